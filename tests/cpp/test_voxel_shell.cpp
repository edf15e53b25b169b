// Tests of voxel_shell.h: the shell is exactly the voxels within h*sqrt(3)/2 of the surface.
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_meshes.h"
#include "voxel_shell.h"

using namespace light_transfer;

namespace {

const double kHalfDiagonal = std::sqrt(3.0) / 2.0;

TriangleMesh read_mesh(const std::string& relative) { return test::shared_mesh(relative); }

TriangleMesh unit_cube() {
  TriangleMesh m;
  m.V.resize(8, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1;
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6,
      3, 0, 4, 3, 4, 7;
  return m;
}

/// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5): written
/// here independently of the library's code.
Vector3d closest_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b,
                             const Vector3d& c) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double brute_distance(const TriangleMesh& m, const Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    if ((b - a).cross(c - a).norm() <= 0) continue;
    best = std::min(best, (closest_on_triangle(p, a, b, c) - p).norm());
  }
  return best;
}

double face_distance(const TriangleMesh& m, int f, const Vector3d& p) {
  const Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
  return (closest_on_triangle(p, a, b, c) - p).norm();
}

/// Checks the shell against brute force: soundness (every voxel within the half diagonal, with the
/// closest face / point right), completeness (every lattice point of the box within the half
/// diagonal is a voxel, and every random surface sample falls in a voxel), order and lookup.
void check_shell(const TriangleMesh& m, double h, int samples) {
  const VoxelShell s = voxelize_shell(m, h);
  ASSERT_GT(s.ijk.rows(), 0);
  ASSERT_EQ(s.voxel_size, h);
  const double r = kHalfDiagonal * h;
  for (Eigen::Index v = 0; v < s.ijk.rows(); ++v) {
    const Vector3d c = s.centers.row(v);
    ASSERT_NEAR((c - s.ijk.row(v).cast<double>().transpose() * h).norm(), 0.0, 1e-12);
    const double d = brute_distance(m, c);
    ASSERT_LE(d, r * (1 + 1e-9)) << "voxel " << v << " is outside the shell";
    const double tol = 1e-9 * h + 1e-13 * c.norm();  // double rounding of the coordinates
    ASSERT_NEAR((s.closest_point.row(v) - c.transpose()).norm(), d, tol);
    ASSERT_NEAR(face_distance(m, s.closest_face[v], c), d, tol);
    ASSERT_NEAR(s.normal.row(v).norm(), 1.0, 1e-12);
    const int f = s.closest_face[v];
    const Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1));
    ASSERT_NEAR(s.normal.row(v).dot(b - a), 0.0, 1e-9 * (b - a).norm());
    ASSERT_EQ(s.find(s.ijk(v, 0), s.ijk(v, 1), s.ijk(v, 2)), v);
    if (v > 0) {
      const std::array<int, 3> prev{s.ijk(v - 1, 0), s.ijk(v - 1, 1), s.ijk(v - 1, 2)};
      const std::array<int, 3> cur{s.ijk(v, 0), s.ijk(v, 1), s.ijk(v, 2)};
      ASSERT_LT(prev, cur) << "voxels are not sorted";
    }
  }
  // Completeness over every lattice point of the box grown by one voxel.
  const Eigen::Array3i lo = (m.V.colwise().minCoeff().array() / h).floor().cast<int>() - 1;
  const Eigen::Array3i hi = (m.V.colwise().maxCoeff().array() / h).ceil().cast<int>() + 1;
  long inside = 0;
  for (int i = lo[0]; i <= hi[0]; ++i)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int k = lo[2]; k <= hi[2]; ++k) {
        const double d = brute_distance(m, Vector3d(i, j, k) * h);
        const int v = s.find(i, j, k);
        if (d <= r * (1 - 1e-9)) {
          ASSERT_GE(v, 0) << "lattice point " << i << " " << j << " " << k << " is missing";
          ++inside;
        }
        if (d > r * (1 + 1e-9)) ASSERT_EQ(v, -1);
      }
  EXPECT_GE(s.ijk.rows(), inside);
  // Random surface samples (area-weighted, seeded) fall in shell voxels.
  std::mt19937_64 rng(7);
  std::vector<double> area(static_cast<std::size_t>(m.F.rows()));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    area[static_cast<std::size_t>(f)] = (b - a).cross(c - a).norm();
  }
  std::discrete_distribution<int> pick(area.begin(), area.end());
  std::uniform_real_distribution<double> u(0, 1);
  for (int n = 0; n < samples; ++n) {
    const int f = pick(rng);
    double x = u(rng), y = u(rng);
    if (x + y > 1) x = 1 - x, y = 1 - y;
    const Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    const Vector3d p = a + x * (b - a) + y * (c - a);
    const Eigen::Vector3i ijk = (p / h).array().round().cast<int>();
    ASSERT_GE(s.find(ijk[0], ijk[1], ijk[2]), 0) << "surface sample " << n << " has no voxel";
  }
}

}  // namespace

