// Tests of detail/voxel_raster.h: the raster equals a reference that tests every lattice point of
// every triangle's grown box, and its work grows with the voxels near a triangle, not with the
// square of a needle's length.
#include <gtest/gtest.h>
#include <openvdb/math/Proximity.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "detail/voxel_raster.h"
#include "test_meshes.h"
#include "voxel_shell.h"

using namespace light_transfer;

namespace {

using Tris = std::vector<std::array<int, 3>>;

/// The triangles voxelize_shell hands the raster: all but the degenerate ones.
Tris triangles_of(const TriangleMesh& m) {
  Tris tris;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    const double longest =
        std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    if ((b - a).cross(c - a).norm() > 1e-14 * longest)
      tris.push_back({m.F(f, 0), m.F(f, 1), m.F(f, 2)});
  }
  return tris;
}

/// Every lattice point of every triangle's box grown by more than the radius, tested with the
/// same closest-point function: the nearest triangle per point, the lowest id on a tie.
std::vector<detail::ShellVoxel> reference(const MatrixX3d& V, const Tris& tris, double h,
                                          double max_d2) {
  std::map<std::array<int, 3>, std::pair<double, int>> best;
  const double reach = std::sqrt(max_d2) / h + 1.0;
  for (std::size_t t = 0; t < tris.size(); ++t) {
    const auto corner = [&](int q) {
      const auto v = tris[t][static_cast<std::size_t>(q)];
      return openvdb::math::Vec3d(V(v, 0), V(v, 1), V(v, 2));
    };
    const openvdb::math::Vec3d a = corner(0), b = corner(1), c = corner(2);
    std::array<int, 3> lo{}, hi{};
    for (int d = 0; d < 3; ++d) {
      lo[static_cast<std::size_t>(d)] =
          static_cast<int>(std::floor(std::min({a[d], b[d], c[d]}) / h - reach));
      hi[static_cast<std::size_t>(d)] =
          static_cast<int>(std::ceil(std::max({a[d], b[d], c[d]}) / h + reach));
    }
    openvdb::math::Vec3d uvw;
    for (int i = lo[0]; i <= hi[0]; ++i)
      for (int j = lo[1]; j <= hi[1]; ++j)
        for (int k = lo[2]; k <= hi[2]; ++k) {
          const openvdb::math::Vec3d p(static_cast<double>(i) * h, static_cast<double>(j) * h,
                                       static_cast<double>(k) * h);
          const double d2 =
              (openvdb::math::closestPointOnTriangleToPoint(a, b, c, p, uvw) - p).lengthSqr();
          if (!(d2 <= max_d2)) continue;
          const auto [it, fresh] = best.try_emplace({i, j, k}, d2, static_cast<int>(t));
          if (!fresh && d2 < it->second.first) it->second = {d2, static_cast<int>(t)};
        }
  }
  std::vector<detail::ShellVoxel> out;
  for (const auto& [ijk, nearest] : best) out.push_back({ijk[0], ijk[1], ijk[2], nearest.second});
  return out;
}

/// The squared radius voxelize_shell uses (the half diagonal, h^2 * 3/4, and its tolerance).
double shell_d2(double h) { return 0.75 * h * h * (1.0 + 1e-9); }

void expect_equal_to_reference(const MatrixX3d& V, const Tris& tris, double h,
                               const std::string& what) {
  const double max_d2 = shell_d2(h);
  const auto got = detail::rasterize_shell(V, tris, h, max_d2, {}, 0.0, 1.0);
  const auto want = reference(V, tris, h, max_d2);
  ASSERT_GT(want.size(), 0u) << what;
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t v = 0; v < got.size(); ++v) {
    ASSERT_EQ(std::make_tuple(got[v].i, got[v].j, got[v].k, got[v].triangle),
              std::make_tuple(want[v].i, want[v].j, want[v].k, want[v].triangle))
        << what << ", voxel " << v;
  }
}

/// One needle triangle: `length` voxels (h = 1) from a along d, `width` wide at its far end
/// along e (e perpendicular to d).
TriangleMesh needle(const Vector3d& a, const Vector3d& d, const Vector3d& e, double length,
                    double width) {
  TriangleMesh m;
  m.V.resize(3, 3);
  m.V.row(0) = a.transpose();
  m.V.row(1) = (a + length * d.normalized()).transpose();
  m.V.row(2) = (a + length * d.normalized() + width * e.normalized()).transpose();
  m.F.resize(1, 3);
  m.F << 0, 1, 2;
  return m;
}

