#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "facade_lattice.h"
#include "facade_regions.h"
#include "patch_synthesis.h"
#include "synth_test_shapes.h"
#include "voxel_shell.h"

namespace lt = light_transfer;
namespace st = light_transfer::synth_test;

namespace {

const lt::Vector3d kUp = lt::Vector3d::UnitZ();

struct Part {
  lt::VoxelShell shell;
  lt::PartFrame frame;
};

Part part(const lt::TriangleMesh& m, double h) {
  Part p;
  p.shell = lt::voxelize_shell(m, h);
  p.frame = st::frame_of(p.shell);
  return p;
}

std::map<lt::FacadeKind, int> major_kinds(const lt::FacadeRegions& r) {
  std::map<lt::FacadeKind, int> out;
  for (int q : r.major) ++out[r.regions[q].kind];
  return out;
}

/// Box area of a region in its wall / roof coordinates (exact for rectangles).
double region_area(const lt::VoxelShell& s, const lt::FacadeRegion& reg) {
  lt::Vector3d t = kUp - kUp.dot(reg.normal) * reg.normal;
  if (t.norm() < 0.1) t = reg.normal.unitOrthogonal();
  t.normalize();
  const lt::Vector3d u = t.cross(reg.normal).normalized();
  double s0 = 1e300, s1 = -1e300, t0 = 1e300, t1 = -1e300;
  for (int v : reg.voxels) {
    const lt::Vector3d p = s.closest_point.row(v).transpose();
    s0 = std::min(s0, p.dot(u));
    s1 = std::max(s1, p.dot(u));
    t0 = std::min(t0, p.dot(t));
    t1 = std::max(t1, p.dot(t));
  }
  return (s1 - s0) * (t1 - t0);
}

struct KindFigures {
  int lights = 0;
  double area = 0;
};

/// Lights per major region kind of the target (by the region of each placement's voxel) and
/// each major region's density; prints a line per case.
struct Figures {
  std::map<lt::FacadeKind, KindFigures> kinds;
  double worst_wall_ratio = 1.0;  ///< the wall region density ratio farthest from 1.
  int unassigned = 0;
};

Figures figures(const Part& t, const lt::Placements& p, double example_wall_density,
                double min_side, const char* what) {
  const lt::FacadeRegions r = lt::facade_regions(t.shell, kUp);
  std::vector<int> count(r.regions.size(), 0);
  Figures f;
  for (int q = 0; q < p.size(); ++q) ++count[r.voxel_region[p.voxel[q]]];
  std::vector<char> major(r.regions.size(), 0);
  for (int q : r.major) major[q] = 1;
  for (std::size_t q = 0; q < r.regions.size(); ++q)
    if (!major[q]) f.unassigned += count[q];
  double worst = 0;
  for (int q : r.major) {
    const lt::FacadeRegion& reg = r.regions[q];
    const double area = region_area(t.shell, reg);
    f.kinds[reg.kind].lights += count[q];
    f.kinds[reg.kind].area += area;
    if (reg.kind != lt::FacadeKind::Wall || area < min_side * min_side) continue;
    const double ratio = count[q] / area / example_wall_density;
    if (std::abs(ratio - 1) > std::abs(worst)) worst = ratio - 1;
  }
  f.worst_wall_ratio = 1 + worst;
  const KindFigures& w = f.kinds[lt::FacadeKind::Wall];
  std::printf(
      "[ facades ] %s: %d lights; walls %d (density ratio %.3f, worst region %.3f), roofs %d, "
      "undersides %d, off major regions %d\n",
      what, p.size(), w.lights, w.lights / w.area / example_wall_density, f.worst_wall_ratio,
      f.kinds[lt::FacadeKind::Roof].lights, f.kinds[lt::FacadeKind::Underside].lights,
      f.unassigned);
  return f;
}

/// The 6 x 4 x 12 tower with a window every metre on its four walls, half a metre from edges.
struct Tower {
  lt::TriangleMesh mesh = st::stepped_block({{1, 1, 1}, {1, 1, 1}}, 2.0, 12.0);
  lt::MatrixX3d lights = st::window_lights(6, 4, 12, 1.0);
  double wall_density = 72.0 * 2 / (2 * (6 + 4) * 12.0);
};

void expect_walls_only(const lt::TriangleMesh& target, const char* what, double tolerance) {
  const Tower tower;
  lt::MatrixX3d both(tower.mesh.V.rows() + target.V.rows(), 3);
  both << tower.mesh.V, target.V;
  const double h = lt::voxel_size_for(both, 64);
  const Part e = part(tower.mesh, h), t = part(target, h);
  const lt::SynthesisReport rep =
      lt::transfer_synthesis_report(e.shell, e.frame, tower.lights, t.shell, t.frame);
  EXPECT_TRUE(rep.facade) << what;
  const double density = tower.lights.rows() / (2 * (6 + 4) * 12.0);
  const Figures f = figures(t, rep.placements, density, 2.0, what);
  EXPECT_EQ(f.kinds.at(lt::FacadeKind::Roof).lights, 0) << what;
  EXPECT_EQ(f.kinds.at(lt::FacadeKind::Underside).lights, 0) << what;
  const KindFigures& w = f.kinds.at(lt::FacadeKind::Wall);
  EXPECT_NEAR(w.lights / w.area / density, 1.0, 0.15) << what;
  EXPECT_NEAR(f.worst_wall_ratio, 1.0, tolerance) << what;
}

}  // namespace

