// PCA frames with skewness-resolved signs, unit-cube normalisation and Chamfer-based alignment.
#include "pca_frame.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "detail/pca_nearest.h"

namespace light_transfer {
namespace {

/// Adjacent eigenvalues closer than this fraction of the larger one count as tied (their axes
/// may swap or turn under a small change of the shape).
constexpr double kTieTolerance = 0.05;
/// Flat axes get at least this fraction of the largest span (so that hi > lo).
constexpr double kMinSpanFraction = 1e-6;
/// align_frame compares at most this many points per set (an even stride over the set).
constexpr Eigen::Index kAlignSamples = 8192;

void check_points(const MatrixX3d& points, const char* stage) {
  if (points.rows() < 1) throw std::invalid_argument(std::string(stage) + ": no points");
  if (!points.allFinite())
    throw std::invalid_argument(std::string(stage) + ": points must be finite (found NaN or inf)");
}

/// Per-axis lo / hi of the points in the frame, with a tiny span for flat axes.
void fit_bounds(PartFrame& f, const MatrixX3d& points) {
  const MatrixX3d local = (points.rowwise() - f.centroid.transpose()) * f.axes;
  f.lo = local.colwise().minCoeff().transpose();
  f.hi = local.colwise().maxCoeff().transpose();
  const double largest = (f.hi - f.lo).maxCoeff();
  const double min_span = kMinSpanFraction * (largest > 0.0 ? largest : 1.0);
  for (int a = 0; a < 3; ++a) {
    const double span = f.hi[a] - f.lo[a];
    if (span < min_span) {
      const double mid = 0.5 * (f.hi[a] + f.lo[a]);
      f.lo[a] = mid - 0.5 * min_span;
      f.hi[a] = mid + 0.5 * min_span;
    }
  }
}

/// tied[a] is true when eigenvalue a ties eigenvalue a + 1 (a = 0, 1).
std::array<bool, 2> ties(const Vector3d& variances) {
  std::array<bool, 2> t{};
  for (int a = 0; a < 2; ++a) {
    const double big = std::max(variances[a], variances[a + 1]);
    t[static_cast<std::size_t>(a)] =
        big <= 0.0 || std::abs(variances[a] - variances[a + 1]) <= kTieTolerance * big;
  }
  return t;
}

/// An even-stride subsample of at most `count` rows.
MatrixX3d subsample(const MatrixX3d& points, Eigen::Index count) {
  if (points.rows() <= count) return points;
  MatrixX3d out(count, 3);
  for (Eigen::Index i = 0; i < count; ++i) out.row(i) = points.row(i * points.rows() / count);
  return out;
}

}  // namespace

PartFrame pca_frame(const MatrixX3d& points, double skew_tolerance) {
  check_points(points, "pca frame");
  if (!std::isfinite(skew_tolerance) || skew_tolerance < 0.0)
    throw std::invalid_argument("pca frame: skew_tolerance must be finite and >= 0");
  const auto n = static_cast<double>(points.rows());
  PartFrame f;
  f.centroid = (points.colwise().sum() / n).transpose();
  const MatrixX3d centred = points.rowwise() - f.centroid.transpose();
  const Matrix3d covariance = (centred.transpose() * centred) / n;
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eig(covariance);
  for (int a = 0; a < 3; ++a) {  // decreasing variance
    f.axes.col(a) = eig.eigenvectors().col(2 - a);
    f.variances[a] = std::max(0.0, eig.eigenvalues()[2 - a]);
  }

  // Sign of each axis: positive third moment; weak skewness marks the axis ambiguous.
  std::array<double, 3> skew{};
  for (int a = 0; a < 3; ++a) {
    const VectorXd x = centred * f.axes.col(a);
    const double m2 = x.array().square().mean();
    const double m3 = x.array().cube().mean();
    const double s = m2 > 0.0 ? m3 / std::pow(m2, 1.5) : 0.0;
    if (s < 0.0) f.axes.col(a) = -f.axes.col(a);
    skew[static_cast<std::size_t>(a)] = std::abs(s);
    if (!(std::abs(s) > skew_tolerance)) f.ambiguous[a] = 1;
  }
  const auto tied = ties(f.variances);
  for (int a = 0; a < 2; ++a)
    if (tied[static_cast<std::size_t>(a)]) f.ambiguous[a] = f.ambiguous[a + 1] = 1;

  // A proper rotation: flip the axis whose sign is least sure.
  if (f.axes.determinant() < 0.0) {
    const auto weakest =
        static_cast<int>(std::min_element(skew.begin(), skew.end()) - skew.begin());
    f.axes.col(weakest) = -f.axes.col(weakest);
  }
  fit_bounds(f, points);
  return f;
}

MatrixX3d to_unit_cube(const PartFrame& frame, const MatrixX3d& world) {
  MatrixX3d local = (world.rowwise() - frame.centroid.transpose()) * frame.axes;
  const Eigen::RowVector3d span = (frame.hi - frame.lo).transpose();
  return (local.rowwise() - frame.lo.transpose()).array().rowwise() / span.array();
}

MatrixX3d from_unit_cube(const PartFrame& frame, const MatrixX3d& unit) {
  const Eigen::RowVector3d span = (frame.hi - frame.lo).transpose();
  const MatrixX3d local =
      (unit.array().rowwise() * span.array()).matrix().rowwise() + frame.lo.transpose();
  return (local * frame.axes.transpose()).rowwise() + frame.centroid.transpose();
}

double chamfer_distance(const MatrixX3d& a, const MatrixX3d& b) {
  check_points(a, "chamfer distance");
  check_points(b, "chamfer distance");
  const detail::NearestNeighbours ta(a), tb(b);
  return 0.5 * (tb.mean_distance(a) + ta.mean_distance(b));
}

PartFrame align_frame(const PartFrame& example, const MatrixX3d& example_points,
                      const PartFrame& target, const MatrixX3d& target_points) {
  check_points(example_points, "align frame");
  check_points(target_points, "align frame");
  if (example.ambiguous.isZero() && target.ambiguous.isZero()) return target;

  // Allowed: new axis c takes old axis p(c) only where c and p(c) are in one tie group of either
  // frame, and a flipped sign only on an axis ambiguous in either frame; det = +1.
  const auto te = ties(example.variances), tt = ties(target.variances);
  const auto group_link = [&](int a) {
    return te[static_cast<std::size_t>(a)] || tt[static_cast<std::size_t>(a)];
  };
  std::array<int, 3> group{0, 0, 0};
  for (int a = 1; a < 3; ++a)
    group[static_cast<std::size_t>(a)] = group_link(a - 1) ? group[a - 1] : a;
  const Eigen::Vector3i sign_free =
      (example.ambiguous.array() + target.ambiguous.array() > 0).cast<int>();

  const MatrixX3d example_unit = to_unit_cube(example, subsample(example_points, kAlignSamples));
  const MatrixX3d target_sample = subsample(target_points, kAlignSamples);
  const detail::NearestNeighbours example_tree(example_unit);

  PartFrame best = target;
  double best_distance = std::numeric_limits<double>::infinity();
  std::array<int, 3> perm{0, 1, 2};
  do {  // permutations in lexicographic order, identity first
    bool ok = true;
    for (int c = 0; c < 3; ++c)
      ok = ok && group[static_cast<std::size_t>(c)] == group[static_cast<std::size_t>(perm[c])];
    if (!ok) continue;
    for (int signs = 0; signs < 8; ++signs) {
      Matrix3d r = Matrix3d::Zero();
      bool allowed = true;
      for (int c = 0; c < 3; ++c) {
        const bool flip = (signs >> c) & 1;
        if (flip && !sign_free[c]) allowed = false;
        r(perm[static_cast<std::size_t>(c)], c) = flip ? -1.0 : 1.0;
      }
      if (!allowed || r.determinant() < 0.0) continue;
      PartFrame candidate = target;
      candidate.axes = target.axes * r;
      for (int c = 0; c < 3; ++c) {
        candidate.variances[c] = target.variances[perm[static_cast<std::size_t>(c)]];
        candidate.ambiguous[c] = target.ambiguous[perm[static_cast<std::size_t>(c)]];
      }
      fit_bounds(candidate, target_points);
      const MatrixX3d target_unit = to_unit_cube(candidate, target_sample);
      const detail::NearestNeighbours target_tree(target_unit);
      const double d =
          0.5 * (example_tree.mean_distance(target_unit) + target_tree.mean_distance(example_unit));
      if (d < best_distance) {
        best_distance = d;
        best = candidate;
      }
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

}  // namespace light_transfer
