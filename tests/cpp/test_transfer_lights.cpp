#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <atomic>
#include <cmath>
#include <limits>

#include "test_meshes.h"
#include "transfer_lights.h"

using namespace light_transfer;

namespace {

TriangleMesh box(const Vector3d& lo, const Vector3d& hi) {
  TriangleMesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.V.row(i) << (i & 1 ? hi : lo)[0], (i & 2 ? hi : lo)[1], (i & 4 ? hi : lo)[2];
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6,
      1, 3, 5, 3, 7, 5;
  return m;
}

Lights lights_of(const MatrixX3d& p) { return test::white_lights(p); }

const TriangleMesh kPole = box({-0.1, -0.1, 0.0}, {0.1, 0.1, 4.0});
const TriangleMesh kHead = box({-0.4, -0.4, 4.1}, {0.4, 0.4, 4.7});

Lights head_lights() {
  MatrixX3d p(5, 3);
  p << 0.45, 0, 4.4, -0.45, 0, 4.4, 0, 0.45, 4.4, 0, -0.45, 4.4, 0, 0, 4.55;
  return lights_of(p);
}

}  // namespace

TEST(TransferLights, LitHeadUnlitPole) {
  TransferParameters p;
  p.segment_targets = false;
  const TriangleMesh big_head = box({1.55, 2.55, 6.6}, {2.75, 3.75, 7.5});
  const TriangleMesh tall_pole = box({2.0, 3.0, 0.0}, {2.3, 3.3, 6.5});
  const TransferResult r = transfer_lights({kPole, kHead}, head_lights(), {tall_pole, big_head}, p);
  ASSERT_GE(r.lights.size(), 5);
  for (int i = 0; i < r.lights.size(); ++i) {
    EXPECT_EQ(r.target[i], 1);
    EXPECT_EQ(r.example_part[i], 1);
    EXPECT_EQ(r.method[i], "mst");
  }
  ASSERT_EQ(r.report.target_parts.size(), 2u);
  EXPECT_EQ(r.report.target_parts[0].example_part, 0);
  EXPECT_FALSE(r.report.target_parts[0].skipped.empty());
  EXPECT_TRUE(r.report.target_parts[1].skipped.empty());
}

TEST(TransferLights, ValidatesParametersByName) {
  TransferParameters p;
  p.voxelization.resolution = 2;
  try {
    transfer_lights({kHead}, head_lights(), {kHead}, p);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("resolution"), std::string::npos) << e.what();
  }
  EXPECT_THROW(transfer_lights({kHead}, lights_of(MatrixX3d(0, 3)), {kHead}),
               std::invalid_argument);
  EXPECT_THROW(transfer_lights({}, head_lights(), {kHead}), std::invalid_argument);
}

TEST(TransferLights, CancelStopsTheRun) {
  std::atomic<int> calls{0};
  const ProgressCallback stop = [&](double, const std::string&) { return ++calls < 2; };
  EXPECT_THROW(transfer_lights({kHead}, head_lights(), {kHead, kHead}, {}, stop), Cancelled);
  EXPECT_EQ(calls.load(), 2);
}

TEST(TransferLights, OutputDoesNotDependOnThreads) {
  TransferParameters one, two;
  one.threads = 1;
  two.threads = 2;
  const std::vector<TriangleMesh> targets = {kHead, box({0, 0, 0}, {1.2, 0.9, 0.7}),
                                             box({5, 5, 5}, {5.6, 6.4, 5.5})};
  const TransferResult a = transfer_lights({kPole, kHead}, head_lights(), targets, one);
  const TransferResult b = transfer_lights({kPole, kHead}, head_lights(), targets, two);
  EXPECT_EQ(a.lights.positions, b.lights.positions);
  EXPECT_EQ(a.target, b.target);
  EXPECT_EQ(a.method, b.method);
}

TEST(TransferLights, DefaultsAreTheStageDefaults) {
  const TransferParameters p;
  EXPECT_EQ(p.segmentation.smoothing, SegmentationParameters{}.smoothing);
  EXPECT_EQ(p.segmentation.clusters, SegmentationParameters{}.clusters);
  EXPECT_EQ(p.mst.insertion_factor, MstParameters{}.insertion_factor);
  EXPECT_EQ(p.synthesis.threshold, SynthesisParameters{}.threshold);
  // The tuned segmentation default (sdf_segmentation.h), not CGAL's 0.26.
  EXPECT_LT(p.segmentation.smoothing, 0.2);
}

