#include <gtest/gtest.h>

#include <random>
#include <stdexcept>

#include "detail/mst_nearest.h"
#include "voxel_shell.h"

using namespace light_transfer;

namespace {

/// A closed box of 12 triangles, corner at the origin.
TriangleMesh box(double x, double y, double z) {
  TriangleMesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.V.row(i) << (i & 1 ? x : 0), (i & 2 ? y : 0), (i & 4 ? z : 0);
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6,
      1, 3, 5, 3, 7, 5;
  return m;
}

}  // namespace

TEST(MstNearest, ShellVoxelsAgreeWithTheKdTree) {
  const double h = 0.1;
  const VoxelShell shell = voxelize_shell(box(2.0, 1.3, 0.7), h);
  ASSERT_GT(shell.centers.rows(), 100);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> near(-0.3, 2.3), lattice(-3, 25);
  MatrixX3d q(6000, 3);
  for (Eigen::Index i = 0; i < 2000; ++i)  // anywhere about the box: in the shell and outside
    q.row(i) << near(rng), near(rng) * 0.65, near(rng) * 0.35;
  for (Eigen::Index i = 2000; i < 4000; ++i)  // on cell boundaries: halfway between centres
    q.row(i) << (std::round(lattice(rng)) + 0.5) * h, std::round(lattice(rng)) * 0.5 * h,
        (std::round(lattice(rng) * 0.3) + 0.5) * h;
  for (Eigen::Index i = 4000; i < 6000; ++i)  // on the centres themselves, and far away
    if (i % 2)
      q.row(i) = shell.centers.row(i % shell.centers.rows());
    else
      q.row(i).setConstant(1e3 * static_cast<double>(i));
  const VectorXi fast = detail::nearest_shell_voxels(shell, q);
  const VectorXi tree = detail::NearestPointIndex(shell.centers).nearest(q);
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    // Equidistant centres may be told apart either way: what must agree is the distance.
    const double df = (q.row(i) - shell.centers.row(fast[i])).norm();
    const double dt = (q.row(i) - shell.centers.row(tree[i])).norm();
    EXPECT_NEAR(df, dt, 1e-12) << "query " << i;
    if (i < 2000 || (i >= 4000 && i % 2)) EXPECT_EQ(fast[i], tree[i]) << "query " << i;
  }
}

TEST(MstNearest, UnindexedShellFallsBackAndEmptyRefused) {
  VoxelShell shell;
  shell.voxel_size = 1.0;
  shell.centers = (MatrixX3d(2, 3) << 0, 0, 0, 5, 0, 0).finished();
  shell.ijk = (MatrixX3c(2, 3) << 0, 0, 0, 5, 0, 0).finished();
  const MatrixX3d q = (MatrixX3d(2, 3) << 0.1, 0, 0, 4.2, 0, 0).finished();
  const VectorXi got = detail::nearest_shell_voxels(shell, q);  // no index: the Kd-tree answers
  EXPECT_EQ(got[0], 0);
  EXPECT_EQ(got[1], 1);
  EXPECT_THROW(detail::nearest_shell_voxels(VoxelShell{}, q), std::invalid_argument);
}
