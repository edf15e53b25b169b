// MST transfer (METHOD.md 6a) on generated shapes with known answers.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "mst_transfer.h"
#include "pca_frame.h"
#include "progress.h"
#include "run_budgets.h"
#include "shell_geodesics.h"
#include "test_meshes.h"
#include "voxel_shell.h"

namespace light_transfer {
namespace {

using test::box;
using test::join;

struct Part {
  VoxelShell shell;
  PartFrame frame;
};

/// An axis-aligned frame over the shell's bounding box.  The tests fix the alignment this way so
/// that the known answers do not depend on how PCA breaks the sign ties of symmetric boxes
/// (tests/python/test_mst.py runs the same cases through pca_frame and align_frame).
PartFrame box_frame(const MatrixX3d& points) {
  PartFrame f;
  f.centroid = points.colwise().mean().transpose();
  f.axes = Matrix3d::Identity();
  f.lo = points.colwise().minCoeff().transpose() - f.centroid;
  f.hi = points.colwise().maxCoeff().transpose() - f.centroid;
  return f;
}

Part make_part(const TriangleMesh& mesh, double h) {
  Part p;
  p.shell = voxelize_shell(mesh, h);
  p.frame = box_frame(p.shell.centers);
  return p;
}

/// Example lights every `spacing` along x at (x, y, z) for x in [x0, x1].
MatrixX3d line_of_lights(double x0, double x1, double spacing, double y, double z) {
  const int n = static_cast<int>(std::floor((x1 - x0) / spacing + 1e-9)) + 1;
  MatrixX3d p(n, 3);
  for (int i = 0; i < n; ++i) p.row(i) << x0 + spacing * i, y, z;
  return p;
}

/// Median edge of the Euclidean MST of points (Prim, O(n^2)).
double median_mst_edge(const MatrixX3d& p) {
  const auto n = p.rows();
  std::vector<double> best(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  std::vector<char> in(static_cast<std::size_t>(n), 0);
  std::vector<double> edges;
  best[0] = 0.0;
  for (Eigen::Index it = 0; it < n; ++it) {
    Eigen::Index u = -1;
    for (Eigen::Index i = 0; i < n; ++i)
      if (!in[i] && (u < 0 || best[i] < best[u])) u = i;
    in[u] = 1;
    if (it > 0) edges.push_back(best[u]);
    for (Eigen::Index i = 0; i < n; ++i)
      if (!in[i]) best[i] = std::min(best[i], (p.row(i) - p.row(u)).norm());
  }
  std::sort(edges.begin(), edges.end());
  return edges.empty() ? 0.0 : edges[edges.size() / 2];
}

struct Match {
  double found = 0.0;  ///< share of expected points with an output within tol
  double extra = 0.0;  ///< outputs near no expected point, as a share of the expected count
};

Match match(const MatrixX3d& out, const MatrixX3d& expected, double tol) {
  int found = 0;
  for (Eigen::Index i = 0; i < expected.rows(); ++i) {
    bool hit = false;
    for (Eigen::Index j = 0; j < out.rows() && !hit; ++j)
      hit = (out.row(j) - expected.row(i)).norm() <= tol;
    found += hit;
  }
  int extra = 0;
  for (Eigen::Index j = 0; j < out.rows(); ++j) {
    bool hit = false;
    for (Eigen::Index i = 0; i < expected.rows() && !hit; ++i)
      hit = (out.row(j) - expected.row(i)).norm() <= tol;
    extra += !hit;
  }
  return {static_cast<double>(found) / expected.rows(),
          static_cast<double>(extra) / expected.rows()};
}

MatrixX3d attach_centers(const VoxelShell& shell, const MatrixX3d& lights) {
  MatrixX3d c(lights.rows(), 3);
  for (Eigen::Index i = 0; i < lights.rows(); ++i) {
    Eigen::Index best = 0;
    (shell.centers.rowwise() - lights.row(i)).rowwise().squaredNorm().minCoeff(&best);
    c.row(i) = shell.centers.row(best);
  }
  return c;
}

/// The bar [0, length] x [0, 1] x [0, 0.6] with lights 1 m apart, 0.25 m above its top.
constexpr double kBarTop = 0.6;
TriangleMesh bar(double length) { return box({0, 0, 0}, {length, 1.0, kBarTop}); }
MatrixX3d bar_lights() { return line_of_lights(0.5, 9.5, 1.0, 0.5, kBarTop + 0.25); }

struct Stretch {
  Placements out;
  MstTree tree;
  double h = 0.0;
};

/// Transfers the 10 m bar's lights onto a bar `factor` times as long (one h for the pair).
Stretch stretch_bar(double factor, const MatrixX3d& lights, const MstParameters& params = {}) {
  const double h = std::max(10.0, 10.0 * factor) / 64.0;
  const Part ex = make_part(bar(10.0), h);
  const Part tg = make_part(bar(10.0 * factor), h);
  Stretch s;
  s.h = h;
  s.out = transfer_mst(ex.shell, ex.frame, lights, tg.shell, tg.frame, params, {}, &s.tree);
  return s;
}

TEST(MstTransfer, IdentityReproducesRectangleOutline) {
  // A plate 8 x 4 x 0.5 with lights every metre along a rectangle 0.2 m above its top.
  const double h = 8.0 / 64.0;
  const Part plate = make_part(box({0, 0, 0}, {8, 4, 0.5}), h);
  std::vector<Vector3d> ring;
  for (int x = 0; x < 7; ++x) ring.emplace_back(0.5 + x, 0.5, 0.7);
  for (int y = 0; y < 3; ++y) ring.emplace_back(7.5, 0.5 + y, 0.7);
  for (int x = 0; x < 7; ++x) ring.emplace_back(7.5 - x, 3.5, 0.7);
  for (int y = 0; y < 3; ++y) ring.emplace_back(0.5, 3.5 - y, 0.7);
  MatrixX3d lights(static_cast<Eigen::Index>(ring.size()), 3);
  for (std::size_t i = 0; i < ring.size(); ++i) lights.row(static_cast<Eigen::Index>(i)) = ring[i];
  MstTree tree;
  const Placements out =
      transfer_mst(plate.shell, plate.frame, lights, plate.shell, plate.frame, {}, {}, &tree);
  ASSERT_EQ(tree.edges.rows(), 19);
  MatrixX3d feet = lights;
  feet.col(2).setConstant(0.5);
  const Match m = match(out.positions, feet, 0.5 * h);
  std::printf("identity rectangle: found %.1f %%, extra %.1f %%\n", 100 * m.found, 100 * m.extra);
  EXPECT_GE(m.found, 0.95);
  EXPECT_LE(m.extra, 0.05);
  EXPECT_EQ(out.size(), lights.rows());
  for (Eigen::Index e = 0; e < tree.edges.rows(); ++e)
    EXPECT_NEAR(tree.target_length[e], tree.example_length[e], 1e-9);
}

TEST(MstTransfer, IdentityOnBarKeepsEveryLightAndItsSource) {
  const double h = 10.0 / 64.0;
  const Part b = make_part(bar(10.0), h);
  const MatrixX3d lights = bar_lights();
  const Placements out = transfer_mst(b.shell, b.frame, lights, b.shell, b.frame);
  ASSERT_EQ(out.size(), lights.rows());
  MatrixX3d feet = lights;
  feet.col(2).setConstant(kBarTop);
  for (int i = 0; i < out.size(); ++i) {
    // every placement is one example light copied onto its foot on the bar's top
    EXPECT_EQ(out.source_a[i], out.source_b[i]);
    EXPECT_LE((out.positions.row(i) - feet.row(out.source_a[i])).norm(), 1e-9);
    EXPECT_EQ(out.voxel[i] >= 0 && out.voxel[i] < b.shell.centers.rows(), true);
  }
}

TEST(MstTransfer, StretchTwiceKeepsSpacingAndDoublesCount) {
  const MatrixX3d lights = bar_lights();
  const Stretch s = stretch_bar(2.0, lights);
  const double ratio = static_cast<double>(s.out.size()) / lights.rows();
  EXPECT_GE(ratio, 1.7);
  EXPECT_LE(ratio, 2.3);
  const double spacing = median_mst_edge(s.out.positions) / median_mst_edge(lights);
  std::printf("stretch 2x: %d -> %d lights (x%.3f), median spacing ratio %.3f\n",
              static_cast<int>(lights.rows()), s.out.size(), ratio, spacing);
  EXPECT_GE(spacing, 1.0 / 1.25);
  EXPECT_LE(spacing, 1.25);
}

TEST(MstTransfer, ChainRemainderGivesProportionalCount) {
  // Per-edge rounding would give every edge one segment (10 lights, spacing 1.4 m).
  const MatrixX3d lights = bar_lights();
  const Stretch s = stretch_bar(1.4, lights);
  const double ratio = static_cast<double>(s.out.size()) / lights.rows();
  EXPECT_GE(ratio, 1.3);
  EXPECT_LE(ratio, 1.5);
  const double spacing = median_mst_edge(s.out.positions) / median_mst_edge(lights);
  std::printf("stretch 1.4x: %d -> %d lights (x%.3f), median spacing ratio %.3f\n",
              static_cast<int>(lights.rows()), s.out.size(), ratio, spacing);
  EXPECT_GE(spacing, 0.85);
  EXPECT_LE(spacing, 1.15);
  // The inserted lights blend two neighbouring example lights.
  for (int i = 0; i < s.out.size(); ++i) {
    EXPECT_LE(std::abs(s.out.source_a[i] - s.out.source_b[i]), 1);
    EXPECT_GE(s.out.blend[i], 0.0);
    EXPECT_LE(s.out.blend[i], 1.0);
  }
}

TEST(MstTransfer, BranchPointStaysWhereTheMappingPutsIt) {
  // A T of lights 1 m apart on a 10 x 10 plate: a bar y = 5 (x = 1..9) and a stem x = 5 (y = 6..9).
  // On the plate stretched 2x along x, the branch light maps to (10, 5), the bar's two chains get
  // twice the lights and the stem keeps its four.
  const double h = 20.0 / 64.0;
  const Part ex = make_part(box({0, 0, 0}, {10, 10, 0.5}), h);
  const Part tg = make_part(box({0, 0, 0}, {20, 10, 0.5}), h);
  MatrixX3d lights(13, 3);
  for (int i = 0; i < 9; ++i) lights.row(i) << 1.0 + i, 5.0, 0.7;
  for (int i = 0; i < 4; ++i) lights.row(9 + i) << 5.0, 6.0 + i, 0.7;
  MstTree tree;
  const Placements out =
      transfer_mst(ex.shell, ex.frame, lights, tg.shell, tg.frame, {}, {}, &tree);
  ASSERT_EQ(tree.edges.rows(), 12);
  EXPECT_NEAR(out.size(), 21, 1);
  int branch = -1;
  for (int i = 0; i < out.size(); ++i)
    if (out.source_a[i] == 4 && out.source_b[i] == 4) branch = i;
  ASSERT_GE(branch, 0) << "the branch light was not kept";
  EXPECT_LE((out.positions.row(branch) - Eigen::RowVector3d(10.0, 5.0, 0.5)).norm(), 1.5 * h);
  int stem = 0;  // lights on the stem: x near 10, y > 5.5
  for (int i = 0; i < out.size(); ++i)
    stem += std::abs(out.positions(i, 0) - 10.0) < 1.5 * h && out.positions(i, 1) > 5.5;
  EXPECT_EQ(stem, 4);
}

TEST(MstTransfer, InsertionFactorScalesCount) {
  MstParameters params;
  params.insertion_factor = 2.0;
  const MatrixX3d lights = bar_lights();
  const Stretch s = stretch_bar(1.0, lights, params);
  EXPECT_NEAR(static_cast<double>(s.out.size()), 2.0 * lights.rows() - 1.0, 1.0);
}

TEST(MstTransfer, ShrunkEdgeCollapses) {
  // Two lights 4 m apart on a bar shrunk to 0.3x: the edge is 0.3x as long and collapses.
  MatrixX3d two(2, 3);
  two << 3.0, 0.5, kBarTop + 0.25, 7.0, 0.5, kBarTop + 0.25;
  const Stretch s = stretch_bar(0.3, two);
  ASSERT_EQ(s.tree.edges.rows(), 1);
  EXPECT_LT(s.tree.target_length[0], 0.5 * s.tree.example_length[0]);
  EXPECT_EQ(s.out.size(), 1);
  // At 0.6x the same edge stays (two lights, nothing inserted).
  EXPECT_EQ(stretch_bar(0.6, two).out.size(), 2);
  // A chain of 10 lights on the 0.3x bar keeps the example's spacing: about 0.3 x 9 + 1 lights.
  const Stretch chain = stretch_bar(0.3, bar_lights());
  std::printf("shrink 0.3x: 10 -> %d lights\n", chain.out.size());
  EXPECT_GE(chain.out.size(), 3);
  EXPECT_LE(chain.out.size(), 5);
}

TEST(MstTransfer, DisconnectedComponentsAreJoined) {
  const double h = 10.0 / 64.0;
  const TriangleMesh two_bars = join(box({0, 0, 0}, {4, 1, 0.6}), box({6, 0, 0}, {10, 1, 0.6}));
  const Part p = make_part(two_bars, h);
  MatrixX3d lights(6, 3);
  lights << 0.5, 0.5, 0.85, 2.0, 0.5, 0.85, 3.5, 0.5, 0.85, 6.5, 0.5, 0.85, 8.0, 0.5, 0.85, 9.5,
      0.5, 0.85;
  MstTree tree;
  const Placements out = transfer_mst(p.shell, p.frame, lights, p.shell, p.frame, {}, {}, &tree);
  ASSERT_EQ(tree.edges.rows(), 5);
  int joins = 0;
  for (Eigen::Index e = 0; e < 5; ++e)
    joins += tree.kind[e] == static_cast<int>(MstEdgeKind::kJoin);
  EXPECT_EQ(joins, 1);
  EXPECT_EQ(out.size(), 6);
  const Match m = match(out.positions, attach_centers(p.shell, lights), 1.5 * h);
  EXPECT_GE(m.found, 1.0);
}

TEST(MstTransfer, SingleLightAndBadInput) {
  const double h = 10.0 / 64.0;
  const Part b = make_part(bar(10.0), h);
  MatrixX3d one(1, 3);
  one << 5.0, 0.5, 0.85;
  const Placements out = transfer_mst(b.shell, b.frame, one, b.shell, b.frame);
  ASSERT_EQ(out.size(), 1);
  EXPECT_EQ(out.source_a[0], 0);
  EXPECT_THROW(transfer_mst(b.shell, b.frame, MatrixX3d(0, 3), b.shell, b.frame),
               std::invalid_argument);
  MatrixX3d nan = one;
  nan(0, 0) = std::nan("");
  EXPECT_THROW(transfer_mst(b.shell, b.frame, nan, b.shell, b.frame), std::invalid_argument);
  MstParameters bad;
  bad.insertion_factor = 0.0;
  EXPECT_THROW(transfer_mst(b.shell, b.frame, one, b.shell, b.frame, bad), std::invalid_argument);
  bad = {};
  bad.merge_ratio = 1.0;
  EXPECT_THROW(transfer_mst(b.shell, b.frame, one, b.shell, b.frame, bad), std::invalid_argument);
  EXPECT_THROW(transfer_mst(VoxelShell{}, b.frame, one, b.shell, b.frame), std::invalid_argument);
}

/// Lights per part: past kMaxLightsPerPart the MST refuses before any work, naming the budget;
/// 10k lights on one part (which once took a 10k x 10k matrix) build a tree of K - 1 edges.
TEST(MstTransfer, LightsPerPartBudget) {
  const double h = 10.0 / 64.0;
  const Part b = make_part(bar(10.0), h);
  const MatrixX3d too_many = MatrixX3d::Constant(kMaxLightsPerPart + 1, 3, 0.5);
  try {
    prepare_mst_example(b.shell, too_many);
    ADD_FAILURE() << "kMaxLightsPerPart + 1 lights were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mst transfer: 100001 example lights on one part"),
              std::string::npos)
        << e.what();
  }
  MatrixX3d many(10000, 3);
  for (int i = 0; i < 10000; ++i) many.row(i) << 0.001 * i, 0.5, kBarTop + 0.25;
  const MstExample ex = prepare_mst_example(b.shell, many);
  EXPECT_EQ(ex.tree.edges.rows(), 9999);
  EXPECT_EQ(ex.light_count, 10000);
}

/// A 40 m beam, 1 m square, turned 35 degrees about the vertical and shifted, with exact frames:
/// every light must map to its moved place.  In the unit cube the long axis is compressed 40x
/// against the short ones, and "nearest voxel" there put lights 2 voxels apart on one voxel.
TEST(MstTransfer, RotatedLongBeamMapsEveryLightToItsMovedPlace) {
  const double h = 40.0 / 64;
  const TriangleMesh beam = box({0, 0, 0}, {40.0, 1.0, 1.0});
  const Matrix3d R = Eigen::AngleAxisd(35.0 * 3.14159265358979 / 180, Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(0.2, Vector3d(1, 0, 0)).toRotationMatrix();
  const Vector3d t(3.3, -7.1, 2.2);
  TriangleMesh moved = beam;
  for (Eigen::Index i = 0; i < moved.V.rows(); ++i)
    moved.V.row(i) = (R * beam.V.row(i).transpose() + t).transpose();
  const VoxelShell es = voxelize_shell(beam, h);
  const VoxelShell ts = voxelize_shell(moved, h);
  PartFrame ef;
  ef.centroid = Vector3d(20.0, 0.5, 0.5);
  ef.lo = Vector3d(-20.0, -0.5, -0.5);
  ef.hi = -ef.lo;
  PartFrame tf = ef;
  tf.centroid = R * ef.centroid + t;
  tf.axes = R;
  const MatrixX3d lights = line_of_lights(0.6, 39.4, 1.25, 0.5, 1.0 + 0.2);
  MstTree tree;
  const Placements out = transfer_mst(es, ef, lights, ts, tf, {}, {}, &tree);
  ASSERT_EQ(out.size(), lights.rows());  // a rigid copy keeps the example's count
  MatrixX3d expected(lights.rows(), 3);  // the lights' feet on the top face, moved
  for (Eigen::Index i = 0; i < lights.rows(); ++i)
    expected.row(i) = (R * Vector3d(lights(i, 0), lights(i, 1), 1.0) + t).transpose();
  const Match m = match(out.positions, expected, 0.5 * h);
  std::printf("[ mst ] rotated 40 m beam: found %.1f %%, extra %.1f %% within 0.5 voxel\n",
              100 * m.found, 100 * m.extra);
  EXPECT_GE(m.found, 0.95);
  EXPECT_LE(m.extra, 0.05);
  for (Eigen::Index e = 0; e < tree.edges.rows(); ++e)  // no edge collapses to one voxel
    EXPECT_NE(tree.mapped[tree.edges(e, 0)], tree.mapped[tree.edges(e, 1)]);
  for (int i = 0; i < out.size(); ++i) EXPECT_EQ(out.source_a[i], out.source_b[i]);
}

/// Determinism across thread counts: one worker and all workers schedule the parallel edge
/// loops differently, yet the placements agree bit for bit.
TEST(MstTransfer, SameResultOnOneAndManyThreads) {
  const MatrixX3d lights = bar_lights();
  Stretch one, many;
  tbb::task_arena(1).execute([&] { one = stretch_bar(1.7, lights); });
  tbb::task_arena(4).execute([&] { many = stretch_bar(1.7, lights); });
  ASSERT_GT(one.out.size(), lights.rows());  // 1.7x the bar: more lights than the example
  EXPECT_EQ(one.out.positions, many.out.positions);
  EXPECT_EQ(one.out.source_a, many.out.source_a);
  EXPECT_EQ(one.out.source_b, many.out.source_b);
  EXPECT_EQ(one.out.blend, many.out.blend);
  EXPECT_EQ(one.tree.target_length, many.tree.target_length);
}

/// A cancel after real progress (the example tree is measured, the target half done) stops the
/// run with Cancelled within a second, and the callback is not called again.
TEST(MstTransfer, CancelsAfterRealProgress) {
  const double h = 40.0 / 128.0;
  const Part ex = make_part(bar(10.0), h);
  const Part tg = make_part(bar(40.0), h);
  const MatrixX3d lights = line_of_lights(0.5, 9.5, 0.05, 0.5, kBarTop + 0.25);  // 181 lights
  double last = 0.0, at_cancel = -1.0;
  int after = 0;
  std::chrono::steady_clock::time_point t_cancel;
  const ProgressCallback stop = [&](double f, const std::string&) {
    if (at_cancel >= 0.0) {
      ++after;
      return false;
    }
    last = f;
    if (f < 0.7) return true;  // prepare_mst_example is [0, 0.6]: the target side has begun
    at_cancel = f;
    t_cancel = std::chrono::steady_clock::now();
    return false;
  };
  EXPECT_THROW(transfer_mst(ex.shell, ex.frame, lights, tg.shell, tg.frame, {}, stop), Cancelled);
  const double latency =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_cancel).count();
  EXPECT_GE(at_cancel, 0.7) << "never reached the target side; last fraction " << last;
  EXPECT_LT(at_cancel, 1.0);
  EXPECT_EQ(after, 0);
  EXPECT_LT(latency, 1.0);
}

}  // namespace
/// The Voronoi candidate tree is a geodesic MST: its total weight equals that of Prim's tree on
/// the dense pairwise geodesics (one Dijkstra per light), on a shape with two shell components.
TEST(MstTransfer, VoronoiTreeWeighsAsTheDenseGeodesicTree) {
  const double h = 0.25;
  const TriangleMesh mesh = join(box({0, 0, 0}, {6, 2, 3}), box({9, 0, 0}, {11, 1, 1}));
  const VoxelShell shell = voxelize_shell(mesh, h);
  MatrixX3d lights(14, 3);
  lights << 0.1, 0.3, 3.05, 1.0, 1.0, 3.05, 2.2, 0.4, 3.05, 3.1, 1.7, 3.05, 4.6, 1.0, 3.05, 5.9,
      1.9, 3.05, 6.05, 1.0, 1.5, 3.0, -0.05, 1.2, 0.7, 2.05, 2.0, 1.0, 2.05, 0.5, 9.5, 0.5, 1.05,
      10.5, 0.5, 1.05, 10.9, 1.05, 0.5, 10.9, 1.05, 0.6;  // the last two attach to one voxel
  const MstExample ex = prepare_mst_example(shell, lights);
  const ShellGraph graph(shell);
  const auto k = static_cast<int>(lights.rows());
  Eigen::MatrixXd geo(k, k);
  for (int i = 0; i < k; ++i) {
    const VectorXd d = graph.distances(ex.tree.attach[i]);
    for (int j = 0; j < k; ++j) geo(i, j) = d[ex.tree.attach[j]];
  }
  // Prim on the dense geodesics within each component; components then count as joined.
  double dense = 0.0;
  int joins = 0;
  std::vector<char> in(k, 0);
  for (int start = 0; start < k; ++start) {
    if (in[start]) continue;
    if (start > 0) ++joins;
    std::vector<double> best(k, std::numeric_limits<double>::infinity());
    best[start] = 0.0;
    while (true) {
      int next = -1;
      for (int j = 0; j < k; ++j)
        if (!in[j] && std::isfinite(best[j]) && (next < 0 || best[j] < best[next])) next = j;
      if (next < 0) break;
      in[next] = 1;
      dense += best[next];
      for (int j = 0; j < k; ++j) best[j] = std::min(best[j], geo(next, j));
    }
  }
  double voronoi = 0.0;
  int voronoi_joins = 0;
  ASSERT_EQ(ex.tree.edges.rows(), k - 1);
  for (Eigen::Index e = 0; e < ex.tree.edges.rows(); ++e) {
    const int a = ex.tree.edges(e, 0), b = ex.tree.edges(e, 1);
    if (ex.tree.kind[e] == static_cast<int>(MstEdgeKind::kJoin))
      ++voronoi_joins;
    else
      voronoi += geo(a, b);
  }
  EXPECT_EQ(voronoi_joins, 1);
  EXPECT_EQ(joins, 1);
  EXPECT_NEAR(voronoi, dense, 1e-9 * dense);
}

}  // namespace light_transfer
