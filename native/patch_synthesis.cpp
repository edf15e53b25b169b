#include "patch_synthesis.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "detail/cancel_flag.h"
#include "detail/synth_voxel_lookup.h"
#include "run_budgets.h"

namespace light_transfer {

namespace {

void check_params(const SynthesisParameters& p) {
  if (p.block_size < 0 || p.block_size > 1024)
    throw std::invalid_argument("synthesis: block_size must be 0 (automatic) or in [2, 1024]");
  if (p.block_size == 1) throw std::invalid_argument("synthesis: block_size must be >= 2");
  if (!(p.overlap > 0.0 && p.overlap <= 0.5))
    throw std::invalid_argument("synthesis: overlap must be in (0, 0.5]");
  if (!(p.tolerance >= 0.0 && p.tolerance <= 10.0))
    throw std::invalid_argument("synthesis: tolerance must be in [0, 10]");
  if (!(p.threshold > 0.0 && p.threshold < 1.0))
    throw std::invalid_argument("synthesis: threshold must be in (0, 1)");
  if (!(p.footprint_sigma >= 0.3 && p.footprint_sigma <= 4.0))
    throw std::invalid_argument("synthesis: footprint_sigma must be in [0.3, 4]");
  if (!(p.align_weight >= 0.0 && p.align_weight <= 1.0))
    throw std::invalid_argument("synthesis: align_weight must be in [0, 1]");
  if (!(p.nms_distance >= 0.0 && p.nms_distance <= 64.0))
    throw std::invalid_argument("synthesis: nms_distance must be in [0, 64]");
}

void check_shell(const VoxelShell& s, const char* which) {
  const auto n = s.centers.rows();
  if (n == 0)
    throw std::invalid_argument(std::string("synthesis: the ") + which + " shell is empty");
  if (s.ijk.rows() != n || s.normal.rows() != n || s.closest_point.rows() != n)
    throw std::invalid_argument(std::string("synthesis: the ") + which +
                                " shell's arrays must have one row per voxel");
  if (!(s.voxel_size > 0.0) || !std::isfinite(s.voxel_size))
    throw std::invalid_argument(std::string("synthesis: the ") + which +
                                " shell's voxel size must be > 0");
}

/// The texels on the surface: those with voxels, plus the holes between them (an invalid texel
/// with valid texels within 2 on both sides along its row or along its column).  A rotated
/// copy's voxels sit unevenly on the surface, so their (u, v) skip a texel here and there
/// (5.5 % of a rotated tower's wall texels); a light quilted onto such a hole was lost.
MaskU8 surface_mask(const TexelGrid& g) {
  MaskU8 m = MaskU8::Zero(g.rows, g.cols);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) m(r, c) = g.valid(r, c) ? 1 : 0;
  MaskU8 out = m;
  constexpr int kReach = 2;
  // A cylinder's columns wrap: the seam column, which a row's perimeter covers only in part
  // (the grid is ceil(perimeter) wide), is a hole between the row's last and first texels.
  const bool wrap = g.kind == ParameterizationKind::Cylinder && g.cols > 2 * kReach;
  auto any = [&](int r, int c, int dr, int dc) {
    for (int s = 1; s <= kReach; ++s) {
      int x = c + s * dc;
      if (wrap) x = (x % g.cols + g.cols) % g.cols;
      if (g.valid(r + s * dr, x)) return true;
    }
    return false;
  };
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      if (!m(r, c) &&
          ((any(r, c, 0, -1) && any(r, c, 0, 1)) || (any(r, c, -1, 0) && any(r, c, 1, 0))))
        out(r, c) = 1;
  return out;
}

/// Shortest u difference on a cylinder grid (period = the row's perimeter), plain on a plane.
double du_wrapped(const TexelGrid& g, double du, int row) {
  if (g.kind != ParameterizationKind::Cylinder || row < 0 || row >= g.row_perimeter.size())
    return du;
  const double p = g.row_perimeter[row];
  if (p <= 0) return du;
  if (!(std::abs(du) < p)) du = std::fmod(du, p);  // fmod(du, p) = du exactly when |du| < p
  if (du > 0.5 * p) du -= p;
  if (du < -0.5 * p) du += p;
  return du;
}

/// Mean unit normal per texel in the part's frame (zero on invalid texels).
std::vector<Eigen::Vector3f> texel_normals(const TexelGrid& g, const VoxelShell& shell,
                                           const PartFrame& frame) {
  std::vector<Eigen::Vector3f> out(static_cast<std::size_t>(g.rows) * g.cols,
                                   Eigen::Vector3f::Zero());
  for (int t = 0; t < g.rows * g.cols; ++t) {
    Vector3d sum = Vector3d::Zero();
    for (int q = g.texel_start[t]; q < g.texel_start[t + 1]; ++q)
      sum += frame.axes.transpose() * shell.normal.row(g.texel_voxels[q]).transpose();
    if (sum.norm() > 0) out[t] = sum.normalized().cast<float>();
  }
  return out;
}

/// A grid's rows run along world up when its row axis lies within 25 degrees of it.
constexpr double kCos25 = 0.90630778703664996;

/// The frame axis a grid's rows (v) run along: a Cylinder's axis, a Plane's smaller other axis.
int row_axis(const TexelGrid& g) {
  if (g.kind == ParameterizationKind::Cylinder) return g.axis;
  return g.axis == 0 ? 1 : 0;
}

/// The continuous row (v) of a building's base on its grid, where the grid's rows run within
/// 25 degrees of world up (+Z or -Z): the surface_uv v of the voxel whose closest surface point is
/// lowest (the first such voxel); std::nullopt otherwise.
std::optional<double> base_row(const TexelGrid& g, const VoxelShell& shell,
                               const PartFrame& frame) {
  if (std::abs(frame.axes.col(row_axis(g)).dot(kFacadeUp)) < kCos25 || g.surface_uv.rows() == 0)
    return std::nullopt;
  Eigen::Index low = 0;
  (shell.closest_point * kFacadeUp).minCoeff(&low);
  return g.surface_uv(low, 1);
}

/// The target frame turned to stand as the example's does: where the example's grid rows run
/// along world up (SynthesisExample::base_row) and the target frame's row axis lies within 25
/// degrees of world up but points the other way (a round tower's axis, whose sign its shape
/// leaves open), the frame turned 180 degrees about its larger other axis, so that a quilt of
/// an example building's floors is not laid upside down; else the frame as given.
PartFrame upright_like_example(const SynthesisExample& ex, const PartFrame& f) {
  const int a = row_axis(ex.grid);
  if (!ex.base_row || std::abs(f.axes.col(a).dot(kFacadeUp)) < kCos25 ||
      (f.axes.col(a).dot(kFacadeUp) > 0) == (ex.frame.axes.col(a).dot(kFacadeUp) > 0))
    return f;
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  const int flip = f.variances[b] >= f.variances[c] ? c : b;
  PartFrame out = f;
  for (int k : {a, flip}) {
    out.axes.col(k) = -f.axes.col(k);
    out.lo[k] = -f.hi[k];
    out.hi[k] = -f.lo[k];
  }
  return out;
}

/// The texel offset (dr, dc) that registers the target grid onto the example's: target texel
/// (r, c) <-> example texel (r + dr, c + dc) (dc modulo the example's width on a cylinder).  The
/// base offset makes the two grids' frame-local coordinates agree (the PCA alignment), or, given
/// rows_from_base, takes that row offset (a building's floors count from its base); around it,
/// +-3 rows and +-4 columns are searched for the smallest mean squared difference of the texels'
/// frame normals, so a wall's corners meet the example's when the frames' centroids differ a
/// little; the smallest deviation from the base among shifts within 5 % of the best wins (walls
/// without features keep the base).
Eigen::Vector2i register_grids(const TexelGrid& eg, const std::vector<Eigen::Vector3f>& en,
                               const TexelGrid& tg, const std::vector<Eigen::Vector3f>& tn,
                               std::optional<int> rows_from_base = std::nullopt) {
  const bool cylinder = eg.kind == ParameterizationKind::Cylinder;
  const double h = eg.texel_size;
  const int base_r = rows_from_base
                         ? *rows_from_base
                         : static_cast<int>(std::lround((tg.origin.y() - eg.origin.y()) / h));
  const int base_c =
      cylinder ? 0 : static_cast<int>(std::lround((tg.origin.x() - eg.origin.x()) / h));
  constexpr int kRows = 3, kCols = 4;
  const int row_step = std::max(1, tg.rows / 64);
  long valid_target = 0;
  for (const Eigen::Vector3f& v : tn) valid_target += v.squaredNorm() > 0 ? 1 : 0;
  // The sampled target rows' valid texels in raster order (each shift sums over them in that
  // order), and which example texels are valid.
  struct Texel {
    int c;
    Eigen::Vector3f a;
  };
  std::vector<Texel> texels;
  std::vector<int> row_of, row_begin;  // per sampled row with texels: its row, its first texel
  for (int r = 0; r < tg.rows; r += row_step) {
    const std::size_t before = texels.size();
    for (int c = 0; c < tg.cols; ++c) {
      const Eigen::Vector3f& a = tn[static_cast<std::size_t>(r) * tg.cols + c];
      if (a.squaredNorm() != 0) texels.push_back({c, a});
    }
    if (texels.size() > before) {
      row_of.push_back(r);
      row_begin.push_back(static_cast<int>(before));
    }
  }
  row_begin.push_back(static_cast<int>(texels.size()));
  std::vector<char> example_valid(en.size());
  for (std::size_t t = 0; t < en.size(); ++t) example_valid[t] = en[t].squaredNorm() != 0;
  struct Trial {
    double cost;
    int shift, dr, dc;
  };
  std::vector<Trial> trials;
  for (int dr = base_r - kRows; dr <= base_r + kRows; ++dr)
    for (int dc = base_c - kCols; dc <= base_c + kCols; ++dc) {
      double sum = 0;
      long n = 0;
      for (std::size_t row = 0; row < row_of.size(); ++row) {
        const int er = row_of[row] + dr;
        if (er < 0 || er >= eg.rows) continue;
        const std::size_t example_row = static_cast<std::size_t>(er) * eg.cols;
        for (int q = row_begin[row]; q < row_begin[row + 1]; ++q) {
          int ec = texels[static_cast<std::size_t>(q)].c + dc;
          if (cylinder && (ec < 0 || ec >= eg.cols)) ec = ((ec % eg.cols) + eg.cols) % eg.cols;
          if (ec < 0 || ec >= eg.cols) continue;
          if (!example_valid[example_row + ec]) continue;
          sum += (texels[static_cast<std::size_t>(q)].a - en[example_row + ec]).squaredNorm();
          ++n;
        }
      }
      if (n == 0 || n < valid_target / (4 * row_step)) continue;
      trials.push_back({sum / n, std::abs(dr - base_r) + std::abs(dc - base_c), dr, dc});
    }
  if (trials.empty()) return Eigen::Vector2i(base_r, base_c);
  double best = std::numeric_limits<double>::infinity();
  for (const Trial& t : trials) best = std::min(best, t.cost);
  const Trial* pick = nullptr;
  for (const Trial& t : trials)
    if (t.cost <= best * 1.05 + 1e-6 && (!pick || t.shift < pick->shift)) pick = &t;
  return Eigen::Vector2i(pick->dr, pick->dc);
}

/// World unit directions in which u and v grow on the surface at voxel k's closest point (the
/// grid's local chart, tangent to the surface): a Plane's two in-plane frame axes; a Cylinder's
/// direction of growing angle around its axis (u, arc length of the contour) and its axis (v).
/// Zero vectors where the chart degenerates (a normal along the direction).
std::pair<Vector3d, Vector3d> chart_axes(const TexelGrid& g, const VoxelShell& shell,
                                         const PartFrame& frame, int k) {
  const Vector3d n = shell.normal.row(k).transpose();
  Vector3d tu, tv;
  if (g.kind == ParameterizationKind::Plane) {
    const int p = g.axis == 0 ? 1 : 0, q = g.axis == 2 ? 1 : 2;
    tu = frame.axes.col(q);
    tv = frame.axes.col(p);
  } else {
    const int a = g.axis, b = (a + 1) % 3, c = (a + 2) % 3;
    const Vector3d local =
        frame.axes.transpose() * (shell.closest_point.row(k).transpose() - frame.centroid);
    Vector3d radial = Vector3d::Zero();
    radial[b] = local[b];
    radial[c] = local[c];
    tu = frame.axes * Vector3d::Unit(a).cross(radial);  // e_a x e_b = e_c: growing angle
    tv = frame.axes.col(a);
  }
  auto tangent = [&](Vector3d t) -> Vector3d {
    t -= t.dot(n) * n;
    const double len = t.norm();
    return len > 0.3 ? Vector3d(t / len) : Vector3d::Zero();
  };
  return {tangent(tu), tangent(tv)};
}

}  // namespace