TEST(FacadeRegions, ABoxSplitsIntoFourWallsARoofAndAnUnderside) {
  const lt::TriangleMesh box = st::stepped_block({{1, 1, 1}, {1, 1, 1}}, 2.0, 12.0);
  const Part b = part(box, 12.0 / 64);
  const lt::FacadeRegions r = lt::facade_regions(b.shell, kUp);
  const auto kinds = major_kinds(r);
  EXPECT_EQ(kinds.at(lt::FacadeKind::Wall), 4);
  EXPECT_EQ(kinds.at(lt::FacadeKind::Roof), 1);
  EXPECT_EQ(kinds.at(lt::FacadeKind::Underside), 1);
  EXPECT_TRUE(lt::is_building(r, static_cast<int>(b.shell.centers.rows())));
  // Every voxel has a region; the six major ones hold nearly all of them.
  long covered = 0;
  for (int q : r.major) covered += static_cast<long>(r.regions[q].voxels.size());
  EXPECT_GE(covered, 0.95 * b.shell.centers.rows());
  // Lying on its side, the same box has its long walls as roof and underside.
  const lt::FacadeRegions side = lt::facade_regions(b.shell, lt::Vector3d::UnitX());
  EXPECT_EQ(major_kinds(side).at(lt::FacadeKind::Roof), 1);
}

TEST(FacadeRegions, ShapesSplitAsDrawn) {
  const double h = 12.0 / 64;
  // L footprint (6 walls), U footprint (8 walls), setback (8 walls, 2 roofs), gable (2 slopes).
  const Part l = part(st::stepped_block({{1, 1, 1}, {1, 0, 0}, {1, 0, 0}}, 4.0, 12.0), h);
  const Part u = part(st::stepped_block({{1, 1, 1}, {1, 0, 1}}, 4.0, 8.0), h);
  const Part setback = part(st::stepped_block({{1, 1, 1}, {1, 3, 1}, {1, 1, 1}}, 4.0, 4.0), h);
  const Part gable = part(st::gable_house(10, 6, 4, 7), h);
  EXPECT_EQ(major_kinds(lt::facade_regions(l.shell, kUp)).at(lt::FacadeKind::Wall), 6);
  EXPECT_EQ(major_kinds(lt::facade_regions(u.shell, kUp)).at(lt::FacadeKind::Wall), 8);
  const auto sk = major_kinds(lt::facade_regions(setback.shell, kUp));
  EXPECT_EQ(sk.at(lt::FacadeKind::Wall), 8);
  EXPECT_EQ(sk.at(lt::FacadeKind::Roof), 2);
  const auto gk = major_kinds(lt::facade_regions(gable.shell, kUp));
  EXPECT_EQ(gk.at(lt::FacadeKind::Wall), 4);
  EXPECT_EQ(gk.at(lt::FacadeKind::Roof), 2);
  // A round tube is no building: its walls are not planar.
  const lt::VoxelShell tube = st::tube_shell(3.0, 12.0, h);
  EXPECT_FALSE(
      lt::is_building(lt::facade_regions(tube, kUp), static_cast<int>(tube.centers.rows())));
}

