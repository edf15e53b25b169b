#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "surface_parameterization.h"
#include "synth_test_shapes.h"

namespace lt = light_transfer;
namespace st = light_transfer::synth_test;

namespace {

int valid_texels(const lt::TexelGrid& g) {
  int n = 0;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) n += g.valid(r, c) ? 1 : 0;
  return n;
}

/// Every mapped voxel is listed under its texel and nowhere else.
void expect_consistent(const lt::TexelGrid& g) {
  ASSERT_EQ(static_cast<int>(g.texel_start.size()), g.rows * g.cols + 1);
  int mapped = 0;
  for (int k = 0; k < g.voxel_texel.size(); ++k) {
    const int t = g.voxel_texel[k];
    if (t < 0) continue;
    ++mapped;
    bool found = false;
    for (int q = g.texel_start[t]; q < g.texel_start[t + 1]; ++q) found |= g.texel_voxels[q] == k;
    EXPECT_TRUE(found);
    EXPECT_EQ(t, static_cast<int>(std::floor(g.uv(k, 1))) * g.cols +
                     std::min(g.cols - 1, static_cast<int>(std::floor(g.uv(k, 0)))));
  }
  EXPECT_EQ(mapped, static_cast<int>(g.texel_voxels.size()));
}

/// An open half pipe of radius 5 and length 30 at h = 0.25 (no axis closes around it).
lt::VoxelShell half_pipe_shell() {
  return st::shell_of(
      [](const lt::Vector3d& p, lt::Vector3d& c, lt::Vector3d& n) {
        double a = std::atan2(p.y(), p.x());
        a = std::clamp(a, 0.0, M_PI);
        c = lt::Vector3d(5 * std::cos(a), 5 * std::sin(a), std::clamp(p.z(), 0.0, 30.0));
        n = lt::Vector3d(std::cos(a), std::sin(a), 0);
      },
      lt::Vector3d(-5, 0, 0), lt::Vector3d(5, 5, 30), 0.25);
}

}  // namespace

TEST(SurfaceParameterization, FlatPlateKeepsTexelArea) {
  const double h = 0.5;
  const lt::VoxelShell s = st::plate_shell(20.0, 30.0, h);
  const lt::PartFrame f = st::frame_of(s);
  const lt::ParameterizationParameters p = lt::choose_parameterization(s, f, lt::MatrixX3d());
  EXPECT_EQ(p.kind, lt::ParameterizationKind::Plane);
  const lt::TexelGrid g = lt::parameterize_shell(s, f, p);
  expect_consistent(g);
  // Area of the plate's texels: 600 m^2 (the grid of voxel centres reaches half a voxel beyond).
  const double area = valid_texels(g) * h * h;
  EXPECT_NEAR(area / 600.0, 1.0, 0.08);
  EXPECT_NEAR(g.rows * h, 30.0, 1.5);
  EXPECT_NEAR(g.cols * h, 20.0, 1.5);
}

TEST(SurfaceParameterization, BoxTowerUnwrapsAllFourWalls) {
  const double h = 0.5, w = 15, d = 9, height = 30;
  const lt::VoxelShell s = st::box_shell(lt::Vector3d(0, 0, 0), lt::Vector3d(w, d, height), h);
  const lt::PartFrame f = st::frame_of(s);
  const lt::MatrixX3d lights = st::window_lights(w, d, height, 3.0);
  const lt::ParameterizationParameters p = lt::choose_parameterization(s, f, lights);
  ASSERT_EQ(p.kind, lt::ParameterizationKind::Cylinder);
  EXPECT_GT(std::abs(f.axes.col(p.axis).z()), 0.99);  // around the height
  const lt::TexelGrid g = lt::parameterize_shell(s, f, p);
  expect_consistent(g);
  EXPECT_GT(g.angular_coverage, 0.95);
  // Perimeter 48 m per layer; texel area = wall area 1440 m^2.
  const int mid = g.rows / 2;
  EXPECT_NEAR(g.row_perimeter[mid] * h / (2 * (w + d)), 1.0, 0.05);
  EXPECT_NEAR(valid_texels(g) * h * h / (2 * (w + d) * height), 1.0, 0.08);
  EXPECT_NEAR(g.rows * h, height, 1.5);
  // Each wall covers its own columns, about its length / h of them, in a middle row.
  std::set<int> cols_of[4];
  std::set<int> all;
  for (int k = 0; k < s.centers.rows(); ++k) {
    if (g.voxel_texel[k] < 0 || static_cast<int>(std::floor(g.uv(k, 1))) != mid) continue;
    const lt::Vector3d n = s.normal.row(k).transpose();
    const int wall = n.y() < -0.5 ? 0 : n.x() > 0.5 ? 1 : n.y() > 0.5 ? 2 : n.x() < -0.5 ? 3 : -1;
    if (wall < 0) continue;
    cols_of[wall].insert(g.voxel_texel[k] % g.cols);
  }
  for (int wall = 0; wall < 4; ++wall) {
    const double len = (wall % 2 == 0) ? w : d;
    EXPECT_NEAR(cols_of[wall].size() * h / len, 1.0, 0.15) << "wall " << wall;
    all.insert(cols_of[wall].begin(), cols_of[wall].end());
  }
  // The four walls' columns barely overlap (corners only).
  EXPECT_GE(all.size() + 8,
            cols_of[0].size() + cols_of[1].size() + cols_of[2].size() + cols_of[3].size());
  // Roof and floor voxels are left out.
  for (int k = 0; k < s.centers.rows(); ++k)
    if (std::abs(s.normal(k, 2)) > 0.9) {
      EXPECT_EQ(g.voxel_texel[k], -1);
    }
}

