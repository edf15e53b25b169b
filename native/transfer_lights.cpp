#include "transfer_lights.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "congruent_meshes.h"
#include "detail/abandonable_call.h"
#include "detail/cancel_flag.h"
#include "detail/pipeline_parts.h"
#include "detail/point_neighbours.h"
#include "example_copies.h"
#include "facade_lattice.h"
#include "facade_turn.h"
#include "orient_parts.h"
#include "pair_placement.h"
#include "parameter_ranges.h"
#include "patch_synthesis.h"
#include "run_budgets.h"

namespace light_transfer {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument("transfer: " + what); }

template <class T>
std::string str(T v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

bool is_method(const std::string& m) { return m == "auto" || m == "mst" || m == "synthesis"; }

/// The caller's callback behind one lock, with a monotone overall fraction: stages report their
/// share of the run, sub-stages (SDF, voxelization, quilting...) report under the current
/// fraction with their own stage name.  Once the callback has said stop, every task still
/// running stops at its next check.
class RunProgress {
 public:
  explicit RunProgress(const ProgressCallback& callback) : callback_(callback) {}

  /// Reports the fraction of the whole run; throws Cancelled when told to stop.
  void report(double fraction, const std::string& stage) {
    if (!callback_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    overall_ = std::max(overall_, fraction);
    if (!ask(stage)) throw Cancelled();
  }

  /// Counts one of `total` items of a stage spanning [lo, hi] of the run.
  void step(double lo, double hi, int total, const std::string& stage) {
    int now;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      now = ++done_;
    }
    report(lo + (hi - lo) * now / std::max(1, total), stage);
  }

  void reset_count() { done_ = 0; }

  /// A callback for the stages below this one.
  ProgressCallback sub() {
    if (!callback_) return {};
    return [this](double, const std::string& stage) {
      std::lock_guard<std::mutex> lock(mutex_);
      return ask(stage);
    };
  }

 private:
  bool ask(const std::string& stage) {
    if (cancelled_) return false;
    cancelled_ = !callback_(overall_, stage);
    return !cancelled_;
  }

  const ProgressCallback& callback_;
  std::mutex mutex_;
  double overall_ = 0.0;
  bool cancelled_ = false;
  int done_ = 0;
};

/// Runs body(i) for i in [0, n) in parallel; the first failure in index order is rethrown, so
/// the error does not depend on the scheduling.
template <class Body>
void parallel_in_order(std::size_t n, const Body& body) {
  std::vector<std::exception_ptr> failure(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) try {
                          body(i);
                        } catch (...) {
                          failure[i] = std::current_exception();
                        }
                    });
  for (const auto& f : failure)
    if (f) std::rethrow_exception(f);
}

void add_timing(std::vector<std::pair<std::string, double>>& timings, const std::string& name,
                double seconds) {
  for (auto& [n, s] : timings)
    if (n == name) {
      s += seconds;
      return;
    }
  timings.emplace_back(name, seconds);
}

}  // namespace

void validate_transfer_parameters(const TransferParameters& p) {
  if (!is_method(p.method))
    bad("method must be 'auto', 'mst' or 'synthesis' (got '" + p.method + "')");
  for (const auto& [part, m] : p.method_overrides) {
    if (part < 0) bad("method_overrides: negative example part " + str(part));
    if (!is_method(m))
      bad("method_overrides[" + str(part) + "] must be 'auto', 'mst' or 'synthesis' (got '" + m +
          "')");
  }
  // Every numeric field against the one table of ranges (parameter_ranges.h).
  const std::pair<const char*, double> fields[] = {
      {"clusters", p.segmentation.clusters},
      {"smoothing", p.segmentation.smoothing},
      {"min_part_area", p.segmentation.min_part_area},
      {"resolution", p.voxelization.resolution},
      {"insertion_factor", p.mst.insertion_factor},
      {"merge_ratio", p.mst.merge_ratio},
      {"max_match_distance", p.max_match_distance},
      {"block_size", p.synthesis.block_size},
      {"overlap", p.synthesis.overlap},
      {"tolerance", p.synthesis.tolerance},
      {"threshold", p.synthesis.threshold},
      {"voxel_budget", static_cast<double>(p.voxelization.voxel_budget)},
      {"threads", p.threads}};
  for (const auto& [name, value] : fields) check_parameter("transfer", name, value);
}

void validate_transfer_lights(const Lights& l) {
  const int k = l.size();
  if (k == 0) bad("the example has no lights");
  if (k > kMaxExampleLights)
    bad(str(k) + " example lights; at most kMaxExampleLights = " + str(kMaxExampleLights) +
        " (run_budgets.h)");
  if (l.colors.rows() != k || l.energies.size() != k || l.radii.size() != k)
    bad("light arrays differ in length (positions " + str(k) + ", colors " + str(l.colors.rows()) +
        ", energies " + str(l.energies.size()) + ", radii " + str(l.radii.size()) + ")");
  if (!l.positions.allFinite() || !l.colors.allFinite() || !l.energies.allFinite() ||
      !l.radii.allFinite())
    bad("non-finite light positions, colours, energies or radii");
  if ((l.colors.array() < 0.0).any() || (l.energies.array() < 0.0).any() ||
      (l.radii.array() < 0.0).any())
    bad("negative light colours, energies or radii");
}