TEST(FacadeRegions, BadInput) {
  lt::VoxelShell empty;
  EXPECT_THROW(lt::facade_regions(empty, kUp), std::invalid_argument);
  const lt::VoxelShell b = st::box_shell(lt::Vector3d(0, 0, 0), lt::Vector3d(2, 2, 2), 0.25);
  EXPECT_THROW(lt::facade_regions(b, lt::Vector3d::Zero()), std::invalid_argument);
  lt::FacadeRegionParameters p;
  p.roof_cosine = 1.0;
  EXPECT_THROW(lt::facade_regions(b, kUp, p), std::invalid_argument);
}

TEST(FacadeRegions, AxesOnRegionsTellsABoxsFrameFromATurnedOne) {
  const lt::TriangleMesh box = st::stepped_block({{1, 1, 1}, {1, 1, 1}}, 3.0, 9.0);
  const Part b = part(box, 9.0 / 48);
  const lt::FacadeRegions r = lt::facade_regions(b.shell, kUp);
  EXPECT_TRUE(lt::axes_on_regions(r, b.frame.axes));
  EXPECT_TRUE(lt::axes_on_regions(r, lt::Matrix3d::Identity()));
  auto turned = [](double deg) {
    return lt::Matrix3d(Eigen::AngleAxisd(deg * 3.14159265358979 / 180, lt::Vector3d::UnitY()));
  };
  EXPECT_TRUE(lt::axes_on_regions(r, turned(8)));
  // A box joined to a round tower turns its principal frame about 27 degrees off its walls.
  EXPECT_FALSE(lt::axes_on_regions(r, turned(27)));
  EXPECT_FALSE(lt::axes_on_regions(r, turned(45)));
}

TEST(FacadeRegions, LikeProportionedReadsALyingTowerInTheExamplesFrame) {
  // Principal extents in decreasing order; the example tower 8 x 6 x 18 stands along axis 0.
  const lt::Vector3d tower(18, 8, 6);
  EXPECT_TRUE(lt::like_proportioned(tower, lt::Vector3d(30, 10, 10), 0));  // lying tower
  EXPECT_TRUE(lt::like_proportioned(tower, lt::Vector3d(36, 16, 12), 0));  // a 2x copy
  EXPECT_FALSE(lt::like_proportioned(tower, lt::Vector3d(30, 14, 6), 0));  // low wide block
  EXPECT_FALSE(lt::like_proportioned(tower, lt::Vector3d(16, 10, 8), 0));  // 16 x 8 x 10 block
  // An 18 x 12 x 12 L from a 12 x 10 x 21 tower: ratios within 1.4, but neither is clearly long.
  EXPECT_FALSE(lt::like_proportioned(lt::Vector3d(21, 12, 10), lt::Vector3d(18, 12, 12), 0));
  EXPECT_THROW(lt::like_proportioned(tower, lt::Vector3d(0, 1, 1), 0), std::invalid_argument);
  EXPECT_THROW(lt::like_proportioned(tower, tower, 3), std::invalid_argument);
}

