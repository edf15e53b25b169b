#include "detail/match_surface_sampling.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace light_transfer::detail {

MatrixX3d sample_surface(const TriangleMesh& mesh, int count, std::uint64_t seed) {
  const auto& V = mesh.V;
  const auto& F = mesh.F;
  const Eigen::Index nf = F.rows();
  if (nf == 0 || count < 1) throw std::invalid_argument("surface sampling: empty mesh");
  VectorXd cdf(nf);
  double area = 0.0;
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
    cdf[f] = area;
  }
  if (!(area > 0.0) || !std::isfinite(area))
    throw std::invalid_argument("surface sampling: the mesh has zero surface area");
  // A guide table (Chen and Asau 1974): for each of nf equal slices of [0, area), the first face
  // whose cumulative area exceeds the slice's start.  The walk from it ends on exactly the face
  // std::upper_bound(cdf, u) finds, whatever the slices' rounding, so the draws are unchanged;
  // it is under two steps on average where the binary search took log2(nf) unpredictable ones.
  const double per_slice = static_cast<double>(nf) / area;
  std::vector<Eigen::Index> guide(static_cast<std::size_t>(nf) + 1);
  for (Eigen::Index s = 0, f = 0; s <= nf; ++s) {
    while (f < nf && cdf[f] <= static_cast<double>(s) / per_slice) ++f;
    guide[static_cast<std::size_t>(s)] = f;
  }
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  const auto uniform01 = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  MatrixX3d out(count, 3);
  for (int i = 0; i < count; ++i) {
    const double u = uniform01() * area;
    const double slice = std::clamp(u * per_slice, 0.0, static_cast<double>(nf));
    Eigen::Index f = guide[static_cast<std::size_t>(slice)];
    while (f > 0 && cdf[f - 1] > u) --f;
    while (f < nf && cdf[f] <= u) ++f;
    if (f >= nf) f = nf - 1;
    const double r1 = std::sqrt(uniform01()), r2 = uniform01();
    const Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    out.row(i) = ((1.0 - r1) * a + r1 * (1.0 - r2) * b + r1 * r2 * c).transpose();
  }
  return out;
}

}  // namespace light_transfer::detail