namespace {

/// Stage 1 of plan_transfer: the parts of every mesh (meshes in parallel, in input order).
void make_all_parts(TransferPlan& plan, const std::vector<TriangleMesh>& examples,
                    const std::vector<TriangleMesh>& targets, const std::vector<char>& solve,
                    const TransferParameters& params, RunProgress& progress) {
  const std::size_t ne = examples.size(), n = ne + targets.size();
  const bool need_sdf = matching_needs_sdf(ne, params);
  std::vector<std::vector<TransferPart>> per_mesh(n);
  const ProgressCallback sub = progress.sub();
  progress.reset_count();
  parallel_in_order(n, [&](std::size_t m) {
    const bool is_example = m < ne;
    const std::size_t i = is_example ? m : m - ne;
    if (!is_example && !solve.empty() && !solve[i]) return;
    per_mesh[m] = split_into_parts(is_example ? examples[i] : targets[i], static_cast<int>(i),
                                   is_example ? params.segment_example : params.segment_targets,
                                   need_sdf, params.segmentation, sub);
    progress.step(0.02, 0.3, static_cast<int>(n), "segmentation");
  });
  for (std::size_t m = 0; m < n; ++m)
    for (auto& p : per_mesh[m])
      (m < ne ? plan.example_parts : plan.target_parts).push_back(std::move(p));
}

}  // namespace

TransferPlan plan_transfer(const std::vector<TriangleMesh>& example_meshes, const Lights& lights,
                           const std::vector<TriangleMesh>& target_meshes,
                           const std::vector<char>& solve, const TransferParameters& params,
                           const ProgressCallback& callback) {
  validate_transfer_parameters(params);
  validate_transfer_lights(lights);
  if (example_meshes.empty()) bad("no example parts");
  if (target_meshes.empty()) bad("no targets");
  RunProgress progress(callback);
  TransferPlan plan;
  auto t0 = Clock::now();
  progress.report(0.02, "segmentation");
  make_all_parts(plan, example_meshes, target_meshes, solve, params, progress);
  plan.timings.emplace_back("segmentation", seconds_since(t0));
  t0 = Clock::now();
  progress.report(0.3, "assigning example lights to parts");
  plan.example_lights = assign_example_lights(plan.example_parts, lights);
  plan.timings.emplace_back("light_assignment", seconds_since(t0));
  t0 = Clock::now();
  progress.report(0.32, "describing parts");
  plan.matches = match_target_parts(plan.example_parts, plan.target_parts,
                                    params.max_match_distance, params.seed, progress.sub());
  if (params.segment_targets) {
    // The example cut by the targets' rules, for targets its parts explain better than its
    // whole does (a double lantern lit from a single one, copies of the example in one mesh).
    ExampleSegments segments;
    if (!params.segment_example)
      segments = segment_example_parts(plan.example_parts, params.segmentation,
                                       plan.matches.sdf_term, params.seed, progress.sub());
    take_whole_matches(plan.target_parts, plan.matches, params.max_match_distance, params.seed,
                       progress.sub(), &plan.example_parts, &segments);
    append_example_segments(std::move(segments), plan.example_parts, plan.example_lights,
                            plan.matches);
  }
  match_far_buildings(plan.example_parts, plan.target_parts, plan.matches,
                      params.max_match_distance);
  // Copies of the example inside a target (joined copies, a copy on a base) are lit exactly.
  split_out_example_copies(plan.example_parts, plan.example_lights, plan.target_parts, plan.matches,
                           params.max_match_distance, params.seed, progress.sub());
  progress.report(0.34, "orienting open parts");
  orient_open_parts(plan.example_parts, plan.target_parts, plan.matches, params.seed, 4096,
                    progress.sub());
  plan.timings.emplace_back("descriptors", seconds_since(t0));
  t0 = Clock::now();
  std::vector<int> parents;
  // With segment_example the overrides name example meshes (segment numbers are not known
  // before the run): every segment takes its mesh's.
  for (const TransferPart& p : plan.example_parts)
    parents.push_back(params.segment_example ? p.mesh : p.parent);
  plan.methods = choose_methods(
      plan.example_lights, params, parents,
      params.segment_example ? static_cast<int>(example_meshes.size()) : -1, progress.sub());
  // A building's lights laid as lattices per facade region go to the synthesis' facade path
  // even where their layout alone reads as chains or a scatter (roof-edge strings, corners).
  for (std::size_t e = 0; e < plan.methods.size(); ++e) {
    ExampleMethod& m = plan.methods[e];
    const TriangleMesh& g = plan.example_parts[e].geometry;
    if (m.source != "auto" || m.method != LayoutMethod::mst || g.V.rows() == 0 ||
        plan.example_lights.lights[e].size() > kMaxLightsPerPart)
      continue;
    const Matrix3d turn = facade_turn(g);  // read as the synthesis would lay it
    const TriangleMesh square = turned(g, turn);
    const double extent = longest_side(square.V);
    if (extent > 0 &&
        lays_as_facades(square, plan.example_lights.lights[e].positions * turn.transpose(),
                        extent / params.voxelization.resolution, kFacadeUp))
      m.method = LayoutMethod::synthesis;
  }
  plan.timings.emplace_back("classification", seconds_since(t0));
  return plan;
}

