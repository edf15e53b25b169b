// PCA frames with skewness-resolved signs, unit-cube normalisation and Chamfer-based alignment.
#include "pca_frame.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "detail/pca_nearest.h"

namespace light_transfer {
namespace {

/// Adjacent eigenvalues closer than this fraction of the larger one count as tied (their axes
/// may swap or turn under a small change of the shape).
constexpr double kTieTolerance = 0.05;
/// Flat axes get at least this fraction of the largest span (so that hi > lo).
constexpr double kMinSpanFraction = 1e-6;
/// align_frame compares at most this many points per set (an even stride over the set).
constexpr Eigen::Index kAlignSamples = 2048;

// Voxel quantisation of the skewness.  Shell voxel centres are not area-weighted samples of the
// surface: a flat face gets one or two layers of centres depending on where it cuts the lattice
// (the shell keeps centres within h*sqrt(3)/2, a band 1.73 h wide), and each layer sits up to
// about h/2 off the face.  Both errors are coherent over a whole face, so they do not average
// out with resolution.  On a slab a few voxels thick, whose distribution along the thin axis is
// two faces, a 2:1 layer count between the faces alone gives a normalised skewness of 0.7 (0.27
// was measured on a 10 x 2.5 x 0.6 L-slab), with nothing in the shape behind it.  Perturbing the
// weights by a relative eps changes E[x^3] by at most eps * E[|x|^3]; moving the points by delta
// along x changes it by at most 3 * delta * E[x^2].  So on a lattice point set an axis's sign is
// trusted only when |skew| > eps * E|x|^3 / sigma^3 + 3 * delta / sigma: an axis spanning a few
// voxels (small sigma / h) or whose skewness could come from reweighting its end faces is
// ambiguous, and align_frame settles it by the Chamfer distance.  The alternative of taking the
// moments of the closest surface points removes the offsets but not the layer weights; exact
// area-weighted surface samples (what the pipeline feeds in) need none of this and are not on a
// lattice, so they keep the plain skew_tolerance.

/// align_frames turns a tied example plane in steps of kTurnStep over a quarter turn, then refines
/// the best turn by golden-section search over +-kTurnStep (about 0.02 degrees after 16 steps).
constexpr int kTurnSteps = 12;
constexpr double kTurnStep = 3.14159265358979323846 / 2.0 / kTurnSteps;
constexpr int kTurnRefinements = 16;
/// Then small turns about each axis within +-kTiltRange, kTiltRounds times over the three axes.
constexpr double kTiltRange = kTurnStep;
constexpr int kTiltRounds = 2;

/// Relative weight error of a face's voxel layers: 1 or 2 layers, i.e. +-1/3 about the mean 1.5.
constexpr double kLayerWeightNoise = 1.0 / 3.0;
/// Coherent offset of a face's voxel layers from the face, in voxels (at most 0.37 h; rounded up).
constexpr double kCentreOffset = 0.5;
/// Two coordinate values closer than this fraction of the set's extent count as one.
constexpr double kSameCoordinate = 1e-9;
/// A coordinate is on the lattice when it is within this many spacings of a lattice plane.
constexpr double kLatticeTolerance = 1e-6;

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

/// The spacing h when every point lies on one cubic lattice (p = p_min + (i, j, k) * h, as voxel
/// centres do), else 0.  h is the smallest gap between distinct coordinate values.
double lattice_spacing(const MatrixX3d& points) {
  if (points.rows() < 2) return 0.0;
  const Eigen::RowVector3d lo = points.colwise().minCoeff();
  const double extent = (points.colwise().maxCoeff() - lo).maxCoeff();
  if (!(extent > 0.0)) return 0.0;
  double h = std::numeric_limits<double>::infinity();
  std::vector<double> values(static_cast<std::size_t>(points.rows()));
  for (int c = 0; c < 3; ++c) {
    for (Eigen::Index i = 0; i < points.rows(); ++i)
      values[static_cast<std::size_t>(i)] = points(i, c);
    std::sort(values.begin(), values.end());
    for (std::size_t i = 1; i < values.size(); ++i) {
      const double gap = values[i] - values[i - 1];
      if (gap > kSameCoordinate * extent) h = std::min(h, gap);
    }
  }
  if (!std::isfinite(h)) return 0.0;
  for (int c = 0; c < 3; ++c)
    for (Eigen::Index i = 0; i < points.rows(); ++i) {
      const double t = (points(i, c) - lo[c]) / h;
      if (std::abs(t - std::round(t)) > kLatticeTolerance) return 0.0;
    }
  return h;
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
  return pca_frame_weighted(points, VectorXd::Constant(points.rows(), 1.0), skew_tolerance);
}

// pca_frame_weighted: the moments of pca_frame with weights (issue 10: the surface frame from an
// exact quadrature of the triangles, so that a re-triangulated copy gets the same frame).
PartFrame pca_frame_weighted(const MatrixX3d& points, const VectorXd& weights,
                             double skew_tolerance) {
  check_points(points, "pca frame");
  if (!std::isfinite(skew_tolerance) || skew_tolerance < 0.0)
    throw std::invalid_argument("pca frame: skew_tolerance must be finite and >= 0");
  if (weights.size() != points.rows() || !weights.allFinite() || (weights.array() < 0.0).any() ||
      !(weights.sum() > 0.0))
    throw std::invalid_argument(
        "pca frame: weights must be one finite, non-negative value per point with a positive sum");
  const VectorXd w = weights / weights.sum();
  PartFrame f;
  f.centroid = (points.transpose() * w);
  const MatrixX3d centred = points.rowwise() - f.centroid.transpose();
  const Matrix3d covariance = centred.transpose() * w.asDiagonal() * centred;
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eig(covariance);
  for (int a = 0; a < 3; ++a) {  // decreasing variance
    f.axes.col(a) = eig.eigenvectors().col(2 - a);
    f.variances[a] = std::max(0.0, eig.eigenvalues()[2 - a]);
  }
  const double spacing = lattice_spacing(points);

  // Skewness of each axis and how far it clears its tolerance (confidence > 1: a sure sign).
  std::array<double, 3> skew{}, confidence{};
  for (int a = 0; a < 3; ++a) {
    const VectorXd x = centred * f.axes.col(a);
    const double m2 = (x.array().square() * w.array()).sum();
    const double m3 = (x.array().cube() * w.array()).sum();
    const double abs_m3 = (x.array().abs().cube() * w.array()).sum();
    const double sigma = std::sqrt(m2);
    double tolerance = skew_tolerance;
    if (spacing > 0.0 && sigma > 0.0)
      tolerance = std::max(tolerance, kLayerWeightNoise * abs_m3 / (m2 * sigma) +
                                          3.0 * kCentreOffset * spacing / sigma);
    const auto i = static_cast<std::size_t>(a);
    skew[i] = m2 > 0.0 ? m3 / (m2 * sigma) : 0.0;
    confidence[i] = tolerance > 0.0
                        ? std::abs(skew[i]) / tolerance
                        : (skew[i] != 0.0 ? std::numeric_limits<double>::infinity() : 0.0);
    if (!(confidence[i] > 1.0)) f.ambiguous[a] = 1;
  }

  // The two surest axes take the sign of their skewness; the third follows from det = +1 (so its
  // sign is a consequence of theirs, never of its own, possibly weak, skewness).  Ties in
  // confidence go to the lower axis index (deterministic).
  std::array<int, 3> order{0, 1, 2};
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return confidence[static_cast<std::size_t>(a)] > confidence[static_cast<std::size_t>(b)];
  });
  for (int k = 0; k < 2; ++k) {
    const int a = order[static_cast<std::size_t>(k)];
    if (skew[static_cast<std::size_t>(a)] < 0.0) f.axes.col(a) = -f.axes.col(a);
  }
  const int forced = order[2];
  if (f.axes.determinant() < 0.0) f.axes.col(forced) = -f.axes.col(forced);
  // An unsure sign among the two surest makes the forced one unsure too (they flip together).
  if (f.ambiguous[order[0]] || f.ambiguous[order[1]]) f.ambiguous[forced] = 1;
  // The forced axis is skewed clearly against the sign det = +1 gives it (a chiral skewness
  // pattern, or one of the three signs is an artefact): do not trust the weaker of the two
  // others either, so that align_frame may flip that pair.
  const double forced_skew = skew[static_cast<std::size_t>(forced)];
  if (confidence[static_cast<std::size_t>(forced)] > 1.0 &&
      f.axes.col(forced).dot(eig.eigenvectors().col(2 - forced)) * forced_skew < 0.0) {
    f.ambiguous[forced] = 1;
    f.ambiguous[order[1]] = 1;
  }
  const auto tied = ties(f.variances);
  for (int a = 0; a < 2; ++a)
    if (tied[static_cast<std::size_t>(a)]) f.ambiguous[a] = f.ambiguous[a + 1] = 1;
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

namespace {

/// The example side of an alignment: its frame and its unit-cube sample with a Kd-tree on it.
struct ExampleSide {
  PartFrame frame;
  MatrixX3d unit;
  std::unique_ptr<detail::NearestNeighbours> tree;
  ExampleSide(const PartFrame& f, const MatrixX3d& sample)
      : frame(f),
        unit(to_unit_cube(f, sample)),
        tree(std::make_unique<detail::NearestNeighbours>(unit)) {}
};

/// The target's unit-cube sample in its own frame (the identity candidate) with a Kd-tree on it.
/// Every candidate of best_orientation is a signed permutation of that frame, and its unit cube
/// is the identity's mapped by an isometry M of the unit cube (axis c takes old axis perm[c],
/// u -> 1 - u where flipped: the refitted bounds flip with the axis), so the distance from an
/// example point e to the candidate's points is the distance from M^-1(e) to this one tree's:
/// one tree per target instead of one per candidate.
struct TargetSide {
  MatrixX3d unit;
  std::unique_ptr<detail::NearestNeighbours> tree;
  TargetSide(const PartFrame& identity, const MatrixX3d& sample)
      : unit(to_unit_cube(identity, sample)),
        tree(std::make_unique<detail::NearestNeighbours>(unit)) {}
};

/// Chamfer distance in the unit cube between the example side and the target seen in
/// `candidate` (axis c of which is the identity's axis perm[c], flipped where flip[c]), or
/// +infinity once its partial sums show it cannot beat `bound` (the early exit: the two directed
/// means only grow as queries are added; a relative margin of 1e-9 keeps rounding from letting a
/// cut-off candidate through, so callers keeping the smallest value choose as without the bound).
double unit_chamfer(const ExampleSide& example, const PartFrame& candidate,
                    const MatrixX3d& target_sample, const TargetSide& target,
                    const std::array<int, 3>& perm, const std::array<bool, 3>& flip,
                    double bound = std::numeric_limits<double>::infinity()) {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  const MatrixX3d target_unit = to_unit_cube(candidate, target_sample);
  const double stop = 2.0 * bound * (1.0 + 1e-9);
  const double a = example.tree->mean_distance(target_unit, stop);
  if (a >= stop) return kInfinity;
  MatrixX3d pulled(example.unit.rows(), 3);  // M^-1 of the example's unit points
  for (int c = 0; c < 3; ++c) {
    const auto i = static_cast<std::size_t>(c);
    if (flip[i])
      pulled.col(perm[i]) = (1.0 - example.unit.col(c).array()).matrix();
    else
      pulled.col(perm[i]) = example.unit.col(c);
  }
  const double b = target.tree->mean_distance(pulled, stop - a);
  if (b >= stop - a) return kInfinity;
  return 0.5 * (a + b);
}

struct Oriented {
  PartFrame frame;
  double distance = std::numeric_limits<double>::infinity();
};

/// The best allowed signed permutation of the target frame against the example side.
/// Candidates that cannot beat `bound` are cut off early; if none does, the result has distance
/// +infinity.
Oriented best_orientation(const ExampleSide& example, const PartFrame& target,
                          const MatrixX3d& target_points, const MatrixX3d& target_sample,
                          double bound = std::numeric_limits<double>::infinity(),
                          const ProgressCallback& progress = {}) {
  // Allowed: new axis c takes old axis p(c) only where c and p(c) are in one tie group of either
  // frame, and a flipped sign only on an axis ambiguous in either frame; det = +1.
  const auto te = ties(example.frame.variances), tt = ties(target.variances);
  const auto group_link = [&](int a) {
    return te[static_cast<std::size_t>(a)] || tt[static_cast<std::size_t>(a)];
  };
  std::array<int, 3> group{0, 0, 0};
  for (int a = 1; a < 3; ++a)
    group[static_cast<std::size_t>(a)] = group_link(a - 1) ? group[a - 1] : a;
  const Eigen::Vector3i sign_free =
      (example.frame.ambiguous.array() + target.ambiguous.array() > 0).cast<int>();

  Oriented best{target, std::numeric_limits<double>::infinity()};
  PartFrame identity = target;
  fit_bounds(identity, target_points);
  const TargetSide side(identity, target_sample);
  std::array<int, 3> perm{0, 1, 2};
  do {  // permutations in lexicographic order, identity first
    bool ok = true;
    for (int c = 0; c < 3; ++c)
      ok = ok && group[static_cast<std::size_t>(c)] == group[static_cast<std::size_t>(perm[c])];
    if (!ok) continue;
    for (int signs = 0; signs < 8; ++signs) {
      Matrix3d r = Matrix3d::Zero();
      bool allowed = true;
      std::array<bool, 3> flip{};
      for (int c = 0; c < 3; ++c) {
        flip[static_cast<std::size_t>(c)] = (signs >> c) & 1;
        if (flip[static_cast<std::size_t>(c)] && !sign_free[c]) allowed = false;
        r(perm[static_cast<std::size_t>(c)], c) = flip[static_cast<std::size_t>(c)] ? -1.0 : 1.0;
      }
      if (!allowed || r.determinant() < 0.0) continue;
      report_progress(progress, 0.0, "transferring lights: alignment");
      PartFrame candidate = target;
      candidate.axes = target.axes * r;
      for (int c = 0; c < 3; ++c) {
        candidate.variances[c] = target.variances[perm[static_cast<std::size_t>(c)]];
        candidate.ambiguous[c] = target.ambiguous[perm[static_cast<std::size_t>(c)]];
      }
      fit_bounds(candidate, target_points);
      const double d = unit_chamfer(example, candidate, target_sample, side, perm, flip,
                                    std::min(bound, best.distance));
      if (d < best.distance) best = {candidate, d};
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

/// The example frame turned by theta (radians) in the plane of its axes i and j.
PartFrame turned(const PartFrame& f, int i, int j, double theta, const MatrixX3d& points) {
  PartFrame g = f;
  const double c = std::cos(theta), s = std::sin(theta);
  g.axes.col(i) = c * f.axes.col(i) + s * f.axes.col(j);
  g.axes.col(j) = -s * f.axes.col(i) + c * f.axes.col(j);
  fit_bounds(g, points);
  return g;
}

/// Golden-section search of a unimodal cost over [a, b]: (argmin, min) after `steps` steps.
/// cost(x, bound) may return +infinity for a value it shows to be >= bound (the point it is
/// compared with): such a point loses its comparison as its exact value would.
template <class Cost>
std::pair<double, double> golden_section(const Cost& cost, double a, double b, int steps) {
  constexpr double kGolden = 0.6180339887498949;
  double x1 = b - kGolden * (b - a), x2 = a + kGolden * (b - a);
  double f1 = cost(x1, std::numeric_limits<double>::infinity()), f2 = cost(x2, f1);
  for (int it = 0; it < steps; ++it) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - kGolden * (b - a);
      f1 = cost(x1, f2);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + kGolden * (b - a);
      f2 = cost(x2, f1);
    }
  }
  return f1 < f2 ? std::make_pair(x1, f1) : std::make_pair(x2, f2);
}

}  // namespace

PartFrame align_frame(const PartFrame& example, const MatrixX3d& example_points,
                      const PartFrame& target, const MatrixX3d& target_points,
                      const ProgressCallback& progress) {
  check_points(example_points, "align frame");
  check_points(target_points, "align frame");
  if (example.ambiguous.isZero() && target.ambiguous.isZero()) return target;
  const ExampleSide side(example, subsample(example_points, kAlignSamples));
  return best_orientation(side, target, target_points, subsample(target_points, kAlignSamples),
                          std::numeric_limits<double>::infinity(), progress)
      .frame;
}

std::pair<PartFrame, PartFrame> align_frames(const PartFrame& example,
                                             const MatrixX3d& example_points,
                                             const PartFrame& target,
                                             const MatrixX3d& target_points) {
  check_points(example_points, "align frames");
  check_points(target_points, "align frames");
  const auto tied = ties(example.variances);
  if (!tied[0] && !tied[1])
    return {example, align_frame(example, example_points, target, target_points)};
  const MatrixX3d example_sample = subsample(example_points, kAlignSamples);
  const MatrixX3d target_sample = subsample(target_points, kAlignSamples);
  PartFrame best_example = example;
  Oriented best;
  for (int plane = 0; plane < 2; ++plane) {
    if (!tied[static_cast<std::size_t>(plane)]) continue;
    const int i = plane, j = plane + 1;
    PartFrame tied_example = example;
    tied_example.ambiguous[i] = tied_example.ambiguous[j] = 1;
    // Coarse: the turns over a quarter (the signed permutations cover the rest), unturned first.
    double best_theta = 0.0;
    Oriented plane_best;
    for (int k = 0; k < kTurnSteps; ++k) {
      const double theta = k * kTurnStep;
      const ExampleSide side(turned(tied_example, i, j, theta, example_points), example_sample);
      Oriented o =
          best_orientation(side, target, target_points, target_sample, plane_best.distance);
      if (o.distance < plane_best.distance) {
        plane_best = std::move(o);
        best_theta = theta;
      }
    }
    // Fine: the turn, then small turns about every axis (the stretch that split the tie also
    // tilts the other axes), each by golden-section search, the target's choice kept.
    const PartFrame target_choice = plane_best.frame;
    const MatrixX3d target_unit = to_unit_cube(target_choice, target_sample);
    const detail::NearestNeighbours target_tree(target_unit);
    PartFrame current = turned(tied_example, i, j, best_theta, example_points);
    double current_distance = plane_best.distance;
    const auto refine = [&](int p, int q, double half_width) {
      // The target's tree is fixed: its direction first, then the turned example's tree is
      // built only for a turn that may still win (see unit_chamfer for the bound).
      const auto cost = [&](double theta, double bound) {
        constexpr double kInfinity = std::numeric_limits<double>::infinity();
        const PartFrame frame = turned(current, p, q, theta, example_points);
        const MatrixX3d unit = to_unit_cube(frame, example_sample);
        const double stop = 2.0 * bound * (1.0 + 1e-9);
        const double b = target_tree.mean_distance(unit, stop);
        if (b >= stop) return kInfinity;
        const detail::NearestNeighbours example_tree(unit);
        const double a = example_tree.mean_distance(target_unit, stop - b);
        if (a >= stop - b) return kInfinity;
        return 0.5 * (a + b);
      };
      const auto [theta, d] = golden_section(cost, -half_width, half_width, kTurnRefinements);
      if (d < current_distance) {
        current = turned(current, p, q, theta, example_points);
        current_distance = d;
      }
    };
    refine(i, j, kTurnStep);
    for (int round = 0; round < kTiltRounds; ++round)
      for (const auto& [p, q] : {std::pair{0, 1}, std::pair{0, 2}, std::pair{1, 2}})
        refine(p, q, kTiltRange);
    if (current_distance < best.distance) {
      best = {target_choice, current_distance};
      best_example = current;
    }
  }
  return {best_example, best.frame};
}

}  // namespace light_transfer