struct NeedleCase {
  const char* name;
  Vector3d d, e;
};

const std::vector<NeedleCase>& needle_cases() {
  static const std::vector<NeedleCase> cases = {
      {"along x", {1, 0, 0}, {0, 0.6, 0.8}},
      {"general", {1, 0.37, 0.21}, Vector3d(1, 0.37, 0.21).cross(Vector3d(0.2, 1, 0.3))},
      // In a plane x = const (normal along x): columns cannot use the plane's interval.
      {"diagonal in a slab", {0, 1, 1}, {0, 1, -1}},
      {"diagonal across slabs", {1, 1, 1}, {1, -1, 0}},
      {"diagonal, steep", {0, 1, 1}, {1, 0, 0}},
  };
  return cases;
}

}  // namespace

TEST(VoxelRaster, RealMeshesEqualTheReferenceAtSeveralResolutions) {
  for (const char* name : {"cgal/cactus.off", "cgal/u_arch.off",
                           "kenney_city_builder/obj/road-straight-lightposts.obj",
                           "kenney_castle_kit/obj/towerSquareArch.obj"}) {
    const TriangleMesh m = test::shared_mesh(name);
    const Tris tris = triangles_of(m);
    for (const int resolution : {8, 24, 64}) {
      const double h = voxel_size_for(m.V, resolution);
      expect_equal_to_reference(m.V, tris, h,
                                std::string(name) + " at " + std::to_string(resolution));
    }
  }
}

/// Needles, slivers and large triangles in every orientation, and the needles above.
TEST(VoxelRaster, NeedlesAndSliversEqualTheReference) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  TriangleMesh m;
  const int n = 80;
  m.V.resize(3 * n, 3);
  m.F.resize(n, 3);
  for (int t = 0; t < n; ++t) {
    const Vector3d a(u(rng), u(rng), u(rng));
    Vector3d e1(u(rng), u(rng), u(rng)), e2(u(rng), u(rng), u(rng));
    if (t % 4 == 1) e1 *= 3.0, e2 = e1 + 0.002 * e2;  // a needle
    if (t % 4 == 2) e1[t % 3] *= 1e-3;                // nearly perpendicular to an axis
    if (t % 4 == 3) e1 *= 0.02, e2 *= 0.02;           // smaller than a voxel
    m.V.row(3 * t) = a.transpose();
    m.V.row(3 * t + 1) = (a + e1).transpose();
    m.V.row(3 * t + 2) = (a + e2).transpose();
    m.F.row(t) << 3 * t, 3 * t + 1, 3 * t + 2;
  }
  for (const double h : {0.093, 0.031}) expect_equal_to_reference(m.V, triangles_of(m), h, "soup");
  for (const NeedleCase& c : needle_cases()) {
    const TriangleMesh one = needle(Vector3d(0.3, -0.2, 0.45), c.d, c.e, 60.0, 0.4);
    expect_equal_to_reference(one.V, triangles_of(one), 1.0, c.name);
  }
}

// Found by CI's tests/fuzz/fuzz_voxelize (corpus/voxelize/crash-needle-quadratic-timeout): each
// slab a needle crosses walked the needle's whole box range on its other in-slab axis, so a
// needle's tests grew with the square of its length (1,000 / 2,000 / 4,000 voxels long: 0.12 /
// 0.37 / 1.38 s; a 70k-voxel needle within the voxel budget would take minutes).
TEST(VoxelRaster, ANeedlesWorkGrowsLinearlyWithItsLength) {
  for (const NeedleCase& c : needle_cases()) {
    std::uint64_t previous = 0;
    for (const double length : {500.0, 1000.0, 2000.0}) {
      const TriangleMesh one = needle(Vector3d(0.3, -0.2, 0.45), c.d, c.e, length, 0.4);
      std::uint64_t tests = 0;
      const auto voxels = detail::rasterize_shell(one.V, triangles_of(one), 1.0, shell_d2(1.0), {},
                                                  0.0, 1.0, &tests);
      ASSERT_GT(voxels.size(), static_cast<std::size_t>(length)) << c.name;
      // A few tests per voxel found, and doubling the length at most ~doubles them.
      EXPECT_LT(tests, 12 * voxels.size()) << c.name << " at " << length;
      if (previous > 0)
        EXPECT_LT(static_cast<double>(tests), 2.2 * static_cast<double>(previous))
            << c.name << " at " << length;
      previous = tests;
    }
  }
}
