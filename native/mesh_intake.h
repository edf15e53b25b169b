// Mesh intake: validate, weld, repair and orient a polygon soup into a clean triangle mesh.
#pragma once

#include "progress.h"
#include "types.h"

namespace light_transfer {

struct IntakeParameters {
  /// Vertices closer than this fraction of the bounding-box diagonal are welded. [0, 1e-3]
  double weld_tolerance = 1e-7;
};

struct IntakeResult {
  /// The repaired mesh: welded, degenerate faces dropped, consistently oriented where possible,
  /// non-manifold vertices split.  Every non-degenerate input triangle appears exactly once; a
  /// repeat of an earlier triangle (the same welded vertices in the same winding, e.g. a mesh
  /// with every face doubled) is the face it repeats.  Two-sided faces (the same vertices in the
  /// opposite winding, such as glass) are kept.
  TriangleMesh mesh;
  /// #mesh.F: index of the input face each output face came from.
  VectorXi face_to_input;
  /// #F input: index of the output face an input face became (for a repeat: the face it repeats),
  /// or -1 for a dropped degenerate face.
  VectorXi input_to_face;
  /// Number of input faces that repeat an earlier one (same vertices, same winding) and were
  /// merged into it.
  int merged_duplicates = 0;
  /// Number of input faces dropped because they had (near) zero area or repeated vertices.
  int dropped_degenerate = 0;
  /// Number of input vertices merged into another one by welding.
  int welded_vertices = 0;
  /// Number of vertices added to split non-manifold edges and vertices or to resolve
  /// orientation conflicts (CGAL orient_polygon_soup); 0 for a clean manifold input.
  int split_vertices = 0;
  /// Number of closed connected components whose faces were all reversed to face outward.
  int flipped_components = 0;
};

/// Validates and repairs a triangle soup: validates the input, welds vertices within
/// params.weld_tolerance x bounding-box diagonal of each other, but never more than a hundredth
/// of the median edge length (a stray vertex far away must not weld a whole part into a point;
/// the first vertex of a cluster in index order is kept), drops faces with repeated or collinear
/// vertices, then runs CGAL's orient_polygon_soup, which duplicates the points of non-manifold
/// edges and vertices, on every connected component that is not already a consistently oriented
/// manifold (not repair_polygon_soup, whose duplicate polygon removal would lose input faces such
/// as two-sided glass; its point merging and isolated-point removal have nothing to do after the
/// weld); finally every closed component is turned to enclose positive volume (outward normals,
/// as SDF needs).  Every repaired component is checked to convert to a CGAL Surface_mesh with every
/// face kept (a component found clean is one by construction).
/// @param[in] V  #V x 3 vertex positions, world units; every coordinate must be finite.
/// @param[in] F  #F x 3 vertex indices into V.
/// @param[in] progress  called as progress(fraction, "mesh intake") at least every 0.05 s of
///        work; CGAL's orient_polygon_soup of one connected component that is not already a
///        consistently oriented manifold (clean components skip it) runs on a thread of its own
///        (detail/abandonable_call.h), so that a cancel inside it returns within a poll too;
///        returning false cancels.
/// @throws Cancelled when progress returned false.
/// @return the repaired mesh and the maps between its faces and the input faces.
/// @throws std::invalid_argument "mesh intake: ..." for empty arrays, non-finite coordinates or
///         coordinates beyond +-1e100,
///         indices out of range, or a mesh without a single non-degenerate triangle, or a
///         weld_tolerance outside [0, 1e-3].
/// @throws std::runtime_error "mesh intake: ..." if the repaired soup still is not a mesh.
IntakeResult intake_mesh(const MatrixX3d& V, const MatrixX3i& F,
                         const IntakeParameters& params = {},
                         const ProgressCallback& progress = {});

}  // namespace light_transfer
