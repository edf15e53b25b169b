// Tests of pca_frame.h: frames of rotated copies align back; unit-cube maps; Chamfer distance.
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "pca_frame.h"
#include "test_meshes.h"
#include "voxel_shell.h"

using namespace light_transfer;

namespace {

TriangleMesh read_off(const std::string& relative) { return test::shared_mesh(relative); }

Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  const Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

/// Maps target points into the example's world through both frames (the transfer's mapping).
MatrixX3d map_to_example(const PartFrame& example, const PartFrame& target, const MatrixX3d& p) {
  return from_unit_cube(example, to_unit_cube(target, p));
}

}  // namespace

TEST(PcaFrame, RotatedCopiesOfTheCactusAlignBack) {
  const TriangleMesh m = read_off("cgal/cactus.off");
  const double h = voxel_size_for(m.V, 48);
  const VoxelShell example = voxelize_shell(m, h);
  const PartFrame fe = pca_frame(example.centers);
  EXPECT_GT(fe.axes.determinant(), 0.999);
  std::mt19937_64 rng(2024);
  for (int trial = 0; trial < 4; ++trial) {
    const Matrix3d rot = random_rotation(rng);
    const Vector3d shift(0.3 * trial - 1.0, 2.0, -0.7 * trial);
    TriangleMesh moved = m;
    moved.V = (m.V * rot.transpose()).rowwise() + shift.transpose();
    const VoxelShell target = voxelize_shell(moved, h);
    const PartFrame ft =
        align_frame(fe, example.centers, pca_frame(target.centers), target.centers);
    EXPECT_GT(ft.axes.determinant(), 0.999);
    // The target's axes are the example's, rotated.
    EXPECT_LT((rot * fe.axes - ft.axes).norm(), 0.05) << "trial " << trial;
    const double chamfer =
        chamfer_distance(map_to_example(fe, ft, target.centers), example.centers);
    EXPECT_LT(chamfer, h) << "trial " << trial;
  }
}

TEST(PcaFrame, ChamferResolvesAmbiguousSigns) {
  // Every axis declared ambiguous and the target's first two axes flipped (still a proper
  // rotation): align_frame must find the orientation back from the shapes alone.
  const TriangleMesh m = read_off("cgal/cactus.off");
  const double h = voxel_size_for(m.V, 32);
  const VoxelShell s = voxelize_shell(m, h);
  const PartFrame fe = pca_frame(s.centers, 1e9);
  EXPECT_EQ(fe.ambiguous.sum(), 3);
  PartFrame flipped = fe;
  flipped.axes.col(0) *= -1;
  flipped.axes.col(1) *= -1;
  const MatrixX3d local = (s.centers.rowwise() - flipped.centroid.transpose()) * flipped.axes;
  flipped.lo = local.colwise().minCoeff().transpose();
  flipped.hi = local.colwise().maxCoeff().transpose();
  const double before = chamfer_distance(map_to_example(fe, flipped, s.centers), s.centers);
  EXPECT_GT(before, 0.5 * h);
  const PartFrame back = align_frame(fe, s.centers, flipped, s.centers);
  EXPECT_LT((back.axes - fe.axes).norm(), 1e-12);
  EXPECT_LT(chamfer_distance(map_to_example(fe, back, s.centers), s.centers), 1e-9);
}

TEST(PcaFrame, KnownAxesAndSigns) {
  // Points spread 4 : 2 : 1 along x, y, z, each skewed towards + (skewness 2, 2, 1): axes =
  // identity.
  std::mt19937_64 rng(5);
  std::exponential_distribution<double> e(1.0);
  std::gamma_distribution<double> g4(4.0, 0.5);
  MatrixX3d p(20000, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) << 4 * e(rng), 2 * e(rng), g4(rng);
  const PartFrame f = pca_frame(p);
  EXPECT_LT((f.axes - Matrix3d::Identity()).norm(), 0.05);
  EXPECT_EQ(f.ambiguous.sum(), 0);
  EXPECT_GT(f.variances[0], f.variances[1]);
  EXPECT_GT(f.variances[1], f.variances[2]);
  // Mirrored along x: the x axis turns round, and the least skewed axis (z) with it (det = +1).
  MatrixX3d q = p;
  q.col(0) *= -1;
  const PartFrame g = pca_frame(q);
  EXPECT_LT((g.axes.col(0) - Vector3d(-1, 0, 0)).norm(), 0.05);
  EXPECT_LT((g.axes.col(1) - Vector3d(0, 1, 0)).norm(), 0.05);
  EXPECT_LT((g.axes.col(2) - Vector3d(0, 0, -1)).norm(), 0.05);
  EXPECT_NEAR(g.axes.determinant(), 1.0, 1e-9);
}

