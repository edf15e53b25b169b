// Cancellation latency of every native stage, measured by cancelling at random moments: a
// progress callback that returns false once a random wall-time delay has passed.  The latency is
// the time from that moment (not from the callback's next call) to the stage's return with
// Cancelled: what a user who presses Esc waits.  Issue 9 asks for at most 1 s; the assertion
// allows kLoadMargin more because CI and the development machine share 2 cores among many jobs.
#include <CGAL/Simple_cartesian.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "detail/cancel_flag.h"
#include "detail/refine_surface_query.h"
#include "image_quilting.h"
#include "mst_transfer.h"
#include "patch_synthesis.h"
#include "progress.h"
#include "refine_lights.h"
#include "sdf_segmentation.h"
#include "synth_test_shapes.h"
#include "test_meshes.h"
#include "transfer_lights.h"
#include "voxel_shell.h"

namespace light_transfer {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kLatency = 1.0;     ///< issue 9: a cancel is obeyed within a second
constexpr double kLoadMargin = 1.0;  ///< a loaded 2-core machine (load average ~15) may add this
constexpr int kRuns = 4;             ///< random moments per stage

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

struct Outcome {
  int cancelled = 0, completed = 0;
  double max_latency = 0.0;
  int calls_after_stop = 0;
};

/// Runs `work(progress)` kRuns times, each with a callback that says stop `delay` seconds after
/// the start (delay uniform in [min_delay, max_delay], seeded), and measures the latency.
Outcome cancel_at_random_moments(const char* stage, double max_delay,
                                 const std::function<void(const ProgressCallback&)>& work,
                                 double min_delay = 0.0) {
  Outcome o;
  std::mt19937_64 rng(std::hash<std::string>{}(stage));
  std::uniform_real_distribution<double> uniform(min_delay, max_delay);
  for (int run = 0; run < kRuns; ++run) {
    const double delay = uniform(rng);
    const Clock::time_point start = Clock::now();
    const Clock::time_point deadline =
        start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(delay));
    std::atomic<bool> said_stop{false};
    std::atomic<int> after{0};
    const ProgressCallback progress = [&](double, const std::string&) {
      if (said_stop.load()) {
        ++after;
        return false;
      }
      if (Clock::now() < deadline) return true;
      said_stop = true;
      return false;
    };
    bool cancelled = false;
    try {
      work(progress);
    } catch (const Cancelled&) {
      cancelled = true;
    }
    const Clock::time_point end = Clock::now();
    if (!cancelled) {
      ++o.completed;  // finished before the moment came: nothing to measure
      EXPECT_LT(end, deadline + std::chrono::milliseconds(1500))
          << stage << ": completed although the callback said stop";
      continue;
    }
    EXPECT_TRUE(said_stop.load()) << stage << ": Cancelled without a stop";
    ++o.cancelled;
    o.calls_after_stop += after.load();
    o.max_latency = std::max(o.max_latency, seconds(end - std::max(deadline, start)));
  }
  std::printf("[ cancel ] %-26s %d cancelled, %d completed, max latency %.3f s\n", stage,
              o.cancelled, o.completed, o.max_latency);
  EXPECT_GT(o.cancelled, 0) << stage << ": the work never outlasted the random moments";
  EXPECT_LE(o.max_latency, kLatency + kLoadMargin) << stage;
  return o;
}

/// A UV sphere of radius r with about 2 n^2 faces, outward.
TriangleMesh uv_sphere(int n, double r) {
  return test::uv_sphere(n, [r](double, double) { return r; });
}

/// Lights on the box's six faces, `offset` outside, on a grid of `per_side` x `per_side`.
MatrixX3d lights_around_box(double side, int per_side, double offset) {
  MatrixX3d p(6 * per_side * per_side, 3);
  int k = 0;
  for (int axis = 0; axis < 3; ++axis)
    for (int s = 0; s < 2; ++s)
      for (int i = 0; i < per_side; ++i)
        for (int j = 0; j < per_side; ++j) {
          Vector3d q;
          q[axis] = s ? side + offset : -offset;
          q[(axis + 1) % 3] = side * (i + 0.5) / per_side;
          q[(axis + 2) % 3] = side * (j + 0.5) / per_side;
          p.row(k++) = q.transpose();
        }
  return p;
}

