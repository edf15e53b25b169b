#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "image_quilting.h"
#include "run_budgets.h"

namespace lt = light_transfer;

namespace {

/// Gaussian spots (sigma 0.75, peak 1) on a square lattice of the given period, all texels valid.
lt::MaskedImage lattice(int rows, int cols, int period, double phase = 2.0) {
  lt::MaskedImage im;
  im.value = lt::ImageF::Zero(rows, cols);
  im.valid = lt::MaskU8::Ones(rows, cols);
  im.label = lt::LabelI::Constant(rows, cols, -1);
  int id = 0;
  for (double y = phase; y < rows; y += period)
    for (double x = phase; x < cols; x += period, ++id)
      for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
          const double d2 = (r - y) * (r - y) + (c - x) * (c - x);
          const float g = float(std::exp(-d2 / (2 * 0.75 * 0.75)));
          if (g > im.value(r, c)) {
            im.value(r, c) = g;
            im.label(r, c) = id;
          }
        }
  return im;
}

struct Peak {
  int r, c;
};

std::vector<Peak> peaks(const lt::MaskedImage& im, float thr = 0.5f) {
  std::vector<Peak> out;
  for (int r = 0; r < im.rows(); ++r)
    for (int c = 0; c < im.cols(); ++c) {
      const float v = im.value(r, c);
      if (v < thr) continue;
      bool best = true;
      for (int y = std::max(0, r - 1); y <= std::min(im.rows() - 1, r + 1); ++y)
        for (int x = std::max(0, c - 1); x <= std::min(im.cols() - 1, c + 1); ++x)
          if ((y != r || x != c) && im.value(y, x) >= v &&
              (im.value(y, x) > v || y * 1000 + x < r * 1000 + c))
            best = false;
      if (best) out.push_back({r, c});
    }
  return out;
}

double median_nn(const std::vector<Peak>& p) {
  std::vector<double> d;
  for (std::size_t a = 0; a < p.size(); ++a) {
    double best = 1e300;
    for (std::size_t b = 0; b < p.size(); ++b)
      if (a != b) best = std::min(best, std::hypot(p[a].r - p[b].r, p[a].c - p[b].c));
    d.push_back(best);
  }
  std::sort(d.begin(), d.end());
  return d[d.size() / 2];
}

}  // namespace

TEST(ImageQuilting, BoundaryCutIsTheMinimumOverAllSeams) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int rows = 6, cols = 4;
    Eigen::MatrixXd cost(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) cost(i, j) = u(rng);
    const std::vector<int> path = lt::min_error_boundary_cut(cost);
    ASSERT_EQ(static_cast<int>(path.size()), rows);
    double sum = 0;
    for (int i = 0; i < rows; ++i) {
      ASSERT_GE(path[i], 0);
      ASSERT_LT(path[i], cols);
      if (i > 0) {
        EXPECT_LE(std::abs(path[i] - path[i - 1]), 1);
      }
      sum += cost(i, path[i]);
    }
    // Brute force over every connected seam.
    double best = 1e300;
    std::vector<int> p(rows, 0);
    std::function<void(int, double)> walk = [&](int i, double acc) {
      if (i == rows) {
        best = std::min(best, acc);
        return;
      }
      for (int j = 0; j < cols; ++j) {
        if (i > 0 && std::abs(j - p[i - 1]) > 1) continue;
        p[i] = j;
        walk(i + 1, acc + cost(i, j));
      }
    };
    walk(0, 0.0);
    EXPECT_NEAR(sum, best, 1e-12);
  }
}

TEST(ImageQuilting, BoundaryCutFollowsAZeroValley) {
  Eigen::MatrixXd cost = Eigen::MatrixXd::Ones(5, 5);
  const int valley[5] = {0, 1, 2, 3, 3};
  for (int i = 0; i < 5; ++i) cost(i, valley[i]) = 0.0;
  const std::vector<int> path = lt::min_error_boundary_cut(cost);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(path[i], valley[i]);
}

