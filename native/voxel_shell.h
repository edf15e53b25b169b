// Surface-shell voxelization of a triangle mesh into an OpenVDB grid.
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

/// Voxelizes the surface shell of a mesh.
/// @param[in] mesh         a mesh from intake_mesh (may be open).
/// @param[in] voxel_size   h > 0, world units.
/// @param[in] voxel_budget maximum shell voxels; the count is estimated before allocating.
/// @throws std::invalid_argument "voxelize: ..." for h <= 0 or not finite, and when the estimated
///         voxel count exceeds the budget (the message gives both numbers and a smaller resolution).
VoxelShell voxelize_shell(const TriangleMesh& mesh, double voxel_size,
                          std::int64_t voxel_budget = kDefaultVoxelBudget,
                          const ProgressCallback& progress = {});

/// h = longest bounding-box side / resolution: the METHOD.md rule for one mesh or pair of meshes.
/// @throws std::invalid_argument for resolution < 1 or an empty / degenerate box.
double voxel_size_for(const MatrixX3d& V, int resolution);

}  // namespace light_transfer