TEST(Cancellation, FlagSerialisesAndThrottlesTheCallback) {
  std::atomic<int> inside{0}, most{0}, calls{0};
  const ProgressCallback cb = [&](double, const std::string&) {
    most = std::max(most.load(), ++inside);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    --inside;
    return ++calls < 5;
  };
  detail::CancelFlag flag(cb, "test");
  std::vector<std::thread> threads;
  const Clock::time_point start = Clock::now();
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&] {
      while (flag.poll(0.5) && Clock::now() < start + std::chrono::seconds(5)) {
      }
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(most.load(), 1);   // never two threads inside the callback
  EXPECT_EQ(calls.load(), 5);  // the fifth call said stop; nobody called again
  EXPECT_TRUE(flag.cancelled());
  // 4 calls went on at most every kPollInterval, so stopping took at least 4 intervals.
  EXPECT_GE(seconds(Clock::now() - start), 4 * detail::kPollInterval);
  EXPECT_THROW(flag.throw_if_cancelled(), Cancelled);
  // An exception thrown by the callback reaches the calling thread, not a worker.
  const ProgressCallback throws = [](double, const std::string&) -> bool {
    throw std::runtime_error("callback failed");
  };
  detail::CancelFlag failing(throws, "test");
  EXPECT_THROW(failing.check(0.0), std::runtime_error);
}

TEST(Cancellation, SdfOfALargeMesh) {
  const TriangleMesh sphere = uv_sphere(160, 1.0);  // ~51k faces
  SegmentationParameters params;
  cancel_at_random_moments("sdf + segmentation", 3.0,
                           [&](const ProgressCallback& p) { segment_sdf(sphere, params, p); });
}

TEST(Cancellation, SegmentationAfterTheRays) {
  // SDF post-processing, soft clustering and graph cut (CGAL's steps, run in pieces): the
  // moments are drawn between the end of the rays (progress 0.6) and 80 % of the way to the end
  // of a first, uncancelled run of the same mesh (later runs may be quicker).
  const TriangleMesh sphere = uv_sphere(113, 1.0);  // ~51k faces
  const SegmentationParameters params;
  const Clock::time_point start = Clock::now();
  double rays_done = 0.0;
  segment_sdf(sphere, params, [&](double f, const std::string&) {
    if (f >= 0.6 && rays_done == 0.0) rays_done = seconds(Clock::now() - start);
    return true;
  });
  const double whole = seconds(Clock::now() - start);
  ASSERT_GT(rays_done, 0.0);
  std::printf("[ cancel ] segmentation run %.2f s, rays done at %.2f s\n", whole, rays_done);
  cancel_at_random_moments(
      "segmentation after rays", rays_done + 0.8 * (whole - rays_done),
      [&](const ProgressCallback& p) { segment_sdf(sphere, params, p); }, rays_done);
}

TEST(Cancellation, MstWithThousandsOfLightsOnOnePart) {
  const double side = 10.0, h = side / 96;
  const VoxelShell ex = voxelize_shell(test::box({0, 0, 0}, {side, side, side}), h);
  const VoxelShell tg = voxelize_shell(test::box({0, 0, 0}, {1.5 * side, side, side}), 1.5 * h);
  const PartFrame fe = synth_test::frame_of(ex), ft = synth_test::frame_of(tg);
  const MatrixX3d lights = lights_around_box(side, 22, 0.1);  // 2904 lights
  // The whole MST takes 0.12-0.17 s on an idle machine: the moments must fall inside it.
  cancel_at_random_moments("mst, 2904 lights", 0.1, [&](const ProgressCallback& p) {
    transfer_mst(ex, fe, lights, tg, ft, {}, p);
  });
}

TEST(Cancellation, QuiltingOfALargeCanvas) {
  MaskedImage source;
  source.value = ImageF::Random(160, 160).cwiseAbs();
  source.valid = MaskU8::Ones(160, 160);
  source.label = LabelI::Constant(160, 160, -1);
  const MaskU8 canvas = MaskU8::Ones(2000, 2000);
  cancel_at_random_moments("quilting 2000^2", 3.0,
                           [&](const ProgressCallback& p) { quilt_image(source, canvas, {}, p); });
}

TEST(Cancellation, SynthesisOfATallBuilding) {
  const double h = 0.25;
  const VoxelShell ex = synth_test::box_shell({0, 0, 0}, {15, 9, 30}, h);
  const VoxelShell tg = synth_test::box_shell({0, 0, 0}, {60, 9, 120}, h);
  const MatrixX3d lights = synth_test::window_lights(15, 9, 30, 1.5);
  // The facade path's regions take a union-find over the lattice now: about 0.15 s on an idle
  // machine (several seconds with the hashed neighbour graph), so the moments fall in 0.1 s.
  cancel_at_random_moments("synthesis 60 x 120", 0.1, [&](const ProgressCallback& p) {
    transfer_synthesis(ex, synth_test::frame_of(ex), lights, tg, synth_test::frame_of(tg), {}, p);
  });
}

