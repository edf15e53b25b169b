// Mesh intake: validate, weld, repair and orient a polygon soup into a clean triangle mesh.
#pragma once

#include "types.h"

namespace light_transfer {

struct IntakeParameters {
  /// Vertices closer than this fraction of the bounding-box diagonal are welded. [0, 1e-3]
  double weld_tolerance = 1e-7;
};

struct IntakeResult {
  /// The repaired mesh: welded, degenerate faces dropped, consistently oriented where possible,
  /// non-manifold vertices split.  Every non-degenerate input triangle appears exactly once.
  TriangleMesh mesh;
  /// #mesh.F: index of the input face each output face came from.
  VectorXi face_to_input;
  /// #F input: index of the output face an input face became, or -1 for a dropped degenerate face.
  VectorXi input_to_face;
  /// Number of input faces dropped because they had (near) zero area or repeated vertices.
  int dropped_degenerate = 0;
};

/// Validates and repairs a triangle soup.
/// @param[in] V  #V x 3 vertex positions, world units; every coordinate must be finite.
/// @param[in] F  #F x 3 vertex indices into V.
/// @return the repaired mesh and the maps between its faces and the input faces.
/// @throws std::invalid_argument "mesh intake: ..." for empty arrays, non-finite coordinates,
///         indices out of range, or a mesh without a single non-degenerate triangle.
IntakeResult intake_mesh(const MatrixX3d& V, const MatrixX3i& F, const IntakeParameters& params = {});

}  // namespace light_transfer