namespace {

/// The texture half of prepare_synthesis_example (parameterisation, painted light texture);
/// its caller has checked the parameters, the shell and the lights.
SynthesisExample prepare_texture_example(const VoxelShell& example_shell,
                                         const PartFrame& example_frame,
                                         const MatrixX3d& example_lights,
                                         const SynthesisParameters& params,
                                         const ProgressCallback& progress) {
  report_progress(progress, 0.0, "synthesis: parameterisation");

  SynthesisExample rep;
  rep.grid =
      parameterize_chosen(example_shell, example_frame, example_lights, &rep.parameterization);
  rep.frame = example_frame;
  const TexelGrid& eg = rep.grid;
  report_progress(progress, 0.1, "synthesis: light texture");

  // Texel position of each light: mean (u, v) of the usable voxels within 1.5 h whose normal is
  // within 25 degrees of the nearest one's, relative to the nearest so that a cylinder's seam
  // does not split the mean.
  const double he = example_shell.voxel_size;
  const detail::SynthVoxelLookup example_lookup(example_shell);
  const int k_lights = static_cast<int>(example_lights.rows());
  std::vector<Eigen::Vector2d> light_uv;
  std::vector<int> light_index;
  std::vector<Vector3d>& light_normal = rep.light_normal;
  std::vector<double>& light_depth = rep.light_depth;
  light_normal.assign(k_lights, Vector3d::Zero());
  light_depth.assign(k_lights, 0.0);
  std::vector<int> light_ref;  // per painted light, its nearest usable voxel
  detail::CancelFlag cancel(progress, "synthesis: light texture", 0.1, 1.0);
  for (int l = 0; l < k_lights; ++l) {
    if ((l & 255) == 0) cancel.tick(0.5 * l / k_lights);
    const Vector3d p = example_lights.row(l).transpose();
    std::vector<int> near = example_lookup.within(p, 1.5 * he);
    int ref = -1;
    double ref_d = std::numeric_limits<double>::infinity();
    for (int k : near) {
      if (eg.voxel_texel[k] < 0) continue;
      const double d = (example_shell.centers.row(k).transpose() - p).norm();
      if (d < ref_d) {
        ref_d = d;
        ref = k;
      }
    }
    if (ref < 0) {
      const int k = example_lookup.nearest(p);
      if (eg.voxel_texel[k] < 0) continue;  // on a cap of a tower unwrap
      ref = k;
      near = {k};
    }
    const int ref_row = static_cast<int>(std::floor(eg.uv(ref, 1)));
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int count = 0;
    for (int k : near) {
      // Only voxels of the same face: across a corner they belong to another wall's columns.
      if (eg.voxel_texel[k] < 0 ||
          example_shell.normal.row(k).dot(example_shell.normal.row(ref)) < 0.9)
        continue;
      sum.x() += eg.uv(ref, 0) + du_wrapped(eg, eg.uv(k, 0) - eg.uv(ref, 0), ref_row);
      sum.y() += eg.uv(k, 1);
      ++count;
    }
    Eigen::Vector2d uv = sum / count;
    // Where the neighbourhood straddles a step of the surface (a ledge), its mean can leave the
    // light's own surface: keep the nearest voxel's position then.
    if ((uv - eg.uv.row(ref).transpose()).norm() > 1.0) uv = eg.uv.row(ref).transpose();
    // On the surface's own chart: the nearest voxel's surface point's continuous (u, v) plus the
    // light's tangential offset from it, so the texel position does not depend on how the
    // voxels sit on the lattice (a rotated copy puts its voxels elsewhere on the surface).
    {
      const auto [tu, tv] = chart_axes(eg, example_shell, example_frame, ref);
      const Vector3d d = p - example_shell.closest_point.row(ref).transpose();
      const Eigen::Vector2d chart =
          eg.surface_uv.row(ref).transpose() + Eigen::Vector2d(tu.dot(d), tv.dot(d)) / he;
      if (tu.squaredNorm() > 0 && tv.squaredNorm() > 0 &&
          (chart - eg.uv.row(ref).transpose()).norm() <= 1.5)
        uv = chart;
    }
    if (eg.kind == ParameterizationKind::Cylinder && ref_row < eg.row_perimeter.size() &&
        eg.row_perimeter[ref_row] > 0) {
      const double per = eg.row_perimeter[ref_row];
      uv.x() = std::fmod(uv.x(), per);
      if (uv.x() < 0) uv.x() += per;
      // At the seam (u = 0 = perimeter) the texel the light paints must exist: a light at
      // u = per - 0.03 rounds into the column past the row's last voxel, where u = -0.03 paints
      // column 0 (footprints do not wrap).
      auto texel_ok = [&](double u) {
        return eg.valid(std::clamp(static_cast<int>(std::lround(uv.y() - 0.5)), 0, eg.rows - 1),
                        std::clamp(static_cast<int>(std::lround(u - 0.5)), 0, eg.cols - 1));
      };
      if (!texel_ok(uv.x())) {
        if (texel_ok(uv.x() - per))
          uv.x() -= per;
        else if (texel_ok(uv.x() + per))
          uv.x() += per;
      }
    }
    light_uv.push_back(uv);
    light_index.push_back(l);
    light_normal[l] = example_frame.axes.transpose() * example_shell.normal.row(ref).transpose();
    light_depth[l] = eg.depth[ref];
    light_ref.push_back(ref);
  }
  rep.lights_painted = static_cast<int>(light_uv.size());
  if (light_uv.empty())
    throw std::invalid_argument(
        "synthesis: no example light lies on the parameterised surface (all on caps)");

  // Nearest-neighbour spacing in texels.
  // Each light's candidates in order of their v distance, up to the nearest found so far
  // (hypot(du, dv) >= |dv|): the minimum of the distances to all the others.
  std::vector<double> nn(light_uv.size(), std::numeric_limits<double>::infinity());
  std::vector<std::size_t> by_v(light_uv.size());
  std::iota(by_v.begin(), by_v.end(), std::size_t{0});
  std::sort(by_v.begin(), by_v.end(), [&](std::size_t x, std::size_t y) {
    return light_uv[x].y() < light_uv[y].y() || (light_uv[x].y() == light_uv[y].y() && x < y);
  });
  for (std::size_t i = 0; i < by_v.size(); ++i) {
    const std::size_t a = by_v[i];
    const int row = static_cast<int>(std::floor(light_uv[a].y()));
    auto visit = [&](std::size_t j) {
      const std::size_t b = by_v[j];
      const double dv = light_uv[b].y() - light_uv[a].y();
      if (std::abs(dv) >= nn[a]) return false;
      const double du = du_wrapped(eg, light_uv[b].x() - light_uv[a].x(), row);
      nn[a] = std::min(nn[a], std::hypot(du, dv));
      return true;
    };
    for (std::size_t j = i + 1; j < by_v.size() && visit(j); ++j) {
    }
    for (std::size_t j = i; j-- > 0 && visit(j);) {
    }
  }
  std::vector<double> finite_nn;
  for (double d : nn)
    if (std::isfinite(d)) finite_nn.push_back(d);
  std::sort(finite_nn.begin(), finite_nn.end());
  rep.median_spacing = finite_nn.empty() ? 0.0 : finite_nn[finite_nn.size() / 2];
  rep.spacing_q10 = finite_nn.empty() ? 0.0 : finite_nn[finite_nn.size() / 10];

  // Paint the light texture: Gaussian footprints (max-combined) for the matching, and each
  // light's index at its own texel only (its "impulse"), carried by the label channel, so that a
  // quilted light is one labelled texel even where footprints of lights two texels apart merge.
  MaskedImage& tex = rep.texture;
  tex.value = ImageF::Zero(eg.rows, eg.cols);
  tex.label = LabelI::Constant(eg.rows, eg.cols, -1);
  tex.valid = surface_mask(eg);
  const double sigma = params.footprint_sigma;
  const int reach = static_cast<int>(std::ceil(3.0 * sigma));
  const bool cylinder = eg.kind == ParameterizationKind::Cylinder;
  std::vector<Eigen::Vector2d>& fraction = rep.fraction;
  fraction.assign(k_lights, Eigen::Vector2d(0.5, 0.5));
  std::vector<double> impulse_d2(static_cast<std::size_t>(eg.rows) * eg.cols,
                                 std::numeric_limits<double>::infinity());
  for (std::size_t q = 0; q < light_uv.size(); ++q) {
    const double cu = light_uv[q].x() - 0.5, cv = light_uv[q].y() - 0.5;  // texel-index space
    const int r0 = static_cast<int>(std::lround(cv)), c0 = static_cast<int>(std::lround(cu));
    for (int r = r0 - reach; r <= r0 + reach; ++r)
      for (int c = c0 - reach; c <= c0 + reach; ++c) {
        // A cylinder's footprints wrap around the seam (its quilting is periodic in columns).
        const int cc = cylinder ? ((c % eg.cols) + eg.cols) % eg.cols : c;
        if (r < 0 || r >= eg.rows || cc < 0 || cc >= eg.cols) continue;
        const double d2 = (r - cv) * (r - cv) + (c - cu) * (c - cu);
        const float g = static_cast<float>(std::exp(-d2 / (2 * sigma * sigma)));
        tex.value(r, cc) = std::max(tex.value(r, cc), g);
      }
    int ir = std::clamp(r0, 0, eg.rows - 1), ic = std::clamp(c0, 0, eg.cols - 1);
    if (!tex.valid(ir, ic)) {  // e.g. past the end of a short row: the nearest voxel's texel
      ir = eg.voxel_texel[light_ref[q]] / eg.cols;
      ic = eg.voxel_texel[light_ref[q]] % eg.cols;
    }
    const double d2 = (ir - cv) * (ir - cv) + (ic - cu) * (ic - cu);
    std::size_t t = static_cast<std::size_t>(ir) * eg.cols + ic;
    if (d2 < impulse_d2[t]) {  // two lights in one texel: the nearer to its centre stays
      impulse_d2[t] = d2;
      tex.label(ir, ic) = light_index[q];
      fraction[light_index[q]] = Eigen::Vector2d(light_uv[q].x() - ic, light_uv[q].y() - ir);
    }
  }
  if (params.align_weight > 0) rep.texel_normals = texel_normals(eg, example_shell, example_frame);
  report_progress(progress, 1.0, "synthesis: light texture");
  return rep;
}

/// How far a building's major walls lean off `up`: the voxel-weighted mean |normal . up| over
/// its major wall regions (0 for walls exactly along it).
double wall_lean(const FacadeRegions& regions, const Vector3d& up) {
  double lean = 0.0, count = 0.0;
  for (int m : regions.major) {
    const FacadeRegion& r = regions.regions[static_cast<std::size_t>(m)];
    if (r.kind != FacadeKind::Wall) continue;
    const auto n = static_cast<double>(r.voxels.size());
    lean += n * std::abs(r.normal.dot(up.normalized()));
    count += n;
  }
  return count > 0 ? lean / count : 1.0;
}

/// Rotation taking the target's world directions to the example's: the least rotation taking
/// the target's up onto +Z.  The target's up is +Z unless the two frames correspond along up: up
/// within 18 degrees of a principal axis of the example, the target's variance along that axis
/// apart from its others' by over 10 % and the two boxes of like proportions (within kCopySpread,
/// kLyingCopySpread for a reading that lays the target down), as a rotated copy of a building is,
/// or stretched within like_proportioned (a tower lying on its side); then it is that axis of the
/// target, signed towards +Z.  (PCA frames of a tower and of a low wide block do not correspond:
/// those stand the same way up.)
/// Facings are compared by world azimuth once levelled.
/// A tilted building's up: the principal axis of `frame` nearest +Z (signed towards it) along
/// which `shell` reads as an upright building, tried in order of nearness to +Z; std::nullopt
/// when none does.  (A building leaning by less than 45 degrees is found by its own walls, not
/// by the alignment, whose axes need not correspond between a tower and a low wide block.)
std::optional<Vector3d> tilted_up(const VoxelShell& shell, const PartFrame& frame) {
  std::array<int, 3> order = {0, 1, 2};
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return std::abs(frame.axes.col(a).z()) > std::abs(frame.axes.col(b).z());
  });
  for (int a : order) {
    Vector3d up = frame.axes.col(a);
    if (up.z() < 0) up = -up;
    if (up.z() > 0.999) continue;  // +Z itself was tried by the caller
    const FacadeRegions regions = facade_regions(shell, up);
    const int n = static_cast<int>(shell.centers.rows());
    if (is_building(regions, n) && is_upright(regions, up)) return up;
    // The regions, their planarity and so the major ones do not depend on up (a region's normal
    // is its voxels' mean normal, unless that sums to zero and up stands in): when too few
    // major regions, or too little of the shell in them, make a building, no other up does.
    bool up_stands_in = false;
    for (const FacadeRegion& r : regions.regions) up_stands_in |= r.normal == up.normalized();
    if (up_stands_in) continue;
    FacadeRegions walls = regions;  // the same major regions, every one taken for a wall
    for (FacadeRegion& r : walls.regions) r.kind = FacadeKind::Wall;
    if (!is_building(walls, n)) return std::nullopt;
  }
  return std::nullopt;
}

