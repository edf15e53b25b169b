#include "surface_parameterization.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <stdexcept>

#include "detail/synth_voxel_lookup.h"

namespace light_transfer {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr long kMaxTexels = 1L << 26;
/// Angle bins (for the coverage test) are one voxel long at the layer's mean radius.  The
/// contour itself is built from the voxels' closest surface points, which lie on the surface, so
/// it does not zig-zag across the shell's thickness (which lengthens a round tower's unwrap by
/// ~50 %) and, unlike averaged bins, keeps a box's corners (bins lose ~5 % of the perimeter).
constexpr double kBinLength = 1.0;

/// Local frame coordinates (#N x 3) of world points (#N x 3).
MatrixX3d local_coordinates(const MatrixX3d& world, const PartFrame& frame) {
  MatrixX3d local(world.rows(), 3);
  for (Eigen::Index n = 0; n < world.rows(); ++n)
    local.row(n) =
        (frame.axes.transpose() * (world.row(n).transpose() - frame.centroid)).transpose();
  return local;
}

/// Local coordinates of the voxels' closest surface points, relative to the middle of their box
/// in the frame.  The surface points' extremes are where the surface is (a box's faces,
/// continuous), so a rigidly moved copy gets the same centre; the centroid of the voxels (or of
/// their surface points) is biased by the shell's thickness, 1 to 3 voxels depending on how each
/// wall falls on the lattice, by up to a voxel per wall, and differently after a rigid motion,
/// which shifted a rotated tower's rows by a voxel.
MatrixX3d surface_local_coordinates(const VoxelShell& shell, const PartFrame& frame) {
  const MatrixX3d& points =
      shell.closest_point.rows() == shell.centers.rows() ? shell.closest_point : shell.centers;
  MatrixX3d surface = local_coordinates(points, frame);
  const Vector3d centre =
      0.5 * (surface.colwise().minCoeff() + surface.colwise().maxCoeff()).transpose();
  surface.rowwise() -= centre.transpose();
  return surface;
}

/// The cylinder unwrap of the voxels in `use` around local axis a: per voxel row and u (texels),
/// per row perimeter (texels), and the mean angular coverage of the layers.
struct Unwrap {
  VectorXi row;
  VectorXd u;
  VectorXd depth;  ///< world units below the outermost surface point of the voxel's angle bin
  VectorXd perimeter;
  int rows = 0;
  double tmin = 0.0;      ///< local height of row 0's lower edge
  double coverage = 0.0;  ///< voxel-weighted share of occupied angle bins
  double closed = 0.0;    ///< voxel-weighted share of layers whose contour has no gap > 3 bins
};

/// How much of an unwrap to compute (the figures computed are the same in every mode).
enum class UnwrapMode {
  Full,
  /// What choose_parameterization tests: the coverage, then, when it reaches the minimum, the
  /// closed share (u, depth and perimeters are left unset).
  Trial,
  /// The tests of a Trial; a full unwrap when both reach their minimum.
  TrialThenFull,
};

/// `min_share`: a Trial or TrialThenFull unwrap stops once its coverage, or its closed share,
/// is known to be below it (the share is then left at an upper bound below min_share).
Unwrap unwrap_cylinder(const MatrixX3d& local, const std::vector<char>& use, int a, double h,
                       double bin_length, UnwrapMode mode = UnwrapMode::Full,
                       double min_share = 0.0) {
  const bool trial = mode == UnwrapMode::Trial;
  const bool coverage_first = mode != UnwrapMode::Full;
  const int n = static_cast<int>(local.rows());
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  Unwrap w;
  w.row = VectorXi::Constant(n, -1);
  if (!trial) {
    w.u = VectorXd::Zero(n);
    w.depth = VectorXd::Zero(n);
  }
  // Rows span the whole surface, caps included: which voxels at a wall's edge count as cap is a
  // matter of the lattice, the surface's extent is not.
  double tmin = std::numeric_limits<double>::infinity(), tmax = -tmin;
  bool any = false;
  for (int k = 0; k < n; ++k) {
    tmin = std::min(tmin, local(k, a));
    tmax = std::max(tmax, local(k, a));
    any |= use[k] != 0;
  }
  if (!any) return w;
  if (!(tmax >= tmin)) return w;
  w.tmin = tmin;
  w.rows = static_cast<int>(std::floor((tmax - tmin) / h)) + 1;
  // The layers' voxels as consecutive runs (counting sort by row; ascending within a row).
  std::vector<int> layer_start(static_cast<std::size_t>(w.rows) + 1, 0);
  for (int k = 0; k < n; ++k)
    if (use[k]) {
      const int r = std::min(w.rows - 1, static_cast<int>(std::floor((local(k, a) - tmin) / h)));
      w.row[k] = r;
      ++layer_start[static_cast<std::size_t>(r) + 1];
    }
  for (int r = 0; r < w.rows; ++r) layer_start[r + 1] += layer_start[r];
  std::vector<int> voxels(static_cast<std::size_t>(layer_start.back()));
  {
    std::vector<int> fill(layer_start.begin(), layer_start.end() - 1);
    for (int k = 0; k < n; ++k)
      if (use[k]) voxels[static_cast<std::size_t>(fill[w.row[k]]++)] = k;
  }
  // Angle around the axis and distance from it of each layer voxel's surface point, in the
  // order of `voxels`.
  std::vector<double> phi_all(voxels.size()), rad_all(voxels.size());
  for (std::size_t q = 0; q < voxels.size(); ++q) {
    const int k = voxels[q];
    phi_all[q] = std::atan2(local(k, c), local(k, b));
    rad_all[q] = std::hypot(local(k, b), local(k, c));
  }
  // Angle bins at most one voxel long on the outermost surface, and per bin the layer point
  // farthest from the axis.
  std::vector<int> outer;
  auto bin_of = [&](double p, int bins) {
    return std::clamp(static_cast<int>((p + kPi) / (2 * kPi) * bins), 0, bins - 1);
  };
  auto outer_points = [&](int r) {
    const int begin = layer_start[r], end = layer_start[r + 1];
    double r_max = 0.0;
    for (int q = begin; q < end; ++q) r_max = std::max(r_max, rad_all[q]);
    const int bins =
        std::clamp(static_cast<int>(std::ceil(2 * kPi * r_max / bin_length)), 8, 1 << 16);
    outer.assign(static_cast<std::size_t>(bins), -1);
    for (int q = begin; q < end; ++q) {
      const int bin = bin_of(phi_all[q], bins);
      const int o = outer[bin];
      if (o < 0 || rad_all[q] > rad_all[o] || (rad_all[q] == rad_all[o] && voxels[q] < voxels[o]))
        outer[bin] = q;
    }
    return bins;
  };
  // Coverage on coarser bins (about two voxels long) so voxel discreteness leaves no gaps.
  auto layer_coverage = [&](int r, int bins) {
    const int coarse = std::max(4, bins / 2);
    std::vector<char> hit(coarse, 0);
    for (int bin = 0; bin < bins; ++bin)
      if (outer[bin] >= 0) hit[static_cast<long>(bin) * coarse / bins] = 1;
    return double(std::count(hit.begin(), hit.end(), 1)) / coarse *
           (layer_start[r + 1] - layer_start[r]);
  };
  double coverage_sum = 0.0, closed_sum = 0.0;
  long coverage_weight = 0;
  if (coverage_first) {  // a trial that fails the coverage needs no contour
    for (int r = 0; r < w.rows; ++r) {
      if (layer_start[r + 1] == layer_start[r]) continue;
      coverage_sum += layer_coverage(r, outer_points(r));
      coverage_weight += layer_start[r + 1] - layer_start[r];
    }
    w.coverage = coverage_weight ? coverage_sum / coverage_weight : 0.0;
    if (w.coverage < min_share) return w;
  }
  if (!trial) w.perimeter = VectorXd::Zero(w.rows);
  // The contours: per layer, its surface points ordered by angle (ties by voxel index), leaving
  // out those more than 1.5 h inside the outermost point of their angle bin.  Surface points on
  // a flat wall are collinear, so the arc length is the wall's length, corners included; inner
  // walls, parapets' backs and interiors (same angle, smaller radius) do not zig-zag it, and take
  // the u of the facade at their angle.
  std::vector<int> contour;  // layer after layer, rows of `voxels`
  std::vector<int> contour_start(static_cast<std::size_t>(w.rows) + 1, 0);
  long unseen = coverage_weight;  // voxels of the layers not yet tested for a closed contour
  for (int r = 0; r < w.rows; ++r) {
    const int begin = layer_start[r], end = layer_start[r + 1];
    contour_start[r] = static_cast<int>(contour.size());
    if (begin == end) continue;
    const int bins = outer_points(r);
    if (!coverage_first) {
      coverage_sum += layer_coverage(r, bins);
      coverage_weight += end - begin;
    }
    const auto first = static_cast<std::ptrdiff_t>(contour.size());
    for (int q = begin; q < end; ++q)
      if (rad_all[q] >= rad_all[outer[bin_of(phi_all[q], bins)]] - 1.5 * h) contour.push_back(q);
    std::sort(contour.begin() + first, contour.end(), [&](int x, int y) {
      return phi_all[x] < phi_all[y] || (phi_all[x] == phi_all[y] && voxels[x] < voxels[y]);
    });
    auto at = [&](std::ptrdiff_t i) {
      const int k = voxels[static_cast<std::size_t>(contour[static_cast<std::size_t>(i)])];
      return Eigen::Vector2d(local(k, b), local(k, c));
    };
    const auto last = static_cast<std::ptrdiff_t>(contour.size()) - 1;
    double max_gap = (at(first) - at(last)).norm();  // the closing chord
    for (std::ptrdiff_t i = first + 1; i <= last; ++i)
      max_gap = std::max(max_gap, (at(i) - at(i - 1)).norm());
    if (max_gap <= 3.0 * h) closed_sum += end - begin;
    // A trial stops once even closing every layer left would not reach min_share (the sums
    // are whole numbers, exact in double).
    unseen -= end - begin;
    if (coverage_first &&
        (closed_sum + static_cast<double>(unseen)) / coverage_weight < min_share) {
      w.closed = (closed_sum + static_cast<double>(unseen)) / coverage_weight;
      return w;
    }
  }
  contour_start[static_cast<std::size_t>(w.rows)] = static_cast<int>(contour.size());
  if (!coverage_first) w.coverage = coverage_weight ? coverage_sum / coverage_weight : 0.0;
  w.closed = coverage_weight ? closed_sum / coverage_weight : 0.0;
  if (trial || (coverage_first && w.closed < min_share)) return w;
  std::vector<Eigen::Vector2d> pts;
  std::vector<double> ang, s;
  for (int r = 0; r < w.rows; ++r) {
    const int begin = layer_start[r], end = layer_start[r + 1];
    if (begin == end) continue;
    const int bins = outer_points(r);
    pts.clear();
    ang.clear();
    for (int i = contour_start[r]; i < contour_start[r + 1]; ++i) {
      const int q = contour[static_cast<std::size_t>(i)];
      pts.emplace_back(local(voxels[q], b), local(voxels[q], c));
      ang.push_back(phi_all[q]);
    }
    s.assign(pts.size(), 0.0);
    for (std::size_t q = 1; q < pts.size(); ++q) s[q] = s[q - 1] + (pts[q] - pts[q - 1]).norm();
    const double chord = (pts.front() - pts.back()).norm();
    const double perimeter = std::max(s.back() + chord, h);
    const double gap = ang.front() + 2 * kPi - ang.back();  // angle spanned by the closing chord
    auto arc_at = [&](double p) {
      if (pts.size() == 1 || p < ang.front() || p >= ang.back()) {
        const double from = p >= ang.back() ? p - ang.back() : p + 2 * kPi - ang.back();
        return s.back() + (gap > 0 ? std::clamp(from / gap, 0.0, 1.0) : 0.0) * chord;
      }
      const std::size_t q = std::upper_bound(ang.begin(), ang.end(), p) - ang.begin();  // >= 1
      const double span = ang[q] - ang[q - 1];
      const double f = span > 0 ? (p - ang[q - 1]) / span : 0.0;
      return s[q - 1] + f * (s[q] - s[q - 1]);
    };
    const double anchor = arc_at(kPi);  // u = 0 at angle -pi (= pi)
    for (int q = begin; q < end; ++q) {
      double u = arc_at(phi_all[q]) - anchor;
      if (!(std::abs(u) < perimeter)) u = std::fmod(u, perimeter);  // = u when |u| < perimeter
      if (u < 0) u += perimeter;
      w.u[voxels[q]] = u / h;
      w.depth[voxels[q]] = rad_all[outer[bin_of(phi_all[q], bins)]] - rad_all[q];
    }
    w.perimeter[r] = perimeter / h;
  }
  return w;
}

void check_shell(const VoxelShell& shell, const char* what) {
  if (shell.centers.rows() == 0)
    throw std::invalid_argument(std::string(what) + ": the voxel shell is empty");
  if (!(shell.voxel_size > 0.0) || !std::isfinite(shell.voxel_size))
    throw std::invalid_argument(std::string(what) + ": the voxel size must be > 0");
  if (shell.normal.rows() != shell.centers.rows())
    throw std::invalid_argument(std::string(what) + ": the shell needs one normal per voxel");
}

}  // namespace