namespace {

/// One matched target part and the preparation it uses.
struct Job {
  int target_part = 0;
  int example_part = 0;
  PairVoxelSize voxel;
};

/// The jobs of a plan (in target-part order) and the report rows of every target part.
std::vector<Job> plan_jobs(const TransferPlan& plan, const TransferParameters& params,
                           std::vector<TargetPartReport>* rows) {
  const PartMatches& mt = plan.matches;
  std::vector<Job> jobs;
  std::vector<double> spacing(plan.example_parts.size(), -1.0);       // synthesis parts, on demand
  std::vector<double> example_side(plan.example_parts.size(), -1.0);  // likewise
  rows->resize(plan.target_parts.size());
  for (std::size_t t = 0; t < plan.target_parts.size(); ++t) {
    const TransferPart& part = plan.target_parts[t];
    TargetPartReport& tr = (*rows)[t];
    tr.target = part.mesh;
    tr.label = part.label;
    tr.face_count = static_cast<int>(part.geometry.F.rows());
    tr.example_part = mt.match[t];
    tr.match_distance = mt.distance[t];
    tr.figures.area = mt.target[t].area;
    const int e = mt.match[t];
    if (e < 0 && !part.unlit_reason.empty()) {
      tr.skipped = part.unlit_reason;
    } else if (e < 0) {
      tr.skipped = "no example part within max_match_distance " + str(params.max_match_distance) +
                   " (nearest at " + str(mt.distance[t]) + ")";
    } else if (plan.example_lights.lights[e].size() == 0) {
      tr.skipped = "matched example part " + str(e) + ", which has no lights";
    } else {
      // The synthesis voxelizes both sides squared to the axes (facade_turn.h): their voxel is
      // sized by the squared boxes, so that a turned building gets the voxel it gets square.
      const bool synthesis = plan.methods[e].method == LayoutMethod::synthesis;
      const auto side = [&](const TriangleMesh& g) {
        return longest_side(synthesis ? squared(g).V : g.V);
      };
      if (example_side[e] < 0) example_side[e] = side(plan.example_parts[e].geometry);
      const double es = example_side[e];
      const double ts = side(part.geometry);
      // The synthesis resolves its example's light spacing (example_preparation.h).
      VoxelLimits limits;
      if (synthesis) {
        if (spacing[e] < 0) spacing[e] = light_spacing(plan.example_lights.lights[e].positions);
        limits.spacing = spacing[e];
        limits.min_h = finest_voxel_size(std::max(mt.example[e].area, mt.target[t].area),
                                         params.voxelization.voxel_budget);
      }
      const PairVoxelSize voxel = pair_voxel_size(es, ts, params.voxelization.resolution, limits);
      tr.warning = voxel_spacing_note(voxel, limits.spacing, params.voxelization.voxel_budget);
      jobs.push_back({static_cast<int>(t), e, voxel});
    }
  }
  return jobs;
}

/// Everything the pairs share: the example frames and the preparations.
struct Prepared {
  std::vector<SurfaceFrame> frames;  ///< per example part (filled for parts with jobs).
  /// Per example part, its geometry as the congruence tests read it: its tree and samples are
  /// built by the first target that needs them and shared by the others.
  std::vector<std::unique_ptr<const CongruenceSurface>> surfaces;
  std::map<PreparationCache::Key, std::shared_ptr<const ExamplePreparation>> preps;
  int built = 0;
  double t_align = 0.0, t_voxelize = 0.0, t_mst = 0.0, t_synthesis = 0.0;
};

/// Stage 5: the example frames and one preparation per distinct key (in parallel, each within
/// the run's voxel budget), from `cache` where it has them.
Prepared prepare_all(const TransferPlan& plan, const std::vector<Job>& jobs,
                     const TransferParameters& params, detail::VoxelBudget& budget,
                     PreparationCache* cache, RunProgress& progress) {
  Prepared out;
  const int ne = static_cast<int>(plan.example_parts.size());
  out.frames.resize(ne);
  out.surfaces.resize(ne);
  for (int e = 0; e < ne; ++e)
    out.surfaces[e] = std::make_unique<const CongruenceSurface>(plan.example_parts[e].geometry);
  std::vector<char> used(ne, 0);
  std::vector<PreparationCache::Key> keys;
  for (const Job& j : jobs) {
    used[j.example_part] = 1;
    keys.emplace_back(j.example_part, j.voxel.step);
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  auto t0 = Clock::now();
  parallel_in_order(ne, [&](std::size_t e) {
    if (used[e]) out.frames[e] = surface_frame(plan.example_parts[e].geometry, params.seed);
  });
  out.t_align = seconds_since(t0);
  std::vector<std::shared_ptr<const ExamplePreparation>> built(keys.size());
  const ProgressCallback sub = progress.sub();
  progress.reset_count();
  parallel_in_order(keys.size(), [&](std::size_t i) {
    // Not a structured binding: clang before 16 (the fuzz build's) cannot capture one.
    const auto e = keys[i].first;
    const auto step = keys[i].second;
    if (cache && (built[i] = cache->find(keys[i]))) return;
    const Job& j = *std::find_if(jobs.begin(), jobs.end(), [&](const Job& x) {
      return x.example_part == e && x.voxel.step == step;
    });
    const TriangleMesh& part = plan.example_parts[e].geometry;
    detail::BudgetHold hold(&budget,
                            detail::estimate_shell_voxels(plan.matches.example[e].area, j.voxel.h));
    built[i] = std::make_shared<const ExamplePreparation>(
        prepare_example(e, part, out.frames[e], plan.example_lights.lights[e].positions,
                        plan.methods[e].method, j.voxel, params, budget.total(), sub));
    progress.step(0.35, 0.45, static_cast<int>(keys.size()), "preparing example parts");
  });
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const ExamplePreparation& p = *built[i];
    if (!cache || !cache->find(keys[i])) {
      ++out.built;
      out.t_voxelize += p.seconds_voxelize;
      (p.method == LayoutMethod::mst ? out.t_mst : out.t_synthesis) += p.seconds_prepare;
    }
    if (cache) cache->store(built[i]);
    out.preps[keys[i]] = built[i];
  }
  return out;
}

/// Stage 6: every pair, in parallel, each target shell within the run's voxel budget.
std::vector<PairPlacement> place_all(const TransferPlan& plan, const std::vector<Job>& jobs,
                                     const Prepared& prepared, const TransferParameters& params,
                                     detail::VoxelBudget& budget, RunProgress& progress) {
  std::vector<PairPlacement> done(jobs.size());
  const ProgressCallback sub = progress.sub();
  progress.reset_count();
  parallel_in_order(jobs.size(), [&](std::size_t j) {
    const Job& job = jobs[j];
    const int e = job.example_part;
    const TransferPart& target = plan.target_parts[job.target_part];
    const ExamplePreparation& prep = *prepared.preps.at({e, job.voxel.step});
    detail::BudgetHold hold(&budget, detail::estimate_shell_voxels(
                                         plan.matches.target[job.target_part].area, job.voxel.h));
    done[j] =
        place_on_target(prep, prepared.frames[e], *prepared.surfaces[e],
                        plan.example_lights.lights[e], plan.example_lights.offsets[e],
                        plan.example_lights.rows[e], target.geometry, params, budget.total(), sub);
    progress.step(0.45, 0.95, static_cast<int>(jobs.size()),
                  "transferred target " + str(target.mesh) + " part " + str(target.label));
  });
  return done;
}

/// Keeps the given rows of a placement's lights and sources.
void keep_rows(PairPlacement& d, const std::vector<int>& rows) {
  d.merged_across_parts = d.lights.size() - static_cast<int>(rows.size());
  d.lights = detail::select_lights(d.lights, rows);
  VectorXi sa(rows.size()), sb(rows.size());
  VectorXd bl(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    sa[static_cast<Eigen::Index>(i)] = d.source_a[rows[i]];
    sb[static_cast<Eigen::Index>(i)] = d.source_b[rows[i]];
    bl[static_cast<Eigen::Index>(i)] = d.blend[rows[i]];
  }
  d.source_a = std::move(sa);
  d.source_b = std::move(sb);
  d.blend = std::move(bl);
}

/// Stage 7a: parts of one target matched to the same example part may place the same light
/// twice (e.g. the panes of a lantern each bring the light inside it): drop a light closer than
/// the larger merge radius to a light kept from an earlier part of the same target.
void merge_across_parts(const TransferPlan& plan, const std::vector<Job>& jobs,
                        std::vector<PairPlacement>& done) {
  const auto mesh_of = [&](std::size_t j) { return plan.target_parts[jobs[j].target_part].mesh; };
  for (std::size_t j = 0; j < jobs.size();) {
    std::size_t end = j;
    while (end < jobs.size() && mesh_of(end) == mesh_of(j)) ++end;
    for (std::size_t b = j + 1; b < end; ++b) {
      PairPlacement& d = done[b];
      std::vector<int> keep;
      for (int i = 0; i < d.lights.size(); ++i) {
        bool duplicate = false;
        for (std::size_t a = j; a < b && !duplicate; ++a) {
          const double r = std::max(d.merge_radius, done[a].merge_radius);
          const PairPlacement& o = done[a];
          for (int k = 0; k < o.lights.size() && !duplicate; ++k)
            duplicate = (o.lights.positions.row(k) - d.lights.positions.row(i)).norm() < r;
        }
        if (!duplicate) keep.push_back(i);
      }
      if (static_cast<int>(keep.size()) != d.lights.size()) keep_rows(d, keep);
    }
    j = end;
  }
}

void ratio(double t, double e, double* out) { *out = (t > 0.0 && e > 0.0) ? t / e : 0.0; }

/// The report rows of the example parts.  A part's figures (a Delaunay MST past 8,192 lights:
/// seconds at 100k) are an abandonable call polled under "preparing example parts".
std::vector<ExamplePartReport> example_reports(const TransferPlan& plan,
                                               const ProgressCallback& progress) {
  std::vector<ExamplePartReport> out(plan.example_parts.size());
  detail::CancelFlag cancel(progress, "preparing example parts");
  for (std::size_t e = 0; e < out.size(); ++e) {
    ExamplePartReport& er = out[e];
    const TransferPart& p = plan.example_parts[e];
    er.mesh = p.mesh;
    er.label = p.label;
    er.face_count = static_cast<int>(p.geometry.F.rows());
    const MatrixX3d& positions = plan.example_lights.lights[e].positions;
    const double area = plan.matches.example[e].area;
    er.figures =
        positions.rows() > detail::kExactPairsLimit
            ? detail::abandonable_call(
                  cancel, 0.0, [positions, area] { return detail::part_figures(positions, area); })
            : detail::part_figures(positions, area);
    if (plan.example_lights.lights[e].size() == 0) continue;
    const ExampleMethod& m = plan.methods[e];
    er.chain_share = m.classification.chain_share;
    er.linearity = m.classification.linearity;
    er.planarity = m.classification.planarity;
    er.method_source = m.source;
    er.method = layout_method_name(m.method);
  }
  return out;
}

/// Sizes every per-light array of the result for n lights.
void resize_lights(TransferResult& r, int n) {
  r.lights.positions.resize(n, 3);
  r.lights.colors.resize(n, 3);
  r.lights.energies.resize(n);
  r.lights.radii.resize(n);
  r.target.resize(n);
  r.example_part.resize(n);
  r.source_a.resize(n);
  r.source_b.resize(n);
  r.blend.resize(n);
  r.method.assign(static_cast<std::size_t>(n), "");
}

/// Writes a placement's lights into rows [row, row + n) of the result.
void write_lights(TransferResult& r, int row, const PairPlacement& d, int target, int example_part,
                  const char* method) {
  const int n = d.lights.size();
  if (n == 0) return;
  r.lights.positions.middleRows(row, n) = d.lights.positions;
  r.lights.colors.middleRows(row, n) = d.lights.colors;
  r.lights.energies.segment(row, n) = d.lights.energies;
  r.lights.radii.segment(row, n) = d.lights.radii;
  r.target.segment(row, n).setConstant(target);
  r.example_part.segment(row, n).setConstant(example_part);
  r.source_a.segment(row, n) = d.source_a;
  r.source_b.segment(row, n) = d.source_b;
  r.blend.segment(row, n) = d.blend;
  std::fill_n(r.method.begin() + row, n, std::string(method));
}

/// Stage 7b: the lights in target-part order and the figures of every row of the report.
void collect(const TransferPlan& plan, const std::vector<Job>& jobs,
             const std::vector<PairPlacement>& done, TransferResult& result) {
  TransferReport& rep = result.report;
  int total = 0;
  std::int64_t placed = 0;
  for (const PairPlacement& d : done) placed += d.lights.size();
  if (placed > kMaxOutputLights)
    bad("the run would return " + str(placed) +
        " lights; at most kMaxOutputLights = " + str(kMaxOutputLights) + " (run_budgets.h)");
  total = static_cast<int>(placed);
  resize_lights(result, total);
  int row = 0;
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    const int t = jobs[j].target_part, e = jobs[j].example_part;
    const PairPlacement& d = done[j];
    const char* method = layout_method_name(plan.methods[e].method);
    write_lights(result, row, d, plan.target_parts[t].mesh, e, method);
    row += d.lights.size();
    TargetPartReport& tr = rep.target_parts[t];
    tr.voxel_size = d.voxel_size;
    tr.merged_across_parts = d.merged_across_parts;
    tr.figures = detail::part_figures(d.lights.positions, plan.matches.target[t].area);
    if (d.lights.size() > 0)
      tr.method = method;
    else if (d.merged_across_parts > 0)
      tr.skipped = "its lights fell on lights of another part of the target (merged across parts)";
    else
      tr.skipped = std::string("the ") + method + " transfer placed no lights";
  }
  for (TargetPartReport& tr : rep.target_parts) {
    if (tr.example_part < 0) continue;
    tr.example_figures = rep.example_parts[tr.example_part].figures;
    ratio(tr.figures.density, tr.example_figures.density, &tr.density_ratio);
    ratio(tr.figures.median_mst_edge, tr.example_figures.median_mst_edge, &tr.mst_edge_ratio);
    ratio(tr.figures.median_nn_distance, tr.example_figures.median_nn_distance,
          &tr.nn_distance_ratio);
  }
}

}  // namespace