/// A frame's principal extents, except that where the two axes other than `a` tie in variance
/// (within 5 %: a square footprint, where PCA may put them anywhere across `a`) they are the
/// extents of the least-area rectangle about `a` of the shell's closest points (1-degree steps),
/// larger first.  (A 10 x 10 x 28 tower lying with its frame 45 degrees off its walls read
/// 28 x 13.9 x 13.9, not like the example tower's proportions.)
Vector3d principal_extents(const PartFrame& f, const VoxelShell& shell, int a) {
  Vector3d e = (f.hi - f.lo).cwiseMax(1e-12);
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  const double vb = f.variances[b], vc = f.variances[c];
  if (std::abs(vb - vc) > 0.05 * std::max(vb, vc) || shell.closest_point.rows() == 0) return e;
  const MatrixX3d& p = shell.closest_point;
  const Eigen::VectorXd pb = p * f.axes.col(b), pc = p * f.axes.col(c);
  double best = std::numeric_limits<double>::infinity();
  for (int deg = 0; deg < 90; ++deg) {
    const double t = deg * 3.14159265358979323846 / 180.0, ct = std::cos(t), sn = std::sin(t);
    const Eigen::VectorXd u = ct * pb + sn * pc, v = -sn * pb + ct * pc;
    const double eu = u.maxCoeff() - u.minCoeff(), ev = v.maxCoeff() - v.minCoeff();
    if (eu * ev < best) {
      best = eu * ev;
      e[b] = std::max({eu, ev, 1e-12});
      e[c] = std::max(std::min(eu, ev), 1e-12);
    }
  }
  if (b > c) std::swap(e[b], e[c]);  // decreasing variance order: the larger on the lower index
  return e;
}

