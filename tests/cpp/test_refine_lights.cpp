// Refinement (METHOD.md 7): signed offsets, snapping with offsets, merging, attributes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "mst_transfer.h"
#include "refine_lights.h"
#include "test_meshes.h"
#include "voxel_shell.h"

namespace light_transfer {
namespace {

using test::box;
using test::join;

TriangleMesh scaled(TriangleMesh m, double s) {
  m.V *= s;
  return m;
}

PartFrame box_frame(const MatrixX3d& points) {
  PartFrame f;
  f.centroid = points.colwise().mean().transpose();
  f.lo = points.colwise().minCoeff().transpose() - f.centroid;
  f.hi = points.colwise().maxCoeff().transpose() - f.centroid;
  return f;
}

Lights lights_at(const MatrixX3d& p) {
  Lights l;
  l.positions = p;
  l.colors.resize(p.rows(), 3);
  l.energies.resize(p.rows());
  l.radii.resize(p.rows());
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const double t = p.rows() > 1 ? static_cast<double>(i) / (p.rows() - 1) : 0.0;
    l.colors.row(i) << 1.0 - t, 0.2, t;
    l.energies[i] = 10.0 + 90.0 * t;
    l.radii[i] = 0.05 + 0.1 * t;
  }
  return l;
}

struct Refined {
  Placements placements;
  Lights lights;
  VectorXi kept;
  VectorXd example_offsets;
  double h = 0.0;
};

/// transfer_mst + refine_lights from `example` to `target` with one h for the pair.
Refined transfer(const TriangleMesh& example, const Lights& lights, const TriangleMesh& target,
                 double h, double merge_distance = 0.0) {
  const VoxelShell es = voxelize_shell(example, h);
  const VoxelShell ts = voxelize_shell(target, h);
  Refined r;
  r.h = h;
  r.placements =
      transfer_mst(es, box_frame(es.centers), lights.positions, ts, box_frame(ts.centers));
  r.example_offsets = signed_surface_offsets(example, lights.positions);
  RefineParameters params;
  params.merge_distance = merge_distance;
  r.lights = refine_lights(target, r.placements, lights, r.example_offsets, params, &r.kept);
  return r;
}

/// Every refined light has the (blended) offset of its example light(s), within one voxel.
void expect_offsets_kept(const Refined& r, const TriangleMesh& target) {
  const VectorXd got = signed_surface_offsets(target, r.lights.positions);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < got.size(); ++i) {
    const int p = r.kept[i];
    const double t = r.placements.blend[p];
    const double want = (1.0 - t) * r.example_offsets[r.placements.source_a[p]] +
                        t * r.example_offsets[r.placements.source_b[p]];
    EXPECT_EQ(got[i] > 0.0, want > 0.0) << "light " << i << " changed side";
    EXPECT_NEAR(got[i], want, r.h) << "light " << i;
    worst = std::max(worst, std::abs(got[i] - want));
  }
  std::printf("offsets kept: %d lights, worst |offset error| %.4f (h = %.4f)\n",
              static_cast<int>(got.size()), worst, r.h);
}

