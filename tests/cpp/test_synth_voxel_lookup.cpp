#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "detail/synth_voxel_lookup.h"
#include "test_meshes.h"
#include "voxel_shell.h"

namespace lt = light_transfer;

namespace {

std::vector<int> brute_within(const lt::VoxelShell& s, const lt::Vector3d& p, double r) {
  std::vector<int> out;
  for (int v = 0; v < s.centers.rows(); ++v)
    if ((s.centers.row(v).transpose() - p).norm() <= r) out.push_back(v);
  return out;
}

int brute_nearest(const lt::VoxelShell& s, const lt::Vector3d& p) {
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int v = 0; v < s.centers.rows(); ++v) {
    const double d2 = (s.centers.row(v).transpose() - p).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = v;
    }
  }
  return best;
}

/// A shell's rows in a shuffled order (what a caller's own shell may be).
lt::VoxelShell shuffled(const lt::VoxelShell& s, unsigned seed) {
  std::vector<int> perm(static_cast<std::size_t>(s.centers.rows()));
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = static_cast<int>(i);
  std::mt19937 rng(seed);
  std::shuffle(perm.begin(), perm.end(), rng);
  lt::VoxelShell out = s;
  for (std::size_t i = 0; i < perm.size(); ++i) {
    const auto to = static_cast<Eigen::Index>(i);
    out.ijk.row(to) = s.ijk.row(perm[i]);
    out.centers.row(to) = s.centers.row(perm[i]);
  }
  return out;
}

void expect_like_brute_force(const lt::VoxelShell& s, const char* what) {
  const lt::detail::SynthVoxelLookup lookup(s);
  const double h = s.voxel_size;
  std::mt19937 rng(7);
  const lt::Vector3d lo = s.centers.colwise().minCoeff().transpose().array() - 3 * h;
  const lt::Vector3d hi = s.centers.colwise().maxCoeff().transpose().array() + 3 * h;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int nonempty = 0;
  std::vector<int> reused;
  for (int q = 0; q < 400; ++q) {
    lt::Vector3d p;
    // Half the queries at voxel centres (as the facade regions ask), half anywhere.
    if (q % 2 == 0) {
      p = s.centers.row(static_cast<Eigen::Index>(u(rng) * (s.centers.rows() - 1))).transpose();
    } else {
      for (int c = 0; c < 3; ++c) p[c] = lo[c] + u(rng) * (hi[c] - lo[c]);
    }
    const double r = (0.3 + 2.5 * u(rng)) * h;
    const std::vector<int> want = brute_within(s, p, r);
    ASSERT_EQ(lookup.within(p, r), want) << what << " query " << q;
    lookup.within(p, r, &reused);
    ASSERT_EQ(reused, want) << what << " query " << q;
    nonempty += want.empty() ? 0 : 1;
    ASSERT_EQ(lookup.nearest(p), brute_nearest(s, p)) << what << " query " << q;
  }
  EXPECT_GT(nonempty, 150) << what;  // the queries did find voxels
  // Exactly at the radius: a neighbour one voxel away is within h.
  const lt::Vector3d c0 = s.centers.row(0).transpose();
  EXPECT_EQ(lookup.within(c0, h), brute_within(s, c0, h)) << what;
}

/// The shell of a box turned off the lattice axes, so that its columns are of every length.
lt::VoxelShell turned_box_shell() {
  lt::TriangleMesh turned = lt::test::box(lt::Vector3d(-1, -2, 0), lt::Vector3d(3, 1, 5));
  const lt::Matrix3d rot = (Eigen::AngleAxisd(0.4, lt::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(0.7, lt::Vector3d(1, 1, 0).normalized()))
                               .toRotationMatrix();
  turned.V = turned.V * rot.transpose();
  return lt::voxelize_shell(turned, 0.23);
}

}  // namespace

