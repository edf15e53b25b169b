// The library calls without a progress hook (CGAL's max-flow, its soup orientation, the
// Delaunay MST of many lights, forming the parts), made cancellable as abandonable calls
// (detail/abandonable_call.h).  The helper's tests count events, not seconds: a call blocked on a
// latch shows that the caller returns on a cancel while the call still runs.  The stage tests
// cancel at the first progress call inside the step that had no check before and count the
// callback's calls after the stop (none may come) and the work done.
#include <gtest/gtest.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "congruent_meshes.h"
#include "detail/abandonable_call.h"
#include "detail/cancel_flag.h"
#include "layout_classifier.h"
#include "mesh_intake.h"
#include "mesh_io.h"
#include "progress.h"
#include "sdf_segmentation.h"
#include "test_meshes.h"

namespace light_transfer {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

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

TEST(CancellationCalls, CongruentMeshesPollsBeforeEachMeshAndEachFit) {
  // Two copies: one fit.  The callback sleeps a poll interval each call, so that every poll
  // reaches it; it says stop at its first call past mesh 0.  Before, the only calls were at 0
  // and at the end (every 64 meshes): a few huge targets were one silence.
  const TriangleMesh a = test::uv_sphere(24, [](double, double) { return 1.0; });
  TriangleMesh b = a;
  b.V = (2.0 * a.V).rowwise() + Eigen::RowVector3d(5.0, 0.0, 0.0);
  const std::vector<TriangleMesh> meshes{a, b};
  ASSERT_EQ(find_congruent_meshes(meshes)[1].representative, 0);  // the fit is reached
  double stopped_at = -1.0;
  int after_stop = 0;
  const ProgressCallback stop_past_the_first = [&](double f, const std::string&) {
    if (stopped_at >= 0.0) {
      ++after_stop;
      return false;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(detail::kPollInterval));
    if (f > 0.0) stopped_at = f;
    return stopped_at < 0.0;
  };
  EXPECT_THROW(find_congruent_meshes(meshes, {}, stop_past_the_first), Cancelled);
  EXPECT_DOUBLE_EQ(stopped_at, 0.5);  // before mesh 1 and its fit, not at the end
  EXPECT_EQ(after_stop, 0);
}

/// An OBJ grid of n x n vertices, 2 (n - 1)^2 triangles, in the temp folder.
std::string grid_obj(const std::string& name, int n) {
  const auto path = std::filesystem::temp_directory_path() / ("light_transfer_test_" + name);
  std::ofstream out(path);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) out << "v " << i << ' ' << j << ' ' << (i * j) % 7 << '\n';
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      const int v = i * n + j + 1;
      out << "f " << v << ' ' << v + n << ' ' << v + 1 << "\nf " << v + 1 << ' ' << v + n << ' '
          << v + n + 1 << '\n';
    }
  return path.string();
}

TEST(CancellationCalls, ReadingAMeshFileStopsWhileCgalReads) {
  // CGAL's readers have no hook: the reading runs as an abandonable call, and the abandoned
  // reading stops at its next point, polygon or index.  A 7 MB OBJ (178k triangles) takes CGAL
  // about 0.2 s idle; the callback says stop at its second call (the first poll, 0.05 s into the
  // reading).
  const std::string path = grid_obj("cancel_grid.obj", 300);
  ASSERT_TRUE(wait_for_abandoned_calls());
  Clock::time_point start = Clock::now();
  const MeshFile whole = read_mesh_file(path);
  const double full = seconds_since(start);
  ASSERT_EQ(whole.mesh.F.rows(), 2 * 299 * 299);
  int calls = 0, after_stop = 0;
  Clock::time_point stopped;
  const ProgressCallback stop_at_second = [&](double f, const std::string& stage) {
    EXPECT_EQ(stage, "reading mesh file");
    EXPECT_EQ(f, 0.0);
    if (++calls > 2) ++after_stop;
    if (calls == 2) stopped = Clock::now();
    return calls < 2;
  };
  start = Clock::now();
  EXPECT_THROW(read_mesh_file(path, stop_at_second), Cancelled);
  const double latency = seconds_since(stopped);
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(after_stop, 0);
  EXPECT_TRUE(wait_for_abandoned_calls());
  const double tail = seconds_since(stopped);  // until the abandoned reading had stopped
  std::printf("[ cancel ] read %.3f s whole; cancel returned in %.4f s, reading gone in %.4f s\n",
              full, latency, tail);
  EXPECT_LE(latency, 0.5);  // one 10 ms poll; a loaded machine may add much
  // The abandoned reading stopped early (at its next element), not at the end of the file.
  if (full > 0.1) EXPECT_LT(tail, 0.5 * full + 0.1);  // + a loaded scheduler's delay
  // Nothing was left behind: the same mesh again, with a callback that never stops.
  const MeshFile again = read_mesh_file(path, [](double, const std::string&) { return true; });
  EXPECT_EQ(again.mesh.F, whole.mesh.F);
  EXPECT_EQ(again.mesh.V, whole.mesh.V);
  std::filesystem::remove(path);
}

TEST(CancellationCallsDeathTest, ProcessExitsCleanlyWhileAnAbandonedCallRunsInsideTbb) {
  // A cancelled call's thread goes on after its caller returned; the process may end meanwhile
  // (a CLI's Ctrl-C, Blender quitting).  Here the abandoned work spins in a TBB parallel_for for
  // up to 20 s: exit(0) must end the process with code 0 at once (no abort from a joinable
  // thread, no crash in TBB's or the C++ runtime's teardown, no wait for the work).
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const Clock::time_point start = Clock::now();
  EXPECT_EXIT(
      {
        int calls = 0;
        const ProgressCallback stop = [&](double, const std::string&) { return ++calls < 3; };
        detail::CancelFlag cancel(stop, "test");
        try {
          detail::abandonable_call(cancel, 0.0, [](const std::atomic<bool>&) {
            const Clock::time_point end = Clock::now() + std::chrono::seconds(20);
            std::atomic<long> spins{0};
            while (Clock::now() < end)
              tbb::parallel_for(tbb::blocked_range<int>(0, 64),
                                [&](const tbb::blocked_range<int>&) {
                                  spins.fetch_add(1, std::memory_order_relaxed);
                                });
            return spins.load();
          });
        } catch (const Cancelled&) {
          std::exit(detail::abandoned_calls().load() == 1 ? 0 : 3);
        }
        std::exit(4);
      },
      ::testing::ExitedWithCode(0), "");
  EXPECT_LT(seconds_since(start), 10.0);  // not the 20 s of the abandoned work
}

}  // namespace
}  // namespace light_transfer
