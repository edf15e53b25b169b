// Tests of shell_geodesics.h: 26-neighbour Dijkstra distances and paths on voxel shells.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "shell_geodesics.h"

using namespace light_transfer;

namespace {

/// The largest overestimate of the 8-neighbour (octile) metric over Euclidean distance, at
/// 22.5 degrees from an axis: sqrt(1 + (sqrt(2) - 1)^2) - 1 = 8.24 %.  The 26-neighbour metric
/// on a voxel layer cannot do better, so this is the bound to hold.
const double kOctileBound = std::sqrt(1.0 + std::pow(std::sqrt(2.0) - 1.0, 2)) - 1.0;

TriangleMesh square(double size) {
  TriangleMesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, size, 0, 0, size, size, 0, 0, size, 0;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 2, 3;
  return m;
}

TriangleMesh cube(const Vector3d& origin, double size) {
  TriangleMesh m;
  m.V.resize(8, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1;
  m.V = (m.V * size).rowwise() + origin.transpose();
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6,
      3, 0, 4, 3, 4, 7;
  return m;
}

double step_length(const VoxelShell& s, int a, int b) {
  const Eigen::Vector3i d = (s.ijk.row(a) - s.ijk.row(b)).transpose().cast<int>();
  if (d.cwiseAbs().maxCoeff() != 1) return -1.0;  // not 26-neighbours
  return s.voxel_size * std::sqrt(static_cast<double>(d.cwiseAbs().sum()));
}

}  // namespace

TEST(ShellGeodesics, PlaneIsEuclideanWithinTheOctileBound) {
  const double h = 1.0 / 64;
  const VoxelShell s = voxelize_shell(square(1.0), h);
  ASSERT_EQ(s.ijk.rows(), 65 * 65);
  const ShellGraph g(s);
  const int src = s.find(32, 32, 0);
  const VectorXd d = g.distances(src);
  double worst = 0.0, mean = 0.0;
  int count = 0;
  for (int v = 0; v < g.voxel_count(); ++v) {
    const double e = (s.centers.row(v) - s.centers.row(src)).norm();
    if (e < 8 * h) continue;
    const double rel = d[v] / e - 1.0;
    EXPECT_GE(rel, -1e-12);
    worst = std::max(worst, rel);
    mean += rel;
    ++count;
  }
  mean /= count;
  EXPECT_LE(worst, kOctileBound + 1e-9);
  EXPECT_LT(mean, 0.08);
  // Along an axis and a diagonal the distance is exact (BFS hop counts would give 1 h per step).
  EXPECT_NEAR(d[s.find(62, 32, 0)], 30 * h, 1e-12);
  EXPECT_NEAR(d[s.find(2, 2, 0)], 30 * std::sqrt(2.0) * h, 1e-12);
  EXPECT_NEAR(d[src], 0.0, 0.0);
}

TEST(ShellGeodesics, AroundACubeEdgeMatchesTheUnfoldedDistance) {
  const double h = 1.0 / 40;
  const VoxelShell s = voxelize_shell(cube(Vector3d::Zero(), 1.0), h);
  const ShellGraph g(s);
  const int src = s.find(20, 20, 40);  // centre of the top face z = 1
  ASSERT_GE(src, 0);
  const VectorXd d = g.distances(src);
  double worst = 0.0, lowest = 0.0;
  int count = 0;
  for (int v = 0; v < g.voxel_count(); ++v) {
    if (s.ijk(v, 0) != 40 || s.ijk(v, 2) > 40 - 8) continue;  // side face x = 1, below the edge
    const Vector3d p = s.centers.row(v);
    const double unfolded = std::hypot((1.0 - 0.5) + (1.0 - p.z()), p.y() - 0.5);
    const double rel = d[v] / unfolded - 1.0;
    worst = std::max(worst, rel);
    lowest = std::min(lowest, rel);
    ++count;
  }
  ASSERT_GT(count, 1000);
  EXPECT_LE(worst, kOctileBound + 1e-9);
  // Cutting the edge corner saves at most (2 - sqrt 2) h; relative to >= 28 h that is < 2.1 %.
  EXPECT_GE(lowest, -0.021);
  // Straight down across the edge: 60 h unfolded, less the one diagonal step over the edge.
  EXPECT_NEAR(d[s.find(40, 20, 0)], (58 + std::sqrt(2.0)) * h, 1e-9);
}

TEST(ShellGeodesics, PathsAreContinuousAndTheirLengthIsTheSumOfSteps) {
  const VoxelShell s = voxelize_shell(cube(Vector3d(0.1, -0.2, 0.3), 1.3), 1.3 / 25);
  const ShellGraph g(s);
  const int n = g.voxel_count();
  for (int a : {0, n / 3, n - 1}) {
    const VectorXd d = g.distances(a);
    for (int b : {n / 2, n / 7, 5, a}) {
      double length = -1.0;
      const std::vector<int> p = g.path(a, b, &length);
      ASSERT_FALSE(p.empty());
      EXPECT_EQ(p.front(), a);
      EXPECT_EQ(p.back(), b);
      double sum = 0.0;
      for (std::size_t q = 1; q < p.size(); ++q) {
        const double step = step_length(s, p[q - 1], p[q]);
        ASSERT_GT(step, 0.0) << "consecutive path voxels are not 26-neighbours";
        sum += step;
      }
      EXPECT_NEAR(length, sum, 1e-9);
      EXPECT_NEAR(length, d[b], 1e-9);
    }
  }
}

TEST(ShellGeodesics, MultiSourceGivesTheNearestSource) {
  const VoxelShell s = voxelize_shell(cube(Vector3d::Zero(), 1.0), 1.0 / 16);
  const ShellGraph g(s);
  const std::vector<int> sources{3, 400, 900, 1200};
  std::vector<int> nearest;
  const VectorXd d = g.distances(sources, &nearest);
  std::vector<VectorXd> single;
  for (int src : sources) single.push_back(g.distances(src));
  for (int v = 0; v < g.voxel_count(); ++v) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& x : single) best = std::min(best, x[v]);
    EXPECT_NEAR(d[v], best, 1e-12);
    ASSERT_GE(nearest[static_cast<std::size_t>(v)], 0);
    EXPECT_NEAR(single[static_cast<std::size_t>(nearest[static_cast<std::size_t>(v)])][v], best,
                1e-12);
  }
}

