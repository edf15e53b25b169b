// The library calls without a progress hook (CGAL's max-flow, its soup orientation, the
// Delaunay MST of many lights, forming the parts), made cancellable as abandonable calls
// (detail/abandonable_call.h).  The helper's tests count events, not seconds: a call blocked on a
// latch shows that the caller returns on a cancel while the call still runs.  The stage tests
// cancel at the first progress call inside the step that had no check before and count the
// callback's calls after the stop (none may come) and the work done.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "detail/abandonable_call.h"
#include "detail/cancel_flag.h"
#include "layout_classifier.h"
#include "mesh_intake.h"
#include "progress.h"
#include "sdf_segmentation.h"
#include "test_meshes.h"

namespace light_transfer {
namespace {

/// Waits (yielding) until no abandoned call is left running; false if one still runs after
/// `spins` yields (a call that never ends).
bool wait_for_abandoned_calls(long spins = 200'000'000) {
  for (long i = 0; i < spins && detail::abandoned_calls().load() > 0; ++i)
    std::this_thread::yield();
  return detail::abandoned_calls().load() == 0;
}

TEST(AbandonableCall, ReturnsOnACancelWhileTheCallStillRuns) {
  ASSERT_TRUE(wait_for_abandoned_calls());
  auto release = std::make_shared<std::atomic<bool>>(false);
  auto finished = std::make_shared<std::atomic<bool>>(false);
  int calls = 0;
  const ProgressCallback stop = [&](double, const std::string&) { return ++calls < 3; };
  detail::CancelFlag cancel(stop, "test");
  EXPECT_THROW(detail::abandonable_call(cancel, 0.5,
                                        [release, finished] {
                                          while (!release->load()) std::this_thread::yield();
                                          finished->store(true);
                                          return 1;
                                        }),
               Cancelled);
  // The caller is back, the call is still blocked on the latch and counted as abandoned.
  EXPECT_FALSE(finished->load());
  EXPECT_EQ(detail::abandoned_calls().load(), 1);
  EXPECT_EQ(calls, 3);
  release->store(true);
  EXPECT_TRUE(wait_for_abandoned_calls());
  EXPECT_TRUE(finished->load());
}

TEST(AbandonableCall, ReturnsTheResultOrRethrowsAndRunsInlineWithoutACallback) {
  const ProgressCallback go = [](double, const std::string&) { return true; };
  detail::CancelFlag flag(go, "test");
  EXPECT_EQ(detail::abandonable_call(flag, 0.0,
                                     [] {
                                       return std::vector<int>{1, 2, 3};
                                     }),
            (std::vector<int>{1, 2, 3}));
  EXPECT_THROW(
      detail::abandonable_call(flag, 0.0, []() -> int { throw std::invalid_argument("x: bad"); }),
      std::invalid_argument);
  const ProgressCallback none;
  detail::CancelFlag inline_flag(none, "test");
  const auto caller = std::this_thread::get_id();
  EXPECT_TRUE(detail::abandonable_call(inline_flag, 0.0,
                                       [caller] { return std::this_thread::get_id() == caller; }));
  const ProgressCallback elsewhere = [](double, const std::string&) { return true; };
  detail::CancelFlag thread_flag(elsewhere, "test");
  EXPECT_FALSE(detail::abandonable_call(thread_flag, 0.0,
                                        [caller] { return std::this_thread::get_id() == caller; }));
}

/// A bumpy UV sphere of about 2 n^2 faces, outward: the SDF has several clusters and the cut has
/// work to do.
TriangleMesh sphere(int n) {
  return test::uv_sphere(
      n, [](double t, double p) { return 1.0 + 0.3 * std::sin(5 * t) * std::cos(3 * p); });
}

/// A callback that says stop at its first call at or past `from`, and counts the calls after.
struct StopFrom {
  double from;
  int calls = 0, after_stop = 0;
  bool stopped = false;
  ProgressCallback callback() {
    return [this](double f, const std::string&) {
      ++calls;
      if (stopped) {
        ++after_stop;
        return false;
      }
      stopped = f >= from;
      return !stopped;
    };
  }
};

TEST(CancellationCalls, SegmentationStopsInsideTheGraphCutAndFormingTheParts) {
  const TriangleMesh mesh = sphere(80);  // ~13k faces
  SegmentationParameters params;
  params.rays = 1;  // the rays are not under test
  std::vector<double> fractions;
  const Segmentation whole = segment_sdf(mesh, params, [&](double f, const std::string&) {
    fractions.push_back(f);
    return true;
  });
  ASSERT_GE(whole.part_count, 1);
  // The graph cut spans [0.7, 0.9] (its cuts from 0.76 on), forming the parts polls at 0.95.
  for (const double from : {0.76, 0.95}) {
    StopFrom stop{from};
    EXPECT_THROW(segment_sdf(mesh, params, stop.callback()), Cancelled) << from;
    EXPECT_TRUE(stop.stopped) << from;
    EXPECT_EQ(stop.after_stop, 0) << from;
  }
  EXPECT_TRUE(wait_for_abandoned_calls());
  // Cancelled runs leave nothing behind: the same labels as before.
  const Segmentation again =
      segment_sdf(mesh, params, [](double, const std::string&) { return true; });
  EXPECT_EQ(again.labels, whole.labels);
}

TEST(CancellationCalls, IntakeStopsInsideTheOrientationOfOneUncleanComponent) {
  TriangleMesh mesh = sphere(100);
  // Every 50th face reversed: one component that CGAL's orient_polygon_soup must fix.
  for (Eigen::Index f = 0; f < mesh.F.rows(); f += 50)
    mesh.F.row(f) = mesh.F.row(f).reverse().eval();
  const IntakeResult whole = intake_mesh(mesh.V, mesh.F);
  ASSERT_EQ(whole.mesh.F.rows(), mesh.F.rows());
  StopFrom stop{0.5};  // orientation of the unclean components spans [0.5, 0.8]
  EXPECT_THROW(intake_mesh(mesh.V, mesh.F, {}, stop.callback()), Cancelled);
  EXPECT_TRUE(stop.stopped);
  EXPECT_EQ(stop.after_stop, 0);
  EXPECT_TRUE(wait_for_abandoned_calls());
  const IntakeResult again =
      intake_mesh(mesh.V, mesh.F, {}, [](double, const std::string&) { return true; });
  EXPECT_EQ(again.mesh.F, whole.mesh.F);
}

TEST(CancellationCalls, LayoutClassifierOfManyLightsReportsAndStops) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  MatrixX3d lights(20000, 3);  // past kExactPairsLimit: Delaunay MST and Kd-tree
  for (Eigen::Index i = 0; i < lights.rows(); ++i) lights.row(i) << u(rng), u(rng), 0.0;
  const LayoutClassification quiet = classify_layout(lights);
  std::vector<std::string> stages;
  const LayoutClassification heard =
      classify_layout(lights, {}, [&](double, const std::string& stage) {
        stages.push_back(stage);
        return true;
      });
  ASSERT_FALSE(stages.empty());
  for (const auto& s : stages) EXPECT_EQ(s, "classifying light layouts");
  EXPECT_EQ(heard.method, quiet.method);
  EXPECT_EQ(heard.chain_share, quiet.chain_share);
  EXPECT_EQ(heard.planarity, quiet.planarity);
  EXPECT_EQ(heard.mean_neighbours, quiet.mean_neighbours);
  for (const double from : {0.0, 0.1, 0.6}) {
    StopFrom stop{from};
    EXPECT_THROW(classify_layout(lights, {}, stop.callback()), Cancelled) << from;
    EXPECT_EQ(stop.after_stop, 0) << from;
  }
  // Few lights: no callback at all (the O(K^2) loops take milliseconds), results unchanged.
  int calls = 0;
  classify_layout(lights.topRows(100), {}, [&](double, const std::string&) {
    ++calls;
    return true;
  });
  EXPECT_EQ(calls, 0);
  EXPECT_TRUE(wait_for_abandoned_calls());
}

}  // namespace
}  // namespace light_transfer
