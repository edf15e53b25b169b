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

  /// Calls pair(a, b), a < b, once for every two shell voxels whose (i, j, k) differ by at most
  /// 1 on each axis (26-neighbours, and voxels sharing an ijk), with no hashing or search: each
  /// lattice column is walked against itself and its 4 following columns in (i, j) order.  On a
  /// shell from voxelize_shell (centres = ijk x h) these are the pairs within(centre of a,
  /// r) finds for any r in [sqrt(3) h, 2 h).  Order of the calls: unspecified.
  template <class Pair>
  void for_each_neighbour_pair(Pair&& pair) const;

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

template <class Pair>
void SynthVoxelLookup::for_each_neighbour_pair(Pair&& pair) const {
  auto voxel = [&](int q) { return sorted_ ? q : order_[static_cast<std::size_t>(q)]; };
  // Rows of column `a` against rows of column `b` (b after a, or a itself) whose k differ by at
  // most 1; both k ranges ascend.
  auto walk = [&](const Column& a, const Column& b) {
    const bool same = &a == &b;
    int lo = b.begin;
    for (int qa = a.begin; qa < a.end; ++qa) {
      const std::int64_t ka = k_[static_cast<std::size_t>(qa)];
      while (lo < b.end && k_[static_cast<std::size_t>(lo)] < ka - 1) ++lo;
      for (int qb = same ? qa + 1 : lo; qb < b.end && k_[static_cast<std::size_t>(qb)] <= ka + 1;
           ++qb) {
        const int va = voxel(qa), vb = voxel(qb);
        va < vb ? pair(va, vb) : pair(vb, va);
      }
    }
  };
  const std::size_t nc = columns_.size();
  std::size_t next = 0;  // first column of layer i + 1 at or after (i + 1, j - 1)
  for (std::size_t c = 0; c < nc; ++c) {
    const Column& col = columns_[c];
    walk(col, col);
    if (c + 1 < nc && columns_[c + 1].i == col.i && columns_[c + 1].j == col.j + 1)
      walk(col, columns_[c + 1]);
    // Columns ascend in (i, j): the search for (i + 1, j - 1) only moves forward.
    if (next < c + 1) next = c + 1;
    while (next < nc && (columns_[next].i < static_cast<std::int64_t>(col.i) + 1 ||
                         (columns_[next].i == static_cast<std::int64_t>(col.i) + 1 &&
                          columns_[next].j < static_cast<std::int64_t>(col.j) - 1)))
      ++next;
    for (std::size_t d = next; d < nc && columns_[d].i == static_cast<std::int64_t>(col.i) + 1 &&
                               columns_[d].j <= static_cast<std::int64_t>(col.j) + 1;
         ++d)
      walk(col, columns_[d]);
  }
}

}  // namespace light_transfer::detail
