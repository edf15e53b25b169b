// The stages of transfer_stages.h on meshes with known answers (issue 10 items 1 and 4).
#include <gtest/gtest.h>

#include <string>

#include "mesh_intake.h"
#include "test_meshes.h"
#include "transfer_stages.h"

using namespace light_transfer;
using light_transfer::test::box;
using light_transfer::test::join;
using light_transfer::test::shared_mesh;

namespace {

Lights lights_of(const MatrixX3d& p) { return test::white_lights(p); }

std::vector<TransferPart> one_part(const TriangleMesh& m) {
  return {TransferPart{0, 0, m, VectorXd(), nullptr, VectorXi()}};
}

}  // namespace

TEST(TransferStages, ALightFartherThanItsPartsDiagonalIsRefused) {
  const TriangleMesh head = box({0, 0, 0}, {1, 1, 1});  // diagonal sqrt(3)
  MatrixX3d near(2, 3), far(2, 3);
  near << 0.5, 0.5, 1.05, 0.5, 0.5, 1.0 + 1.7;  // 1.7 off the top: within the diagonal
  far << 0.5, 0.5, 1.05, 0.5, 0.5, 1.0 + 1.8;   // 1.8 > 1.73
  EXPECT_EQ(assign_example_lights(one_part(head), lights_of(near)).rows[0].size(), 2u);
  try {
    assign_example_lights(one_part(head), lights_of(far));
    FAIL() << "a stray light was given to a part";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("light assignment"), std::string::npos) << what;
    EXPECT_NE(what.find("example light 1"), std::string::npos) << what;
    EXPECT_NE(what.find("bounding-box diagonal"), std::string::npos) << what;
  }
}