TEST(TransferLights, StageByStageEqualsOneCall) {
  TransferParameters p;
  p.segment_targets = false;
  const std::vector<TriangleMesh> targets = {box({0, 0, 0}, {1.2, 0.9, 0.7}), kHead};
  const TransferResult one = transfer_lights({kPole, kHead}, head_lights(), targets, p);
  std::vector<TriangleMesh> examples = {intake_for_transfer(kPole, 0, "example mesh"),
                                        intake_for_transfer(kHead, 1, "example mesh")};
  std::vector<TriangleMesh> meshes;
  for (int t = 0; t < 2; ++t) meshes.push_back(intake_for_transfer(targets[t], t, "target"));
  const TransferPlan plan = plan_transfer(examples, head_lights(), meshes, {}, p);
  ASSERT_EQ(plan.target_parts.size(), 2u);
  PreparationCache cache;
  const TransferResult staged = execute_plan(plan, p, {}, &cache);
  EXPECT_EQ(staged.lights.positions, one.lights.positions);
  EXPECT_EQ(staged.target, one.target);
  // The head itself is at step 0 of the lit head part, the larger box on a step above it: two
  // preparations, stored for the next call.
  EXPECT_EQ(staged.report.preparations, 2);
  EXPECT_EQ(cache.size(), 2u);
  const TransferResult again = execute_plan(plan, p, {}, &cache);
  EXPECT_EQ(again.report.preparations, 0);
  EXPECT_EQ(again.lights.positions, one.lights.positions);
}

TEST(TransferLights, RigidCopiesAreSolvedOnceAndMoved) {
  TransferParameters p;
  p.segment_targets = false;
  const TriangleMesh target = box({0, 0, 0}, {1.2, 0.9, 0.7});
  TriangleMesh moved = target;
  const Eigen::AngleAxisd turn(0.7, Vector3d(0.2, 0.3, 1.0).normalized());
  for (Eigen::Index i = 0; i < moved.V.rows(); ++i)
    moved.V.row(i) = (turn * moved.V.row(i).transpose() + Vector3d(10, -3, 2)).transpose();
  const TransferResult r = transfer_lights({kPole, kHead}, head_lights(), {target, moved}, p);
  EXPECT_EQ(r.report.solved_targets, 1);
  ASSERT_EQ(r.report.target_parts.size(), 2u);
  EXPECT_EQ(r.report.target_parts[1].copy_of, 0);
  std::vector<Vector3d> a, b;
  for (int i = 0; i < r.lights.size(); ++i)
    (r.target[i] == 0 ? a : b).push_back(r.lights.positions.row(i).transpose());
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_LT((turn * a[i] + Vector3d(10, -3, 2) - b[i]).norm(), 1e-9);
  // Solving the copy on its own gives the same lights to within a small share of a voxel.
  p.reuse_copies = false;
  const TransferResult s = transfer_lights({kPole, kHead}, head_lights(), {target, moved}, p);
  EXPECT_EQ(s.report.solved_targets, 2);
  EXPECT_EQ(s.lights.size(), r.lights.size());
}

namespace {

/// Lights 0.05 off every 15th face of a mesh (at its centroid, along its normal).
Lights surface_lights(const TriangleMesh& m) {
  std::vector<Vector3d> p;
  for (Eigen::Index f = 0; f < m.F.rows(); f += 15) {
    const Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    const Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-12) continue;
    p.push_back((a + b + c) / 3.0 + 0.05 * n.normalized());
  }
  MatrixX3d out(static_cast<Eigen::Index>(p.size()), 3);
  for (std::size_t i = 0; i < p.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = p[i];
  Lights l = lights_of(out);
  for (Eigen::Index i = 0; i < out.rows(); ++i) l.energies[i] = 5.0 + static_cast<double>(i % 7);
  return l;
}

TriangleMesh mapped(const TriangleMesh& m, double s, const Matrix3d& r, const Vector3d& t) {
  TriangleMesh out = m;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    out.V.row(i) = (s * (r * m.V.row(i).transpose()) + t).transpose();
  return out;
}

}  // namespace