/// The principal axis of `f` nearest world up (its index) and how near (|cosine|).
std::pair<int, double> up_axis_of(const PartFrame& f) {
  const Vector3d local = f.axes.transpose() * kFacadeUp;
  Eigen::Index a = 0;
  const double c = local.cwiseAbs().maxCoeff(&a);
  return {static_cast<int>(a), c};
}

Matrix3d target_to_example(const SynthesisExample& ex, const PartFrame& tf,
                           const VoxelShell& target_shell) {
  const PartFrame& ef = ex.frame;
  const auto [a, near] = up_axis_of(ef);
  if (near < 0.95) return Matrix3d::Identity();
  for (int b = 0; b < 3; ++b) {
    if (b == a) continue;
    const double va = tf.variances[a], vb = tf.variances[b];
    if (std::abs(va - vb) <= 0.1 * std::max(va, vb)) return Matrix3d::Identity();
  }
  const Vector3d te = principal_extents(tf, target_shell, a);
  constexpr double kCos45 = 0.70710678118654752;
  const bool lays_down = std::abs(tf.axes.col(a).dot(kFacadeUp)) < kCos45;
  if (!like_proportioned(ex.facade_extents, te, a, lays_down ? kLyingCopySpread : kCopySpread))
    return Matrix3d::Identity();
  Vector3d up = tf.axes.col(a);
  if (up.dot(kFacadeUp) < 0) up = -up;
  // A target lying down (its up axis over 60 degrees off world up): world up does not tell its
  // top from its base, its ends' widths may (end_width_ratio).  Its top is the end that compares
  // with the other as the example's top does with its base; where the example's ends are alike
  // (a plain box), the narrower end (a penthouse, a setback, a spire).  Ends alike on the target
  // too: the principal frame's guess stands.
  if (std::abs(up.dot(kFacadeUp)) < 0.5) {
    const double r = end_width_ratio(target_shell, up);
    if (r < kEndsAlike || r > 1.0 / kEndsAlike) {
      const bool top_wider = ex.facade_top_to_base > 1.0 / kEndsAlike;
      if ((r > 1.0) != top_wider) up = -up;
    }
  }
  return Eigen::Quaterniond::FromTwoVectors(up, kFacadeUp).toRotationMatrix();
}

}  // namespace