TEST(SynthVoxelLookup, WithinAndNearestMatchBruteForce) {
  const lt::VoxelShell s = turned_box_shell();
  ASSERT_GT(s.centers.rows(), 1000);
  expect_like_brute_force(s, "sorted box shell");
  expect_like_brute_force(shuffled(s, 3), "shuffled box shell");
}

TEST(SynthVoxelLookup, FarQueriesFallBackToTheWholeShell) {
  const lt::VoxelShell s =
      lt::voxelize_shell(lt::test::box(lt::Vector3d(0, 0, 0), lt::Vector3d(1, 1, 1)), 0.1);
  const lt::detail::SynthVoxelLookup lookup(s);
  const lt::Vector3d far(40, -35, 12);  // past the ring search
  EXPECT_EQ(lookup.nearest(far), brute_nearest(s, far));
  EXPECT_TRUE(lookup.within(far, 1.0).empty());
}

namespace {

/// The 26-neighbour pairs (a < b) of a shell as the facade regions asked for them before the
/// lattice walk: within(centre of a, 1.75 h), b > a.
std::vector<std::pair<int, int>> pairs_by_within(const lt::VoxelShell& s) {
  const lt::detail::SynthVoxelLookup lookup(s);
  std::vector<std::pair<int, int>> out;
  for (int a = 0; a < s.centers.rows(); ++a)
    for (int b : lookup.within(s.centers.row(a).transpose(), 1.75 * s.voxel_size))
      if (b > a) out.emplace_back(a, b);
  return out;
}

std::vector<std::pair<int, int>> pairs_by_walk(const lt::VoxelShell& s) {
  const lt::detail::SynthVoxelLookup lookup(s);
  std::vector<std::pair<int, int>> out;
  lookup.for_each_neighbour_pair([&](int a, int b) {
    EXPECT_LT(a, b);
    out.emplace_back(a, b);
  });
  std::sort(out.begin(), out.end());
  EXPECT_EQ(std::adjacent_find(out.begin(), out.end()), out.end()) << "a pair twice";
  return out;
}

}  // namespace

/// The lattice walk the facade regions join voxels by finds exactly the pairs of the hashed
/// queries it replaced, on a turned box, its shuffled rows, and a shell of a few far voxels
/// (columns with gaps, negative indices).
TEST(SynthVoxelLookup, NeighbourPairsAreThoseWithinOneAndThreeQuarterVoxels) {
  const lt::VoxelShell s = turned_box_shell();
  const auto want = pairs_by_within(s);
  ASSERT_GT(want.size(), 5000u);
  EXPECT_EQ(pairs_by_walk(s), want);
  const lt::VoxelShell mixed = shuffled(s, 5);
  EXPECT_EQ(pairs_by_walk(mixed), pairs_by_within(mixed));

  lt::VoxelShell sparse;
  sparse.voxel_size = 0.5;
  const std::vector<Eigen::Vector3i> ijk = {{-3, -1, 2}, {-3, 0, 3}, {-2, -2, 2}, {-2, 0, 1},
                                            {-2, 0, 4},  {-1, 1, 2}, {0, 0, 0},   {5, 5, 5}};
  sparse.ijk.resize(static_cast<Eigen::Index>(ijk.size()), 3);
  sparse.centers.resize(static_cast<Eigen::Index>(ijk.size()), 3);
  for (std::size_t q = 0; q < ijk.size(); ++q) {
    sparse.ijk.row(static_cast<Eigen::Index>(q)) = ijk[q].transpose();
    sparse.centers.row(static_cast<Eigen::Index>(q)) =
        (ijk[q].cast<double>() * sparse.voxel_size).transpose();
  }
  const std::vector<std::pair<int, int>> sparse_want = {{0, 1}, {0, 2}, {0, 3}, {1, 4}, {3, 5}};
  EXPECT_EQ(pairs_by_within(sparse), sparse_want);
  EXPECT_EQ(pairs_by_walk(sparse), sparse_want);
}