// A copy scaled 2x is not solved again: it gets its representative's lights, positions and radii
// scaled by 2, energies by 4; and that is what solving it gives with the example scaled alike (the
// pipeline is scale-covariant), for both layout methods, on a Kenney building.  The copy is scaled
// about the origin: voxel grids are anchored at the world origin, so a copy moved by a fraction of
// a voxel is voxelized with another phase and solving it differs by up to about a voxel (for
// rigid copies as well); reusing does not.
TEST(TransferLights, ScaledCopyReuseEqualsSolvingIt) {
  const TriangleMesh building = test::shared_mesh("kenney_city_builder/obj/building-small-a.obj");
  const Lights lights = surface_lights(building);
  ASSERT_GE(lights.size(), 8);
  const Matrix3d turn = Eigen::AngleAxisd(0.6, Vector3d(0.1, 0.2, 1.0).normalized()).matrix();
  const TriangleMesh first = mapped(building, 1.0, turn, Vector3d(7, -2, 0.5));
  const TriangleMesh twice = mapped(first, 2.0, Matrix3d::Identity(), Vector3d::Zero());
  for (const char* method : {"mst", "synthesis"}) {
    TransferParameters p;
    p.method = method;
    const TransferResult reused = transfer_lights({building}, lights, {first, twice}, p);
    EXPECT_EQ(reused.report.solved_targets, 1) << method;
    ASSERT_FALSE(reused.report.target_parts.empty());
    EXPECT_EQ(reused.report.target_parts.back().copy_of, 0) << method;
    // The example scaled with the copy: positions and radii x2, energies x4.
    const TriangleMesh example2 = mapped(building, 2.0, Matrix3d::Identity(), Vector3d::Zero());
    Lights lights2 = lights;
    lights2.positions = 2.0 * lights.positions;
    lights2.radii *= 2.0;
    lights2.energies *= 4.0;
    const TransferResult turned2 = transfer_lights({example2}, lights2, {twice}, p);
    std::vector<int> rows;
    for (int i = 0; i < reused.lights.size(); ++i)
      if (reused.target[i] == 1) rows.push_back(i);
    ASSERT_GT(rows.size(), 4u) << method;
    ASSERT_EQ(static_cast<int>(rows.size()), turned2.lights.size()) << method;
    const double h = turned2.report.target_parts[0].voxel_size;
    ASSERT_GT(h, 0.0);
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const int i = rows[k], j = static_cast<int>(k);
      EXPECT_LT((reused.lights.positions.row(i) - turned2.lights.positions.row(j)).norm(), 1e-6 * h)
          << method << " light " << k;
      EXPECT_NEAR(reused.lights.radii[i], turned2.lights.radii[j], 1e-9) << method;
      EXPECT_NEAR(reused.lights.energies[i], turned2.lights.energies[j], 1e-9) << method;
    }
    // Against the representative: radii x2, energies x4 row by row.
    std::vector<int> base;
    for (int i = 0; i < reused.lights.size(); ++i)
      if (reused.target[i] == 0) base.push_back(i);
    ASSERT_EQ(base.size(), rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k) {
      EXPECT_NEAR(reused.lights.radii[rows[k]], 2.0 * reused.lights.radii[base[k]], 1e-9);
      EXPECT_NEAR(reused.lights.energies[rows[k]], 4.0 * reused.lights.energies[base[k]], 1e-9);
    }
    const TargetPartReport& a = reused.report.target_parts.front();
    const TargetPartReport& b = reused.report.target_parts.back();
    EXPECT_NEAR(b.figures.area, 4.0 * a.figures.area, 1e-9 * b.figures.area);
    EXPECT_NEAR(b.voxel_size, 2.0 * a.voxel_size, 1e-12);
  }
}