TEST(ImageQuilting, LatticeKeepsPeriodAndDensity) {
  const int period = 6;
  const lt::MaskedImage src = lattice(48, 48, period);
  lt::QuiltParameters qp;
  qp.block_size = 16;
  qp.overlap = 3;
  qp.seed = 3;
  const lt::QuiltResult out = lt::quilt_image(src, lt::MaskU8::Ones(120, 120), qp);
  ASSERT_EQ(out.image.rows(), 120);
  const std::vector<Peak> p = peaks(out.image);
  // Interior density (peaks per texel) against the lattice's 1 / period^2, away from the edges.
  int interior = 0;
  for (const Peak& q : p)
    if (q.r >= 12 && q.r < 108 && q.c >= 12 && q.c < 108) ++interior;
  const double density = interior / (96.0 * 96.0);
  EXPECT_NEAR(density * period * period, 1.0, 0.10);
  EXPECT_NEAR(median_nn(p) / period, 1.0, 0.10);
  // Labels travel with the values.
  for (const Peak& q : p) EXPECT_GE(out.image.label(q.r, q.c), 0);
}

TEST(ImageQuilting, SameSeedSameOutputOtherSeedOther) {
  const lt::MaskedImage src = lattice(48, 48, 6);
  lt::QuiltParameters qp;
  qp.block_size = 12;
  qp.overlap = 2;
  qp.tolerance = 0.5;
  qp.seed = 11;
  const lt::QuiltResult a = lt::quilt_image(src, lt::MaskU8::Ones(70, 70), qp);
  const lt::QuiltResult b = lt::quilt_image(src, lt::MaskU8::Ones(70, 70), qp);
  EXPECT_TRUE(a.image.value == b.image.value);
  EXPECT_TRUE(a.image.label == b.image.label);
  qp.seed = 12;
  const lt::QuiltResult c = lt::quilt_image(src, lt::MaskU8::Ones(70, 70), qp);
  bool differ = false;
  for (std::size_t k = 0; k < a.blocks.size(); ++k)
    differ |= a.blocks[k].source_row != c.blocks[k].source_row ||
              a.blocks[k].source_col != c.blocks[k].source_col;
  EXPECT_TRUE(differ);
}

TEST(ImageQuilting, AlignedQuiltOfItselfIsACopy) {
  // A non-periodic image: random spots.  With the alignment cost, a canvas of the source's size
  // takes every block from its own position.
  std::mt19937_64 rng(5);
  lt::MaskedImage src;
  src.value = lt::ImageF::Zero(40, 52);
  src.valid = lt::MaskU8::Ones(40, 52);
  src.label = lt::LabelI::Zero(40, 52);
  std::uniform_int_distribution<int> r(0, 39), c(0, 51);
  for (int k = 0; k < 60; ++k) src.value(r(rng), c(rng)) = 1.0f;
  for (int y = 30; y < 40; ++y)
    for (int x = 0; x < 8; ++x) src.valid(y, x) = 0;
  lt::QuiltParameters qp;
  qp.block_size = 12;
  qp.overlap = 2;
  qp.align_weight = 1e-3;
  const lt::QuiltResult out = lt::quilt_image(src, src.valid, qp);
  for (const lt::QuiltBlock& b : out.blocks) {
    if (b.row + 12 > 40 || b.col + 12 > 52) continue;  // clipped edge blocks may shift
    EXPECT_EQ(b.source_row, b.row);
    EXPECT_EQ(b.source_col, b.col);
  }
  for (int y = 0; y < 28; ++y)
    for (int x = 0; x < 40; ++x)
      if (src.valid(y, x)) {
        EXPECT_EQ(out.image.value(y, x), src.value(y, x)) << y << "," << x;
      }
}