TEST(TransferStages, AWholeTargetIsItsUnsplitMesh) {
  // The cactus splits into several parts by default; a copy is taken whole, and the whole is
  // the mesh itself (faces in their order, SDF per face), not the parts glued back.
  const TriangleMesh cactus =
      intake_mesh(shared_mesh("cgal/cactus.off").V, shared_mesh("cgal/cactus.off").F).mesh;
  TransferParameters p;
  std::vector<TransferPart> example = split_into_parts(cactus, 0, false, true, p.segmentation);
  std::vector<TransferPart> target = split_into_parts(cactus, 0, true, true, p.segmentation);
  ASSERT_GT(target.size(), 1u);
  for (const TransferPart& part : target) {
    ASSERT_TRUE(part.whole);
    EXPECT_EQ(part.faces.size(), part.geometry.F.rows());
  }
  PartMatches m = match_target_parts(example, target, p.max_match_distance, p.seed);
  EXPECT_EQ(take_whole_matches(target, m, p.max_match_distance, p.seed), 1);
  ASSERT_EQ(target.size(), 1u);
  EXPECT_EQ(target[0].geometry.F, cactus.F);
  EXPECT_EQ(target[0].geometry.V, cactus.V);
  ASSERT_EQ(target[0].sdf.size(), example[0].sdf.size());
  EXPECT_LT((target[0].sdf - example[0].sdf).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(m.distance[0], 1e-9);
}

TEST(TransferStages, IntakeMergesRepeatedFacesAndKeepsTwoSidedOnes) {
  const TriangleMesh b = box({0, 0, 0}, {1, 2, 3});
  TriangleMesh doubled = b;
  doubled.F.resize(24, 3);
  doubled.F << b.F, b.F;
  const IntakeResult r = intake_mesh(doubled.V, doubled.F);
  EXPECT_EQ(r.mesh.F.rows(), 12);
  EXPECT_EQ(r.merged_duplicates, 12);
  for (int f = 0; f < 12; ++f) EXPECT_EQ(r.input_to_face[12 + f], r.input_to_face[f]);
  // A two-sided quad (the same triangles in both windings, as glass often is) keeps all four.
  TriangleMesh glass;
  glass.V.resize(4, 3);
  glass.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  glass.F.resize(4, 3);
  glass.F << 0, 1, 2, 0, 2, 3, 0, 2, 1, 0, 3, 2;
  const IntakeResult g = intake_mesh(glass.V, glass.F);
  EXPECT_EQ(g.mesh.F.rows(), 4);
  EXPECT_EQ(g.merged_duplicates, 0);
}

TEST(TransferStages, ChooseMethodsSendsA3DScatterToMst) {
  // Lights scattered through the volume of a tree's crown (fairy lights): no lattice to repeat.
  MatrixX3d p(60, 3);
  unsigned s = 7;
  const auto next = [&s] {
    s = s * 1103515245u + 12345u;
    return static_cast<double>((s >> 8) & 0xffff) / 65535.0;
  };
  for (int i = 0; i < 60; ++i) p.row(i) << 4 * next(), 4 * next(), 2 + 4 * next();
  ExampleLights el;
  el.lights = {lights_of(p)};
  el.offsets = {VectorXd::Zero(60)};
  el.rows = {std::vector<int>(60)};
  const std::vector<ExampleMethod> m = choose_methods(el, TransferParameters());
  EXPECT_EQ(m[0].method, LayoutMethod::mst);
  EXPECT_EQ(m[0].source, "auto");
  EXPECT_LT(m[0].classification.planarity, 0.4);
}

TEST(TransferStages, ADoubleLanternIsExplainedByTheSingleLanternsSegments) {
  // Default options: the single lantern is one example part, the double lantern is segmented.
  // Its whole lies 0.45 from the single lantern; its parts lie far nearer the single lantern's
  // own segments, so they are matched to those (appended as example parts with a parent), and
  // each segment gets the lights of its parent nearest to it (all segments tied for a light).
  const auto load = [](const char* name) {
    const TriangleMesh m = shared_mesh(std::string("kenney_graveyard_kit/obj/") + name);
    return intake_mesh(m.V, m.F).mesh;
  };
  const TriangleMesh single = load("lanternSingle.obj"), twin = load("lanternDouble.obj");
  TransferParameters p;
  std::vector<TransferPart> example = split_into_parts(single, 0, false, true, p.segmentation);
  std::vector<TransferPart> target = split_into_parts(twin, 0, true, true, p.segmentation);
  MatrixX3d at(1, 3);
  at << 0.0, 11.106, -2.3566;  // the middle of the glass
  ExampleLights lights = assign_example_lights(example, lights_of(at));
  PartMatches m = match_target_parts(example, target, p.max_match_distance, p.seed);
  ExampleSegments segments = segment_example_parts(example, p.segmentation, m.sdf_term, p.seed);
  ASSERT_GT(segments.parts.size(), 1u);
  EXPECT_EQ(take_whole_matches(target, m, p.max_match_distance, p.seed, {}, &example, &segments),
            0);
  const int added = append_example_segments(std::move(segments), example, lights, m);
  ASSERT_GT(added, 1);
  ASSERT_EQ(example.size(), static_cast<std::size_t>(1 + added));
  ASSERT_EQ(lights.lights.size(), example.size());
  int lit = 0;
  for (std::size_t e = 1; e < example.size(); ++e) {
    EXPECT_EQ(example[e].parent, 0);
    lit += lights.lights[e].size();
  }
  // The one light, amid the four identical glass panes, given to each of them (they tie).
  EXPECT_EQ(lit, 4);
  for (Eigen::Index t = 0; t < m.match.size(); ++t) EXPECT_GE(m.match[t], -1);
  int on_segments = 0;
  for (Eigen::Index t = 0; t < m.match.size(); ++t) on_segments += m.match[t] >= 1;
  EXPECT_GT(on_segments, static_cast<int>(target.size()) / 2);
  // The example's own copy is taken whole (congruent), whatever the segments say.
  std::vector<TransferPart> copy = split_into_parts(single, 0, true, true, p.segmentation);
  PartMatches mc = match_target_parts(example, copy, p.max_match_distance, p.seed);
  std::vector<TransferPart> whole_example(example.begin(), example.begin() + 1);
  ExampleSegments again = segment_example_parts(whole_example, p.segmentation, mc.sdf_term, p.seed);
  EXPECT_EQ(take_whole_matches(copy, mc, p.max_match_distance, p.seed, {}, &whole_example, &again),
            1);
}