TEST(SignedSurfaceOffsets, BoxFacesEdgesAndCorners) {
  const TriangleMesh b = box({-1, -1, -1}, {1, 1, 1});
  MatrixX3d p(7, 3);
  p << 0, 0, 1.5,       // above a face
      0, 0, 0.5,        // inside under a face
      1.5, 1.5, 0,      // off an edge
      1.2, 1.2, 1.2,    // off a corner
      0.9, 0.9, 0,      // inside near an edge
      0.3, -0.2, -1.0,  // on a face
      -1.0, -1.0, 0.4;  // on an edge
  VectorXi faces;
  const VectorXd d = signed_surface_offsets(b, p, &faces);
  EXPECT_NEAR(d[0], 0.5, 1e-12);
  EXPECT_NEAR(d[1], -0.5, 1e-12);
  EXPECT_NEAR(d[2], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(d[3], std::sqrt(3 * 0.04), 1e-12);
  EXPECT_NEAR(d[4], -0.1, 1e-12);
  EXPECT_NEAR(d[5], 0.0, 1e-12);
  EXPECT_NEAR(d[6], 0.0, 1e-12);
  ASSERT_EQ(faces.size(), 7);
  EXPECT_TRUE(faces.minCoeff() >= 0 && faces.maxCoeff() < 12);
  // An inward-facing box (the inside of a lantern's glass) flips every sign.
  const VectorXd flipped = signed_surface_offsets(box({-1, -1, -1}, {1, 1, 1}, true), p);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(flipped[i], -d[i], 1e-12);
}

TEST(SignedSurfaceOffsets, BadInput) {
  MatrixX3d p(1, 3);
  p << 0, 0, 0;
  EXPECT_THROW(signed_surface_offsets(TriangleMesh{}, p), std::invalid_argument);
  TriangleMesh b = box({0, 0, 0}, {1, 1, 1});
  b.F(0, 0) = 99;
  EXPECT_THROW(signed_surface_offsets(b, p), std::invalid_argument);
  p(0, 0) = std::nan("");
  EXPECT_THROW(signed_surface_offsets(box({0, 0, 0}, {1, 1, 1}), p), std::invalid_argument);
}

TEST(RefineLights, FloatedLightsStayOutsideAtTheirOffset) {
  // Lights 0.3 m above the top, 0.3 m off a side and diagonally off a top edge of a 4 x 2 x 1 box;
  // the target is the box scaled 1.5x (so lights are inserted between them).
  const TriangleMesh example = box({0, 0, 0}, {4, 2, 1});
  MatrixX3d p(7, 3);
  p << 0.5, 1.0, 1.3, 1.5, 1.0, 1.3, 2.5, 1.0, 1.3, 3.5, 1.0, 1.3, 3.5, -0.3, 0.5, 2.0, -0.2, 1.2,
      1.0, -0.3, 0.5;
  const TriangleMesh target = scaled(example, 1.5);
  const Refined r = transfer(example, lights_at(p), target, 6.0 / 64.0);
  EXPECT_GT(r.lights.size(), p.rows());
  for (Eigen::Index i = 0; i < r.example_offsets.size(); ++i) EXPECT_GT(r.example_offsets[i], 0.0);
  expect_offsets_kept(r, target);
}

/// 16 lights on a square ring |x|, |y| <= r at height z, spacing r / 2.
MatrixX3d square_ring(double r, double z) {
  MatrixX3d p(16, 3);
  for (int i = 0; i < 4; ++i) {
    const double s = -r + 0.5 * r * i;
    p.row(i) << s, -r, z;
    p.row(4 + i) << r, s, z;
    p.row(8 + i) << -s, r, z;
    p.row(12 + i) << -r, -s, z;
  }
  return p;
}

TEST(RefineLights, LightsInsideALanternStayInside) {
  // A lantern: glass walls 0.2 thick (outer box facing out, inner box facing in); a ring of lights
  // floats in the cavity 0.3 from the inner glass, turning at its concave corners.  The target is
  // the lantern scaled 1.6x, so lights are inserted along the ring.
  const TriangleMesh lantern =
      join(box({-1, -1, -1}, {1, 1, 1}), box({-0.8, -0.8, -0.8}, {0.8, 0.8, 0.8}, true));
  const MatrixX3d p = square_ring(0.5, 0.0);
  const TriangleMesh target = scaled(lantern, 1.6);
  const Refined r = transfer(lantern, lights_at(p), target, 3.2 / 64.0);
  EXPECT_GT(r.lights.size(), p.rows());
  for (Eigen::Index i = 0; i < r.example_offsets.size(); ++i)
    EXPECT_NEAR(r.example_offsets[i], 0.3, 1e-9);
  expect_offsets_kept(r, target);
  for (Eigen::Index i = 0; i < r.lights.size(); ++i)
    EXPECT_LT(r.lights.positions.row(i).cwiseAbs().maxCoeff(), 0.8 * 1.6) << "left the cavity";
}

TEST(RefineLights, LightsInsideAClosedBoxStayInside) {
  // A ring of lights 0.25 deep inside a closed box, turning at its convex corners; target 1.6x.
  const TriangleMesh solid = box({-1, -1, -1}, {1, 1, 1});
  const MatrixX3d q = square_ring(0.75, 0.2);
  const TriangleMesh target = scaled(solid, 1.6);
  const Refined s = transfer(solid, lights_at(q), target, 3.2 / 64.0);
  EXPECT_GT(s.lights.size(), q.rows());
  for (Eigen::Index i = 0; i < s.example_offsets.size(); ++i)
    EXPECT_NEAR(s.example_offsets[i], -0.25, 1e-9);
  expect_offsets_kept(s, target);
}

TEST(RefineLights, InsertedLightsInterpolateAttributes) {
  // Two lights (red, 10 W and blue, 100 W) 4 m apart; the target is 2x as long.
  const TriangleMesh example = box({0, 0, 0}, {6, 1, 1});
  MatrixX3d p(2, 3);
  p << 1.0, 0.5, 1.2, 5.0, 0.5, 1.2;
  const Lights ex = lights_at(p);
  const Refined r = transfer(example, ex, box({0, 0, 0}, {12, 1, 1}), 12.0 / 64.0);
  ASSERT_GE(r.lights.size(), 3);
  bool mixed = false;
  for (Eigen::Index i = 0; i < r.lights.size(); ++i) {
    const int k = r.kept[i];
    const double t = r.placements.blend[k];
    const int a = r.placements.source_a[k];
    const int b = r.placements.source_b[k];
    EXPECT_LE(((1 - t) * ex.colors.row(a) + t * ex.colors.row(b) - r.lights.colors.row(i)).norm(),
              1e-12);
    EXPECT_NEAR(r.lights.energies[i], (1 - t) * ex.energies[a] + t * ex.energies[b], 1e-9);
    EXPECT_NEAR(r.lights.radii[i], (1 - t) * ex.radii[a] + t * ex.radii[b], 1e-12);
    EXPECT_GE(r.lights.energies[i], 10.0 - 1e-9);
    EXPECT_LE(r.lights.energies[i], 100.0 + 1e-9);
    mixed = mixed || (r.lights.colors(i, 0) > 0.2 && r.lights.colors(i, 2) > 0.2);
  }
  EXPECT_TRUE(mixed) << "no inserted light blends the two example lights";
}

TEST(RefineLights, MergesNearDuplicatesKeepingTheLowerIndex) {
  const TriangleMesh target = box({0, 0, 0}, {1, 1, 1});
  Placements pl;
  pl.positions.resize(3, 3);
  pl.positions << 0.5, 0.5, 1.0, 0.52, 0.5, 1.0, 0.9, 0.5, 1.0;
  pl.voxel = VectorXi::Zero(3);
  pl.source_a = VectorXi::Zero(3);
  pl.source_b = VectorXi::Zero(3);
  pl.blend = VectorXd::Zero(3);
  MatrixX3d one(1, 3);
  one << 0, 0, 2;
  const Lights ex = lights_at(one);
  const VectorXd offsets = VectorXd::Constant(1, 0.1);
  RefineParameters params;
  params.merge_distance = 0.05;
  VectorXi kept;
  const Lights out = refine_lights(target, pl, ex, offsets, params, &kept);
  ASSERT_EQ(out.size(), 2);
  EXPECT_EQ(kept[0], 0);
  EXPECT_EQ(kept[1], 2);
  EXPECT_NEAR(out.positions(0, 2), 1.1, 1e-12);
  EXPECT_EQ(refine_lights(target, pl, ex, offsets).size(), 3);  // merge_distance 0: no merging

  Placements bad = pl;
  bad.source_b[1] = 5;
  EXPECT_THROW(refine_lights(target, bad, ex, offsets), std::invalid_argument);
  bad = pl;
  bad.blend[0] = 1.5;
  EXPECT_THROW(refine_lights(target, bad, ex, offsets), std::invalid_argument);
  EXPECT_THROW(refine_lights(target, pl, ex, VectorXd::Zero(2)), std::invalid_argument);
  params.merge_distance = -1.0;
  EXPECT_THROW(refine_lights(target, pl, ex, offsets, params), std::invalid_argument);
}

}  // namespace
}  // namespace light_transfer