TEST(FacadeRegions, LikeProportionedLaysATargetDownOnlyWhenItIsACopy) {
  // A 10 x 8 x 12 box from a 12 x 8 x 9 example standing along axis 1: the ratios lie within
  // 15 % (1.11), but a reading that lays it down needs a copy within the measurement.
  const lt::Vector3d example(12, 9, 8), standing(12, 10, 8);
  EXPECT_TRUE(lt::like_proportioned(example, standing, 1, lt::kCopySpread));
  EXPECT_FALSE(lt::like_proportioned(example, standing, 1, lt::kLyingCopySpread));
  EXPECT_TRUE(
      lt::like_proportioned(example, lt::Vector3d(12.3, 9.1, 8.1), 1, lt::kLyingCopySpread));
  // A building turned at random, its voxel-centre frame's extents off by up to 1.077
  // (test_rigid_motion.py's random2), is still its copy lying down.
  EXPECT_TRUE(lt::like_proportioned(example, lt::Vector3d(12 * 1.028, 9 * 1.042, 8 * 1.108), 1,
                                    lt::kLyingCopySpread));
  // A lying tower stays a tower lying down whatever the copy tolerance (its clear axis).
  EXPECT_TRUE(lt::like_proportioned(lt::Vector3d(18, 8, 6), lt::Vector3d(30, 10, 10), 0,
                                    lt::kLyingCopySpread));
  EXPECT_THROW(lt::like_proportioned(example, standing, 1, 0.9), std::invalid_argument);
}

TEST(FacadeSynthesis, TowerOnItselfIsACopy) {
  const Tower tower;
  const double h = 12.0 / 64;
  const Part e = part(tower.mesh, h);
  const lt::SynthesisReport rep =
      lt::transfer_synthesis_report(e.shell, e.frame, tower.lights, e.shell, e.frame);
  EXPECT_TRUE(rep.facade);
  EXPECT_EQ(rep.facade_regions, 6);
  EXPECT_EQ(rep.placements.size(), tower.lights.rows());
  EXPECT_EQ(st::matched_within(tower.lights, rep.placements.positions, 0.1 + 0.5 * h),
            tower.lights.rows());
  for (int q = 0; q < rep.placements.size(); ++q)
    EXPECT_LE(
        (tower.lights.row(rep.placements.source_a[q]) - rep.placements.positions.row(q)).norm(),
        0.1 + 0.5 * h);
}

TEST(FacadeSynthesis, LowWideBlockGetsWallWindowsOnly) {
  expect_walls_only(
      st::stepped_block(std::vector<std::vector<int>>(6, std::vector<int>(12, 1)), 2.0, 4.0),
      "low wide 24x12x4", 0.25);
}

TEST(FacadeSynthesis, LShapeGetsWallWindowsOnly) {
  expect_walls_only(st::stepped_block({{1, 1, 1}, {1, 0, 0}, {1, 0, 0}}, 4.0, 12.0),
                    "L 12x12x12, arms 4", 0.25);
}

TEST(FacadeSynthesis, UShapeGetsWallWindowsOnly) {
  expect_walls_only(st::stepped_block({{1, 1, 1}, {1, 0, 1}}, 4.0, 8.0), "U 12x8x8", 0.25);
}

TEST(FacadeSynthesis, SetbackGetsWallWindowsOnly) {
  expect_walls_only(st::stepped_block({{1, 1, 1}, {1, 3, 1}, {1, 1, 1}}, 4.0, 4.0),
                    "setback 12x12x4 + 4x4x12", 0.25);
}