SynthesisExample prepare_synthesis_example(const VoxelShell& example_shell,
                                           const PartFrame& example_frame,
                                           const MatrixX3d& example_lights,
                                           const SynthesisParameters& params,
                                           const ProgressCallback& progress) {
  check_params(params);
  check_shell(example_shell, "example");
  if (example_lights.rows() == 0) throw std::invalid_argument("synthesis: no example lights");
  if (example_lights.rows() > kMaxLightsPerPart)
    throw std::invalid_argument("synthesis: " + std::to_string(example_lights.rows()) +
                                " example lights on one part; at most kMaxLightsPerPart = " +
                                std::to_string(kMaxLightsPerPart) + " (run_budgets.h)");
  if (!example_lights.allFinite())
    throw std::invalid_argument("synthesis: example light positions must be finite");
  std::optional<FacadeLightModel> facade = facade_model(example_shell, example_lights, kFacadeUp);
  if (!facade) {  // a tilted example building: its own up
    if (const std::optional<Vector3d> up = tilted_up(example_shell, example_frame))
      facade = facade_model(example_shell, example_lights, *up);
  }
  SynthesisExample rep;
  try {
    rep = prepare_texture_example(example_shell, example_frame, example_lights, params, progress);
  } catch (const std::invalid_argument&) {
    if (!facade) throw;
    rep = SynthesisExample{};
    rep.frame = example_frame;
    rep.quilting = false;
    rep.lights_painted = static_cast<int>(facade->sources.size());
  }
  if (facade && rep.quilting && facade->up.z() > 0.999)
    rep.base_row = base_row(rep.grid, example_shell, example_frame);
  if (facade) {
    rep.facade_axes_on_regions =
        axes_on_regions(facade_regions(example_shell, facade->up), example_frame.axes);
    rep.facade_top_to_base = end_width_ratio(example_shell, facade->up);
    rep.facade_extents =
        principal_extents(example_frame, example_shell, up_axis_of(example_frame).first);
  }
  rep.facade = std::move(facade);
  return rep;
}

