// Surface-shell voxelization of a triangle mesh (exact, in double precision).
#pragma once

#include <cstdint>
#include <memory>

#include "progress.h"
#include "types.h"

namespace light_transfer {

/// Default ceiling on the number of shell voxels one call may produce (about 1.5 GB of output).
constexpr std::int64_t kDefaultVoxelBudget = 20'000'000;

/// The voxels whose centres lie within half a voxel diagonal (h*sqrt(3)/2) of the surface.
/// Voxel (i, j, k) has its centre at (i, j, k) * voxel_size in world units (OpenVDB's convention).
struct VoxelShell {
  double voxel_size = 0.0;  ///< h, world units.
  MatrixX3c ijk;            ///< #N x 3 voxel coordinates, sorted lexicographically (i, j, k).
  MatrixX3d centers;        ///< #N x 3 world-space voxel centres.
  VectorXi closest_face;    ///< #N index of the closest triangle of the voxelized mesh.
  MatrixX3d closest_point;  ///< #N x 3 closest surface point, world units.
  MatrixX3d normal;         ///< #N x 3 unit normal of the closest triangle.

  /// Index of voxel (i, j, k) in the arrays above, or -1 when it is not a shell voxel.
  int find(int i, int j, int k) const;

  /// Builds the lookup used by find(); voxelize_shell calls it.
  void build_index();

 private:
  struct Index;
  std::shared_ptr<const Index> index_;
};

/// Voxelizes the surface shell of a mesh exactly: every voxel centre within h*sqrt(3)/2 of a
/// triangle (up to 1e-9 relative), found slab by slab from each triangle's box and plane
/// (detail/voxel_raster.h), its distance to every triangle near it computed in double precision
/// (OpenVDB's closestPointOnTriangleToPoint), so that closest_face / closest_point are the true
/// closest ones.  Work is about the number of (voxel, triangle within h*sqrt(3)/2) pairs, memory
/// the shell plus one slab of candidates per thread; no distance grid is built.  Deterministic
/// for any thread count (ties go to the lowest face index).  Degenerate (zero-area) triangles
/// are skipped.
/// @param[in] mesh         triangles in world units: a mesh from intake_mesh or a raw soup (may be
///                         open); V finite, F indices in range, at least one non-degenerate face.
/// @param[in] voxel_size   h > 0, world units.
/// @param[in] voxel_budget maximum shell voxels.  The count is estimated before anything is
///                         allocated, by the polyhedral tube formula (2 r A + sum of edge fold
///                         angle / 2 * r^2 * L, r = h*sqrt(3)/2, over h^3; 1.0 to 1.7 times the
///                         real count on the project's meshes), and checked again exactly.
/// @param[in] progress     called between chunks with fractions in [0, 1]; false cancels.
/// @return the shell; closest_face indexes rows of mesh.F.
/// @throws std::invalid_argument "voxelize: ..." for h <= 0 or not finite, empty arrays,
///         non-finite coordinates, indices out of range, only degenerate faces, and when the
///         voxel count exceeds the budget ("voxelize: about N voxels exceed the budget of M;
///         lower the resolution to R").
/// @throws Cancelled when progress returns false.
VoxelShell voxelize_shell(const TriangleMesh& mesh, double voxel_size,
                          std::int64_t voxel_budget = kDefaultVoxelBudget,
                          const ProgressCallback& progress = {});

/// h = longest bounding-box side / resolution: the METHOD.md rule for one mesh or pair of meshes.
/// @throws std::invalid_argument for resolution < 1 or an empty / degenerate box.
double voxel_size_for(const MatrixX3d& V, int resolution);

/// h for a pair of parts measured in the same units (METHOD.md stage 3): the longest
/// bounding-box side of the larger part (each box taken on its own, wherever the parts are)
/// / resolution.
/// @throws std::invalid_argument for resolution < 1, or when both boxes are single points.
double voxel_size_for(const MatrixX3d& A, const MatrixX3d& B, int resolution);

}  // namespace light_transfer