TEST(FacadeSynthesis, PitchedRoofLitOnlyWhereTheExampleIs) {
  // Example: a gable house with windows below the eaves; then the same with roof lights too.
  const lt::TriangleMesh ex = st::gable_house(8, 6, 4, 7);
  const lt::TriangleMesh tg = st::gable_house(16, 8, 6, 10);
  lt::MatrixX3d both(ex.V.rows() + tg.V.rows(), 3);
  both << ex.V, tg.V;
  const double h = lt::voxel_size_for(both, 64);
  const Part e = part(ex, h), t = part(tg, h);
  const lt::MatrixX3d windows = st::window_lights(8, 6, 4, 1.0);
  const double density = windows.rows() / (2 * (8 + 6) * 4.0);
  lt::SynthesisReport rep =
      lt::transfer_synthesis_report(e.shell, e.frame, windows, t.shell, t.frame);
  EXPECT_TRUE(rep.facade);
  Figures f = figures(t, rep.placements, density, 2.0, "gable 16x8, walls lit");
  EXPECT_EQ(f.kinds.at(lt::FacadeKind::Roof).lights, 0);
  EXPECT_EQ(f.kinds.at(lt::FacadeKind::Underside).lights, 0);
  EXPECT_GT(f.kinds.at(lt::FacadeKind::Wall).lights, 2 * windows.rows());

  // Roof lights every metre along each slope (slope length 3.6: rows at 0.8 and 1.8 and 2.8 m
  // up the slope), 1 m apart along the ridge.
  std::vector<lt::Vector3d> roof;
  const double slope = std::hypot(3.0, 3.0);
  const lt::Vector3d up_slope0 = lt::Vector3d(0, 3, 3) / slope,
                     up_slope1 = lt::Vector3d(0, -3, 3) / slope;
  for (double a = 0.5; a < 8; a += 1.0)
    for (double b = 0.8; b < slope; b += 1.0) {
      roof.push_back(lt::Vector3d(a, 0, 4) + b * up_slope0);
      roof.push_back(lt::Vector3d(a, 6, 4) + b * up_slope1);
    }
  lt::MatrixX3d lit(windows.rows() + static_cast<int>(roof.size()), 3);
  lit.topRows(windows.rows()) = windows;
  for (std::size_t q = 0; q < roof.size(); ++q)
    lit.row(windows.rows() + static_cast<int>(q)) = roof[q].transpose();
  rep = lt::transfer_synthesis_report(e.shell, e.frame, lit, t.shell, t.frame);
  EXPECT_TRUE(rep.facade);
  f = figures(t, rep.placements, density, 2.0, "gable 16x8, walls and roof lit");
  const double roof_density = roof.size() / (2 * 8 * slope);
  const KindFigures& r = f.kinds.at(lt::FacadeKind::Roof);
  std::printf("[ facades ] roof density ratio %.3f (%d lights)\n", r.lights / r.area / roof_density,
              r.lights);
  EXPECT_NEAR(r.lights / r.area / roof_density, 1.0, 0.2);
  EXPECT_EQ(f.kinds.at(lt::FacadeKind::Underside).lights, 0);
}

TEST(FacadeSynthesis, AGroundFloorLitUnlikeTheFloorsAboveKeepsItsOwnRow) {
  // Windows every metre from 2.5 m up; on the ground floor doors at 1 m, 3 m apart on the long
  // walls, one on the short walls.  A 12 m wide block gets doors 3 m apart and no window row
  // at the ground.
  const Tower tower;
  std::vector<lt::Vector3d> pts;
  for (int q = 0; q < tower.lights.rows(); ++q)
    if (tower.lights(q, 2) > 2.0) pts.push_back(tower.lights.row(q).transpose());
  for (double x : {1.5, 4.5}) {
    pts.emplace_back(x, -0.05, 1.0);
    pts.emplace_back(x, 4.05, 1.0);
  }
  pts.emplace_back(-0.05, 2.0, 1.0);
  pts.emplace_back(6.05, 2.0, 1.0);
  lt::MatrixX3d lights(static_cast<int>(pts.size()), 3);
  for (std::size_t q = 0; q < pts.size(); ++q) lights.row(static_cast<int>(q)) = pts[q];
  const lt::TriangleMesh wide =
      st::stepped_block(std::vector<std::vector<int>>(2, std::vector<int>(6, 1)), 2.0, 12.0);
  const double h = 12.0 / 64;
  const Part e = part(tower.mesh, h), t = part(wide, h);
  const lt::FacadeRegions er = lt::facade_regions(e.shell, kUp);
  const lt::FacadeLightModel model = lt::learn_facade_lights(e.shell, er, lights, kUp);
  EXPECT_TRUE(model.lattice_like);
  int grounds = 0;
  for (int key = lt::kWallSector0; key < lt::kWallSector0 + 4; ++key) {
    const lt::FacadeLattice& L = model.lattice[key];
    ASSERT_TRUE(L.lit) << key;
    EXPECT_TRUE(L.ground.present) << key;
    EXPECT_NEAR(L.ground.offset, 1.0, 0.1) << key;
    EXPECT_NEAR(L.margin_t0, 2.5, 0.1) << key;  // the first window row, from the base
    EXPECT_NEAR(L.spacing_t, 1.0, 0.05) << key;
    if (L.ground.spacing_s > 0) {
      EXPECT_NEAR(L.ground.spacing_s, 3.0, 0.1) << key;
      ++grounds;
    }
  }
  EXPECT_EQ(grounds, 2);  // the long walls' doors are 3 m apart, the short walls have one
  const lt::FacadeRegions tr = lt::facade_regions(t.shell, kUp);
  const lt::Placements p = lt::lay_facade_lights(model, t.shell, tr, lt::Matrix3d::Identity());
  std::vector<double> front;  // the doors on the y = 0 wall
  int low = 0;
  for (int q = 0; q < p.size(); ++q) {
    const lt::Vector3d x = p.positions.row(q).transpose();
    if (x.z() > 2.0) continue;
    ++low;
    EXPECT_NEAR(x.z(), 1.0, 0.5 * h) << "a window row on the ground floor";
    if (x.y() < 0.5) front.push_back(x.x());
  }
  // 12 m walls: doors at 1.5, 4.5, 7.5, 10.5; 4 m walls: one each.
  EXPECT_EQ(low, 10);
  ASSERT_EQ(front.size(), 4u);
  std::sort(front.begin(), front.end());
  for (std::size_t q = 1; q < front.size(); ++q) EXPECT_NEAR(front[q] - front[q - 1], 3.0, h);
}

