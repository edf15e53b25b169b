#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "patch_synthesis.h"
#include "synth_test_shapes.h"

namespace lt = light_transfer;
namespace st = light_transfer::synth_test;

namespace {

struct Building {
  lt::VoxelShell shell;
  lt::PartFrame frame;
  lt::MatrixX3d lights;
  double wall_area;
};

Building building(double w, double d, double height, double h, double spacing = 3.0) {
  Building b;
  b.shell = st::box_shell(lt::Vector3d(0, 0, 0), lt::Vector3d(w, d, height), h);
  b.frame = st::frame_of(b.shell);
  b.lights = st::window_lights(w, d, height, spacing);
  b.wall_area = 2 * (w + d) * height;
  return b;
}

void expect_identity(const Building& b, double h, const char* what) {
  const lt::Placements p = lt::transfer_synthesis(b.shell, b.frame, b.lights, b.shell, b.frame);
  const int found = st::matched_within(b.lights, p.positions, 1.5 * h);
  const double found_share = double(found) / b.lights.rows();
  const double extra_share = double(p.size() - found) / b.lights.rows();
  EXPECT_GE(found_share, 0.95) << what;
  EXPECT_LE(extra_share, 0.05) << what;
  // Each placement copies the example light it lies at.
  for (int q = 0; q < p.size(); ++q) {
    ASSERT_GE(p.source_a[q], 0);
    ASSERT_LT(p.source_a[q], b.lights.rows());
    EXPECT_EQ(p.source_a[q], p.source_b[q]);
    if ((b.lights.row(p.source_a[q]) - p.positions.row(q)).norm() > 1.5 * h) {
      ADD_FAILURE() << what << ": placement " << q << " far from its source light";
      break;
    }
  }
  std::printf("[ synthesis ] %s identity: %d lights, found %.1f %%, extra %.1f %%\n", what,
              static_cast<int>(b.lights.rows()), 100 * found_share, 100 * extra_share);
}

}  // namespace

TEST(PatchSynthesis, IdentityOnABuildingReproducesItsWindows) {
  const double h = 30.0 / 64;
  expect_identity(building(15, 9, 30, h), h, "15x9x30 m, res 64");
}

TEST(PatchSynthesis, IdentityAtResolution32) {
  const double h = 48.0 / 32;
  expect_identity(building(15, 9, 48, h), h, "15x9x48 m, res 32");
}

TEST(PatchSynthesis, TallerTargetKeepsDensity) {
  const double h = 60.0 / 64;  // one voxel size for the pair: the larger part's box / 64
  const Building ex = building(15, 9, 30, h);
  const Building tg = building(15, 9, 60, h);
  const lt::SynthesisReport rep =
      lt::transfer_synthesis_report(ex.shell, ex.frame, ex.lights, tg.shell, tg.frame);
  const lt::Placements& p = rep.placements;
  const double density_ex = ex.lights.rows() / ex.wall_area;
  const double density_tg = p.size() / tg.wall_area;
  const double ratio = density_tg / density_ex;
  std::printf("[ synthesis ] 2x taller: %d -> %d lights, density ratio %.3f, B = %d\n",
              static_cast<int>(ex.lights.rows()), p.size(), ratio, rep.block_size);
  EXPECT_GT(ratio, 1 / 1.25);
  EXPECT_LT(ratio, 1.25);
  EXPECT_NEAR(double(p.size()) / ex.lights.rows(), 2.0, 0.4);
  // Every face of the target gets windows.
  int faces[4] = {0, 0, 0, 0};
  for (int q = 0; q < p.size(); ++q) {
    const lt::Vector3d n = tg.shell.normal.row(p.voxel[q]).transpose();
    if (n.y() < -0.5) ++faces[0];
    if (n.x() > 0.5) ++faces[1];
    if (n.y() > 0.5) ++faces[2];
    if (n.x() < -0.5) ++faces[3];
  }
  for (int f = 0; f < 4; ++f) EXPECT_GT(faces[f], 10) << "face " << f;
}

TEST(PatchSynthesis, WiderTargetKeepsDensity) {
  const double h = 30.0 / 64;
  const Building ex = building(15, 9, 30, h);
  const Building tg = building(27, 15, 30, h);
  const lt::Placements p =
      lt::transfer_synthesis(ex.shell, ex.frame, ex.lights, tg.shell, tg.frame);
  const double ratio = (p.size() / tg.wall_area) / (ex.lights.rows() / ex.wall_area);
  std::printf("[ synthesis ] wider: %d -> %d lights, density ratio %.3f\n",
              static_cast<int>(ex.lights.rows()), p.size(), ratio);
  EXPECT_GT(ratio, 1 / 1.25);
  EXPECT_LT(ratio, 1.25);
}

TEST(PatchSynthesis, FlatFacadeIdentityAndStretch) {
  const double h = 0.25;
  const lt::VoxelShell s = st::plate_shell(12, 18, h);
  const lt::PartFrame f = st::frame_of(s);
  lt::MatrixX3d lights(4 * 6, 3);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 6; ++j) lights.row(i * 6 + j) << 1.5 + 3 * i, 1.5 + 3 * j, 0.05;
  const lt::Placements p = lt::transfer_synthesis(s, f, lights, s, f);
  EXPECT_GE(st::matched_within(lights, p.positions, 1.5 * h), 23);
  EXPECT_LE(p.size(), 25);
  const lt::VoxelShell big = st::plate_shell(24, 18, h);
  const lt::Placements q = lt::transfer_synthesis(s, f, lights, big, st::frame_of(big));
  EXPECT_NEAR(q.size() / 48.0, 1.0, 0.2);
}