namespace {

/// parameterize_shell on the shell's surface_local_coordinates, its parameters checked; a
/// Cylinder's unwrap is `unwrap` when given (unwrap_cylinder of the same voxels and axis).
TexelGrid grid_of(const VoxelShell& shell, const PartFrame& frame,
                  const ParameterizationParameters& params, const MatrixX3d& surface,
                  const Unwrap* unwrap) {
  const double h = shell.voxel_size;
  const int n = static_cast<int>(shell.centers.rows());
  TexelGrid g;
  g.kind = params.kind;
  g.axis = params.axis;
  g.texel_size = h;
  g.uv = Eigen::MatrixX2d::Zero(n, 2);
  g.voxel_texel = VectorXi::Constant(n, -1);
  g.depth = VectorXd::Zero(n);
  std::vector<char> use(n, 1);
  if (params.kind == ParameterizationKind::Plane) {
    const int p = params.axis == 0 ? 1 : 0, q = params.axis == 2 ? 1 : 2;
    // The voxels' closest surface points, projected: continuous, on the surface.
    const double vmin = surface.col(p).minCoeff(), umin = surface.col(q).minCoeff();
    g.rows = static_cast<int>(std::floor((surface.col(p).maxCoeff() - vmin) / h)) + 1;
    g.cols = static_cast<int>(std::floor((surface.col(q).maxCoeff() - umin) / h)) + 1;
    for (int k = 0; k < n; ++k)
      g.uv.row(k) << (surface(k, q) - umin) / h, (surface(k, p) - vmin) / h;
    g.surface_uv = g.uv;
    g.origin = Eigen::Vector2d(umin, vmin);
  } else {
    const Vector3d axis = frame.axes.col(params.axis);
    for (int k = 0; k < n; ++k)
      use[k] = std::abs(shell.normal.row(k).dot(axis.transpose())) < params.cap_cosine ||
               params.cap_cosine >= 1.0;
    if (std::find(use.begin(), use.end(), 1) == use.end()) std::fill(use.begin(), use.end(), 1);
    Unwrap own;
    if (!unwrap) own = unwrap_cylinder(surface, use, params.axis, h, kBinLength * h);
    const Unwrap& w = unwrap ? *unwrap : own;
    g.rows = w.rows;
    g.cols = std::max(1, static_cast<int>(std::ceil(w.perimeter.maxCoeff() - 1e-9)));
    g.row_perimeter = w.perimeter;
    g.angular_coverage = w.coverage;
    g.origin = Eigen::Vector2d(0.0, w.tmin);
    g.surface_uv = Eigen::MatrixX2d::Zero(n, 2);
    for (int k = 0; k < n; ++k)
      if (use[k]) {
        g.uv.row(k) << w.u[k], w.row[k] + 0.5;
        g.surface_uv.row(k) << w.u[k], (surface(k, params.axis) - w.tmin) / h;
        g.depth[k] = w.depth[k];
      }
  }
  if (static_cast<long>(g.rows) * g.cols > kMaxTexels)
    throw std::invalid_argument("parameterize: the texel grid would exceed 2^26 texels");
  std::vector<int> counts(static_cast<std::size_t>(g.rows) * g.cols + 1, 0);
  for (int k = 0; k < n; ++k) {
    if (!use[k]) continue;
    const int col = std::clamp(static_cast<int>(std::floor(g.uv(k, 0))), 0, g.cols - 1);
    const int row = std::clamp(static_cast<int>(std::floor(g.uv(k, 1))), 0, g.rows - 1);
    g.voxel_texel[k] = row * g.cols + col;
    ++counts[g.voxel_texel[k] + 1];
  }
  std::partial_sum(counts.begin(), counts.end(), counts.begin());
  g.texel_start = counts;
  g.texel_voxels.assign(counts.back(), 0);
  std::vector<int> fill(counts.begin(), counts.end() - 1);
  for (int k = 0; k < n; ++k)
    if (g.voxel_texel[k] >= 0) g.texel_voxels[fill[g.voxel_texel[k]]++] = k;
  return g;
}

/// choose_parameterization on the shell's surface_local_coordinates; when `chosen_unwrap` is
/// given and a Cylinder is chosen, it receives that Cylinder's full unwrap.
ParameterizationParameters choose_on(const VoxelShell& shell, const PartFrame& frame,
                                     const MatrixX3d& points, const MatrixX3d& surface,
                                     Unwrap* chosen_unwrap) {
  const double h = shell.voxel_size;
  const int n = static_cast<int>(shell.centers.rows());
  ParameterizationParameters plane;
  plane.kind = ParameterizationKind::Plane;
  plane.axis = 2;
  // The surface's own thickness (closest points), not the voxels', so the rule does not depend
  // on the resolution.
  const double thickness = surface.col(2).maxCoeff() - surface.col(2).minCoeff();
  const double v1 = std::max(frame.variances[1], 0.0), v2 = std::max(frame.variances[2], 0.0);
  if (thickness <= 1.5 * h || (v1 > 0 && std::sqrt(v2 / v1) < 0.25)) return plane;

  std::vector<int> attach;
  if (points.rows() > 0) {
    const detail::SynthVoxelLookup lookup(shell);
    for (Eigen::Index k = 0; k < points.rows(); ++k)
      attach.push_back(lookup.nearest(points.row(k).transpose()));
  } else {
    attach.resize(n);
    std::iota(attach.begin(), attach.end(), 0);
  }
  ParameterizationParameters best = plane;
  long best_side = -1;
  for (int a = 0; a < 3; ++a) {
    ParameterizationParameters p;
    p.kind = ParameterizationKind::Cylinder;
    p.axis = a;
    const Vector3d axis = frame.axes.col(a);
    std::vector<char> use(n);
    for (int k = 0; k < n; ++k)
      use[k] = std::abs(shell.normal.row(k).dot(axis.transpose())) < p.cap_cosine;
    if (std::find(use.begin(), use.end(), 1) == use.end()) continue;
    Unwrap w = unwrap_cylinder(surface, use, a, h, kBinLength * h,
                               chosen_unwrap ? UnwrapMode::TrialThenFull : UnwrapMode::Trial, 0.75);
    if (w.coverage < 0.75 || w.closed < 0.75) continue;
    long side = 0;
    for (int k : attach) side += use[k] ? 1 : 0;
    if (side > best_side) {
      best_side = side;
      best = p;
      if (chosen_unwrap) *chosen_unwrap = std::move(w);
    }
  }
  return best;
}

void check_params(const ParameterizationParameters& params) {
  if (params.axis < 0 || params.axis > 2)
    throw std::invalid_argument("parameterize: axis must be 0, 1 or 2");
  if (!(params.cap_cosine > 0.0 && params.cap_cosine <= 1.0))
    throw std::invalid_argument("parameterize: cap_cosine must be in (0, 1]");
}

}  // namespace

TexelGrid parameterize_shell(const VoxelShell& shell, const PartFrame& frame,
                             const ParameterizationParameters& params) {
  check_shell(shell, "parameterize");
  check_params(params);
  return grid_of(shell, frame, params, surface_local_coordinates(shell, frame), nullptr);
}

ParameterizationParameters choose_parameterization(const VoxelShell& shell, const PartFrame& frame,
                                                   const MatrixX3d& points) {
  check_shell(shell, "parameterize");
  return choose_on(shell, frame, points, surface_local_coordinates(shell, frame), nullptr);
}

TexelGrid parameterize_chosen(const VoxelShell& shell, const PartFrame& frame,
                              const MatrixX3d& points, ParameterizationParameters* chosen) {
  check_shell(shell, "parameterize");
  const MatrixX3d surface = surface_local_coordinates(shell, frame);
  Unwrap unwrap;
  const ParameterizationParameters params = choose_on(shell, frame, points, surface, &unwrap);
  if (chosen) *chosen = params;
  return grid_of(shell, frame, params, surface,
                 params.kind == ParameterizationKind::Cylinder ? &unwrap : nullptr);
}

}  // namespace light_transfer