TEST(FacadeRegions, EndWidthRatioTellsATowersTopFromItsBase) {
  // A 9 x 9 x 9 block with a 3 x 3 x 3 penthouse on its middle cell: narrower at its top.
  const Part p = part(st::stepped_block({{3, 3, 3}, {3, 4, 3}, {3, 3, 3}}, 3.0, 3.0), 12.0 / 48);
  EXPECT_LT(lt::end_width_ratio(p.shell, kUp), lt::kEndsAlike);
  EXPECT_GT(lt::end_width_ratio(p.shell, -kUp), 1.0 / lt::kEndsAlike);
  // Lying on its side, the same along its own axis.
  const Part b = part(st::stepped_block({{3, 3, 3}, {3, 3, 3}, {3, 3, 3}}, 3.0, 3.0), 9.0 / 48);
  const double r = lt::end_width_ratio(b.shell, kUp);
  EXPECT_GT(r, lt::kEndsAlike);
  EXPECT_LT(r, 1.0 / lt::kEndsAlike);
  EXPECT_THROW(lt::end_width_ratio(b.shell, lt::Vector3d::Zero()), std::invalid_argument);
  EXPECT_THROW(lt::end_width_ratio(lt::VoxelShell{}, kUp), std::invalid_argument);
}

TEST(FacadeRegions, AxesOnRegionsTakesTiedAxesAsAnyPairAcrossTheThird) {
  // A 3 x 3 x 12 tower: its two short axes tie, so a frame turned 45 degrees about its long
  // axis is as principal as one on its walls (before: read as off its walls, so a square
  // tower lying on its side stood on world up as a low block).
  const Part p = part(st::stepped_block({{4}}, 3.0, 3.0), 12.0 / 48);
  const lt::FacadeRegions r = lt::facade_regions(p.shell, kUp);
  const lt::Matrix3d turned(Eigen::AngleAxisd(3.14159265358979 / 4, lt::Vector3d::UnitZ()));
  const lt::Matrix3d axes = turned * lt::Matrix3d::Identity().rowwise().reverse();  // z, y, x
  const lt::Vector3d tied(12.0, 1.0, 1.0);
  EXPECT_FALSE(lt::axes_on_regions(r, axes));
  EXPECT_TRUE(lt::axes_on_regions(r, axes, tied));
  // Not tied: each axis must lie on a region.
  EXPECT_FALSE(lt::axes_on_regions(r, axes, lt::Vector3d(12.0, 2.0, 1.0)));
}