TEST(SurfaceParameterization, TubeUnwrapKeepsCircumference) {
  const double h = 0.25, r = 5, height = 20;
  const lt::VoxelShell s = st::tube_shell(r, height, h);
  const lt::PartFrame f = st::frame_of(s);
  const lt::ParameterizationParameters p = lt::choose_parameterization(s, f, lt::MatrixX3d());
  ASSERT_EQ(p.kind, lt::ParameterizationKind::Cylinder);
  const lt::TexelGrid g = lt::parameterize_shell(s, f, p);
  expect_consistent(g);
  EXPECT_NEAR(g.row_perimeter[g.rows / 2] * h / (2 * M_PI * r), 1.0, 0.05);
  EXPECT_NEAR(valid_texels(g) * h * h / (2 * M_PI * r * height), 1.0, 0.08);
}

TEST(SurfaceParameterization, WideBuildingUnwrapsAroundItsHeight) {
  // 24 x 20 x 9: height is the smallest PCA axis; the lights on the four walls pick it.
  const double h = 0.5;
  const lt::VoxelShell s = st::box_shell(lt::Vector3d(0, 0, 0), lt::Vector3d(24, 20, 9), h);
  const lt::PartFrame f = st::frame_of(s);
  const lt::ParameterizationParameters p =
      lt::choose_parameterization(s, f, st::window_lights(24, 20, 9, 3.0));
  ASSERT_EQ(p.kind, lt::ParameterizationKind::Cylinder);
  EXPECT_GT(std::abs(f.axes.col(p.axis).z()), 0.99);
}

TEST(SurfaceParameterization, OpenHalfPipeIsAPlane) {
  const lt::VoxelShell s = half_pipe_shell();
  const lt::PartFrame f = st::frame_of(s);
  EXPECT_EQ(lt::choose_parameterization(s, f, lt::MatrixX3d()).kind,
            lt::ParameterizationKind::Plane);
}

TEST(SurfaceParameterization, BadInputThrows) {
  lt::VoxelShell empty;
  empty.voxel_size = 1.0;
  EXPECT_THROW(lt::parameterize_shell(empty, lt::PartFrame{}), std::invalid_argument);
  const lt::VoxelShell s = st::plate_shell(2, 2, 0.5);
  lt::ParameterizationParameters p;
  p.axis = 3;
  EXPECT_THROW(lt::parameterize_shell(s, st::frame_of(s), p), std::invalid_argument);
}

/// parameterize_chosen (one unwrap of the chosen axis, trial unwraps that stop early) gives the
/// grid of choose_parameterization then parameterize_shell, to the bit, on a plate, a tower
/// with its windows, a tube, a wide building and an open half pipe.
TEST(SurfaceParameterization, ChosenGridIsTheGridOfTheChoice) {
  const double h = 0.5;
  const lt::VoxelShell half_pipe = half_pipe_shell();
  const struct {
    lt::VoxelShell shell;
    lt::MatrixX3d points;
  } cases[] = {
      {st::plate_shell(20.0, 30.0, h), lt::MatrixX3d()},
      {st::box_shell(lt::Vector3d(0, 0, 0), lt::Vector3d(15, 9, 30), h),
       st::window_lights(15, 9, 30, 3.0)},
      {st::tube_shell(5, 20, 0.25), lt::MatrixX3d()},
      {st::box_shell(lt::Vector3d(0, 0, 0), lt::Vector3d(24, 20, 9), h),
       st::window_lights(24, 20, 9, 3.0)},
      {half_pipe, lt::MatrixX3d()},
  };
  int cylinders = 0;
  for (const auto& c : cases) {
    const lt::PartFrame f = st::frame_of(c.shell);
    const lt::ParameterizationParameters p = lt::choose_parameterization(c.shell, f, c.points);
    const lt::TexelGrid want = lt::parameterize_shell(c.shell, f, p);
    lt::ParameterizationParameters chosen;
    chosen.axis = -1;
    const lt::TexelGrid got = lt::parameterize_chosen(c.shell, f, c.points, &chosen);
    EXPECT_EQ(chosen.kind, p.kind);
    EXPECT_EQ(chosen.axis, p.axis);
    EXPECT_EQ(got.kind, want.kind);
    EXPECT_EQ(got.rows, want.rows);
    EXPECT_EQ(got.cols, want.cols);
    EXPECT_EQ(got.uv, want.uv);
    EXPECT_EQ(got.surface_uv, want.surface_uv);
    EXPECT_EQ(got.depth, want.depth);
    EXPECT_EQ(got.voxel_texel, want.voxel_texel);
    EXPECT_EQ(got.texel_start, want.texel_start);
    EXPECT_EQ(got.texel_voxels, want.texel_voxels);
    EXPECT_EQ(got.row_perimeter, want.row_perimeter);
    EXPECT_EQ(got.angular_coverage, want.angular_coverage);
    EXPECT_EQ(got.origin, want.origin);
    cylinders += p.kind == lt::ParameterizationKind::Cylinder ? 1 : 0;
  }
  EXPECT_EQ(cylinders, 3);  // the tower, the tube and the wide building
}