TEST(VoxelShell, UnitCubeCountIsKnown) {
  // At h = 1/32 the lattice points within h*sqrt(3)/2 of the cube's surface are exactly those on
  // it (the next layer is h away): 33^3 - 31^3 voxels.
  const VoxelShell s = voxelize_shell(unit_cube(), 1.0 / 32);
  EXPECT_EQ(s.ijk.rows(), 33 * 33 * 33 - 31 * 31 * 31);
}

TEST(VoxelShell, UnitCubeMatchesBruteForce) { check_shell(unit_cube(), 1.0 / 13.7, 20000); }

TEST(VoxelShell, RotatedCubeMatchesBruteForce) {
  TriangleMesh m = unit_cube();
  const Matrix3d rot = Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  m.V = (m.V * rot.transpose()).rowwise() + Eigen::RowVector3d(0.31, -0.17, 2.05);
  check_shell(m, 1.0 / 12.3, 20000);
}

TEST(VoxelShell, CactusMatchesBruteForce) {
  const TriangleMesh m = read_mesh("cgal/cactus.off");
  check_shell(m, voxel_size_for(m.V, 20), 20000);
}

TEST(VoxelShell, FarFromTheOriginMatchesBruteForce) {
  // Millions of voxels away from the origin (a Blender scene's far corner): float index-space
  // coordinates there would be off by a fraction of a voxel.
  TriangleMesh m = read_mesh("cgal/cactus.off");
  const double h = voxel_size_for(m.V, 24);
  m.V.rowwise() += Eigen::RowVector3d(3e6 * h, -2.5e6 * h, 1.7e6 * h);
  check_shell(m, h, 20000);
}

TEST(VoxelShell, TinyAndHugeCopiesHaveTheSameVoxels) {
  // A model 1e-4 units across (h ~ 1e-6) raised OpenVDB's "Non-zero scale values required".
  const TriangleMesh m = read_mesh("cgal/cactus.off");
  const double h = voxel_size_for(m.V, 24);
  const VoxelShell base = voxelize_shell(m, h);
  for (const double scale :
       {1e-4 / (m.V.colwise().maxCoeff() - m.V.colwise().minCoeff()).maxCoeff(), 1e4}) {
    TriangleMesh scaled = m;
    scaled.V *= scale;
    check_shell(scaled, h * scale, 2000);
    const VoxelShell s = voxelize_shell(scaled, h * scale);
    ASSERT_EQ(s.ijk.rows(), base.ijk.rows()) << scale;
    EXPECT_TRUE(s.ijk == base.ijk) << scale;
  }
}

TEST(VoxelShell, AStrayTriangleFarAwayLeavesTheOthersNonDegenerate) {
  // One unit triangle 1e12 units away from a unit cube: the degenerate-triangle test relative to
  // the whole mesh's extent (area < 1e-24 x 1e24) dropped every triangle.
  TriangleMesh m = unit_cube();
  const Eigen::Index n = m.V.rows();
  m.V.conservativeResize(n + 3, 3);
  m.V.row(n) << 1e12, 0, 0;
  m.V.row(n + 1) << 1e12 + 1, 0, 0;
  m.V.row(n + 2) << 1e12, 1, 0;
  m.F.conservativeResize(m.F.rows() + 1, 3);
  m.F.row(m.F.rows() - 1) << static_cast<int>(n), static_cast<int>(n + 1), static_cast<int>(n + 2);
  const VoxelShell s = voxelize_shell(m, 2000.0);  // 5e8 voxels across: within the 1e9 limit
  EXPECT_GE(s.find(0, 0, 0), 0);
}

TEST(VoxelShell, OpenKenneyRoadMatchesBruteForce) {
  const TriangleMesh m = read_mesh("kenney_city_builder/obj/road-straight-lightposts.obj");
  check_shell(m, voxel_size_for(m.V, 40) * 1.0137, 20000);
}

/// A soup of triangles in every orientation: near-axis-aligned, steep, slivers and large ones
/// crossing many slabs, so that every way the rasterizer bounds a triangle's columns (the plane's
/// interval, the box where the plane is too flat along the column) is checked by brute force.
TEST(VoxelShell, RandomSoupInEveryOrientationMatchesBruteForce) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  TriangleMesh m;
  const int n = 60;
  m.V.resize(3 * n, 3);
  m.F.resize(n, 3);
  for (int t = 0; t < n; ++t) {
    const Vector3d a(u(rng), u(rng), u(rng));
    Vector3d e1(u(rng), u(rng), u(rng)), e2(u(rng), u(rng), u(rng));
    if (t % 4 == 1) e1[t % 3] *= 1e-3;       // nearly perpendicular to an axis
    if (t % 4 == 2) e2 = e1 + 1e-3 * e2;     // a sliver
    if (t % 4 == 3) e1 *= 0.02, e2 *= 0.02;  // smaller than a voxel
    m.V.row(3 * t) = a.transpose();
    m.V.row(3 * t + 1) = (a + e1).transpose();
    m.V.row(3 * t + 2) = (a + e2).transpose();
    m.F.row(t) << 3 * t, 3 * t + 1, 3 * t + 2;
  }
  check_shell(m, 0.093, 5000);
}

