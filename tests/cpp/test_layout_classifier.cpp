#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "detail/match_point_stats.h"
#include "layout_classifier.h"

using namespace light_transfer;

namespace {

/// rows x cols lights on a facade (x along the width, z up), spacing sx, sz, jitter j.
MatrixX3d window_grid(int rows, int cols, double sx, double sz, double jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  MatrixX3d p(rows * cols, 3);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) p.row(r * cols + c) << c * sx + u(rng), 0.0, r * sz + u(rng);
  return p;
}

/// Lights every `step` along the outline of a w x h rectangle (a facade outline).
MatrixX3d outline(double w, double h, double step) {
  std::vector<Vector3d> pts;
  const int nw = static_cast<int>(std::round(w / step)),
            nh = static_cast<int>(std::round(h / step));
  for (int i = 0; i < nw; ++i) pts.emplace_back(i * step, 0, 0);
  for (int i = 0; i < nh; ++i) pts.emplace_back(w, 0, i * step);
  for (int i = 0; i < nw; ++i) pts.emplace_back(w - i * step, 0, h);
  for (int i = 0; i < nh; ++i) pts.emplace_back(0, 0, h - i * step);
  MatrixX3d p(pts.size(), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) p.row(i) = pts[i];
  return p;
}

}  // namespace

TEST(LayoutClassifier, AStraightStringIsMst) {
  MatrixX3d p(20, 3);
  for (int i = 0; i < 20; ++i) p.row(i) << 0.5 * i, 1.0, 2.0;
  const auto c = classify_layout(p);
  EXPECT_EQ(c.method, LayoutMethod::mst);
  EXPECT_DOUBLE_EQ(c.chain_share, 1.0);
  EXPECT_NEAR(c.linearity, 1.0, 1e-9);
  EXPECT_NEAR(c.median_spacing, 0.5, 1e-12);
}

TEST(LayoutClassifier, AnOutlineAndACableCurveAreMst) {
  EXPECT_EQ(classify_layout(outline(10, 6, 0.5)).method, LayoutMethod::mst);
  MatrixX3d cable(40, 3);  // a catenary-like sag between two towers, in 3-D
  for (int i = 0; i < 40; ++i) {
    const double x = i * 0.5 - 10.0;
    cable.row(i) << x, 0.2 * x, 4.0 * std::cosh(x / 8.0);
  }
  EXPECT_EQ(classify_layout(cable).method, LayoutMethod::mst);
}

TEST(LayoutClassifier, AWindowGridIsSynthesis) {
  const auto square = classify_layout(window_grid(8, 10, 1.0, 1.0, 0.05, 1));
  EXPECT_EQ(square.method, LayoutMethod::synthesis);
  EXPECT_LT(square.linearity, 0.5);
  // Windows wider apart than storeys are high (up to 2x) still form a lattice.
  EXPECT_EQ(classify_layout(window_grid(6, 12, 2.0, 1.0, 0.0, 2)).method, LayoutMethod::synthesis);
  EXPECT_EQ(classify_layout(window_grid(10, 5, 1.0, 2.0, 0.1, 3)).method, LayoutMethod::synthesis);
}

TEST(LayoutClassifier, RowsFarApartAreSeparateStrings) {
  // Rows 6 spacings apart: each row is a string of lights, not a lattice.
  EXPECT_EQ(classify_layout(window_grid(3, 20, 0.5, 3.0, 0.0, 4)).method, LayoutMethod::mst);
}

TEST(LayoutClassifier, FewLightsAreMstAndBadInputThrows) {
  EXPECT_EQ(classify_layout(window_grid(2, 2, 1.0, 1.0, 0.0, 5)).method, LayoutMethod::mst);
  EXPECT_THROW(classify_layout(MatrixX3d(0, 3)), std::invalid_argument);
  MatrixX3d nan = MatrixX3d::Zero(3, 3);
  nan(1, 1) = std::nan("");
  EXPECT_THROW(classify_layout(nan), std::invalid_argument);
  LayoutClassifierParameters p;
  p.min_linearity = 2.0;
  EXPECT_THROW(classify_layout(window_grid(3, 3, 1, 1, 0, 6), p), std::invalid_argument);
  EXPECT_EQ(parse_layout_method("synthesis"), LayoutMethod::synthesis);
  EXPECT_THROW(parse_layout_method("quilt"), std::invalid_argument);
  // Squared distances past 1e308 are infinite: the MST wrote out of bounds (the process
  // aborted with "double free or corruption"); positions are bounded as mesh coordinates.
  MatrixX3d far = MatrixX3d::Zero(3, 3);
  far(0, 0) = 1e160;
  far(2, 1) = 1.0;
  EXPECT_THROW(classify_layout(far), std::invalid_argument);
}