TEST(ImageQuilting, MaskedTexelsStayEmptyAndErrorsAreClear) {
  const lt::MaskedImage src = lattice(30, 30, 5);
  lt::MaskU8 canvas = lt::MaskU8::Ones(40, 40);
  canvas.block(10, 10, 20, 20).setZero();
  const lt::QuiltResult out = lt::quilt_image(src, canvas, {});
  EXPECT_EQ(out.image.value.block(10, 10, 20, 20).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_GT(out.image.value.maxCoeff(), 0.9f);

  lt::MaskedImage bad = src;
  bad.value(3, 3) = std::nanf("");
  EXPECT_THROW(lt::quilt_image(bad, canvas, {}), std::invalid_argument);
  lt::QuiltParameters qp;
  qp.overlap = 0;
  EXPECT_THROW(lt::quilt_image(src, canvas, qp), std::invalid_argument);
  EXPECT_THROW(lt::quilt_image(src, lt::MaskU8(), {}), std::invalid_argument);
  lt::MaskedImage empty = src;
  empty.valid.setZero();
  EXPECT_THROW(lt::quilt_image(empty, canvas, {}), std::invalid_argument);
}

TEST(ImageQuilting, CancelStopsTheRun) {
  const lt::MaskedImage src = lattice(30, 30, 5);
  EXPECT_THROW(lt::quilt_image(src, lt::MaskU8::Ones(80, 80), {},
                               [](double f, const std::string&) { return f < 0.3; }),
               lt::Cancelled);
}

/// A canvas or source past kMaxQuiltTexels is refused before the run allocates its ~10 bytes per
/// texel (a 20000^2 canvas took 4 GB), with the budget named; one just inside is accepted.
TEST(ImageQuilting, CanvasAndSourceBeyondTheTexelBudgetAreRefused) {
  const lt::MaskedImage src = lattice(30, 30, 5);
  const lt::MaskU8 huge = lt::MaskU8::Zero(8193, 8192);  // 2^26 + 8192 texels
  try {
    lt::quilt_image(src, huge, {});
    ADD_FAILURE() << "a canvas of 8193 x 8192 texels was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("quilt: the canvas has 8193 x 8192"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("kMaxQuiltTexels"), std::string::npos) << e.what();
  }
  lt::MaskedImage big;
  big.value = lt::ImageF::Zero(1, lt::kMaxQuiltTexels + 1);
  big.valid = lt::MaskU8::Ones(1, lt::kMaxQuiltTexels + 1);
  big.label = lt::LabelI::Constant(1, lt::kMaxQuiltTexels + 1, -1);
  EXPECT_THROW(lt::quilt_image(big, lt::MaskU8::Ones(4, 4), {}), std::invalid_argument);
  // Inside the budget: a long thin canvas (all texels masked out) runs.
  const lt::QuiltResult ok = lt::quilt_image(src, lt::MaskU8::Zero(8192, 64), {});
  EXPECT_EQ(ok.image.rows(), 8192);
}

/// A periodic canvas (wrap_cols, a tower's unwrap) has no seam where its last column meets its
/// first: the last block of each row wraps onto the first, so the peaks either side of the seam
/// lie one period apart, as they do elsewhere.  Without wrapping, the same run leaves a gap or a
/// bunch there (the canvas width, 100, is no multiple of the period, 6).
TEST(ImageQuilting, WrappedCanvasKeepsThePeriodAcrossItsSeam) {
  const int period = 6;
  const lt::MaskedImage src = lattice(48, 48, period);
  for (const bool wrap : {false, true}) {
    lt::QuiltParameters qp;
    qp.block_size = 16;
    qp.overlap = 3;
    qp.seed = 5;
    qp.wrap_cols = wrap;
    qp.wrap_source_cols = false;
    const int cols = 100;
    const lt::QuiltResult out = lt::quilt_image(src, lt::MaskU8::Ones(60, cols), qp);
    if (wrap) {
      bool crossed = false;
      for (const lt::QuiltBlock& b : out.blocks) crossed = crossed || b.col + qp.block_size > cols;
      EXPECT_TRUE(crossed);
    }
    const std::vector<Peak> p = peaks(out.image);
    // Per lattice row of peaks (rows 12..48, away from the top and bottom edges): the gap from
    // the last peak around the seam to the first, in periods.
    int rows_checked = 0, off = 0;
    for (int r = 12; r < 48; ++r) {
      std::vector<int> cs;
      for (const Peak& q : p)
        if (q.r == r) cs.push_back(q.c);
      if (cs.size() < 4) continue;
      std::sort(cs.begin(), cs.end());
      const double seam_gap = double(cs.front() + cols - cs.back()) / period;
      ++rows_checked;
      if (seam_gap < 0.75 || seam_gap > 1.25) ++off;
    }
    ASSERT_GE(rows_checked, 4);
    if (wrap)
      EXPECT_EQ(off, 0) << off << " of " << rows_checked << " rows";
    else
      EXPECT_GT(off, 0) << "the plain quilt should show the seam";
  }
}

/// A periodic source offers blocks across its last column, and the aligned copy of a source onto
/// a canvas of its own size stays exact with both wraps on.
TEST(ImageQuilting, WrappedAlignedCopyOfItselfIsExact) {
  const lt::MaskedImage src = lattice(40, 42, 6);
  lt::QuiltParameters qp;
  qp.block_size = 12;
  qp.overlap = 2;
  qp.align_weight = 1e-3;
  qp.align_col_period = 42;
  qp.wrap_cols = true;
  qp.wrap_source_cols = true;
  const lt::QuiltResult out = lt::quilt_image(src, src.valid, qp);
  EXPECT_EQ(out.image.value, src.value);
  EXPECT_EQ(out.image.label, src.label);
}

/// Pruning leaves out only candidates that cannot be chosen: on random spot images with holes in
/// the source and the canvas, with and without alignment costs and wraps, the pruned quilt places
/// exactly the blocks (positions, sources, errors) of scoring every candidate.
TEST(ImageQuilting, PruningChoosesWhatScoringEveryCandidateChooses) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int trials = 0, pruned = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const int hs = 20 + trial % 5 * 6, ws = 24 + trial % 3 * 10;
    lt::MaskedImage src = lattice(hs, ws, 4 + trial % 3, 1.0 + 0.5 * (trial % 4));
    for (int y = 0; y < hs; ++y)
      for (int x = 0; x < ws; ++x) {
        if (u(rng) < 0.1) src.value(y, x) = float(u(rng));
        if (trial % 2 && u(rng) < 0.08) src.valid(y, x) = 0;
      }
    lt::MaskU8 canvas = lt::MaskU8::Ones(hs + 13, ws + 21);
    if (trial % 3 == 1) canvas.block(4, 5, 6, 9).setZero();
    lt::QuiltParameters qp;
    qp.block_size = 6 + trial % 4 * 2;
    qp.overlap = std::max(1, qp.block_size / (3 + trial % 3));
    qp.tolerance = trial % 4 == 0 ? 0.0 : 0.1 * (trial % 4);
    qp.seed = static_cast<std::uint64_t>(trial);
    qp.align_weight = trial % 4 == 3 ? 0.0 : 2e-3 * (1 + trial % 3);
    qp.align_row = trial % 5 - 2;
    qp.align_col = trial % 7 - 3;
    qp.wrap_source_cols = trial % 6 >= 3;
    qp.wrap_cols = trial % 4 >= 2;
    if (qp.wrap_source_cols) qp.align_col_period = ws;
    lt::QuiltParameters all = qp;
    all.prune = false;
    const lt::QuiltResult a = lt::quilt_image(src, canvas, qp);
    const lt::QuiltResult b = lt::quilt_image(src, canvas, all);
    ASSERT_EQ(a.blocks.size(), b.blocks.size()) << trial;
    for (std::size_t k = 0; k < a.blocks.size(); ++k) {
      ASSERT_EQ(a.blocks[k].row, b.blocks[k].row) << trial << " block " << k;
      ASSERT_EQ(a.blocks[k].col, b.blocks[k].col) << trial << " block " << k;
      ASSERT_EQ(a.blocks[k].source_row, b.blocks[k].source_row) << trial << " block " << k;
      ASSERT_EQ(a.blocks[k].source_col, b.blocks[k].source_col) << trial << " block " << k;
      ASSERT_EQ(a.blocks[k].error, b.blocks[k].error) << trial << " block " << k;
    }
    EXPECT_EQ(a.image.value, b.image.value) << trial;
    EXPECT_EQ(a.image.label, b.image.label) << trial;
    EXPECT_LE(a.scored, b.scored) << trial;
    if (qp.align_weight > 0) pruned += a.scored < b.scored / 2 ? 1 : 0;
    ++trials;
  }
  EXPECT_EQ(trials, 24);
  EXPECT_GE(pruned, 9);  // half of the 18 quilts with alignment costs score under half of them
}
