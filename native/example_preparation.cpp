#include "example_preparation.h"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/match_point_stats.h"
#include "detail/match_surface_sampling.h"
#include "facade_turn.h"
#include "refine_lights.h"
#include "run_budgets.h"
#include "voxel_shell.h"

namespace light_transfer {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// The frame's per-axis bounds from the mesh vertices (exact extremes of the surface).
void fit_vertex_bounds(PartFrame& f, const MatrixX3d& V) {
  const MatrixX3d local = (V.rowwise() - f.centroid.transpose()) * f.axes;
  f.lo = local.colwise().minCoeff().transpose();
  f.hi = local.colwise().maxCoeff().transpose();
  for (int a = 0; a < 3; ++a)
    if (!(f.hi[a] - f.lo[a] > 1e-12)) {
      f.lo[a] -= 0.5e-6;
      f.hi[a] += 0.5e-6;
    }
}

/// Nodes and weights (area / 6) of the 6-point degree-3 rule on every triangle.
void surface_quadrature(const TriangleMesh& mesh, MatrixX3d* nodes, VectorXd* weights) {
  constexpr double kA = 0.659027622374092, kB = 0.231933368553031, kC = 0.109039009072877;
  constexpr double kBary[6][3] = {{kA, kB, kC}, {kA, kC, kB}, {kB, kA, kC},
                                  {kB, kC, kA}, {kC, kA, kB}, {kC, kB, kA}};
  const Eigen::Index m = mesh.F.rows();
  nodes->resize(6 * m, 3);
  weights->resize(6 * m);
  for (Eigen::Index f = 0; f < m; ++f) {
    const Vector3d a = mesh.V.row(mesh.F(f, 0)).transpose();
    const Vector3d b = mesh.V.row(mesh.F(f, 1)).transpose();
    const Vector3d c = mesh.V.row(mesh.F(f, 2)).transpose();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    for (int q = 0; q < 6; ++q) {
      nodes->row(6 * f + q) = (kBary[q][0] * a + kBary[q][1] * b + kBary[q][2] * c).transpose();
      (*weights)[6 * f + q] = area / 6.0;
    }
  }
}

}  // namespace

SurfaceFrame surface_frame(const TriangleMesh& part, std::uint64_t seed) {
  SurfaceFrame out;
  out.samples = detail::sample_surface(part, kFrameSamples, seed);
  // The moments come from Strang & Fix's 6-point rule, exact for cubics over each triangle: the
  // covariance and skewness of the surface itself, so a re-triangulated copy (whose random
  // samples differ) gets the same frame; a near tie of two variances no longer turns the axes.
  MatrixX3d nodes;
  VectorXd weights;
  surface_quadrature(part, &nodes, &weights);
  out.frame = weights.sum() > 0.0 ? pca_frame_weighted(nodes, weights) : pca_frame(out.samples);
  fit_vertex_bounds(out.frame, part.V);
  return out;
}

PartFrame aligned_target_frame(const SurfaceFrame& example, const TriangleMesh& target,
                               std::uint64_t seed, const ProgressCallback& progress) {
  return aligned_target_frame(example, surface_frame(target, seed), target, progress);
}

PartFrame aligned_target_frame(const SurfaceFrame& example, const SurfaceFrame& t,
                               const TriangleMesh& target, const ProgressCallback& progress) {
  report_progress(progress, 0.0, "transferring lights: alignment");
  PartFrame f = align_frame(example.frame, example.samples, t.frame, t.samples, progress);
  fit_vertex_bounds(f, target.V);
  return f;
}

double longest_side(const MatrixX3d& V) {
  if (V.rows() == 0) return 0.0;
  return (V.colwise().maxCoeff() - V.colwise().minCoeff()).maxCoeff();
}

PairVoxelSize pair_voxel_size(double example_side, double target_side, int resolution,
                              const VoxelLimits& limits) {
  if (resolution < 1) throw std::invalid_argument("voxel size: resolution must be at least 1");
  if (!(example_side > 0.0) || !std::isfinite(example_side) || !(target_side > 0.0) ||
      !std::isfinite(target_side))
    throw std::invalid_argument("voxel size: the bounding boxes must have a positive side");
  if (!(limits.spacing >= 0.0) || !std::isfinite(limits.spacing) || !(limits.min_h >= 0.0) ||
      !std::isfinite(limits.min_h))
    throw std::invalid_argument("voxel size: the spacing and finest h must be >= 0 and finite");
  PairVoxelSize out;
  const double he = example_side / resolution;
  // Steps of the ladder for a ratio of h to he (1e-12 keeps exact ratios on their step).
  const auto steps = [](double ratio) { return kVoxelStepsPerOctave * std::log2(ratio); };
  int method_step = 0;
  if (target_side > example_side) {
    // The smallest step whose h reaches the METHOD's.
    method_step = static_cast<int>(std::ceil(steps(target_side / example_side) - 1e-12));
  }
  const auto h_of = [&](int step) {
    return he * std::exp2(static_cast<double>(step) / kVoxelStepsPerOctave);
  };
  out.method_h = h_of(method_step);
  out.step = method_step;
  if (limits.spacing > 0.0) {
    const double cap = limits.spacing / kSynthesisVoxelsPerSpacing;
    if (out.method_h > cap) {
      // The largest step whose h stays within the cap.
      const int cap_step = static_cast<int>(std::floor(steps(cap / he) + 1e-12));
      out.step = std::min(method_step, cap_step);
      const double min_h = std::max(limits.min_h, out.method_h / kMaxSpacingRefinement);
      {
        const int min_step = static_cast<int>(std::ceil(steps(min_h / he) - 1e-12));
        if (min_step > out.step) {
          out.step = std::min(min_step, method_step);
          out.budget_bound = true;
        }
      }
    }
  }
  out.h = h_of(out.step);
  if (limits.spacing > 0.0) out.spacing_voxels = limits.spacing / out.h;
  return out;
}

