#include "detail/synth_voxel_lookup.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace light_transfer::detail {

std::int64_t SynthVoxelLookup::key(std::int64_t i, std::int64_t j, std::int64_t k) {
  constexpr std::int64_t kBias = 1 << 20;
  return ((i + kBias) << 42) ^ ((j + kBias) << 21) ^ (k + kBias);
}

SynthVoxelLookup::SynthVoxelLookup(const VoxelShell& shell) : shell_(shell) {
  index_.reserve(static_cast<std::size_t>(shell.ijk.rows()) * 2);
  for (int n = 0; n < shell.ijk.rows(); ++n)
    index_.emplace(key(shell.ijk(n, 0), shell.ijk(n, 1), shell.ijk(n, 2)), n);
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
  constexpr int kMaxRing = 6;
  for (int ring = 0; ring <= kMaxRing; ++ring) {
    for (int di = -ring; di <= ring; ++di)
      for (int dj = -ring; dj <= ring; ++dj)
        for (int dk = -ring; dk <= ring; ++dk) {
          if (std::max({std::abs(di), std::abs(dj), std::abs(dk)}) != ring) continue;
          auto it = index_.find(key(ci + di, cj + dj, ck + dk));
          if (it != index_.end()) consider(it->second);
        }
    // Every voxel outside the searched cube is farther than (ring + 0.5) h from p.
    if (best >= 0 && std::sqrt(best_d2) <= (ring + 0.5) * h) return best;
  }
  for (int n = 0; n < shell_.centers.rows(); ++n) consider(n);
  return best;
}

std::vector<int> SynthVoxelLookup::within(const Vector3d& p, double radius) const {
  const double h = shell_.voxel_size;
  const std::int64_t lo_i = std::llround(std::floor((p.x() - radius) / h)),
                     hi_i = std::llround(std::ceil((p.x() + radius) / h));
  const std::int64_t lo_j = std::llround(std::floor((p.y() - radius) / h)),
                     hi_j = std::llround(std::ceil((p.y() + radius) / h));
  const std::int64_t lo_k = std::llround(std::floor((p.z() - radius) / h)),
                     hi_k = std::llround(std::ceil((p.z() + radius) / h));
  std::vector<int> out;
  for (std::int64_t i = lo_i; i <= hi_i; ++i)
    for (std::int64_t j = lo_j; j <= hi_j; ++j)
      for (std::int64_t k = lo_k; k <= hi_k; ++k) {
        auto it = index_.find(key(i, j, k));
        if (it == index_.end()) continue;
        if ((shell_.centers.row(it->second).transpose() - p).norm() <= radius)
          out.push_back(it->second);
      }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace light_transfer::detail