TEST(ShellGeodesics, SortedAndIndexedConstructionsAgree) {
  // The same voxels in shuffled order (indexed) give the same distances, permuted.
  const VoxelShell s = voxelize_shell(cube(Vector3d(0.05, 0.1, -0.2), 0.9), 0.9 / 14.5);
  const int n = static_cast<int>(s.ijk.rows());
  VoxelShell shuffled = s;
  std::vector<int> perm(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) perm[static_cast<std::size_t>(v)] = (v * 7919) % n;
  ASSERT_EQ(std::gcd(7919, n), 1);
  for (int v = 0; v < n; ++v) shuffled.ijk.row(v) = s.ijk.row(perm[static_cast<std::size_t>(v)]);
  shuffled.build_index();
  const VectorXd a = ShellGraph(s).distances(perm[0]);
  const VectorXd b = ShellGraph(shuffled).distances(0);
  for (int v = 0; v < n; ++v) EXPECT_NEAR(b[v], a[perm[static_cast<std::size_t>(v)]], 1e-12);
}

TEST(ShellGeodesics, DisconnectedPartsAreUnreachable) {
  TriangleMesh a = cube(Vector3d::Zero(), 1.0), b = cube(Vector3d(3, 0, 0), 1.0);
  TriangleMesh m;
  m.V.resize(16, 3);
  m.V << a.V, b.V;
  m.F.resize(24, 3);
  m.F << a.F, (b.F.array() + 8).matrix();
  const VoxelShell s = voxelize_shell(m, 0.1);
  const ShellGraph g(s);
  const int u = s.find(0, 0, 0), v = s.find(30, 0, 0);
  ASSERT_GE(u, 0);
  ASSERT_GE(v, 0);
  EXPECT_TRUE(std::isinf(g.distances(u)[v]));
  double length = 0.0;
  EXPECT_TRUE(g.path(u, v, &length).empty());
  EXPECT_TRUE(std::isinf(length));
  std::vector<int> nearest;
  g.distances(std::vector<int>{u}, &nearest);
  EXPECT_EQ(nearest[static_cast<std::size_t>(v)], -1);
}

TEST(ShellGeodesics, BadIndicesThrow) {
  const VoxelShell s = voxelize_shell(cube(Vector3d::Zero(), 1.0), 0.25);
  const ShellGraph g(s);
  EXPECT_THROW(g.distances(-1), std::invalid_argument);
  EXPECT_THROW(g.distances(g.voxel_count()), std::invalid_argument);
  EXPECT_THROW(g.distances(std::vector<int>{}, nullptr), std::invalid_argument);
  EXPECT_THROW(g.path(0, g.voxel_count()), std::invalid_argument);
  VoxelShell unsorted;  // neither sorted nor indexed
  unsorted.voxel_size = 1.0;
  unsorted.ijk.resize(2, 3);
  unsorted.ijk << 0, 0, 1, 0, 0, 0;
  EXPECT_THROW(ShellGraph{unsorted}, std::invalid_argument);
  unsorted.build_index();
  EXPECT_NO_THROW(ShellGraph{unsorted});
}
