#include "image_quilting.h"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "detail/cancel_flag.h"
#include "run_budgets.h"

namespace light_transfer {

namespace {

/// Refuses an image of more than kMaxQuiltTexels before anything of its size is allocated.
void check_texels(const char* what, Eigen::Index rows, Eigen::Index cols) {
  if (rows * cols > kMaxQuiltTexels)
    throw std::invalid_argument(std::string("quilt: the ") + what + " has " + std::to_string(rows) +
                                " x " + std::to_string(cols) +
                                " texels; at most kMaxQuiltTexels = " +
                                std::to_string(kMaxQuiltTexels) + " (run_budgets.h)");
}

void check_source(const MaskedImage& s) {
  if (s.rows() < 1 || s.cols() < 1) throw std::invalid_argument("quilt: the source is empty");
  check_texels("source", s.rows(), s.cols());
  if (s.valid.rows() != s.rows() || s.valid.cols() != s.cols() || s.label.rows() != s.rows() ||
      s.label.cols() != s.cols())
    throw std::invalid_argument("quilt: source value, valid and label must have the same shape");
  if (!s.value.allFinite()) throw std::invalid_argument("quilt: source values must be finite");
  bool any = false;
  for (Eigen::Index k = 0; k < s.valid.size() && !any; ++k) any = s.valid.data()[k] != 0;
  if (!any) throw std::invalid_argument("quilt: the source has no valid texel");
}

void check_params(const QuiltParameters& p) {
  if (p.block_size < 2 || p.block_size > 1024)
    throw std::invalid_argument("quilt: block_size must be in [2, 1024]");
  if (p.overlap < 1 || p.overlap > p.block_size / 2)
    throw std::invalid_argument("quilt: overlap must be in [1, block_size / 2]");
  if (!(p.tolerance >= 0.0 && p.tolerance <= 10.0))
    throw std::invalid_argument("quilt: tolerance must be in [0, 10]");
  if (!(p.align_weight >= 0.0) || !std::isfinite(p.align_weight))
    throw std::invalid_argument("quilt: align_weight must be finite and >= 0");
  if (p.align_col_period < 0) throw std::invalid_argument("quilt: align_col_period must be >= 0");
  if (!std::isfinite(p.coverage_weight))
    throw std::invalid_argument("quilt: coverage_weight must be finite");
}

/// A scored candidate: its index (source row x candidate columns + source column), its error.
struct Scored {
  int index;
  double error;
};

/// Indices [0, n) in order of growing distance from `at` (around a period of n when `wrap`),
/// ties to the smaller index; [0, n) in order when `at` is outside it.
void nearest_first(int n, int at, bool wrap, std::vector<int>* order) {
  order->clear();
  if (at < 0 || at >= n) {
    for (int k = 0; k < n; ++k) order->push_back(k);
    return;
  }
  order->push_back(at);
  for (int d = 1; static_cast<int>(order->size()) < n; ++d) {
    int a = at - d, b = at + d;
    if (wrap) {
      if (2 * d > n) break;
      a = ((a % n) + n) % n;
      b %= n;
      if (a == b) {
        order->push_back(a);
        continue;
      }
      if (b < a) std::swap(a, b);
      order->push_back(a);
      order->push_back(b);
    } else {
      if (a >= 0) order->push_back(a);
      if (b < n) order->push_back(b);
    }
  }
}

/// Below this many candidate-texel terms a block's candidates are scored on the calling thread.
constexpr long kSerialScoring = 1L << 15;

struct OverlapTexel {
  int i, j;     // offset inside the block
  float value;  // current canvas value
};

}  // namespace

std::vector<int> min_error_boundary_cut(const Eigen::MatrixXd& cost) {
  const int rows = static_cast<int>(cost.rows()), cols = static_cast<int>(cost.cols());
  if (rows < 1 || cols < 1) throw std::invalid_argument("quilt: the cut cost is empty");
  if (!cost.allFinite()) throw std::invalid_argument("quilt: the cut cost must be finite");
  Eigen::MatrixXd acc(rows, cols);
  acc.row(0) = cost.row(0);
  for (int i = 1; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      double best = acc(i - 1, j);
      if (j > 0) best = std::min(best, acc(i - 1, j - 1));
      if (j + 1 < cols) best = std::min(best, acc(i - 1, j + 1));
      acc(i, j) = cost(i, j) + best;
    }
  std::vector<int> path(rows);
  int j = 0;
  for (int k = 1; k < cols; ++k)
    if (acc(rows - 1, k) < acc(rows - 1, j)) j = k;
  path[rows - 1] = j;
  for (int i = rows - 1; i > 0; --i) {
    // Re-trace: the predecessor with the smallest accumulated cost, smaller column on ties.
    int best_j = j;
    double best = std::numeric_limits<double>::infinity();
    for (int d = -1; d <= 1; ++d) {
      const int k = j + d;
      if (k < 0 || k >= cols) continue;
      if (acc(i - 1, k) < best) {
        best = acc(i - 1, k);
        best_j = k;
      }
    }
    j = best_j;
    path[i - 1] = j;
  }
  return path;
}

QuiltResult quilt_image(const MaskedImage& source, const MaskU8& canvas_valid,
                        const QuiltParameters& params, const ProgressCallback& progress) {
  check_source(source);
  check_params(params);
  const int rows = static_cast<int>(canvas_valid.rows()),
            cols = static_cast<int>(canvas_valid.cols());
  if (rows < 1 || cols < 1) throw std::invalid_argument("quilt: the canvas is empty");
  check_texels("canvas", rows, cols);
  detail::CancelFlag cancel(progress, "synthesis: quilting");

  const int hs = source.rows(), ws = source.cols();
  const int bh = std::min(params.block_size, hs), bw = std::min(params.block_size, ws);
  const int oh = std::min(params.overlap, std::max(bh - 1, 0));
  const int ow = std::min(params.overlap, std::max(bw - 1, 0));
  const int step_r = bh - oh, step_c = bw - ow;
  const bool wrap = params.wrap_cols && cols >= bw + step_c;
  const bool wrap_src = params.wrap_source_cols && ws > 1;
  // Source column j of a candidate starting at sc (wrapped around a periodic source).
  auto scol = [&](int sc, int j) {
    const int x = sc + j;  // sc < ws and j < ws
    return wrap_src && x >= ws ? x - ws : x;
  };

  double coverage_weight = params.coverage_weight;
  if (coverage_weight < 0.0) {
    double sum = 0.0;
    long n = 0;
    for (Eigen::Index k = 0; k < source.value.size(); ++k)
      if (source.valid.data()[k]) {
        sum += double(source.value.data()[k]) * source.value.data()[k];
        ++n;
      }
    coverage_weight = n ? 2.0 * sum / double(n) : 0.0;
    if (coverage_weight <= 0.0) coverage_weight = 1e-6;
  }

  // Integral image of invalid source texels: holes of a candidate under a fully valid block.
  Eigen::MatrixXi invalid_sum = Eigen::MatrixXi::Zero(hs + 1, ws + 1);
  for (int i = 0; i < hs; ++i)
    for (int j = 0; j < ws; ++j)
      invalid_sum(i + 1, j + 1) = invalid_sum(i, j + 1) + invalid_sum(i + 1, j) -
                                  invalid_sum(i, j) + (source.valid(i, j) ? 0 : 1);
  auto invalid_box = [&](int r0, int c0, int h, int w) {
    return invalid_sum(r0 + h, c0 + w) - invalid_sum(r0, c0 + w) - invalid_sum(r0 + h, c0) +
           invalid_sum(r0, c0);
  };
  auto invalid_in = [&](int r0, int c0, int h, int w) {  // w <= ws; wraps past the last column
    if (c0 + w <= ws) return invalid_box(r0, c0, h, w);
    return invalid_box(r0, c0, h, ws - c0) + invalid_box(r0, 0, h, c0 + w - ws);
  };

  QuiltResult result;
  MaskedImage& out = result.image;
  out.value = ImageF::Zero(rows, cols);
  out.valid = canvas_valid;
  out.label = LabelI::Constant(rows, cols, -1);
  MaskU8 filled = MaskU8::Zero(rows, cols);
  std::mt19937_64 rng(params.seed);
  std::vector<Scored> errors;
  std::vector<double> row_cost, col_cost;
  std::vector<int> row_order, col_order;

  int block_rows = 1;
  for (int r = 0; r + bh < rows; r += step_r) ++block_rows;
  int row_index = 0;
  for (int r = 0;; r += step_r, ++row_index) {
    cancel.check(double(row_index) / block_rows);
    for (int c = 0;; c += step_c) {
      cancel.tick(double(row_index) / block_rows);
      const int ch = std::min(bh, rows - r), cw = wrap ? bw : std::min(bw, cols - c);
      // Canvas column of block column j (wrapped on a periodic canvas).
      auto ccol = [&](int j) { return wrap ? (c + j) % cols : c + j; };
      // A block clipped by the canvas edge takes a source block of its clipped size, which may
      // then come from the source's own edge (where an aligned copy finds it).
      const int cand_rows = hs - ch + 1, cand_cols = wrap_src ? ws : ws - cw + 1;
      std::vector<OverlapTexel> overlap;
      std::vector<std::pair<int, int>> covered;
      for (int i = 0; i < ch; ++i)
        for (int j = 0; j < cw; ++j) {
          const int x = ccol(j);
          if (!canvas_valid(r + i, x)) continue;
          covered.emplace_back(i, j);
          if (filled(r + i, x)) overlap.push_back({i, j, out.value(r + i, x)});
        }
      const bool all_valid = static_cast<int>(covered.size()) == ch * cw;
      const int ar = r + params.align_row;
      int ac = c + params.align_col;
      if (params.align_col_period > 0) {
        ac %= params.align_col_period;
        if (ac < 0) ac += params.align_col_period;
      }
      const bool align_r = params.align_weight > 0 && ar >= 0 && ar < cand_rows;
      const bool align_c = params.align_weight > 0 && ac >= 0 && ac < cand_cols;
      // Alignment costs per candidate row and column (the same expressions as the error's).
      row_cost.assign(static_cast<std::size_t>(cand_rows), 0.0);
      col_cost.assign(static_cast<std::size_t>(cand_cols), 0.0);
      if (align_r)
        for (int sr = 0; sr < cand_rows; ++sr)
          row_cost[sr] = params.align_weight * double(sr - ar) * (sr - ar);
      if (align_c)
        for (int sc = 0; sc < cand_cols; ++sc) {
          int d = sc - ac;  // in (-ws, ws): sc and ac are in [0, ws)
          if (wrap_src) {
            if (d < 0) d += ws;
            if (2 * d > ws) d -= ws;
          }
          col_cost[sc] = params.align_weight * double(d) * d;
        }
      // Candidates in order of growing alignment cost, so that the best error found so far
      // soon bounds the rest.
      nearest_first(cand_rows, align_r ? ar : -1, false, &row_order);
      nearest_first(cand_cols, align_c ? ac : -1, wrap_src, &col_order);
      // Canvas texels of the block that are not covered (outside the canvas mask): the holes of
      // a candidate are those of its whole block less those under these, when they are fewer.
      std::vector<std::pair<int, int>> uncovered;
      const bool few_uncovered = !all_valid && static_cast<int>(covered.size()) * 2 > ch * cw;
      if (few_uncovered)
        for (int i = 0; i < ch; ++i)
          for (int j = 0; j < cw; ++j)
            if (!canvas_valid(r + i, ccol(j))) uncovered.emplace_back(i, j);
      // Every candidate's error is at least its hole and alignment costs (all terms >= 0, and
      // the floating-point sums are monotone), and one above the bound of an error already
      // found, e (1 + tolerance) + 1e-9 (1 + e), lies above the final limit: it is never chosen
      // and need not be scored (QuiltParameters::prune).  The bound only falls, so the set of
      // candidates within the limit, and the choice, do not depend on the order of scoring.
      std::atomic<double> bound(std::numeric_limits<double>::infinity());
      const auto lower_bound_on = [&](double e) {
        double b = bound.load(std::memory_order_relaxed);
        const double nb = e * (1.0 + params.tolerance) + 1e-9 * (1.0 + e);
        while (nb < b && !bound.compare_exchange_weak(b, nb, std::memory_order_relaxed)) {
        }
      };
      const bool prune = params.prune;
      tbb::combinable<std::vector<Scored>> scored_by_thread;

      const auto score_rows = [&](const tbb::blocked_range<int>& rr, std::vector<Scored>& scored) {
        for (int q = rr.begin(); q != rr.end(); ++q) {
          if (!cancel.poll(double(row_index) / block_rows)) return;
          const int sr = row_order[q];
          const double rc = row_cost[sr];
          if (prune && rc > bound.load(std::memory_order_relaxed)) break;  // rows sorted
          for (int sc_index = 0; sc_index < cand_cols; ++sc_index) {
            const int sc = col_order[sc_index];
            if (prune && rc + col_cost[sc] > bound.load(std::memory_order_relaxed)) {
              if (align_c) break;  // columns sorted by their cost
              continue;
            }
            int holes = 0;
            if (all_valid) {
              holes = invalid_in(sr, sc, ch, cw);
            } else if (few_uncovered) {
              holes = invalid_in(sr, sc, ch, cw);
              for (const auto& [i, j] : uncovered)
                holes -= source.valid(sr + i, scol(sc, j)) ? 0 : 1;
            } else {
              for (const auto& [i, j] : covered) holes += source.valid(sr + i, scol(sc, j)) ? 0 : 1;
            }
            const double cover = coverage_weight * holes;
            if (prune) {
              double low = cover;
              if (align_r) low += rc;
              if (align_c) low += col_cost[sc];
              if (low > bound.load(std::memory_order_relaxed)) continue;
            }
            // The error, with the same sums as below, of the overlap scored so far: it only
            // grows (terms >= 0), so once it passes the bound the candidate is left out.
            const auto error_of = [&](double ssd) {
              double e = ssd + cover;
              if (align_r) e += rc;
              if (align_c) e += col_cost[sc];
              return e;
            };
            double ssd = 0.0;
            bool passed = false;
            int since_check = 0;
            for (const OverlapTexel& t : overlap) {
              const int x = scol(sc, t.j);
              if (!source.valid(sr + t.i, x)) continue;
              const double d = double(source.value(sr + t.i, x)) - t.value;
              ssd += d * d;
              if (prune && ++since_check == 4) {
                since_check = 0;
                if (error_of(ssd) > bound.load(std::memory_order_relaxed)) {
                  passed = true;
                  break;
                }
              }
            }
            if (passed) continue;
            const double e = error_of(ssd);
            scored.push_back({sr * cand_cols + sc, e});
            if (prune) lower_bound_on(e);
          }
        }
      };
      // One thread, or too little work to share: no tasks (the choice does not depend on
      // which thread scored what).
      if (tbb::this_task_arena::max_concurrency() == 1 ||
          static_cast<long>(cand_rows) * cand_cols * static_cast<long>(overlap.size() + 1) <
              kSerialScoring) {
        score_rows(tbb::blocked_range<int>(0, cand_rows), scored_by_thread.local());
      } else {
        tbb::parallel_for(
            tbb::blocked_range<int>(0, cand_rows),
            [&](const tbb::blocked_range<int>& rr) { score_rows(rr, scored_by_thread.local()); });
      }
      cancel.throw_if_cancelled();

      // The scored candidates within the limit of the best, in index order (the thread that
      // scored each does not matter).
      errors.clear();
      scored_by_thread.combine_each(
          [&](const std::vector<Scored>& v) { errors.insert(errors.end(), v.begin(), v.end()); });
      result.scored += static_cast<std::int64_t>(errors.size());
      double best = std::numeric_limits<double>::infinity();
      for (const Scored& x : errors) best = std::min(best, x.error);
      const double limit = best * (1.0 + params.tolerance) + 1e-9 * (1.0 + best);
      std::vector<Scored> candidates;
      for (const Scored& x : errors)
        if (x.error <= limit) candidates.push_back(x);
      std::sort(candidates.begin(), candidates.end(),
                [](const Scored& a, const Scored& b) { return a.index < b.index; });
      const Scored& chosen =
          candidates[std::uniform_int_distribution<std::size_t>(0, candidates.size() - 1)(rng)];
      const int pick = chosen.index;
      const int sr = pick / cand_cols, sc = pick % cand_cols;
      result.blocks.push_back({r, c, sr, sc, chosen.error});

      // Minimum-error boundary cuts through the left and top overlaps (and, for a block that
      // wraps onto the row's first block, through the right one).
      auto seam_cost = [&](int i, int j) {
        const int x = ccol(j), sx = scol(sc, j);
        if (!filled(r + i, x) || !canvas_valid(r + i, x) || !source.valid(sr + i, sx)) return 0.0;
        const double d = double(source.value(sr + i, sx)) - out.value(r + i, x);
        return d * d;
      };
      const int owc = (c > 0) ? std::min(ow, cw) : 0;
      const int ohc = (r > 0) ? std::min(oh, ch) : 0;
      // Wrapped columns j >= jr0 lie over the row's first block (filled before this one).
      const int jr0 = wrap && c + cw > cols ? std::max(cols - c, owc) : cw;
      std::vector<int> left(ch, 0), top(cw, 0), right(ch, cw - jr0);
      if (owc > 0) {
        Eigen::MatrixXd cost(ch, owc);
        for (int i = 0; i < ch; ++i)
          for (int j = 0; j < owc; ++j) cost(i, j) = seam_cost(i, j);
        left = min_error_boundary_cut(cost);
      }
      if (ohc > 0) {
        Eigen::MatrixXd cost(cw, ohc);  // transposed: one row per block column
        for (int j = 0; j < cw; ++j)
          for (int i = 0; i < ohc; ++i) cost(j, i) = seam_cost(i, j);
        top = min_error_boundary_cut(cost);
      }
      if (jr0 < cw) {
        Eigen::MatrixXd cost(ch, cw - jr0);
        for (int i = 0; i < ch; ++i)
          for (int j = jr0; j < cw; ++j) cost(i, j - jr0) = seam_cost(i, j);
        right = min_error_boundary_cut(cost);
      }
      for (int i = 0; i < ch; ++i)
        for (int j = 0; j < cw; ++j) {
          const int y = r + i, x = ccol(j);
          bool take = true;
          if (filled(y, x)) {
            if (owc > 0 && j < owc && j < left[i]) take = false;
            if (ohc > 0 && i < ohc && i < top[j]) take = false;
            if (j >= jr0 && j - jr0 > right[i]) take = false;
          }
          filled(y, x) = 1;
          if (!take) continue;
          const int sx = scol(sc, j);
          if (source.valid(sr + i, sx)) {
            out.value(y, x) = source.value(sr + i, sx);
            out.label(y, x) = source.label(sr + i, sx);
          } else {
            out.value(y, x) = 0.0f;
            out.label(y, x) = -1;
          }
        }
      if (wrap ? c + bw >= cols + ow : c + bw >= cols) break;
    }
    if (r + bh >= rows) break;
  }
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x)
      if (!canvas_valid(y, x)) {
        out.value(y, x) = 0.0f;
        out.label(y, x) = -1;
      }
  cancel.check(1.0);
  return result;
}

}  // namespace light_transfer