TEST(VoxelShell, Deterministic) {
  const TriangleMesh m = read_mesh("cgal/cactus.off");
  const double h = voxel_size_for(m.V, 48);
  const VoxelShell a = voxelize_shell(m, h), b = voxelize_shell(m, h);
  EXPECT_EQ(a.ijk, b.ijk);
  EXPECT_EQ(a.closest_face, b.closest_face);
  EXPECT_EQ(a.closest_point, b.closest_point);
  // The same on one thread: nothing depends on the schedule.
  const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const VoxelShell c = voxelize_shell(m, h);
  EXPECT_EQ(a.ijk, c.ijk);
  EXPECT_EQ(a.closest_face, c.closest_face);
  EXPECT_EQ(a.closest_point, c.closest_point);
}

TEST(VoxelShell, FindOutsideIsMinusOne) {
  const VoxelShell s = voxelize_shell(unit_cube(), 0.1);
  EXPECT_EQ(s.find(5, 5, 5), -1);
  EXPECT_EQ(s.find(1000, -1000, 3), -1);
  EXPECT_GE(s.find(0, 5, 5), 0);
}

TEST(VoxelShell, BudgetFailsBeforeAllocating) {
  const TriangleMesh m = unit_cube();
  try {
    voxelize_shell(m, 1e-4, 1'000'000);  // about 1e8 voxels
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("exceed the budget of 1000000"), std::string::npos) << msg;
    EXPECT_NE(msg.find("lower the resolution to"), std::string::npos) << msg;
  }
  // The suggested resolution fits.
  EXPECT_NO_THROW(voxelize_shell(m, voxel_size_for(m.V, 64), 1'000'000));
}

TEST(VoxelShell, BadInputThrowsInvalidArgument) {
  TriangleMesh m = unit_cube();
  EXPECT_THROW(voxelize_shell(m, 0.0), std::invalid_argument);
  EXPECT_THROW(voxelize_shell(m, -1.0), std::invalid_argument);
  EXPECT_THROW(voxelize_shell(m, std::nan("")), std::invalid_argument);
  TriangleMesh nan = m;
  nan.V(3, 1) = std::nan("");
  EXPECT_THROW(voxelize_shell(nan, 0.1), std::invalid_argument);
  TriangleMesh out = m;
  out.F(2, 2) = 8;
  EXPECT_THROW(voxelize_shell(out, 0.1), std::invalid_argument);
  out.F(2, 2) = -1;
  EXPECT_THROW(voxelize_shell(out, 0.1), std::invalid_argument);
  EXPECT_THROW(voxelize_shell(TriangleMesh{}, 0.1), std::invalid_argument);
  TriangleMesh flat = m;
  flat.F.resize(1, 3);
  flat.F << 0, 1, 1;
  EXPECT_THROW(voxelize_shell(flat, 0.1), std::invalid_argument);
  EXPECT_THROW(voxel_size_for(m.V, 0), std::invalid_argument);
  EXPECT_THROW(voxel_size_for(MatrixX3d::Zero(4, 3), 10), std::invalid_argument);
}

TEST(VoxelShell, VoxelSizeFor) {
  TriangleMesh m = unit_cube();
  m.V.col(1) *= 3.0;
  EXPECT_DOUBLE_EQ(voxel_size_for(m.V, 30), 0.1);
  // A pair: the larger box decides, wherever the parts are.
  const MatrixX3d far = (unit_cube().V.array() + 100.0).matrix();
  EXPECT_DOUBLE_EQ(voxel_size_for(far, m.V, 30), 0.1);
  EXPECT_DOUBLE_EQ(voxel_size_for(far, far, 10), 0.1);
  EXPECT_THROW(voxel_size_for(MatrixX3d::Zero(2, 3), MatrixX3d::Ones(2, 3), 10),
               std::invalid_argument);
}

TEST(VoxelShell, CancelFromProgress) {
  const TriangleMesh m = read_mesh("cgal/cactus.off");
  const double h = voxel_size_for(m.V, 64);
  EXPECT_THROW(
      voxelize_shell(m, h, kDefaultVoxelBudget, [](double, const std::string&) { return false; }),
      Cancelled);
  int calls = 0;
  EXPECT_THROW(voxelize_shell(m, h, kDefaultVoxelBudget,
                              [&](double f, const std::string&) { return ++calls < 3 && f < 0.9; }),
               Cancelled);
  double last = -1;
  bool monotone = true;
  voxelize_shell(m, h, kDefaultVoxelBudget, [&](double f, const std::string&) {
    monotone = monotone && f >= last && f <= 1.0;
    last = f;
    return true;
  });
  EXPECT_TRUE(monotone);
  EXPECT_EQ(last, 1.0);
}