TEST(PcaFrame, ForcedAxisFollowsTheSurerAxes) {
  // Skewed along x (strongly) and z, symmetric along y: y's sign follows from x, z and det = +1,
  // so the frame is fully determined although y is ambiguous.
  std::mt19937_64 rng(7);
  std::exponential_distribution<double> e(1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  std::gamma_distribution<double> g2(2.0, 0.5);
  MatrixX3d p(20000, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) << 4 * e(rng), 2 * g(rng), g2(rng);
  const PartFrame f = pca_frame(p);
  EXPECT_EQ(f.ambiguous, Eigen::Vector3i(0, 1, 0));
  EXPECT_LT((f.axes - Matrix3d::Identity()).norm(), 0.05);
  // Mirrored in z: z turns round (its skewness says so) and y with it (det), with no new doubt.
  MatrixX3d q = p;
  q.col(2) *= -1;
  const PartFrame m = pca_frame(q);
  EXPECT_EQ(m.ambiguous, Eigen::Vector3i(0, 1, 0));
  EXPECT_LT((m.axes - Vector3d(1, -1, -1).asDiagonal().toDenseMatrix()).norm(), 0.05);
}

TEST(PcaFrame, ChiralSkewnessMarksTheForcedPairAmbiguous) {
  // Skewed towards + along x and y and towards - along z: the skewness signs make a left-handed
  // frame, so the least sure axis (z) cannot keep its own sign: it and the next least sure (y)
  // are marked, and align_frame can turn that pair over.
  // Skewness 2, 1.41 and -0.67; variances 16, 2 and 0.36.
  std::mt19937_64 rng(5);
  std::exponential_distribution<double> e(1.0);
  std::gamma_distribution<double> g2(2.0, 1.0), g9(9.0, 0.2);
  MatrixX3d p(20000, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) << 4 * e(rng), g2(rng), -g9(rng);
  const PartFrame f = pca_frame(p);
  EXPECT_EQ(f.ambiguous, Eigen::Vector3i(0, 1, 1));
  EXPECT_NEAR(f.axes.determinant(), 1.0, 1e-9);
  EXPECT_LT((f.axes.col(0) - Vector3d(1, 0, 0)).norm(), 0.05);
  // The same set with that pair turned over is found back by the Chamfer distance.
  PartFrame flipped = f;
  flipped.axes.col(1) *= -1;
  flipped.axes.col(2) *= -1;
  const PartFrame back = align_frame(f, p, flipped, p);
  EXPECT_LT((back.axes - f.axes).norm(), 1e-12);
}

TEST(PcaFrame, VoxelLayersAloneDoNotSignAThinAxis) {
  // An axis-aligned slab 4.5 voxels thick whose lower face lies on a lattice plane (one layer of
  // shell centres) and whose upper face lies half-way between two (two layers): the centres are
  // skewed along the thin axis by the layer counts alone, which must not be trusted.
  const double h = 0.1;
  TriangleMesh slab;
  slab.V.resize(8, 3);
  slab.V << 0, 0, 0, 6, 0, 0, 6, 4, 0, 0, 4, 0, 0, 0, 0.45, 6, 0, 0.45, 6, 4, 0.45, 0, 4, 0.45;
  slab.F.resize(12, 3);
  slab.F << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7,
      6, 3, 0, 4, 3, 4, 7;
  const VoxelShell s = voxelize_shell(slab, h);
  const PartFrame f = pca_frame(s.centers);
  const VectorXd z = s.centers.col(2).array() - s.centers.col(2).mean();
  const double skew = z.array().cube().mean() / std::pow(z.array().square().mean(), 1.5);
  EXPECT_GT(std::abs(skew), 0.2);  // what the old plain threshold (0.05) trusted
  EXPECT_GT(std::abs(f.axes(2, 2)), 0.999);
  EXPECT_EQ(f.ambiguous[2], 1);
  // The same slab as exact (non-lattice) points keeps the plain threshold.
  MatrixX3d jittered = s.centers;
  jittered.col(0).array() += 1e-3 * h;
  jittered(0, 1) += 0.37e-3 * h;
  EXPECT_EQ(pca_frame(jittered).ambiguous[2], 0);
}

TEST(PcaFrame, StretchedEqualArmCornerAlignsByTurningTheTiedPlane) {
  // Kenney's wallCorner: an L of two equal 10-unit arms, 13.1 high.  Its two smaller variances
  // tie, so its axes in that plane are the diagonals; stretched 2x along one arm, the target's
  // axes are the arms.  Only turning the example's tied plane maps one onto the other.
  const TriangleMesh m = read_off("kenney_castle_kit/obj/wallCorner.obj");
  TriangleMesh stretched = m;
  stretched.V.col(0) *= 2.0;
  const double h = voxel_size_for(m.V, stretched.V, 64);
  const VoxelShell e = voxelize_shell(m, h), t = voxelize_shell(stretched, h);
  const PartFrame fe = pca_frame(e.centers), ft = pca_frame(t.centers);
  const double plain = chamfer_distance(
      map_to_example(fe, align_frame(fe, e.centers, ft, t.centers), t.centers), e.centers);
  const auto [ge, gt] = align_frames(fe, e.centers, ft, t.centers);
  const double turned = chamfer_distance(map_to_example(ge, gt, t.centers), e.centers);
  // The floor: the exact inverse of the stretch, which the voxels of the two shapes allow.
  MatrixX3d unstretched = t.centers;
  unstretched.col(0) /= 2.0;
  const double exact = chamfer_distance(unstretched, e.centers);
  std::printf(
      "wallCorner x2: Chamfer %.2f voxels (align_frame), %.2f (align_frames), %.2f "
      "(exact inverse)\n",
      plain / h, turned / h, exact / h);
  EXPECT_GT(plain, 2.0 * h);  // the diagonal frame against the arms' frame
  // Measured 4.39 -> 0.99 voxels (floor 0.12): the stretch also tilts the untied axis by a few
  // degrees, which the small turns follow only in part.
  EXPECT_LT(turned, 0.3 * plain);
  EXPECT_LT(turned, 1.25 * h);
  EXPECT_NEAR(ge.axes.determinant(), 1.0, 1e-9);
  EXPECT_LT((ge.axes.transpose() * ge.axes - Matrix3d::Identity()).norm(), 1e-9);
  // Without a tie the example frame is kept and the target is align_frame's.
  const TriangleMesh cactus = read_off("cgal/cactus.off");
  const VoxelShell c = voxelize_shell(cactus, voxel_size_for(cactus.V, 32));
  const PartFrame fc = pca_frame(c.centers);
  const auto [ce, ct] = align_frames(fc, c.centers, fc, c.centers);
  EXPECT_EQ(ce.axes, fc.axes);
  EXPECT_EQ(ct.axes, align_frame(fc, c.centers, fc, c.centers).axes);
}

TEST(PcaFrame, SymmetricSetsAreAmbiguous) {
  // A box's corners: no skewness anywhere; two equal sides tie.
  MatrixX3d p(8, 3);
  p << 0, 0, 0, 2, 0, 0, 0, 1, 0, 2, 1, 0, 0, 0, 1, 2, 0, 1, 0, 1, 1, 2, 1, 1;
  const PartFrame f = pca_frame(p);
  EXPECT_EQ(f.ambiguous, Eigen::Vector3i(1, 1, 1));
  EXPECT_NEAR(f.axes.determinant(), 1.0, 1e-12);
}

TEST(PcaFrame, UnitCubeRoundTrip) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-3, 5);
  MatrixX3d p(500, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) << u(rng), 0.5 * u(rng), 0.1 * u(rng);
  const PartFrame f = pca_frame(p);
  const MatrixX3d unit = to_unit_cube(f, p);
  EXPECT_NEAR(unit.minCoeff(), 0.0, 1e-12);
  EXPECT_NEAR(unit.maxCoeff(), 1.0, 1e-12);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(unit.col(a).minCoeff(), 0.0, 1e-12);
    EXPECT_NEAR(unit.col(a).maxCoeff(), 1.0, 1e-12);
  }
  EXPECT_LT((from_unit_cube(f, unit) - p).cwiseAbs().maxCoeff(), 1e-12);
  // A flat set still gets hi > lo.
  MatrixX3d flat = p;
  flat.col(2).setConstant(1.5);
  const PartFrame g = pca_frame(flat);
  EXPECT_TRUE(((g.hi - g.lo).array() > 0).all());
  EXPECT_TRUE(to_unit_cube(g, flat).allFinite());
}