TransferResult execute_plan(const TransferPlan& plan, const TransferParameters& params,
                            const ProgressCallback& callback, PreparationCache* cache) {
  validate_transfer_parameters(params);
  RunProgress progress(callback);
  TransferResult result;
  TransferReport& rep = result.report;
  rep.timings = plan.timings;
  // Neither layout method runs on a part past kMaxLightsPerPart (both refuse): refused before the
  // report's figures of its lights (200k lights: 6.3 s of silence at load 13).
  for (Eigen::Index t = 0; t < plan.matches.match.size(); ++t) {
    const int e = plan.matches.match[t];
    if (e >= 0 && plan.example_lights.lights[e].size() > kMaxLightsPerPart)
      bad("example part " + str(e) + " has " + str(plan.example_lights.lights[e].size()) +
          " lights; at most kMaxLightsPerPart = " + str(kMaxLightsPerPart) + " (run_budgets.h)");
  }
  progress.report(0.35, "preparing example parts");
  rep.example_parts = example_reports(plan, progress.sub());
  const std::vector<Job> jobs = plan_jobs(plan, params, &rep.target_parts);
  detail::VoxelBudget budget(params.voxelization.voxel_budget);
  const Prepared prepared = prepare_all(plan, jobs, params, budget, cache, progress);
  progress.report(0.45, "transferring lights");
  std::vector<PairPlacement> done = place_all(plan, jobs, prepared, params, budget, progress);
  auto t0 = Clock::now();
  merge_across_parts(plan, jobs, done);
  const double t_merge = seconds_since(t0);
  t0 = Clock::now();
  collect(plan, jobs, done, result);
  double t_vox = prepared.t_voxelize, t_align = prepared.t_align, t_mst = prepared.t_mst,
         t_syn = prepared.t_synthesis, t_ref = 0.0;
  for (const PairPlacement& d : done) {
    t_vox += d.t_voxelize;
    t_align += d.t_align;
    t_mst += d.t_mst;
    t_syn += d.t_synthesis;
    t_ref += d.t_refine;
  }
  for (const auto& [name, s] :
       std::vector<std::pair<std::string, double>>{{"voxelization", t_vox},
                                                   {"alignment", t_align},
                                                   {"mst", t_mst},
                                                   {"synthesis", t_syn},
                                                   {"refinement", t_ref},
                                                   {"cross_part_merge", t_merge},
                                                   {"report", seconds_since(t0)}})
    add_timing(rep.timings, name, s);
  rep.preparations = prepared.built;
  rep.peak_voxels = budget.peak();
  return result;
}