double finest_voxel_size(double area, std::int64_t voxel_budget) {
  if (!(area > 0.0) || !std::isfinite(area)) return 0.0;
  // estimate_shell_voxels: ceil(1.3 sqrt(3) A / h^2) + 27 (detail/pipeline_parts.h).
  const double voxels = std::max(1.0, 0.5 * static_cast<double>(voxel_budget) - 28.0);
  const double by_voxels = std::sqrt(1.3 * std::sqrt(3.0) * area / voxels);
  const double by_texels = std::sqrt(4.0 * area / static_cast<double>(kMaxQuiltTexels));
  return std::max(by_voxels, by_texels);
}

double light_spacing(const MatrixX3d& lights) {
  if (lights.rows() < 2) return 0.0;
  const VectorXd nn = detail::nearest_neighbour_distances(lights);
  std::vector<double> finite;
  for (Eigen::Index i = 0; i < nn.size(); ++i)
    if (std::isfinite(nn[i])) finite.push_back(nn[i]);
  return detail::median(std::move(finite));
}

std::string voxel_spacing_note(const PairVoxelSize& voxel, double spacing,
                               std::int64_t voxel_budget) {
  if (!(spacing > 0.0) || !voxel.budget_bound) return "";
  std::ostringstream s;
  s.precision(3);
  const bool lost = voxel.spacing_voxels < kSynthesisMinVoxelsPerSpacing;
  s << "synthesis: the example part's lights lie " << spacing << " apart, only "
    << voxel.spacing_voxels << " voxels at the finest voxel the budgets allow (h = " << voxel.h
    << "; voxel_budget " << voxel_budget << ", at most " << kMaxSpacingRefinement
    << "x finer than resolution gives); it needs " << kSynthesisVoxelsPerSpacing
    << (lost ? " and loses most lights below " : " and may lose lights below it, most below ")
    << kSynthesisMinVoxelsPerSpacing << ": raise resolution or voxel_budget";
  return s.str();
}

ExamplePreparation prepare_example(int example_part, const TriangleMesh& part,
                                   const SurfaceFrame& frame, const MatrixX3d& lights,
                                   LayoutMethod method, const PairVoxelSize& voxel,
                                   const TransferParameters& params, std::int64_t voxel_budget,
                                   const ProgressCallback& progress) {
  ExamplePreparation prep;
  prep.example_part = example_part;
  prep.voxel = voxel;
  prep.method = method;
  prep.frame = frame.frame;
  // The synthesis reads facades on the voxel lattice: its example is voxelized with its walls
  // square to the axes (the target likewise in place_on_target), the MST's geodesics need not.
  if (method == LayoutMethod::synthesis) prep.turn = facade_turn(part);
  const bool turn = !prep.turn.isIdentity();
  if (turn) prep.frame = turned(frame.frame, prep.turn);
  auto t0 = Clock::now();
  const VoxelShell shell =
      voxelize_shell(turn ? turned(part, prep.turn) : part, voxel.h, voxel_budget, progress);
  prep.shell_voxels = shell.centers.rows();
  prep.seconds_voxelize = seconds_since(t0);
  // The MST is built on the lights' closest surface points (their feet), so that a copy's
  // placements are those points carried over and refinement offsets each from there along its
  // own direction: a light floating away from an edge or a spike comes back where it was.
  MatrixX3d feet;
  prep.light_directions = surface_offset_directions(part, lights, &feet);
  t0 = Clock::now();
  if (method == LayoutMethod::mst) {
    prep.mst = prepare_mst_example(shell, feet, progress);
  } else {
    SynthesisParameters sp = params.synthesis;
    sp.seed = params.seed;
    prep.synthesis = prepare_synthesis_example(
        shell, prep.frame, turn ? MatrixX3d(lights * prep.turn.transpose()) : lights, sp, progress);
  }
  prep.seconds_prepare = seconds_since(t0);
  return prep;
}

std::shared_ptr<const ExamplePreparation> PreparationCache::find(const Key& key) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = items_.find(key);
  return it == items_.end() ? nullptr : it->second;
}

void PreparationCache::store(std::shared_ptr<const ExamplePreparation> prep) {
  if (!prep) return;
  std::lock_guard<std::mutex> lock(mutex_);
  items_[{prep->example_part, prep->voxel.step}] = std::move(prep);
}

std::size_t PreparationCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return items_.size();
}

}  // namespace light_transfer
