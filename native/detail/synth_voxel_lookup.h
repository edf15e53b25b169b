// Shell voxels near world points, by columns of the voxel lattice (synthesis internals).
#pragma once

#include <cstdint>
#include <vector>

#include "types.h"
#include "voxel_shell.h"

namespace light_transfer::detail {

/// Neighbour queries on a shell's voxels.  The voxels are kept in (i, j, k) order in columns of
/// one (i, j) each, found by an open-addressing hash of (i, j); a query visits only the columns
/// whose axis passes within its radius and, in each, the k range it spans (binary search), so a
/// query of radius 1.75 h at a voxel centre visits 9 columns instead of 125 cells.  A shell whose
/// ijk rows are not sorted (voxelize_shell sorts them) is looked up through a sorted permutation.
/// Keeps a reference to the shell, which must outlive it.
class SynthVoxelLookup {
 public:
  explicit SynthVoxelLookup(const VoxelShell& shell);

  /// Index of the shell voxel whose centre is nearest to `p` (world units); ties to the smaller
  /// index.  The shell must not be empty.
  int nearest(const Vector3d& p) const;

  /// Indices (ascending) of the shell voxels whose centres lie within `radius` of `p` (distance
  /// <= radius, world units).
  std::vector<int> within(const Vector3d& p, double radius) const;

  /// within() into `out` (cleared first), reusing its storage.
  void within(const Vector3d& p, double radius, std::vector<int>* out) const;

 private:
  struct Column {
    std::int32_t i = 0, j = 0;
    int begin = 0, end = 0;  ///< rows [begin, end) of order_ / k_.
  };
  /// The column (i, j), or null.
  const Column* column(std::int64_t i, std::int64_t j) const;

  const VoxelShell& shell_;
  bool sorted_ = true;           ///< shell rows already in (i, j, k) order.
  std::vector<int> order_;       ///< shell rows in (i, j, k) order (empty when sorted_).
  std::vector<std::int32_t> k_;  ///< k of each row of that order.
  std::vector<Column> columns_;
  std::vector<int> slots_;  ///< open addressing: column index + 1, 0 = empty; size a power of 2.
};

}  // namespace light_transfer::detail