TargetCopies find_target_copies(const std::vector<TriangleMesh>& targets,
                                const TransferParameters& params,
                                const ProgressCallback& progress) {
  const std::size_t n = targets.size();
  TargetCopies out{std::vector<char>(n, 1), std::vector<int>(n, -1),
                   std::vector<SimilarityTransform>(n)};
  if (!params.reuse_copies || n < 2) return out;
  // Meshes intake would reject stay out (solved, so that intake names them in its error).
  std::vector<const TriangleMesh*> valid;
  std::vector<int> index;
  for (std::size_t m = 0; m < n; ++m) {
    const TriangleMesh& t = targets[m];
    if (t.V.rows() == 0 || t.F.rows() == 0 || !t.V.allFinite() || t.F.minCoeff() < 0 ||
        t.F.maxCoeff() >= t.V.rows())
      continue;
    valid.push_back(&t);
    index.push_back(static_cast<int>(m));
  }
  // Before intake, at the run's fraction 0 (intake reports [0, 0.02] after it).
  detail::CancelFlag cancel(progress, "finding copies", 0.0, 0.0);
  cancel.check(0.0);
  const std::vector<Congruence> c = find_congruent_meshes(valid, {}, cancel.sub());
  cancel.throw_if_cancelled();
  for (std::size_t i = 0; i < valid.size(); ++i) {
    const int r = c[i].representative;
    if (r == static_cast<int>(i)) continue;
    const auto m = static_cast<std::size_t>(index[i]);
    out.solve[m] = 0;
    out.source[m] = index[static_cast<std::size_t>(r)];
    out.move[m] = c[i].transform;  // m ≈ transform(r); r is its own representative.
  }
  return out;
}