TEST(PatchSynthesis, DeterministicPerSeed) {
  const double h = 60.0 / 64;
  const Building ex = building(15, 9, 30, h);
  const Building tg = building(15, 9, 60, h);
  lt::SynthesisParameters sp;
  sp.seed = 4;
  const lt::Placements a =
      lt::transfer_synthesis(ex.shell, ex.frame, ex.lights, tg.shell, tg.frame, sp);
  const lt::Placements b =
      lt::transfer_synthesis(ex.shell, ex.frame, ex.lights, tg.shell, tg.frame, sp);
  EXPECT_TRUE(a.voxel == b.voxel);
  EXPECT_TRUE(a.source_a == b.source_a);
  // The seed drives the quilting's random candidate choice.  A box building takes the facade
  // lattices, which have no random choice, so the seed's effect is checked on a round tower (no
  // planar walls: the texture path), windows every 3 m and every 22.5 degrees.
  const lt::VoxelShell tube_ex = st::tube_shell(5, 30, h), tube_tg = st::tube_shell(5, 60, h);
  std::vector<lt::Vector3d> windows;
  for (double z = 1.5; z < 30; z += 3)
    for (int q = 0; q < 16; ++q) {
      const double a = q * 3.14159265358979 / 8;
      windows.emplace_back(5.1 * std::cos(a), 5.1 * std::sin(a), z);
    }
  lt::MatrixX3d tube_lights(static_cast<int>(windows.size()), 3);
  for (std::size_t q = 0; q < windows.size(); ++q)
    tube_lights.row(static_cast<int>(q)) = windows[q].transpose();
  const lt::PartFrame fe = st::frame_of(tube_ex), ft = st::frame_of(tube_tg);
  sp.tolerance = 1.0;
  const lt::SynthesisReport ta =
      lt::transfer_synthesis_report(tube_ex, fe, tube_lights, tube_tg, ft, sp);
  EXPECT_FALSE(ta.facade);
  sp.seed = 5;
  const lt::Placements c = lt::transfer_synthesis(tube_ex, fe, tube_lights, tube_tg, ft, sp);
  const lt::Placements& d = ta.placements;
  EXPECT_FALSE(d.voxel.size() == c.voxel.size() && d.voxel == c.voxel && d.source_a == c.source_a);
}

TEST(PatchSynthesis, BadInputThrows) {
  const double h = 1.0;
  const Building b = building(15, 9, 30, h);
  EXPECT_THROW(lt::transfer_synthesis(b.shell, b.frame, lt::MatrixX3d(), b.shell, b.frame),
               std::invalid_argument);
  lt::MatrixX3d nan = b.lights;
  nan(0, 0) = std::nan("");
  EXPECT_THROW(lt::transfer_synthesis(b.shell, b.frame, nan, b.shell, b.frame),
               std::invalid_argument);
  lt::SynthesisParameters sp;
  sp.threshold = 1.5;
  EXPECT_THROW(lt::transfer_synthesis(b.shell, b.frame, b.lights, b.shell, b.frame, sp),
               std::invalid_argument);
  EXPECT_THROW(lt::transfer_synthesis(b.shell, b.frame, b.lights, lt::VoxelShell{}, b.frame),
               std::invalid_argument);
  EXPECT_THROW(lt::transfer_synthesis(b.shell, b.frame, b.lights, b.shell, b.frame, {},
                                      [](double, const std::string&) { return false; }),
               lt::Cancelled);
}

/// A 6 x 4 x 12 m tower with a window every metre, voxelised from its mesh, and a rotated and
/// shifted copy of it with the exactly moved frame: the copy's voxels sit unevenly on its walls,
/// so its unwrap skips texels here and there; every window must still come back.  (Before the
/// quilting canvas covered those holes, 14 of 240 windows, 5.8 %, were lost.)
TEST(PatchSynthesis, RotatedTowerKeepsEveryWindow) {
  const double w = 6.0, d = 4.0, height = 12.0;
  lt::TriangleMesh mesh;
  mesh.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    mesh.V.row(i) << ((i & 1) ? w : 0.0), ((i & 2) ? d : 0.0), ((i & 4) ? height : 0.0);
  mesh.F.resize(12, 3);
  mesh.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4,
      6, 1, 3, 5, 3, 7, 5;
  const lt::Matrix3d R =
      Eigen::AngleAxisd(0.9, lt::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  const lt::Vector3d t(20.0, -5.0, 3.0);
  lt::TriangleMesh moved = mesh;
  for (int i = 0; i < 8; ++i) moved.V.row(i) = (R * mesh.V.row(i).transpose() + t).transpose();
  const double h = 0.206;
  const lt::VoxelShell es = lt::voxelize_shell(mesh, h);
  const lt::VoxelShell ts = lt::voxelize_shell(moved, h);
  const lt::PartFrame ef = st::frame_of(es);
  lt::PartFrame tf = ef;
  tf.centroid = R * ef.centroid + t;
  tf.axes = R * ef.axes;
  const lt::MatrixX3d lights = st::window_lights(w, d, height, 1.0, 0.05);
  const lt::Placements p = lt::transfer_synthesis(es, ef, lights, ts, tf);
  lt::MatrixX3d expected(lights.rows(), 3);
  for (Eigen::Index i = 0; i < lights.rows(); ++i)
    expected.row(i) = (R * lights.row(i).transpose() + t).transpose();
  const int found = st::matched_within(expected, p.positions, 1.5 * h);
  const double found_share = double(found) / lights.rows();
  const double extra_share = double(p.size() - found) / lights.rows();
  std::printf("[ synthesis ] rotated tower: %d lights, found %.1f %%, extra %.1f %%\n",
              static_cast<int>(lights.rows()), 100 * found_share, 100 * extra_share);
  EXPECT_GE(found_share, 0.99);
  EXPECT_LE(extra_share, 0.01);
}
