// Progress of the run's stages that used to be silent (issue 8 item 5): mesh intake and the
// orienting of open parts report their stage, and a stop said there cancels the run.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "progress.h"
#include "test_meshes.h"
#include "transfer_lights.h"

namespace light_transfer {
namespace {

using test::box;
using test::white_lights;

/// An example box lit on one face and `n` open boxes (no bottom) as targets.
struct Scene {
  std::vector<TriangleMesh> examples, targets;
  Lights lights;
};

Scene open_boxes(int n) {
  Scene r;
  r.examples = {box(Vector3d(0, 0, 0), Vector3d(2, 1, 3))};
  r.lights =
      white_lights((MatrixX3d(3, 3) << 0.5, -0.05, 1, 1.0, -0.05, 2, 1.5, -0.05, 1).finished());
  for (int t = 0; t < n; ++t) {
    TriangleMesh m = box(Vector3d(10.0 * t, 5, 0), Vector3d(10.0 * t + 2, 6, 3));
    m.F = m.F.topRows(10).eval();  // two faces fewer: a boundary, so the part is "open"
    r.targets.push_back(m);
  }
  return r;
}

TEST(RunProgress, IntakeAndOrientingOpenPartsReportTheirStage) {
  const Scene r = open_boxes(4);
  std::vector<std::string> stages;
  const ProgressCallback record = [&](double, const std::string& stage) {
    if (stages.empty() || stages.back() != stage) stages.push_back(stage);
    return true;
  };
  TransferParameters params;
  params.segment_targets = false;
  params.threads = 1;
  transfer_lights(r.examples, r.lights, r.targets, params, record);
  const auto at = [&](const std::string& s) {
    return std::find(stages.begin(), stages.end(), s) - stages.begin();
  };
  const auto n = static_cast<std::ptrdiff_t>(stages.size());
  ASSERT_LT(at("mesh intake"), n);
  ASSERT_LT(at("orienting open parts"), n);
  EXPECT_LT(at("mesh intake"), at("segmentation"));
  EXPECT_LT(at("describing parts"), at("orienting open parts"));
  EXPECT_LT(at("orienting open parts"), at("preparing example parts"));
}

TEST(RunProgress, StopDuringIntakeOrOrientingCancels) {
  const Scene r = open_boxes(3);
  TransferParameters params;
  params.segment_targets = false;
  for (const std::string stop_at : {"mesh intake", "orienting open parts"}) {
    bool later = false;
    const ProgressCallback stop = [&](double, const std::string& stage) {
      later = later || (stage == "preparing example parts");
      return stage != stop_at;
    };
    EXPECT_THROW(transfer_lights(r.examples, r.lights, r.targets, params, stop), Cancelled)
        << stop_at;
    EXPECT_FALSE(later) << stop_at;
  }
}

}  // namespace
}  // namespace light_transfer