SynthesisReport transfer_synthesis_report(const SynthesisExample& ex,
                                          const VoxelShell& target_shell,
                                          const PartFrame& target_frame_in,
                                          const SynthesisParameters& params,
                                          const ProgressCallback& progress) {
  check_params(params);
  check_shell(target_shell, "target");
  report_progress(progress, 0.0, "synthesis: parameterisation");
  SynthesisReport rep;
  if (ex.facade) {
    // The target's up: the example's through a like-proportioned alignment, else world up,
    // else (a tilted building) its principal axis nearest world up that it stands upright on.
    const Vector3d ex_up = ex.facade->up;
    Matrix3d to_example = target_to_example(ex, target_frame_in, target_shell);
    if (ex_up.z() < 0.999) to_example = Matrix3d::Identity();  // a tilted example
    // The target's regions on world up, found once for the two tests below that need them.
    std::optional<FacadeRegions> level;
    const auto level_regions = [&]() -> const FacadeRegions& {
      if (!level) level = facade_regions(target_shell, kFacadeUp);
      return *level;
    };
    // The frames correspond only where the target's axes lie on its planar regions as the
    // example's do (a box joined to a round tower has its principal frame turned off its walls).
    if (!to_example.isIdentity() && ex.facade_axes_on_regions &&
        !axes_on_regions(level_regions(), target_frame_in.axes, target_frame_in.variances))
      to_example = Matrix3d::Identity();
    Vector3d up = to_example.transpose() * kFacadeUp;
    FacadeRegions regions = up == kFacadeUp ? level_regions() : facade_regions(target_shell, up);
    const int n = static_cast<int>(target_shell.centers.rows());
    // A building joined to a round tower or other curved parts: its planar regions cover less.
    auto building = [&](const FacadeRegions& r, const Vector3d& u) {
      return is_building(r, n, 4, 0.4) && is_upright(r, u);
    };
    // The principal axis of a target standing on world up is off it by a degree or two where
    // its mass is uneven (a crypt's columns and pediment: 1.4 degrees), which tilts every row
    // laid on its walls (0.13 m over a 4 m front): world up stands where the target is an
    // upright building on it and its walls stand straighter on it than on the axis (a copy
    // tilted by 10 degrees has its walls along its axis and keeps it).
    if (up != kFacadeUp && up.dot(kFacadeUp) >= kUpSnapCosine) {
      const FacadeRegions& on_up = level_regions();
      if (building(on_up, kFacadeUp) && wall_lean(on_up, kFacadeUp) < wall_lean(regions, up)) {
        up = kFacadeUp;
        regions = on_up;
      }
    }
    bool facade_path = building(regions, up);
    if (!facade_path) {
      if (const std::optional<Vector3d> tilted = tilted_up(target_shell, target_frame_in)) {
        up = *tilted;
        regions = facade_regions(target_shell, up);
        facade_path = true;
      }
    }
    to_example = Eigen::Quaterniond::FromTwoVectors(up, ex_up).toRotationMatrix();
    if (!ex.quilting || facade_path) {
      rep.facade = true;
      rep.facade_regions = static_cast<int>(regions.major.size());
      rep.lights_painted = ex.lights_painted;
      rep.placements = lay_facade_lights(*ex.facade, target_shell, regions, to_example);
      report_progress(progress, 1.0, "synthesis: facades");
      return rep;
    }
  }
  // The texture path, in the target frame standing as the example's (a building's floors).
  const PartFrame target_frame = upright_like_example(ex, target_frame_in);
  rep.target_grid = parameterize_shell(target_shell, target_frame, ex.parameterization);
  rep.lights_painted = ex.lights_painted;
  rep.median_spacing = ex.median_spacing;
  const TexelGrid& eg = ex.grid;
  const TexelGrid& tg = rep.target_grid;
  const MaskedImage& tex = ex.texture;
  const std::vector<Eigen::Vector2d>& fraction = ex.fraction;
  const std::vector<Vector3d>& light_normal = ex.light_normal;
  const std::vector<double>& light_depth = ex.light_depth;
  const double q10 = ex.spacing_q10;
  report_progress(progress, 0.1, "synthesis: quilting");

  // Quilt the target's texture.
  int block = params.block_size;
  if (block == 0)
    block = std::clamp(static_cast<int>(std::lround(4.0 * rep.median_spacing)), 8, 64);
  block = std::min({block, eg.rows, eg.cols});
  block = std::max(block, 2);
  QuiltParameters qp;
  qp.block_size = block;
  qp.overlap =
      std::clamp(static_cast<int>(std::lround(block * params.overlap)), 1, std::max(1, block / 2));
  qp.tolerance = params.tolerance;
  qp.seed = params.seed;
  qp.align_weight = params.align_weight;
  if (params.align_weight > 0) {
    // An example building's floors count from its base, on a target that is no building too (a
    // round tower joined to a box): rows registered base to base where both grids' rows run
    // along world up the same way, not middle to middle (a 15 m tower from an 18 m example
    // had its windows half a floor down, a row on its base edge).
    std::optional<int> rows_from_base;
    if (ex.base_row) {
      const std::optional<double> target_base = base_row(tg, target_shell, target_frame);
      const int a = row_axis(tg);
      if (target_base && (ex.frame.axes.col(a).z() > 0) == (target_frame.axes.col(a).z() > 0))
        rows_from_base = static_cast<int>(std::lround(*ex.base_row - *target_base));
    }
    const Eigen::Vector2i offset = register_grids(
        eg, ex.texel_normals, tg, texel_normals(tg, target_shell, target_frame), rows_from_base);
    qp.align_row = offset.x();
    qp.align_col = offset.y();
    if (eg.kind == ParameterizationKind::Cylinder) qp.align_col_period = eg.cols;
    rep.align_offset = offset;
  }
  // A tower unwrap is periodic in u: blocks cross the seam, and the last block of a row is
  // matched against (and cut into) the first, so lights neither bunch nor gap there.
  const bool cylinder = eg.kind == ParameterizationKind::Cylinder;
  qp.wrap_cols = cylinder && tg.kind == ParameterizationKind::Cylinder;
  qp.wrap_source_cols = cylinder;
  rep.block_size = std::min({block, eg.rows, eg.cols});
  rep.overlap = qp.overlap;
  const MaskU8 canvas = surface_mask(tg);
  if (eg.rows < 2 || eg.cols < 2) {
    // A one-texel-wide example: quilting has nothing to choose; tile it instead of failing.
    qp.block_size = 2;
    qp.overlap = 1;
    MaskedImage padded;
    padded.value = ImageF::Zero(std::max(2, eg.rows), std::max(2, eg.cols));
    padded.valid = MaskU8::Zero(padded.value.rows(), padded.value.cols());
    padded.label = LabelI::Constant(padded.value.rows(), padded.value.cols(), -1);
    padded.value.topLeftCorner(eg.rows, eg.cols) = tex.value;
    padded.valid.topLeftCorner(eg.rows, eg.cols) = tex.valid;
    padded.label.topLeftCorner(eg.rows, eg.cols) = tex.label;
    rep.target_texture = quilt_image(padded, canvas, qp, [&](double f, const std::string& s) {
                           return !progress || progress(0.2 + 0.7 * f, s);
                         }).image;
  } else {
    rep.target_texture = quilt_image(tex, canvas, qp, [&](double f, const std::string& s) {
                           return !progress || progress(0.2 + 0.7 * f, s);
                         }).image;
  }
  report_progress(progress, 0.9, "synthesis: peaks");

  // Peaks: labelled texels whose value reaches the threshold, kept by non-maximum suppression
  // among such texels (ties to the first in raster order).
  const MaskedImage& out = rep.target_texture;
  const double nms = params.nms_distance > 0 ? params.nms_distance : std::max(0.5, 0.5 * q10);
  rep.nms_distance = nms;
  const int reach_nms = static_cast<int>(std::ceil(nms)) + 1;
  const float thr = static_cast<float>(params.threshold);
  const double ht = target_shell.voxel_size;
  auto candidate = [&](int y, int x) {
    return canvas(y, x) && out.label(y, x) >= 0 && out.value(y, x) >= thr;
  };
  auto position = [&](int y, int x) {
    return Eigen::Vector2d(x + fraction[out.label(y, x)].x(), y + fraction[out.label(y, x)].y());
  };
  std::vector<int> voxels, sources;
  std::vector<Vector3d> points;
  std::vector<char> used(target_shell.centers.rows(), 0);
  detail::CancelFlag cancel(progress, "synthesis: peaks", 0.9, 1.0);
  for (int r = 0; r < tg.rows; ++r)
    for (int c = 0; c < tg.cols; ++c) {
      if (c == 0) cancel.tick(static_cast<double>(r) / tg.rows);
      if (!candidate(r, c)) continue;
      const float v = out.value(r, c);
      const Eigen::Vector2d here = position(r, c);
      bool peak = true;
      for (int y = std::max(0, r - reach_nms); y <= std::min(tg.rows - 1, r + reach_nms) && peak;
           ++y)
        for (int xx = c - reach_nms; xx <= c + reach_nms; ++xx) {
          // Around a cylinder's seam the neighbours wrap (the quilt is periodic in u).
          const int x = qp.wrap_cols ? ((xx % tg.cols) + tg.cols) % tg.cols : xx;
          if (x < 0 || x >= tg.cols || (qp.wrap_cols && xx != c && x == c)) continue;
          if ((y == r && x == c) || !candidate(y, x)) continue;
          const Eigen::Vector2d d = position(y, x) - here;
          if (std::hypot(du_wrapped(tg, d.x(), r), d.y()) >= nms) continue;
          const float w = out.value(y, x);
          if (w > v || (w == v && (y < r || (y == r && x < c)))) {
            peak = false;
            break;
          }
        }
      if (!peak) continue;
      const int source = out.label(r, c);
      const double pu = here.x(), pv = here.y();
      int best = -1;
      double best_cost = std::numeric_limits<double>::infinity();
      for (int y = std::max(0, r - 1); y <= std::min(tg.rows - 1, r + 1); ++y)
        for (int xx = c - 1; xx <= c + 1; ++xx) {
          const int x = qp.wrap_cols ? ((xx % tg.cols) + tg.cols) % tg.cols : xx;
          if (x < 0 || x >= tg.cols || (qp.wrap_cols && xx != c && x == c)) continue;
          const int t = y * tg.cols + x;
          for (int q = tg.texel_start[t]; q < tg.texel_start[t + 1]; ++q) {
            const int k = tg.texel_voxels[q];
            const double du = du_wrapped(tg, tg.surface_uv(k, 0) - pu, y),
                         dv = tg.surface_uv(k, 1) - pv;
            const double off =
                (target_shell.centers.row(k) - target_shell.closest_point.row(k)).norm() / ht;
            // Facing like the source light's surface (frame-local normals): a plane projection
            // puts a box's front and back walls on the same texels.
            const Vector3d nt =
                target_frame.axes.transpose() * target_shell.normal.row(k).transpose();
            const double facing = 1.0 - nt.dot(light_normal[source]);
            const double depth = (tg.depth[k] - light_depth[source]) / ht;
            const double cost =
                du * du + dv * dv + 0.25 * off * off + 2.0 * facing + 0.5 * depth * depth;
            if (cost < best_cost || (cost == best_cost && k < best)) {
              best_cost = cost;
              best = k;
            }
          }
        }
      if (best < 0 || used[best]) continue;
      used[best] = 1;
      voxels.push_back(best);
      sources.push_back(source);
      // The continuous surface point of the peak: the chosen voxel's closest surface point moved
      // along the chart by the peak's remaining (u, v) offset (at most 1.5 texels, else kept).
      Vector3d at = target_shell.closest_point.row(best).transpose();
      const auto [tu, tv] = chart_axes(tg, target_shell, target_frame, best);
      const double du = du_wrapped(tg, pu - tg.surface_uv(best, 0), r);
      const double dv = pv - tg.surface_uv(best, 1);
      if (tu.squaredNorm() > 0 && tv.squaredNorm() > 0 && std::hypot(du, dv) <= 1.5)
        at += ht * (du * tu + dv * tv);
      points.push_back(at);
    }

  rep.placements = copied_placements(voxels, points, sources);
  report_progress(progress, 1.0, "synthesis: peaks");
  return rep;
}