TEST(Cancellation, PipelineOnATargetOfManyPieces) {
  TriangleMesh pieces = test::box({0, 0, 0}, {1, 1, 1});
  for (int i = 0; i < 12; ++i)
    for (int j = i == 0 ? 1 : 0; j < 12; ++j)
      pieces = test::join(pieces, test::box({3.0 * i, 3.0 * j, 0}, {3.0 * i + 1, 3.0 * j + 1, 1}));
  MatrixX3d light(1, 3);
  light << 0.5, 0.5, 1.1;
  const std::vector<TriangleMesh> examples{test::box({0, 0, 0}, {1, 1, 1})};
  // Each piece is a copy of the example, found at once: the run takes about 0.2 s idle.
  cancel_at_random_moments("pipeline, 144 pieces", 0.1, [&](const ProgressCallback& p) {
    transfer_lights(examples, test::white_lights(light), {pieces}, {}, p);
  });
}

TEST(Cancellation, PipelineWithThousandsOfExampleLights) {
  const MatrixX3d lights = lights_around_box(10.0, 16, 0.1);  // 1536 lights
  const std::vector<TriangleMesh> examples{test::box({0, 0, 0}, {10, 10, 10})};
  const std::vector<TriangleMesh> targets{test::box({0, 0, 0}, {15, 10, 10})};
  TransferParameters params;
  params.method = "mst";
  // The whole run takes 0.22-0.35 s on an idle machine.
  cancel_at_random_moments("pipeline, 1536 lights", 0.2, [&](const ProgressCallback& p) {
    transfer_lights(examples, test::white_lights(lights), targets, params, p);
  });
}

TEST(Cancellation, RefineOfManyPlacements) {
  // 300k placements on an 80k-face sphere, each snapped and offset by up to 8 closest-point
  // queries, then merged: 1-3 s on an idle machine (the placed-per-part budget is 1M).
  const TriangleMesh sphere = uv_sphere(200, 1.0);
  const int n = 300000;
  Placements placed;
  placed.positions = MatrixX3d::Random(n, 3);
  placed.positions.rowwise().normalize();
  placed.positions *= 1.1;
  placed.source_a = VectorXi::Zero(n);
  placed.source_b = VectorXi::Ones(n);
  placed.blend = VectorXd::Constant(n, 0.5);
  MatrixX3d example(2, 3);
  example << 0, 0, 1.1, 0, 0, -1.1;
  const VectorXd offsets = VectorXd::Constant(2, 0.1);
  RefineParameters params;
  params.merge_distance = 0.01;
  cancel_at_random_moments("refine, 300k placements", 1.0, [&](const ProgressCallback& p) {
    refine_lights(sphere, placed, test::white_lights(example), offsets, params, nullptr, p);
  });
}

TEST(Cancellation, RefinementTreesOfALargeTargetAreBuiltInChunks) {
  // CGAL built refinement's AABB tree in one call (4.6 s for 2M triangles at load 13): a mesh of
  // more than 2^18 triangles now gets a tree per chunk, with the flag checked after each.  The
  // callback says stop at its first call after the triangles were read (fraction 0.1): the old
  // single build never called it there.  Counted, not timed.
  const TriangleMesh sphere = uv_sphere(420, 1.0);  // ~353k triangles: two trees
  ASSERT_GT(sphere.F.rows(), 1 << 18);
  int after_reading = 0;
  const ProgressCallback stop_after_reading = [&](double f, const std::string&) {
    if (f < 0.1) return true;
    ++after_reading;
    return false;
  };
  detail::CancelFlag flag(stop_after_reading, "refine");
  EXPECT_THROW(detail::SurfaceQuery(sphere, &flag), Cancelled);
  EXPECT_EQ(after_reading, 1);
  // The chunked trees answer like brute force.
  const detail::SurfaceQuery query(sphere);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  using K = CGAL::Simple_cartesian<double>;
  auto point = [&sphere](int v) {
    return K::Point_3(sphere.V(v, 0), sphere.V(v, 1), sphere.V(v, 2));
  };
  for (int k = 0; k < 6; ++k) {
    const Vector3d p(u(rng), u(rng), u(rng));
    const K::Point_3 q(p.x(), p.y(), p.z());
    double best = std::numeric_limits<double>::infinity();
    for (Eigen::Index f = 0; f < sphere.F.rows(); ++f) {
      const K::Triangle_3 t(point(sphere.F(f, 0)), point(sphere.F(f, 1)), point(sphere.F(f, 2)));
      if (t.is_degenerate()) continue;
      best = std::min(best, CGAL::squared_distance(q, t));
    }
    const detail::SurfaceHit hit = query.closest(p);
    EXPECT_NEAR((hit.point - p).squaredNorm(), best, 1e-12 * (1.0 + best));
    EXPECT_NEAR(std::abs(hit.signed_distance), (hit.point - p).norm(), 1e-12);
    EXPECT_EQ(hit.signed_distance < 0, p.norm() < hit.point.norm());
  }
}

}  // namespace
}  // namespace light_transfer
