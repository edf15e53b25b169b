// Shape Diameter Function segmentation (CGAL Surface_mesh_segmentation) into connected parts.
#pragma once

#include "progress.h"
#include "types.h"

namespace light_transfer {

struct SegmentationParameters {
  double cone_angle = 2.0 * 3.14159265358979323846 / 3.0;  ///< SDF cone aperture, radians. (0, pi)
  int rays = 25;                                           ///< rays per face for SDF. [1, 1000]
  int clusters = 5;                                        ///< soft clusters k. [1, 20]
  double smoothing = 0.26;                                 ///< graph-cut smoothing lambda. [0, 1]
  double min_part_area = 0.005;  ///< parts below this share of total area are merged. [0, 0.5)
};

struct Segmentation {
  /// #F raw SDF value per face in world units (after CGAL's post-processing; -1 never remains).
  VectorXd sdf;
  /// #F part label per face: connected components of one CGAL segment id, small parts merged
  /// into their largest neighbour, labels 0..part_count-1 in order of first face.
  VectorXi labels;
  int part_count = 0;
};

/// Segments a clean triangle mesh (from intake_mesh) into parts.
/// @param[in] mesh  a mesh from intake_mesh; may be open.
/// @throws std::invalid_argument for parameters out of range; Cancelled when progress says stop.
Segmentation segment_sdf(const TriangleMesh& mesh, const SegmentationParameters& params = {},
                         const ProgressCallback& progress = {});

}  // namespace light_transfer
