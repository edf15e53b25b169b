// The synthesis pair's voxel refined to the example's light spacing (example_preparation.h).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "detail/pipeline_parts.h"
#include "example_preparation.h"
#include "run_budgets.h"
#include "test_meshes.h"
#include "transfer_lights.h"

using namespace light_transfer;

namespace {

constexpr double kStep = 1.0905077326652577;  // 2^(1/8), one rung of the ladder

}  // namespace

TEST(SpacingVoxels, PairVoxelSizeRefinesToTheSpacing) {
  // No spacing: the METHOD's h as before (the MST's rule).
  const PairVoxelSize plain = pair_voxel_size(13.0, 20.0, 32);
  EXPECT_GE(plain.step, 0);
  EXPECT_DOUBLE_EQ(plain.h, plain.method_h);
  EXPECT_EQ(plain.spacing_voxels, 0.0);
  // Lights 0.39 apart on a pair whose METHOD h is 0.63 (the paper's castle wall at 32).
  const PairVoxelSize fine = pair_voxel_size(13.0, 20.0, 32, {0.39, 0.0});
  EXPECT_LT(fine.step, 0);
  EXPECT_DOUBLE_EQ(fine.method_h, plain.h);
  EXPECT_LE(fine.h, 0.39 / kSynthesisVoxelsPerSpacing * (1 + 1e-12));
  EXPECT_GT(fine.h, 0.39 / kSynthesisVoxelsPerSpacing / kStep);
  EXPECT_NEAR(fine.spacing_voxels, 0.39 / fine.h, 1e-12);
  EXPECT_FALSE(fine.budget_bound);
  // The bound depends on the example only: every target needing it shares the step.
  EXPECT_EQ(pair_voxel_size(13.0, 14.0, 32, {0.39, 0.0}).step, fine.step);
  EXPECT_EQ(pair_voxel_size(13.0, 5.0, 32, {0.39, 0.0}).step, fine.step);
  // A spacing the METHOD's voxels already resolve changes nothing.
  EXPECT_EQ(pair_voxel_size(13.0, 20.0, 32, {3.0, 0.0}).step, plain.step);
  // The budgets' finest h wins over the spacing, and says so; never coarser than the METHOD's.
  const PairVoxelSize bound = pair_voxel_size(13.0, 20.0, 32, {0.39, 0.45});
  EXPECT_TRUE(bound.budget_bound);
  EXPECT_GE(bound.h, 0.45 * (1 - 1e-12));
  EXPECT_LT(bound.h, 0.45 * kStep);
  const PairVoxelSize capped = pair_voxel_size(13.0, 20.0, 32, {0.39, 5.0});
  EXPECT_TRUE(capped.budget_bound);
  EXPECT_DOUBLE_EQ(capped.h, plain.h);
  EXPECT_THROW(pair_voxel_size(13.0, 20.0, 32, {-1.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(pair_voxel_size(13.0, 20.0, 32, {0.39, std::nan("")}), std::invalid_argument);
}

TEST(SpacingVoxels, FinestVoxelKeepsTheShellWithinTheBudgets) {
  for (const double area : {1.0, 250.0, 4.0e4}) {
    for (const std::int64_t budget : {std::int64_t{2000}, std::int64_t{20'000'000}}) {
      const double h = finest_voxel_size(area, budget);
      ASSERT_GT(h, 0.0);
      EXPECT_LE(detail::estimate_shell_voxels(area, h), budget / 2 + 1) << area << " " << budget;
      EXPECT_LE(area / (h * h), 0.25 * static_cast<double>(kMaxQuiltTexels) * (1 + 1e-9));
    }
  }
  EXPECT_EQ(finest_voxel_size(0.0, 1000), 0.0);
}

TEST(SpacingVoxels, RefinementIsBoundedToAFactorOfTheMethodVoxel) {
  // Lights 1 cm apart on a 13 m example: at most kMaxSpacingRefinement below the METHOD's h.
  const PairVoxelSize v = pair_voxel_size(13.0, 20.0, 32, {0.01, 0.0});
  EXPECT_TRUE(v.budget_bound);
  EXPECT_GE(v.h, v.method_h / kMaxSpacingRefinement * (1 - 1e-12));
  EXPECT_LT(v.h, v.method_h / kMaxSpacingRefinement * kStep);
}

TEST(SpacingVoxels, NoteWarns) {
  PairVoxelSize v;
  v.h = 0.3;
  v.spacing_voxels = 1.3;
  EXPECT_EQ(voxel_spacing_note(v, 0.39, 1000), "");  // not bound by the budgets
  v.budget_bound = true;
  v.spacing_voxels = 1.1;
  const std::string warn = voxel_spacing_note(v, 0.39, 1000);
  EXPECT_NE(warn.find("may lose lights"), std::string::npos) << warn;
  EXPECT_NE(warn.find("voxel_budget 1000"), std::string::npos) << warn;
  v.spacing_voxels = 0.7;
  const std::string lost = voxel_spacing_note(v, 0.39, 1000);
  EXPECT_NE(lost.find("loses most lights"), std::string::npos) << lost;
  EXPECT_NE(lost.find("raise resolution or voxel_budget"), std::string::npos) << lost;
}

/// Through the pipeline: a plate whose lights lie 0.4 apart, at a resolution whose METHOD voxel
/// (0.5) is coarser than that, gets its pattern at a refined voxel; the MST at the same settings
/// keeps the METHOD's voxel; a budget too small to refine says so in the report.
TEST(SpacingVoxels, PipelineRefinesSynthesisAndReportsTheBudget) {
  const TriangleMesh plate = test::box(Vector3d(0, 0, 0), Vector3d(8, 5, 0.2));
  MatrixX3d p(0, 3);
  for (double x = 0.2; x < 8; x += 0.4)
    for (double y = 0.2; y < 5; y += 0.4) {
      p.conservativeResize(p.rows() + 1, 3);
      p.row(p.rows() - 1) << x, y, 0.25;
    }
  const Lights lights = test::white_lights(p);
  TransferParameters params;
  params.segment_targets = false;
  params.reuse_copies = false;
  params.voxelization.resolution = 16;  // h = 0.5 for an 8 m plate
  params.method = "synthesis";
  TriangleMesh target = plate;
  target.V.col(0) *= 1.5;  // 12 m: METHOD h 0.75
  const TransferResult r = transfer_lights({plate}, lights, {target}, params);
  ASSERT_EQ(r.report.target_parts.size(), 1u);
  const TargetPartReport& row = r.report.target_parts[0];
  EXPECT_LE(row.voxel_size, 0.4 / kSynthesisVoxelsPerSpacing * (1 + 1e-12));
  EXPECT_EQ(row.warning, "");
  const double expected = 1.5 * static_cast<double>(p.rows());
  EXPECT_GT(r.lights.size(), 0.9 * expected);
  EXPECT_LT(r.lights.size(), 1.1 * expected);
  EXPECT_NEAR(row.nn_distance_ratio, 1.0, 0.1);

  TransferParameters mst = params;
  mst.method = "mst";
  // 2.5x wide: past the stretch a stretched copy may have (max_stretch 2), so the MST lays it.
  TriangleMesh wide = plate;
  wide.V.col(0) *= 2.5;
  const TransferResult m = transfer_lights({plate}, lights, {wide}, mst);
  // The MST keeps the METHOD's h: the target's side / resolution, up to one rung coarser.
  EXPECT_GE(m.report.target_parts[0].voxel_size, 20.0 / 16 * (1 - 1e-12));
  EXPECT_LE(m.report.target_parts[0].voxel_size, 20.0 / 16 * kStep * (1 + 1e-12));
  EXPECT_GT(m.lights.size(), 0);

  TransferParameters small = params;
  small.voxelization.voxel_budget = 1000;  // the finest h it allows is about 0.78
  const TransferResult s = transfer_lights({plate}, lights, {target}, small);
  const TargetPartReport& bound = s.report.target_parts[0];
  EXPECT_GT(bound.voxel_size, 0.4);
  EXPECT_NE(bound.warning.find("loses most lights"), std::string::npos) << bound.warning;
  EXPECT_EQ(row.warning, "");
}
