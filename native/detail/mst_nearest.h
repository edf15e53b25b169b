// Nearest-neighbour index over a fixed point set (CGAL Kd-tree), used by the MST transfer to
// attach lights to shell voxels and to map attach voxels into the target.
#pragma once

#include <memory>

#include "types.h"
#include "voxel_shell.h"

namespace light_transfer::detail {

/// A Kd-tree over #P points.  Built once; const queries are safe from several threads.
class NearestPointIndex {
 public:
  /// @param[in] points  #P x 3 points (P >= 1), any units.
  /// @throws std::invalid_argument when points is empty.
  explicit NearestPointIndex(const MatrixX3d& points);
  ~NearestPointIndex();
  NearestPointIndex(NearestPointIndex&&) noexcept;
  NearestPointIndex& operator=(NearestPointIndex&&) noexcept;

  /// Row of the point nearest to q (Euclidean).
  int nearest(const Vector3d& q) const;
  /// Nearest row for each query row (parallel, deterministic).
  VectorXi nearest(const MatrixX3d& queries) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// For each query row the shell voxel whose centre is nearest to it, as NearestPointIndex over
/// shell.centers gives it: a query strictly inside the cube of half-side h/2 (up to 1e-9
/// relative) round its rounded lattice voxel takes that voxel when it is a shell voxel (every
/// other lattice centre is then strictly farther); the others (outside the shell, on a cell's
/// boundary) go to a Kd-tree over the centres, built only when one does.
/// @param[in] shell    an indexed shell (voxelize_shell's) of at least one voxel.
/// @param[in] queries  #Q x 3 points, world units.
/// @throws std::invalid_argument for an empty shell.
VectorXi nearest_shell_voxels(const VoxelShell& shell, const MatrixX3d& queries);

}  // namespace light_transfer::detail