TEST(PcaFrame, ChamferKnownAnswers) {
  MatrixX3d a(1, 3), b(2, 3);
  a << 0, 0, 0;
  b << 3, 0, 0, 0, 4, 0;
  // a -> b: 3; b -> a: (3 + 4) / 2; symmetric mean: (3 + 3.5) / 2.
  EXPECT_NEAR(chamfer_distance(a, b), 3.25, 1e-12);
  EXPECT_NEAR(chamfer_distance(b, b), 0.0, 0.0);
}

TEST(PcaFrame, BadInputThrows) {
  EXPECT_THROW(pca_frame(MatrixX3d(0, 3)), std::invalid_argument);
  MatrixX3d p = MatrixX3d::Ones(4, 3);
  p(2, 1) = std::nan("");
  EXPECT_THROW(pca_frame(p), std::invalid_argument);
  EXPECT_THROW(chamfer_distance(MatrixX3d(0, 3), MatrixX3d::Ones(2, 3)), std::invalid_argument);
  EXPECT_THROW(pca_frame(MatrixX3d::Ones(3, 3), -1.0), std::invalid_argument);
}

TEST(PcaFrame, Deterministic) {
  const TriangleMesh m = read_off("cgal/cactus.off");
  const VoxelShell s = voxelize_shell(m, voxel_size_for(m.V, 32));
  const PartFrame a = pca_frame(s.centers, 1e9), b = pca_frame(s.centers, 1e9);
  EXPECT_EQ(a.axes, b.axes);
  const PartFrame x = align_frame(a, s.centers, b, s.centers),
                  y = align_frame(a, s.centers, b, s.centers);
  EXPECT_EQ(x.axes, y.axes);
}