namespace {

/// A source's report row for a copy scaled by s: lengths scale by s, areas by s^2.
TargetPartReport scaled_row(TargetPartReport row, int target, int source, double s) {
  row.target = target;
  row.copy_of = source;
  row.voxel_size *= s;
  row.figures.area *= s * s;
  row.figures.density /= s * s;
  row.figures.median_mst_edge *= s;
  row.figures.median_nn_distance *= s;
  const auto ratio_of = [](double t, double e) { return (t > 0.0 && e > 0.0) ? t / e : 0.0; };
  row.density_ratio = ratio_of(row.figures.density, row.example_figures.density);
  row.mst_edge_ratio = ratio_of(row.figures.median_mst_edge, row.example_figures.median_mst_edge);
  row.nn_distance_ratio =
      ratio_of(row.figures.median_nn_distance, row.example_figures.median_nn_distance);
  return row;
}

}  // namespace

TransferResult expand_copies(const TransferResult& solved, const TargetCopies& copies) {
  TransferResult out;
  out.report = solved.report;
  out.report.target_parts.clear();
  const std::size_t n = copies.solve.size();
  std::vector<std::vector<int>> rows(n), parts(n);
  for (int i = 0; i < solved.lights.size(); ++i) rows[solved.target[i]].push_back(i);
  for (std::size_t p = 0; p < solved.report.target_parts.size(); ++p)
    parts[solved.report.target_parts[p].target].push_back(static_cast<int>(p));
  std::int64_t placed = 0;
  for (std::size_t t = 0; t < n; ++t)
    placed += static_cast<std::int64_t>(rows[copies.solve[t] ? t : copies.source[t]].size());
  if (placed > kMaxOutputLights)
    bad("the run would return " + str(placed) + " lights (copies included); at most " +
        "kMaxOutputLights = " + str(kMaxOutputLights) + " (run_budgets.h)");
  resize_lights(out, static_cast<int>(placed));
  int row = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const bool copy = !copies.solve[t];
    const int from = copy ? copies.source[t] : static_cast<int>(t);
    const double s = copy ? copies.move[t].scale : 1.0;
    for (int p : parts[from]) {
      if (copy)
        out.report.target_parts.push_back(
            scaled_row(solved.report.target_parts[p], static_cast<int>(t), from, s));
      else
        out.report.target_parts.push_back(solved.report.target_parts[p]);
    }
    for (int q : rows[from]) {
      const Vector3d p = solved.lights.positions.row(q).transpose();
      out.lights.positions.row(row) = (copy ? copies.move[t].apply(p) : p).transpose();
      out.lights.colors.row(row) = solved.lights.colors.row(q);
      out.lights.energies[row] = s * s * solved.lights.energies[q];
      out.lights.radii[row] = s * solved.lights.radii[q];
      out.target[row] = static_cast<int>(t);
      out.example_part[row] = solved.example_part[q];
      out.source_a[row] = solved.source_a[q];
      out.source_b[row] = solved.source_b[q];
      out.blend[row] = solved.blend[q];
      out.method[static_cast<std::size_t>(row)] = solved.method[static_cast<std::size_t>(q)];
      ++row;
    }
  }
  return out;
}