SynthesisReport transfer_synthesis_report(
    const VoxelShell& example_shell, const PartFrame& example_frame,
    const MatrixX3d& example_lights, const VoxelShell& target_shell, const PartFrame& target_frame,
    const SynthesisParameters& params, const ProgressCallback& progress) {
  check_params(params);
  check_shell(target_shell, "target");
  SynthesisExample ex = prepare_synthesis_example(
      example_shell, example_frame, example_lights, params,
      [&](double f, const std::string& s) { return !progress || progress(0.2 * f, s); });
  SynthesisReport rep = transfer_synthesis_report(
      ex, target_shell, target_frame, params,
      [&](double f, const std::string& s) { return !progress || progress(0.2 + 0.8 * f, s); });
  rep.example_grid = std::move(ex.grid);
  rep.example_texture = std::move(ex.texture);
  return rep;
}

Placements transfer_synthesis(const SynthesisExample& example, const VoxelShell& target_shell,
                              const PartFrame& target_frame, const SynthesisParameters& params,
                              const ProgressCallback& progress) {
  return transfer_synthesis_report(example, target_shell, target_frame, params, progress)
      .placements;
}

Placements transfer_synthesis(const VoxelShell& example_shell, const PartFrame& example_frame,
                              const MatrixX3d& example_lights, const VoxelShell& target_shell,
                              const PartFrame& target_frame, const SynthesisParameters& params,
                              const ProgressCallback& progress) {
  return transfer_synthesis_report(example_shell, example_frame, example_lights, target_shell,
                                   target_frame, params, progress)
      .placements;
}

}  // namespace light_transfer