TEST(LayoutClassifier, TheMstJoinsPointsWhoseDistancesAreInfinite) {
  MatrixX3d far(3, 3);
  far << 1e200, 0, 0, -1e200, 0, 0, 0, 1e200, 0;
  const auto edges = detail::euclidean_mst(far);
  ASSERT_EQ(edges.size(), 2u);
  std::vector<int> degree(3, 0);
  for (const auto& [a, b] : edges) {
    ASSERT_TRUE(a >= 0 && a < 3 && b >= 0 && b < 3 && a != b);
    ++degree[a];
    ++degree[b];
  }
  EXPECT_EQ(degree[0] + degree[1] + degree[2], 4);
}

namespace {

/// n seeded points uniform in the box [lo, hi].
MatrixX3d scatter(int n, const Vector3d& lo, const Vector3d& hi, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  MatrixX3d p(n, 3);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) p(i, a) = lo[a] + (hi[a] - lo[a]) * u(rng);
  return p;
}

}  // namespace

TEST(LayoutClassifier, RowsTwoAndAHalfToThreeSpacingsApartAreStrings) {
  // The documented boundary: rows 2 spacings apart still make a lattice, 2.5 and 3 do not.
  for (double gap : {2.5, 2.75, 3.0}) {
    for (int rows : {2, 4}) {
      const auto c = classify_layout(window_grid(rows, 12, 1.0, gap, 0.0, 8));
      EXPECT_EQ(c.method, LayoutMethod::mst) << gap << " " << rows << " " << c.mean_neighbours;
      EXPECT_LT(c.mean_neighbours, 5.5);
    }
  }
  EXPECT_EQ(classify_layout(window_grid(4, 12, 1.0, 2.0, 0.0, 9)).method, LayoutMethod::synthesis);
}

TEST(LayoutClassifier, TwoByNGridsAreLattices) {
  for (double gap : {1.0, 1.5, 2.0}) {
    const auto c = classify_layout(window_grid(2, 12, 1.0, gap, 0.03, 10));
    EXPECT_EQ(c.method, LayoutMethod::synthesis) << gap << " " << c.mean_neighbours;
  }
}

TEST(LayoutClassifier, ThreeDScattersAreMst) {
  // Fairy lights through a tree's crown, and a chandelier: three tiers of 12 lights on arms
  // 0.3, 0.6 and 0.9 long, 0.4 apart in height.
  const auto tree = classify_layout(scatter(60, {0, 0, 2}, {4, 4, 6}, 11));
  EXPECT_EQ(tree.method, LayoutMethod::mst);
  EXPECT_LT(tree.planarity, 0.4);
  MatrixX3d chandelier(36, 3);
  for (int ring = 0; ring < 3; ++ring)
    for (int i = 0; i < 12; ++i) {
      const double t = 2 * 3.14159265358979 * (i + 0.5 * ring) / 12, r = 0.3 * (ring + 1);
      chandelier.row(12 * ring + i) << r * std::cos(t), r * std::sin(t), 0.4 * ring;
    }
  EXPECT_EQ(classify_layout(chandelier).method, LayoutMethod::mst);
  // An irregular scatter on a wall has no lattice either: regularity stays low.
  const auto wall = classify_layout(scatter(60, {0, 0, 0}, {10, 0, 6}, 12));
  EXPECT_EQ(wall.method, LayoutMethod::mst);
  EXPECT_LT(wall.regularity, 0.6);
  EXPECT_GT(wall.planarity, 0.4);
}

TEST(LayoutClassifier, APlanarRegularOutlineIsMst) {
  // A circle of 40 lights: planar and regular, but every light has only its string neighbours.
  MatrixX3d ring(40, 3);
  for (int i = 0; i < 40; ++i)
    ring.row(i) << 6 * std::cos(2 * 3.14159265358979 * i / 40),
        6 * std::sin(2 * 3.14159265358979 * i / 40), 0;
  const auto c = classify_layout(ring);
  EXPECT_EQ(c.method, LayoutMethod::mst);
  EXPECT_DOUBLE_EQ(c.regularity, 1.0);
}
