#include "patch_synthesis.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/synth_voxel_lookup.h"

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

/// Shortest u difference on a cylinder grid (period = the row's perimeter), plain on a plane.
double du_wrapped(const TexelGrid& g, double du, int row) {
  if (g.kind != ParameterizationKind::Cylinder || row < 0 || row >= g.row_perimeter.size())
    return du;
  const double p = g.row_perimeter[row];
  if (p <= 0) return du;
  du = std::fmod(du, p);
  if (du > 0.5 * p) du -= p;
  if (du < -0.5 * p) du += p;
  return du;
}

}  // namespace

SynthesisReport transfer_synthesis_report(
    const VoxelShell& example_shell, const PartFrame& example_frame,
    const MatrixX3d& example_lights, const VoxelShell& target_shell, const PartFrame& target_frame,
    const SynthesisParameters& params, const ProgressCallback& progress) {
  check_params(params);
  check_shell(example_shell, "example");
  check_shell(target_shell, "target");
  if (example_lights.rows() == 0) throw std::invalid_argument("synthesis: no example lights");
  if (!example_lights.allFinite())
    throw std::invalid_argument("synthesis: example light positions must be finite");
  report_progress(progress, 0.0, "synthesis: parameterisation");

  SynthesisReport rep;
  const ParameterizationParameters pp =
      choose_parameterization(example_shell, example_frame, example_lights);
  rep.example_grid = parameterize_shell(example_shell, example_frame, pp);
  rep.target_grid = parameterize_shell(target_shell, target_frame, pp);
  const TexelGrid& eg = rep.example_grid;
  const TexelGrid& tg = rep.target_grid;
  report_progress(progress, 0.1, "synthesis: light texture");

  // Texel position of each light: mean (u, v) of the usable voxels within 1.5 h whose normal is
  // within 25 degrees of the nearest one's, relative to the nearest so that a cylinder's seam
  // does not split the mean.
  const double he = example_shell.voxel_size;
  const detail::SynthVoxelLookup example_lookup(example_shell);
  const int k_lights = static_cast<int>(example_lights.rows());
  std::vector<Eigen::Vector2d> light_uv;
  std::vector<int> light_index;
  for (int l = 0; l < k_lights; ++l) {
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
    if (eg.kind == ParameterizationKind::Cylinder && ref_row < eg.row_perimeter.size() &&
        eg.row_perimeter[ref_row] > 0) {
      const double per = eg.row_perimeter[ref_row];
      uv.x() = std::fmod(uv.x(), per);
      if (uv.x() < 0) uv.x() += per;
    }
    light_uv.push_back(uv);
    light_index.push_back(l);
  }
  rep.lights_painted = static_cast<int>(light_uv.size());
  if (light_uv.empty())
    throw std::invalid_argument(
        "synthesis: no example light lies on the parameterised surface (all on caps)");

  // Nearest-neighbour spacing in texels.
  std::vector<double> nn(light_uv.size(), std::numeric_limits<double>::infinity());
  for (std::size_t a = 0; a < light_uv.size(); ++a)
    for (std::size_t b = 0; b < light_uv.size(); ++b) {
      if (a == b) continue;
      const double du = du_wrapped(eg, light_uv[b].x() - light_uv[a].x(),
                                   static_cast<int>(std::floor(light_uv[a].y())));
      const double d = std::hypot(du, light_uv[b].y() - light_uv[a].y());
      nn[a] = std::min(nn[a], d);
    }
  std::vector<double> finite_nn;
  for (double d : nn)
    if (std::isfinite(d)) finite_nn.push_back(d);
  std::sort(finite_nn.begin(), finite_nn.end());
  rep.median_spacing = finite_nn.empty() ? 0.0 : finite_nn[finite_nn.size() / 2];
  const double q10 = finite_nn.empty() ? 0.0 : finite_nn[finite_nn.size() / 10];

  // Paint the light texture: Gaussian footprints (max-combined) for the matching, and each
  // light's index at its own texel only (its "impulse"), carried by the label channel, so that a
  // quilted light is one labelled texel even where footprints of lights two texels apart merge.
  MaskedImage& tex = rep.example_texture;
  tex.value = ImageF::Zero(eg.rows, eg.cols);
  tex.label = LabelI::Constant(eg.rows, eg.cols, -1);
  tex.valid = MaskU8::Zero(eg.rows, eg.cols);
  for (int r = 0; r < eg.rows; ++r)
    for (int c = 0; c < eg.cols; ++c) tex.valid(r, c) = eg.valid(r, c) ? 1 : 0;
  const double sigma = params.footprint_sigma;
  const int reach = static_cast<int>(std::ceil(3.0 * sigma));
  std::vector<Eigen::Vector2d> fraction(k_lights, Eigen::Vector2d(0.5, 0.5));
  std::vector<double> impulse_d2(static_cast<std::size_t>(eg.rows) * eg.cols,
                                 std::numeric_limits<double>::infinity());
  for (std::size_t q = 0; q < light_uv.size(); ++q) {
    const double cu = light_uv[q].x() - 0.5, cv = light_uv[q].y() - 0.5;  // texel-index space
    const int r0 = static_cast<int>(std::lround(cv)), c0 = static_cast<int>(std::lround(cu));
    for (int r = r0 - reach; r <= r0 + reach; ++r)
      for (int c = c0 - reach; c <= c0 + reach; ++c) {
        if (r < 0 || r >= eg.rows || c < 0 || c >= eg.cols) continue;
        const double d2 = (r - cv) * (r - cv) + (c - cu) * (c - cu);
        const float g = static_cast<float>(std::exp(-d2 / (2 * sigma * sigma)));
        tex.value(r, c) = std::max(tex.value(r, c), g);
      }
    const int ir = std::clamp(r0, 0, eg.rows - 1), ic = std::clamp(c0, 0, eg.cols - 1);
    const double d2 = (ir - cv) * (ir - cv) + (ic - cu) * (ic - cu);
    std::size_t t = static_cast<std::size_t>(ir) * eg.cols + ic;
    if (d2 < impulse_d2[t]) {  // two lights in one texel: the nearer to its centre stays
      impulse_d2[t] = d2;
      tex.label(ir, ic) = light_index[q];
      fraction[light_index[q]] = Eigen::Vector2d(light_uv[q].x() - ic, light_uv[q].y() - ir);
    }
  }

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
  rep.block_size = std::min({block, eg.rows, eg.cols});
  rep.overlap = qp.overlap;
  MaskU8 canvas = MaskU8::Zero(tg.rows, tg.cols);
  for (int r = 0; r < tg.rows; ++r)
    for (int c = 0; c < tg.cols; ++c) canvas(r, c) = tg.valid(r, c) ? 1 : 0;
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
  std::vector<char> used(target_shell.centers.rows(), 0);
  for (int r = 0; r < tg.rows; ++r)
    for (int c = 0; c < tg.cols; ++c) {
      if (!candidate(r, c)) continue;
      const float v = out.value(r, c);
      const Eigen::Vector2d here = position(r, c);
      bool peak = true;
      for (int y = std::max(0, r - reach_nms); y <= std::min(tg.rows - 1, r + reach_nms) && peak;
           ++y)
        for (int x = std::max(0, c - reach_nms); x <= std::min(tg.cols - 1, c + reach_nms); ++x) {
          if ((y == r && x == c) || !candidate(y, x)) continue;
          if ((position(y, x) - here).norm() >= nms) continue;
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
        for (int x = std::max(0, c - 1); x <= std::min(tg.cols - 1, c + 1); ++x) {
          const int t = y * tg.cols + x;
          for (int q = tg.texel_start[t]; q < tg.texel_start[t + 1]; ++q) {
            const int k = tg.texel_voxels[q];
            const double du = tg.uv(k, 0) - pu, dv = tg.uv(k, 1) - pv;
            const double off =
                (target_shell.centers.row(k) - target_shell.closest_point.row(k)).norm() / ht;
            const double cost = du * du + dv * dv + 0.25 * off * off;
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
    }

  Placements& pl = rep.placements;
  const int m = static_cast<int>(voxels.size());
  pl.voxel.resize(m);
  pl.positions.resize(m, 3);
  pl.source_a.resize(m);
  pl.source_b.resize(m);
  pl.blend = VectorXd::Zero(m);
  for (int q = 0; q < m; ++q) {
    pl.voxel[q] = voxels[q];
    pl.positions.row(q) = target_shell.centers.row(voxels[q]);
    pl.source_a[q] = pl.source_b[q] = sources[q];
  }
  report_progress(progress, 1.0, "synthesis: peaks");
  return rep;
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
