#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "detail/match_surface_sampling.h"

using namespace light_transfer;

namespace {

/// The sampler as it was before the guide table: the face by std::upper_bound on the area CDF.
MatrixX3d binary_search_samples(const TriangleMesh& mesh, int count, std::uint64_t seed) {
  const auto& V = mesh.V;
  const auto& F = mesh.F;
  const Eigen::Index nf = F.rows();
  VectorXd cdf(nf);
  double area = 0.0;
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
    cdf[f] = area;
  }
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

/// n triangles of areas spread over `decades` orders of magnitude, every `zero_every`-th one
/// degenerate (zero area), in random order.
TriangleMesh uneven_soup(int n, double decades, int zero_every, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  TriangleMesh m;
  m.V.resize(3 * n, 3);
  m.F.resize(n, 3);
  for (int t = 0; t < n; ++t) {
    const double s = std::pow(10.0, -decades * u(rng));
    const Vector3d o(u(rng) * 100, u(rng) * 100, u(rng) * 100);
    m.V.row(3 * t) = o.transpose();
    m.V.row(3 * t + 1) = (o + Vector3d(s, 0, 0)).transpose();
    m.V.row(3 * t + 2) =
        (zero_every > 0 && t % zero_every == 0 ? o + Vector3d(2 * s, 0, 0) : o + Vector3d(0, s, 0))
            .transpose();
    m.F.row(t) << 3 * t, 3 * t + 1, 3 * t + 2;
  }
  return m;
}

}  // namespace

TEST(SurfaceSampling, GuideTableDrawsTheFacesOfTheBinarySearch) {
  // Even areas, areas over 12 decades, runs of zero-area faces, one face holding nearly all the
  // area (every other face crowds into one slice of the guide table), a single face.
  std::vector<TriangleMesh> meshes = {uneven_soup(500, 0.0, 0, 1), uneven_soup(2000, 12.0, 0, 2),
                                      uneven_soup(3000, 3.0, 3, 3), uneven_soup(1, 0.0, 0, 4)};
  TriangleMesh dominant = uneven_soup(4000, 8.0, 5, 5);
  dominant.V.row(1) << 1e6, 0, 0;  // face 0 becomes huge
  dominant.V.row(2) << 0, 1e6, 0;
  meshes.push_back(dominant);
  for (std::size_t m = 0; m < meshes.size(); ++m)
    for (std::uint64_t seed : {0ULL, 7ULL, 0xffffffffffffffffULL}) {
      const MatrixX3d got = detail::sample_surface(meshes[m], 20000, seed);
      const MatrixX3d want = binary_search_samples(meshes[m], 20000, seed);
      EXPECT_TRUE((got.array() == want.array()).all()) << "mesh " << m << " seed " << seed;
    }
}

TEST(SurfaceSampling, RefusesEmptyAndZeroAreaMeshes) {
  EXPECT_THROW(detail::sample_surface(TriangleMesh{}, 10, 0), std::invalid_argument);
  EXPECT_THROW(detail::sample_surface(uneven_soup(10, 0.0, 1, 0), 10, 0), std::invalid_argument);
  EXPECT_THROW(detail::sample_surface(uneven_soup(10, 0.0, 0, 0), 0, 0), std::invalid_argument);
}
