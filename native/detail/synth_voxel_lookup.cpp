#include "detail/synth_voxel_lookup.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace light_transfer::detail {
namespace {

std::uint64_t column_hash(std::int64_t i, std::int64_t j) {
  std::uint64_t x = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(i)) << 32) |
                    static_cast<std::uint32_t>(j);
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  return x;
}

}  // namespace

SynthVoxelLookup::SynthVoxelLookup(const VoxelShell& shell) : shell_(shell) {
  const int n = static_cast<int>(shell.ijk.rows());
  auto less = [&](int a, int b) {
    for (int c = 0; c < 3; ++c)
      if (shell.ijk(a, c) != shell.ijk(b, c)) return shell.ijk(a, c) < shell.ijk(b, c);
    return a < b;
  };
  for (int v = 1; v < n && sorted_; ++v) sorted_ = less(v - 1, v);
  if (!sorted_) {
    order_.resize(static_cast<std::size_t>(n));
    std::iota(order_.begin(), order_.end(), 0);
    std::sort(order_.begin(), order_.end(), less);
  }
  k_.resize(static_cast<std::size_t>(n));
  for (int q = 0; q < n; ++q) {
    const int v = sorted_ ? q : order_[static_cast<std::size_t>(q)];
    k_[static_cast<std::size_t>(q)] = shell.ijk(v, 2);
    const std::int32_t i = shell.ijk(v, 0), j = shell.ijk(v, 1);
    if (columns_.empty() || columns_.back().i != i || columns_.back().j != j)
      columns_.push_back({i, j, q, q});
    columns_.back().end = q + 1;
  }
  std::size_t size = 16;
  while (size < 2 * columns_.size()) size *= 2;
  slots_.assign(size, 0);
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    std::size_t s = column_hash(columns_[c].i, columns_[c].j) & (size - 1);
    while (slots_[s] != 0) s = (s + 1) & (size - 1);
    slots_[s] = static_cast<int>(c) + 1;
  }
}

const SynthVoxelLookup::Column* SynthVoxelLookup::column(std::int64_t i, std::int64_t j) const {
  if (i < std::numeric_limits<std::int32_t>::min() ||
      i > std::numeric_limits<std::int32_t>::max() ||
      j < std::numeric_limits<std::int32_t>::min() || j > std::numeric_limits<std::int32_t>::max())
    return nullptr;
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t s = column_hash(i, j) & mask;; s = (s + 1) & mask) {
    const int c = slots_[s];
    if (c == 0) return nullptr;
    const Column& col = columns_[static_cast<std::size_t>(c - 1)];
    if (col.i == i && col.j == j) return &col;
  }
}

int SynthVoxelLookup::nearest(const Vector3d& p) const {
  const double h = shell_.voxel_size;
  const std::int64_t ci = std::llround(p.x() / h), cj = std::llround(p.y() / h),
                     ck = std::llround(p.z() / h);
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  auto consider = [&](int n) {
    const double d2 = (shell_.centers.row(n).transpose() - p).squaredNorm();
    if (d2 < best_d2 || (d2 == best_d2 && n < best)) {
      best_d2 = d2;
      best = n;
    }
  };
  // Cubes of growing half-width around p's cell (the voxels of each cube are those of its
  // columns within its k range).
  constexpr int kMaxRing = 6;
  for (int ring = 0; ring <= kMaxRing; ++ring) {
    for (std::int64_t i = ci - ring; i <= ci + ring; ++i)
      for (std::int64_t j = cj - ring; j <= cj + ring; ++j) {
        const Column* col = column(i, j);
        if (!col) continue;
        const auto first = k_.begin() + col->begin, last = k_.begin() + col->end;
        for (auto it = std::lower_bound(first, last, ck - ring); it != last && *it <= ck + ring;
             ++it) {
          const auto q = static_cast<std::size_t>(it - k_.begin());
          consider(sorted_ ? static_cast<int>(q) : order_[q]);
        }
      }
    // Every voxel outside the searched cube is farther than (ring + 0.5) h from p.
    if (best >= 0 && std::sqrt(best_d2) <= (ring + 0.5) * h) return best;
  }
  for (int n = 0; n < shell_.centers.rows(); ++n) consider(n);
  return best;
}

void SynthVoxelLookup::within(const Vector3d& p, double radius, std::vector<int>* out) const {
  out->clear();
  const double h = shell_.voxel_size;
  if (!(radius >= 0.0)) return;
  const std::int64_t lo_i = std::llround(std::floor((p.x() - radius) / h)),
                     hi_i = std::llround(std::ceil((p.x() + radius) / h));
  const std::int64_t lo_j = std::llround(std::floor((p.y() - radius) / h)),
                     hi_j = std::llround(std::ceil((p.y() + radius) / h));
  const std::int64_t lo_k = std::llround(std::floor((p.z() - radius) / h)),
                     hi_k = std::llround(std::ceil((p.z() + radius) / h));
  // A column is skipped only when its axis lies farther than the radius (with a margin for the
  // rounding of the exact test below, which decides).
  const double reach2 = radius * radius * (1.0 + 1e-9) + 1e-300;
  for (std::int64_t i = lo_i; i <= hi_i; ++i) {
    const double dx = static_cast<double>(i) * h - p.x();
    if (dx * dx > reach2) continue;
    for (std::int64_t j = lo_j; j <= hi_j; ++j) {
      const double dy = static_cast<double>(j) * h - p.y();
      if (dx * dx + dy * dy > reach2) continue;
      const Column* col = column(i, j);
      if (!col) continue;
      const auto first = k_.begin() + col->begin, last = k_.begin() + col->end;
      for (auto it = std::lower_bound(first, last, lo_k); it != last && *it <= hi_k; ++it) {
        const auto q = static_cast<std::size_t>(it - k_.begin());
        const int v = sorted_ ? static_cast<int>(q) : order_[q];
        if ((shell_.centers.row(v).transpose() - p).norm() <= radius) out->push_back(v);
      }
    }
  }
  // Columns and k are visited in (i, j, k) order: row order when the shell is sorted.
  if (!sorted_) std::sort(out->begin(), out->end());
}

std::vector<int> SynthVoxelLookup::within(const Vector3d& p, double radius) const {
  std::vector<int> out;
  out.reserve(32);
  within(p, radius, &out);
  return out;
}

}  // namespace light_transfer::detail