TransferPlan select_targets(const TransferPlan& plan, const std::vector<int>& targets) {
  // Sized by the plan's targets, not by the indices asked for ([2^31 - 1] took 2 GB).
  std::size_t meshes = 0;
  for (const TransferPart& part : plan.target_parts)
    meshes = std::max(meshes, static_cast<std::size_t>(part.mesh) + 1);
  std::vector<char> keep(meshes, 0);
  for (int t : targets) {
    if (t < 0) bad("select_targets: negative target " + str(t));
    if (static_cast<std::size_t>(t) < meshes) keep[static_cast<std::size_t>(t)] = 1;
  }
  TransferPlan out;
  out.example_parts = plan.example_parts;
  out.example_lights = plan.example_lights;
  out.methods = plan.methods;
  out.timings = plan.timings;
  out.matches.example = plan.matches.example;
  out.matches.sdf_term = plan.matches.sdf_term;
  std::vector<Eigen::Index> rows;
  for (std::size_t p = 0; p < plan.target_parts.size(); ++p) {
    const auto m = static_cast<std::size_t>(plan.target_parts[p].mesh);
    if (m < keep.size() && keep[m]) rows.push_back(static_cast<Eigen::Index>(p));
  }
  out.matches.match.resize(static_cast<Eigen::Index>(rows.size()));
  out.matches.distance.resize(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto p = static_cast<std::size_t>(rows[i]);
    out.target_parts.push_back(plan.target_parts[p]);
    out.matches.target.push_back(plan.matches.target[p]);
    out.matches.match[static_cast<Eigen::Index>(i)] = plan.matches.match[rows[i]];
    out.matches.distance[static_cast<Eigen::Index>(i)] = plan.matches.distance[rows[i]];
  }
  return out;
}

