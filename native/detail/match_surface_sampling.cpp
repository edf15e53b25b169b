#include "detail/match_surface_sampling.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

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
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  const auto uniform01 = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  MatrixX3d out(count, 3);
  for (int i = 0; i < count; ++i) {
    const double u = uniform01() * area;
    Eigen::Index f = std::upper_bound(cdf.data(), cdf.data() + nf, u) - cdf.data();
    if (f >= nf) f = nf - 1;
    const double r1 = std::sqrt(uniform01()), r2 = uniform01();
    const Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    out.row(i) = ((1.0 - r1) * a + r1 * (1.0 - r2) * b + r1 * r2 * c).transpose();
  }
  return out;
}

}  // namespace light_transfer::detail