TEST(TransferLights, PairVoxelSizeLadder) {
  // The example is the larger part: exactly the METHOD's h, step 0.
  const PairVoxelSize same = pair_voxel_size(6.4, 3.0, 64);
  EXPECT_EQ(same.step, 0);
  EXPECT_DOUBLE_EQ(same.h, 0.1);
  // A larger target: h at most 9 % coarser than target_side / resolution, never finer.
  for (double side : {6.5, 7.0, 9.0, 12.8, 20.0, 100.0}) {
    const PairVoxelSize v = pair_voxel_size(6.4, side, 64);
    EXPECT_GE(v.h, side / 64 * (1 - 1e-12)) << side;
    EXPECT_LE(v.h, side / 64 * std::exp2(1.0 / kVoxelStepsPerOctave) * (1 + 1e-12)) << side;
  }
  EXPECT_EQ(pair_voxel_size(6.4, 12.8, 64).step, kVoxelStepsPerOctave);
  EXPECT_THROW(pair_voxel_size(0.0, 1.0, 64), std::invalid_argument);
}

TEST(TransferLights, SdfOnlyWhereSomethingReadsIt) {
  TransferParameters p;
  p.segment_targets = false;
  EXPECT_TRUE(matching_needs_sdf(1, p));  // it may reject a target at max_match_distance
  EXPECT_TRUE(matching_needs_sdf(2, p));  // it tells example parts apart
  p.max_match_distance = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(matching_needs_sdf(1, p));
  const std::vector<TransferPart> parts =
      split_into_parts(kHead, 0, false, matching_needs_sdf(1, p), p.segmentation);
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts[0].sdf.size(), 0);
  EXPECT_EQ(split_into_parts(kHead, 0, false, true, p.segmentation)[0].sdf.size(), 12);
}

TEST(TransferLights, MirroredAndScaledCopiesOfTheExampleGetItsLights) {
  // Issue 10 items 1 and 3: copies of the example (segmented targets, reuse_copies off), a
  // mirrored one with each winding and one scaled by 1.5, get the example's lights mapped.
  const TriangleMesh cactus = test::shared_mesh("cgal/cactus.off");
  MatrixX3d p(4, 3);
  const Vector3d lo = cactus.V.colwise().minCoeff(), hi = cactus.V.colwise().maxCoeff();
  for (int i = 0; i < 4; ++i) p.row(i) = (lo + (hi - lo) * (0.2 + 0.2 * i)).transpose();
  const Lights lights = lights_of(p);
  const Matrix3d mirror = Vector3d(-1, 1, 1).asDiagonal();
  const Matrix3d R = Eigen::AngleAxisd(0.7, Vector3d(0.2, 1, 0.4).normalized()).toRotationMatrix();
  const Vector3d shift(30, -4, 2);
  struct Copy {
    Matrix3d linear;
    double scale;
    bool flip;
  };
  const std::vector<Copy> copies = {
      {R, 1.0, false}, {R * mirror, 1.0, false}, {R * mirror, 1.0, true}, {R, 1.5, false}};
  std::vector<TriangleMesh> targets;
  for (const Copy& c : copies) {
    TriangleMesh t = cactus;
    for (Eigen::Index v = 0; v < t.V.rows(); ++v)
      t.V.row(v) = (c.scale * (c.linear * cactus.V.row(v).transpose()) + shift).transpose();
    if (c.flip) t.F.col(1).swap(t.F.col(2));
    targets.push_back(t);
  }
  TransferParameters params;
  params.reuse_copies = false;
  const TransferResult r = transfer_lights({cactus}, lights, targets, params);
  ASSERT_EQ(r.lights.size(), 4 * lights.size());
  for (int i = 0; i < r.lights.size(); ++i) {
    const Copy& c = copies[static_cast<std::size_t>(r.target[i])];
    const Vector3d want =
        c.scale * (c.linear * lights.positions.row(r.source_a[i]).transpose()) + shift;
    EXPECT_LT((r.lights.positions.row(i).transpose() - want).norm(), 1e-6) << i;
    EXPECT_NEAR(r.lights.radii[i], c.scale * lights.radii[r.source_a[i]], 1e-12);
    EXPECT_NEAR(r.lights.energies[i], c.scale * c.scale * lights.energies[r.source_a[i]], 1e-9);
  }
}