TransferResult merge_results(const std::vector<TransferResult>& shards) {
  TransferResult out;
  if (shards.empty()) return out;
  int total = 0;
  for (const TransferResult& r : shards) total += r.lights.size();
  resize_lights(out, total);
  TransferReport& rep = out.report;
  rep = shards.front().report;
  rep.target_parts.clear();
  rep.timings.clear();
  rep.preparations = 0;
  int row = 0;
  for (const TransferResult& r : shards) {
    const int n = r.lights.size();
    out.lights.positions.middleRows(row, n) = r.lights.positions;
    out.lights.colors.middleRows(row, n) = r.lights.colors;
    out.lights.energies.segment(row, n) = r.lights.energies;
    out.lights.radii.segment(row, n) = r.lights.radii;
    out.target.segment(row, n) = r.target;
    out.example_part.segment(row, n) = r.example_part;
    out.source_a.segment(row, n) = r.source_a;
    out.source_b.segment(row, n) = r.source_b;
    out.blend.segment(row, n) = r.blend;
    std::copy(r.method.begin(), r.method.end(), out.method.begin() + row);
    row += n;
    const TransferReport& s = r.report;
    rep.target_parts.insert(rep.target_parts.end(), s.target_parts.begin(), s.target_parts.end());
    for (const auto& [name, t] : s.timings) add_timing(rep.timings, name, t);
    rep.preparations += s.preparations;
    rep.peak_voxels = std::max(rep.peak_voxels, s.peak_voxels);
    rep.seconds = std::max(rep.seconds, s.seconds);
    rep.threads = std::max(rep.threads, s.threads);
  }
  return out;
}

void intake_all(const std::vector<TriangleMesh>& example_meshes,
                const std::vector<TriangleMesh>& target_meshes, const std::vector<char>& solve,
                std::vector<TriangleMesh>* examples, std::vector<TriangleMesh>* targets,
                const ProgressCallback& progress) {
  if (!solve.empty() && solve.size() != target_meshes.size())
    bad("intake: solve has " + str(solve.size()) + " entries for " + str(target_meshes.size()) +
        " targets");
  examples->assign(example_meshes.size(), {});
  targets->assign(target_meshes.size(), {});
  const std::size_t ne = example_meshes.size();
  const std::size_t n = ne + target_meshes.size();
  // One flag: a cancel stops every mesh.
  detail::CancelFlag cancel(progress, "mesh intake", 0.0, 0.02);
  parallel_in_order(n, [&](std::size_t m) {
    const double from = static_cast<double>(m) / static_cast<double>(n);
    if (!cancel.poll(from)) return;
    const ProgressCallback sub = cancel.sub(from, from + 1.0 / static_cast<double>(n));
    if (m < ne)
      (*examples)[m] =
          intake_for_transfer(example_meshes[m], static_cast<int>(m), "example mesh", sub);
    else if (solve.empty() || solve[m - ne])
      (*targets)[m - ne] =
          intake_for_transfer(target_meshes[m - ne], static_cast<int>(m - ne), "target", sub);
  });
  cancel.check(1.0);
}

TransferResult transfer_lights(const std::vector<TriangleMesh>& example_meshes,
                               const Lights& example_lights,
                               const std::vector<TriangleMesh>& targets,
                               const TransferParameters& params, const ProgressCallback& progress,
                               PreparationCache* cache) {
  const auto t_start = Clock::now();
  validate_transfer_parameters(params);
  if (example_meshes.empty()) bad("no example parts");
  if (targets.empty()) bad("no targets");
  validate_transfer_lights(example_lights);
  tbb::task_arena arena(params.threads > 0 ? params.threads : tbb::task_arena::automatic);
  TransferResult result;
  arena.execute([&] {
    auto t0 = Clock::now();
    const TargetCopies copies = find_target_copies(targets, params, progress);
    const double t_copies = seconds_since(t0);
    t0 = Clock::now();
    std::vector<TriangleMesh> examples, meshes;
    intake_all(example_meshes, targets, copies.solve, &examples, &meshes, progress);
    const double t_intake = seconds_since(t0);
    TransferPlan plan =
        plan_transfer(examples, example_lights, meshes, copies.solve, params, progress);
    plan.timings.insert(plan.timings.begin(), {{"copies", t_copies}, {"intake", t_intake}});
    result = expand_copies(execute_plan(plan, params, progress, cache), copies);
    result.report.threads = arena.max_concurrency();
    result.report.solved_targets =
        static_cast<int>(std::count(copies.solve.begin(), copies.solve.end(), 1));
  });
  report_progress(progress, 1.0, "done");
  result.report.seconds = seconds_since(t_start);
  return result;
}

}  // namespace light_transfer
