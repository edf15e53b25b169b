// Shape Diameter Function segmentation (CGAL Surface_mesh_segmentation) into connected parts.
#pragma once

#include "progress.h"
#include "types.h"

namespace light_transfer {

/// Defaults: CGAL's SDF cone and ray count and k = 5 (METHOD.md stage 1); lambda = 0.08 and the
/// merging of similar adjacent parts chosen on the Princeton segmentation benchmark subset (53
/// meshes; mean Rand Index error against the human segmentations, bench_segmentation.py):
/// k = 5 and lambda 0 -> 0.261, 0.08 -> 0.2515, 0.26 (CGAL's default) -> 0.360, which
/// collapses thin-limbed shapes such as the hand into one part; + merging with the boundary's
/// mean signed dihedral angle (convex edges cancelling concave ones), merge_contrast 0.2,
/// concavity_weight 2 -> 0.2144; with its mean concave angle (convex edges count 0),
/// merge_contrast 0.5, concavity_weight 5 -> 0.1887 (held out: chosen on alternate meshes of
/// each category 0.173 / 0.203 on the rest, leave-one-category-out 0.189).  Finer graph cuts
/// (k = 3, lambda = 0.03) split the wall block of the Kenney city-builder buildings into 4-9
/// parts (window recesses behind concave creases), so k and lambda stay.
struct SegmentationParameters {
  double cone_angle = 2.0 * 3.14159265358979323846 / 3.0;  ///< SDF cone aperture, radians. (0, pi)
  int rays = 25;                                           ///< rays per face for SDF. [1, 1000]
  int clusters = 5;                                        ///< soft clusters k. [1, 20]
  double smoothing = 0.08;                                 ///< graph-cut smoothing lambda. [0, 1]
  double min_part_area = 0.005;  ///< parts below this share of total area are merged. [0, 0.5)
  /// Adjacent parts merge while |difference of their mean log SDF| + concavity_weight x their
  /// boundary's mean concave dihedral angle (radians, convex edges 0) is below this
  /// (detail/segmentation_parts.h merge_similar_parts); 0 merges none.  [0, 10], not a run
  /// parameter.
  double merge_contrast = 0.5;
  double concavity_weight = 5.0;  ///< see merge_contrast.  [0, 100], not a run parameter.
};

struct Segmentation {
  /// #F SDF value per face in world units: CGAL's post-processed values (holes filled from the
  /// neighbours, bilateral smoothing) scaled back from [0, 1] with the min/max CGAL returns.
  VectorXd sdf;
  /// #F part label per face: connected components of one CGAL segment id, small parts merged
  /// into their largest neighbour, then similar adjacent parts merged (merge_contrast), labels
  /// 0..part_count-1 in order of first face.
  VectorXi labels;
  int part_count = 0;
};

/// Post-processed SDF per face, in world units: the raw values of sdf_ray_values (CGAL's
/// sdf_values definition, cast in parallel with Embree) with params.cone_angle and params.rays,
/// then CGAL's sdf_values_postprocessing.  Faces where no ray hit anything get their
/// neighbours' average; if no face has a value at all (e.g. a lone open triangle) every value is 0.
/// @param[in] mesh  a mesh from intake_mesh (manifold, triangles); may be open.
/// @throws std::invalid_argument for parameters out of range or an empty mesh;
///         Cancelled when progress says stop.
VectorXd shape_diameter(const TriangleMesh& mesh, const SegmentationParameters& params = {},
                        const ProgressCallback& progress = {});

/// Segments a mesh from per-face SDF values (as from shape_diameter; world units, any scale:
/// they are normalised linearly to [0, 1] as CGAL expects) with CGAL
/// segmentation_from_sdf_values (params.clusters, params.smoothing), then forms parts.
/// @param[in] sdf  #F SDF values, finite and >= 0.
/// @throws std::invalid_argument for parameters out of range or sdf of the wrong size.
Segmentation segment_from_sdf(const TriangleMesh& mesh, const VectorXd& sdf,
                              const SegmentationParameters& params = {},
                              const ProgressCallback& progress = {});

/// Segments a clean triangle mesh (from intake_mesh) into parts: shape_diameter followed by
/// segment_from_sdf on CGAL's own normalised values (so labels equal CGAL's segments as a
/// partition when params.min_part_area = 0).
/// @param[in] mesh  a mesh from intake_mesh; may be open.
/// @throws std::invalid_argument for parameters out of range; Cancelled when progress says stop.
Segmentation segment_sdf(const TriangleMesh& mesh, const SegmentationParameters& params = {},
                         const ProgressCallback& progress = {});

/// Raw SDF values per face as CGAL::sdf_values defines them (no post-processing), the rays cast
/// in parallel with Embree (see detail/sdf_rays.h): the same cone, ray distribution, segment
/// length, acute-exit test, outlier rejection and averaging as CGAL, single-precision traversal
/// with the hit distance recomputed in double.  Values agree with cgal_sdf_values up to ties
/// between nearly equidistant hits; they do not depend on the thread count.
/// @param[in] V, F  a manifold triangle mesh (as from intake_mesh), world units.
/// @param[in] progress  called between chunks of faces (at most about 0.1 s apart).
/// @return #F raw SDF values in world units, -1 where no ray counted.
/// @throws std::invalid_argument as cgal_sdf_values (a non-manifold face included);
///         std::runtime_error if Embree cannot start; Cancelled when progress says stop.
VectorXd sdf_ray_values(const MatrixX3d& V, const MatrixX3i& F,
                        double cone_angle = SegmentationParameters{}.cone_angle,
                        int rays = SegmentationParameters{}.rays,
                        const ProgressCallback& progress = {});

/// A plain call of CGAL::sdf_values (no post-processing) on the mesh built from V, F by
/// CGAL polygon_soup_to_polygon_mesh: the baseline of the benchmark.
/// @return #F raw SDF values in world units, -1 where CGAL found none.
/// @throws std::invalid_argument for empty input, bad indices, parameters out of range or a
///         face CGAL would refuse (non-manifold input: use intake_mesh first).
VectorXd cgal_sdf_values(const MatrixX3d& V, const MatrixX3i& F,
                         double cone_angle = SegmentationParameters{}.cone_angle,
                         int rays = SegmentationParameters{}.rays);

}  // namespace light_transfer