namespace {

/// A w x d x height box (cells of 2 m) lit by rows of windows `spacing` apart at the heights
/// `rows`, on each wall as many as fit 0.4 m from its edges, centred (bench_buildings.py's rule):
/// the margins differ from wall to wall by the whole counts' remainder.
struct RuleLitBox {
  lt::TriangleMesh mesh;
  lt::MatrixX3d lights;
};
RuleLitBox rule_lit_box(int w, int d, double height, double spacing, std::vector<double> rows) {
  RuleLitBox b;
  b.mesh = st::stepped_block(std::vector<std::vector<int>>(d / 2, std::vector<int>(w / 2, 1)), 2.0,
                             height);
  std::vector<lt::Vector3d> pts;
  auto centred = [&](double width) {
    const int n = static_cast<int>(std::floor((width - 0.8) / spacing + 1e-9)) + 1;
    std::vector<double> c;
    for (int q = 0; q < n; ++q) c.push_back(0.5 * (width - (n - 1) * spacing) + q * spacing);
    return c;
  };
  for (double z : rows) {
    for (double a : centred(w)) {
      pts.emplace_back(a, -0.05, z);
      pts.emplace_back(a, d + 0.05, z);
    }
    for (double a : centred(d)) {
      pts.emplace_back(-0.05, a, z);
      pts.emplace_back(w + 0.05, a, z);
    }
  }
  b.lights.resize(static_cast<int>(pts.size()), 3);
  for (std::size_t q = 0; q < pts.size(); ++q) b.lights.row(static_cast<int>(q)) = pts[q];
  return b;
}

lt::FacadeLightModel model_of(const RuleLitBox& b, double h) {
  const lt::VoxelShell shell = lt::voxelize_shell(b.mesh, h);
  return lt::learn_facade_lights(shell, lt::facade_regions(shell, kUp), b.lights, kUp);
}

}  // namespace

TEST(FacadeLattice, AFixedInsetIsTheSmallestMarginOnEveryFacing) {
  // 2.5 m windows on 4 m floors above a dark 5 m ground floor: 1.00 m margins on the 12 m walls,
  // 1.25 m on the 10 m walls, within a tenth of the spacing: a fixed inset.  Every facing takes
  // 1.00 m (main: each facing its own, 1.25 m on the 10 m walls' facings, so a 6 m wall facing
  // like them took two columns where the rule has three).
  const RuleLitBox b = rule_lit_box(12, 10, 21, 2.5, {6.5, 10.5, 14.5, 18.5});
  const lt::FacadeLightModel m = model_of(b, 21.0 / 64);
  for (int key = lt::kWallSector0; key < lt::kWallSector0 + 4; ++key) {
    const lt::FacadeLattice& L = m.lattice[static_cast<std::size_t>(key)];
    ASSERT_TRUE(L.lit) << key;
    EXPECT_FALSE(L.margin_bound) << key;
    EXPECT_NEAR(L.spacing_s, 2.5, 1e-6) << key;
    EXPECT_NEAR(L.margin_s0, 1.0, 1e-6) << key;
    EXPECT_NEAR(L.margin_s1, 1.0, 1e-6) << key;
  }
}

TEST(FacadeLattice, MarginsReadAlikeAtEveryVoxelSize) {
  // 1.5 m windows, margins 0.50 m (16 m walls) and 0.75 m (12 m walls): a sixth of the spacing
  // apart, so a least margin, at h = 0.25 and at h = 0.5 (main: within h / 2 at 0.5, read as a
  // fixed inset there, and a 14 m wall packed 10 columns for the rule's 9).
  const RuleLitBox b = rule_lit_box(16, 12, 6, 1.5, {1.5, 4.5});
  for (double h : {0.25, 0.5}) {
    const lt::FacadeLightModel m = model_of(b, h);
    for (int key = lt::kWallSector0; key < lt::kWallSector0 + 4; ++key) {
      const lt::FacadeLattice& L = m.lattice[static_cast<std::size_t>(key)];
      ASSERT_TRUE(L.lit) << key << " h " << h;
      EXPECT_TRUE(L.margin_bound) << key << " h " << h;
      EXPECT_NEAR(L.margin_s0, 0.45, 1e-6) << key << " h " << h;
    }
  }
}
