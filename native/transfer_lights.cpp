#include "transfer_lights.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "detail/match_point_stats.h"
#include "detail/match_surface_sampling.h"
#include "detail/pipeline_parts.h"
#include "layout_classifier.h"
#include "mesh_intake.h"
#include "mst_transfer.h"
#include "patch_synthesis.h"
#include "pca_frame.h"
#include "refine_lights.h"
#include "sdf_segmentation.h"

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

void check_range(const char* name, double v, double lo, double hi, bool lo_open, bool hi_open) {
  const bool ok = !std::isnan(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  if (!ok)
    bad(std::string(name) + " must be in " + (lo_open ? "(" : "[") + str(lo) + ", " + str(hi) +
        (hi_open ? ")" : "]") + " (got " + str(v) + ")");
}

bool is_method(const std::string& m) { return m == "auto" || m == "mst" || m == "synthesis"; }

/// A part of an example or target mesh, ready for matching.
struct Part {
  int mesh = 0;
  int label = 0;
  TriangleMesh geometry;
  VectorXd sdf;  ///< per face of geometry
};

/// Intake + (optional) segmentation of one mesh into parts.
std::vector<Part> make_parts(const TriangleMesh& input, int index, const char* kind, bool segment,
                             const TransferParameters& params, const ProgressCallback& progress,
                             double* intake_s, double* segment_s) {
  auto t0 = Clock::now();
  IntakeResult in;
  try {
    in = intake_mesh(input.V, input.F);
  } catch (const std::invalid_argument& e) {
    bad(std::string(kind) + " " + str(index) + ": " + e.what());
  }
  *intake_s += seconds_since(t0);
  t0 = Clock::now();
  SegmentationParameters sp;
  sp.clusters = params.clusters;
  sp.smoothing = params.smoothing;
  sp.min_part_area = params.min_part_area;
  // The SDF is computed for every mesh (it feeds the descriptors); the labels only when asked.
  Segmentation seg = segment_sdf(in.mesh, sp, progress);
  *segment_s += seconds_since(t0);
  std::vector<Part> parts;
  if (!segment || seg.part_count <= 1) {
    Part p;
    p.mesh = index;
    p.geometry = std::move(in.mesh);
    p.sdf = seg.sdf;
    parts.push_back(std::move(p));
    return parts;
  }
  std::vector<std::vector<int>> faces;
  std::vector<TriangleMesh> pieces =
      detail::split_parts(in.mesh, seg.labels, seg.part_count, &faces);
  for (int l = 0; l < seg.part_count; ++l) {
    if (faces[l].empty()) continue;
    Part p;
    p.mesh = index;
    p.label = l;
    p.geometry = std::move(pieces[l]);
    p.sdf.resize(static_cast<Eigen::Index>(faces[l].size()));
    for (std::size_t i = 0; i < faces[l].size(); ++i)
      p.sdf[static_cast<Eigen::Index>(i)] = seg.sdf[faces[l][i]];
    parts.push_back(std::move(p));
  }
  return parts;
}

Lights select_lights(const Lights& all, const std::vector<int>& rows) {
  Lights out;
  const auto n = static_cast<Eigen::Index>(rows.size());
  out.positions.resize(n, 3);
  out.colors.resize(n, 3);
  out.energies.resize(n);
  out.radii.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    out.positions.row(i) = all.positions.row(rows[i]);
    out.colors.row(i) = all.colors.row(rows[i]);
    out.energies[i] = all.energies[rows[i]];
    out.radii[i] = all.radii[rows[i]];
  }
  return out;
}

/// What the per-pair work of one target part produced.
struct JobResult {
  Lights lights;
  VectorXi source_a, source_b;  ///< global example light indices per output light
  VectorXd blend;
  double voxel_size = 0.0;
  double merge_radius = 0.0;    ///< duplicates from other parts of the target closer than this go
  int merged_across_parts = 0;  ///< lights dropped as duplicates of another part's lights
  double t_voxelize = 0.0, t_align = 0.0, t_mst = 0.0, t_synthesis = 0.0, t_refine = 0.0;
};

/// Surface samples per part for its frame: enough for the PCA to settle well below a voxel.
constexpr int kFrameSamples = 20000;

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

/// METHOD.md 4 computes the PCA frame of the shell voxels; the pipeline uses area-weighted
/// samples of the surface the shell encloses instead (the same distribution without the voxel
/// quantisation), so that a rigidly moved target gets exactly the moved frame (the samples are
/// drawn per face in barycentric coordinates with one seed), and the unit cube spans the exact
/// vertex extremes.  Rigid-motion errors of voxel-centre frames reached 1.7 voxels in tests.
PartFrame surface_frame(const TriangleMesh& mesh, std::uint64_t seed) {
  PartFrame f = pca_frame(detail::sample_surface(mesh, kFrameSamples, seed));
  fit_vertex_bounds(f, mesh.V);
  return f;
}

/// The target's surface frame re-oriented to the example's by align_frame (Chamfer distance of
/// the surface samples where an axis sign or order is ambiguous).
PartFrame aligned_surface_frame(const PartFrame& example_frame, const TriangleMesh& example,
                                const TriangleMesh& target, std::uint64_t seed) {
  const MatrixX3d es = detail::sample_surface(example, kFrameSamples, seed);
  const MatrixX3d ts = detail::sample_surface(target, kFrameSamples, seed);
  PartFrame example_sampled = example_frame;
  PartFrame f = align_frame(example_sampled, es, surface_frame(target, seed), ts);
  fit_vertex_bounds(f, target.V);
  return f;
}

void ratio(double t, double e, double* out) { *out = (t > 0.0 && e > 0.0) ? t / e : 0.0; }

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
  check_range("clusters", p.clusters, 1, 20, false, false);
  check_range("smoothing", p.smoothing, 0.0, 1.0, false, false);
  check_range("min_part_area", p.min_part_area, 0.0, 0.5, false, true);
  check_range("resolution", p.resolution, 4, 1024, false, false);
  check_range("insertion_factor", p.insertion_factor, 0.0, 10.0, true, false);
  check_range("merge_ratio", p.merge_ratio, 0.0, 1.0, false, true);
  if (std::isnan(p.max_match_distance) || p.max_match_distance < 0.0)
    bad("max_match_distance must be >= 0 (got " + str(p.max_match_distance) + ")");
  if (p.block_size != 0) check_range("block_size", p.block_size, 4, 256, false, false);
  check_range("overlap", p.overlap, 0.0, 0.5, true, false);
  check_range("tolerance", p.tolerance, 0.0, 10.0, false, false);
  check_range("threshold", p.threshold, 0.0, 1.0, true, true);
  check_range("voxel_budget", static_cast<double>(p.voxel_budget), 1000, 2e9, false, false);
  check_range("threads", p.threads, 0, 1024, false, false);
}

TransferResult transfer_lights(const std::vector<TriangleMesh>& example_meshes,
                               const Lights& example_lights,
                               const std::vector<TriangleMesh>& targets,
                               const TransferParameters& params, const ProgressCallback& progress) {
  const auto t_start = Clock::now();
  validate_transfer_parameters(params);
  if (example_meshes.empty()) bad("no example parts");
  if (targets.empty()) bad("no targets");
  const int k = example_lights.size();
  if (k == 0) bad("the example has no lights");
  if (example_lights.colors.rows() != k || example_lights.energies.size() != k ||
      example_lights.radii.size() != k)
    bad("light arrays differ in length (positions " + str(k) + ", colors " +
        str(example_lights.colors.rows()) + ", energies " + str(example_lights.energies.size()) +
        ", radii " + str(example_lights.radii.size()) + ")");
  if (!example_lights.positions.allFinite() || !example_lights.colors.allFinite() ||
      !example_lights.energies.allFinite() || !example_lights.radii.allFinite())
    bad("non-finite light positions, colours, energies or radii");
  if ((example_lights.colors.array() < 0.0).any() ||
      (example_lights.energies.array() < 0.0).any() || (example_lights.radii.array() < 0.0).any())
    bad("negative light colours, energies or radii");

  std::mutex progress_mutex;
  double overall = 0.0;
  bool cancelled = false;
  // The caller's callback under a lock; once it has said stop, it is not called again and every
  // task still running stops at its next check.
  const auto ask = [&](double fraction, const std::string& stage) {
    if (cancelled) return false;
    cancelled = !progress(fraction, stage);
    return !cancelled;
  };
  // Sub-stages report under the lock with the pipeline's overall fraction.
  ProgressCallback sub;
  if (progress)
    sub = [&](double, const std::string& stage) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      return ask(overall, stage);
    };
  auto report = [&](double fraction, const std::string& stage) {
    if (!progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    overall = std::max(overall, fraction);
    if (!ask(overall, stage)) throw Cancelled();
  };

  tbb::task_arena arena(params.threads > 0 ? params.threads : tbb::task_arena::automatic);
  TransferResult result;
  arena.execute([&] {
    TransferReport& rep = result.report;
    rep.threads = arena.max_concurrency();
    double t_intake = 0.0, t_segment = 0.0;

    // 1. Intake and segmentation, meshes in parallel; the first failing mesh (in input order)
    // reports its error, whatever the scheduling.
    std::vector<Part> eparts, tparts;
    const std::size_t n_examples = example_meshes.size();
    const std::size_t n_meshes = n_examples + targets.size();
    std::vector<std::vector<Part>> per_mesh(n_meshes);
    std::vector<std::exception_ptr> failure(n_meshes);
    std::vector<double> mesh_intake(n_meshes, 0.0), mesh_segment(n_meshes, 0.0);
    int meshes_done = 0;
    report(0.0, "segmentation");
    tbb::parallel_for(std::size_t{0}, n_meshes, [&](std::size_t m) {
      try {
        const bool is_example = m < n_examples;
        const std::size_t i = is_example ? m : m - n_examples;
        per_mesh[m] = make_parts(is_example ? example_meshes[i] : targets[i], static_cast<int>(i),
                                 is_example ? "example mesh" : "target",
                                 is_example ? params.segment_example : params.segment_targets,
                                 params, sub, &mesh_intake[m], &mesh_segment[m]);
        int now;
        {
          std::lock_guard<std::mutex> lock(progress_mutex);
          now = ++meshes_done;
        }
        report(0.25 * now / static_cast<double>(n_meshes), "segmentation");
      } catch (...) {
        failure[m] = std::current_exception();
      }
    });
    for (std::size_t m = 0; m < n_meshes; ++m) {
      if (failure[m]) std::rethrow_exception(failure[m]);
      t_intake += mesh_intake[m];
      t_segment += mesh_segment[m];
      for (auto& p : per_mesh[m]) (m < n_examples ? eparts : tparts).push_back(std::move(p));
    }
    for (const auto& [part, m] : params.method_overrides)
      if (part >= static_cast<int>(eparts.size()))
        bad("method_overrides: example part " + str(part) + " does not exist (the example has " +
            str(eparts.size()) + " parts)");

    // 2. Each example light belongs to the nearest example part (distance to its surface).
    report(0.25, "assigning example lights to parts");
    auto t0 = Clock::now();
    const int ne = static_cast<int>(eparts.size());
    std::vector<VectorXd> offsets(ne);
    tbb::parallel_for(0, ne, [&](int e) {
      offsets[e] = signed_surface_offsets(eparts[e].geometry, example_lights.positions);
    });
    std::vector<std::vector<int>> light_rows(ne);
    for (int i = 0; i < k; ++i) {
      int best = 0;
      for (int e = 1; e < ne; ++e)
        if (std::abs(offsets[e][i]) < std::abs(offsets[best][i])) best = e;
      light_rows[best].push_back(i);
    }
    std::vector<Lights> elights(ne);
    std::vector<VectorXd> eoffsets(ne);
    for (int e = 0; e < ne; ++e) {
      elights[e] = select_lights(example_lights, light_rows[e]);
      eoffsets[e].resize(static_cast<Eigen::Index>(light_rows[e].size()));
      for (std::size_t j = 0; j < light_rows[e].size(); ++j)
        eoffsets[e][static_cast<Eigen::Index>(j)] = offsets[e][light_rows[e][j]];
    }
    const double t_assign = seconds_since(t0);

    // 3. Descriptors and matching.
    report(0.3, "describing parts");
    t0 = Clock::now();
    const int nt = static_cast<int>(tparts.size());
    std::vector<PartDescriptor> edesc(ne), tdesc(nt);
    DescriptorParameters dp;
    dp.seed = params.seed;
    tbb::parallel_for(0, ne + nt, [&](int i) {
      if (i < ne)
        edesc[i] = describe_part(eparts[i].geometry, eparts[i].sdf, dp);
      else
        tdesc[i - ne] = describe_part(tparts[i - ne].geometry, tparts[i - ne].sdf, dp);
    });
    const double t_describe = seconds_since(t0);
    t0 = Clock::now();
    VectorXd match_distance;
    const VectorXi match = match_parts(edesc, tdesc, params.max_match_distance, &match_distance);
    const double t_match = seconds_since(t0);

    // 4. Layout method per example part with lights.
    t0 = Clock::now();
    std::vector<LayoutMethod> emethod(ne, LayoutMethod::mst);
    rep.example_parts.resize(ne);
    for (int e = 0; e < ne; ++e) {
      ExamplePartReport& er = rep.example_parts[e];
      er.mesh = eparts[e].mesh;
      er.label = eparts[e].label;
      er.face_count = static_cast<int>(eparts[e].geometry.F.rows());
      er.figures = detail::part_figures(elights[e].positions, edesc[e].area);
      if (elights[e].size() == 0) continue;
      const LayoutClassification c = classify_layout(elights[e].positions);
      er.chain_share = c.chain_share;
      er.linearity = c.linearity;
      er.planarity = c.planarity;
      std::string chosen = params.method;
      er.method_source = params.method == "auto" ? "auto" : "option";
      const auto o = params.method_overrides.find(e);
      if (o != params.method_overrides.end() && o->second != "auto") {
        chosen = o->second;
        er.method_source = "override";
      } else if (o != params.method_overrides.end()) {
        chosen = "auto";
        er.method_source = "override";
      }
      emethod[e] = chosen == "auto" ? c.method : parse_layout_method(chosen);
      er.method = layout_method_name(emethod[e]);
    }
    const double t_classify = seconds_since(t0);

    // 5. Per matched target part: voxelize, align, transfer, refine (in parallel).
    rep.target_parts.resize(nt);
    std::vector<int> jobs;
    for (int t = 0; t < nt; ++t) {
      TargetPartReport& tr = rep.target_parts[t];
      tr.target = tparts[t].mesh;
      tr.label = tparts[t].label;
      tr.face_count = static_cast<int>(tparts[t].geometry.F.rows());
      tr.example_part = match[t];
      tr.match_distance = match_distance[t];
      tr.figures.area = tdesc[t].area;
      if (match[t] < 0) {
        tr.skipped = "no example part within max_match_distance " + str(params.max_match_distance) +
                     " (nearest at " + str(match_distance[t]) + ")";
      } else if (elights[match[t]].size() == 0) {
        tr.skipped = "matched example part " + str(match[t]) + ", which has no lights";
      } else {
        jobs.push_back(t);
      }
    }
    std::vector<JobResult> done(jobs.size());
    int finished = 0;
    report(0.35, "transferring lights");
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, jobs.size(), 1),
        [&](const tbb::blocked_range<std::size_t>& range) {
          for (std::size_t j = range.begin(); j != range.end(); ++j) {
            const int t = jobs[j];
            const int e = match[t];
            const TriangleMesh& em = eparts[e].geometry;
            const TriangleMesh& tm = tparts[t].geometry;
            JobResult& out = done[j];
            auto s = Clock::now();
            const double h = voxel_size_for(em.V, tm.V, params.resolution);
            out.voxel_size = h;
            const VoxelShell es = voxelize_shell(em, h, params.voxel_budget, sub);
            const VoxelShell ts = voxelize_shell(tm, h, params.voxel_budget, sub);
            out.t_voxelize = seconds_since(s);
            s = Clock::now();
            const PartFrame ef = surface_frame(em, params.seed);
            const PartFrame tf = aligned_surface_frame(ef, em, tm, params.seed);
            out.t_align = seconds_since(s);
            s = Clock::now();
            Placements placed;
            if (emethod[e] == LayoutMethod::mst) {
              MstParameters mp;
              mp.insertion_factor = params.insertion_factor;
              mp.merge_ratio = params.merge_ratio;
              placed = transfer_mst(es, ef, elights[e].positions, ts, tf, mp, sub);
              out.t_mst = seconds_since(s);
            } else {
              SynthesisParameters spar;
              spar.block_size = params.block_size;
              spar.overlap = params.overlap;
              spar.tolerance = params.tolerance;
              spar.threshold = params.threshold;
              spar.seed = params.seed;
              placed = transfer_synthesis(es, ef, elights[e].positions, ts, tf, spar, sub);
              out.t_synthesis = seconds_since(s);
            }
            s = Clock::now();
            RefineParameters rp;
            if (elights[e].size() >= 2) {
              const VectorXd nn = detail::nearest_neighbour_distances(elights[e].positions);
              rp.merge_distance = 0.25 * nn.minCoeff();
            }
            out.merge_radius = std::max(rp.merge_distance, 0.5 * h);
            if (placed.size() > 0) {
              VectorXi kept;
              out.lights = refine_lights(tm, placed, elights[e], eoffsets[e], rp, &kept);
              const auto n = static_cast<Eigen::Index>(out.lights.size());
              if (kept.size() != n)
                throw std::runtime_error("transfer: refinement lost track of its lights");
              out.source_a.resize(n);
              out.source_b.resize(n);
              out.blend.resize(n);
              for (Eigen::Index i = 0; i < n; ++i) {
                const int q = kept[i];
                out.source_a[i] = light_rows[e][placed.source_a[q]];
                out.source_b[i] = light_rows[e][placed.source_b[q]];
                out.blend[i] = placed.blend[q];
              }
            }
            out.t_refine = seconds_since(s);
            int now;
            {
              std::lock_guard<std::mutex> lock(progress_mutex);
              now = ++finished;
            }
            report(0.35 + 0.6 * now / static_cast<double>(jobs.size()),
                   "transferred target " + str(tparts[t].mesh) + " part " + str(tparts[t].label));
          }
        });

    // 6. Parts of one target matched to the same example part may place the same light twice
    // (e.g. the panes of a lantern each bring the light inside it): drop a light closer than
    // the larger merge radius to a light kept from an earlier part of the same target.
    t0 = Clock::now();
    for (std::size_t j = 0; j < jobs.size();) {
      std::size_t end = j;
      while (end < jobs.size() && tparts[jobs[end]].mesh == tparts[jobs[j]].mesh) ++end;
      for (std::size_t b = j + 1; b < end; ++b) {
        JobResult& d = done[b];
        std::vector<int> keep;
        for (int i = 0; i < d.lights.size(); ++i) {
          bool duplicate = false;
          for (std::size_t a = j; a < b && !duplicate; ++a) {
            const double r = std::max(d.merge_radius, done[a].merge_radius);
            const JobResult& o = done[a];
            for (int k = 0; k < o.lights.size() && !duplicate; ++k)
              duplicate = (o.lights.positions.row(k) - d.lights.positions.row(i)).norm() < r;
          }
          if (!duplicate) keep.push_back(i);
        }
        if (static_cast<int>(keep.size()) == d.lights.size()) continue;
        d.merged_across_parts = d.lights.size() - static_cast<int>(keep.size());
        std::vector<int> rows(keep.begin(), keep.end());
        Lights kept = select_lights(d.lights, rows);
        VectorXi sa(rows.size()), sb(rows.size());
        VectorXd bl(rows.size());
        for (std::size_t i = 0; i < rows.size(); ++i) {
          sa[static_cast<Eigen::Index>(i)] = d.source_a[rows[i]];
          sb[static_cast<Eigen::Index>(i)] = d.source_b[rows[i]];
          bl[static_cast<Eigen::Index>(i)] = d.blend[rows[i]];
        }
        d.lights = std::move(kept);
        d.source_a = std::move(sa);
        d.source_b = std::move(sb);
        d.blend = std::move(bl);
      }
      j = end;
    }
    const double t_dedupe = seconds_since(t0);

    // 7. Collect lights in target-part order and fill the report.
    t0 = Clock::now();
    int total = 0;
    for (const auto& d : done) total += d.lights.size();
    Lights& L = result.lights;
    L.positions.resize(total, 3);
    L.colors.resize(total, 3);
    L.energies.resize(total);
    L.radii.resize(total);
    result.target.resize(total);
    result.example_part.resize(total);
    result.source_a.resize(total);
    result.source_b.resize(total);
    result.blend.resize(total);
    result.method.clear();
    result.method.reserve(total);
    double t_vox = 0, t_align = 0, t_mst = 0, t_syn = 0, t_ref = 0;
    int row = 0;
    for (std::size_t j = 0; j < jobs.size(); ++j) {
      const int t = jobs[j];
      const int e = match[t];
      const JobResult& d = done[j];
      const int n = d.lights.size();
      if (n > 0) {
        L.positions.middleRows(row, n) = d.lights.positions;
        L.colors.middleRows(row, n) = d.lights.colors;
        L.energies.segment(row, n) = d.lights.energies;
        L.radii.segment(row, n) = d.lights.radii;
        result.target.segment(row, n).setConstant(tparts[t].mesh);
        result.example_part.segment(row, n).setConstant(e);
        result.source_a.segment(row, n) = d.source_a;
        result.source_b.segment(row, n) = d.source_b;
        result.blend.segment(row, n) = d.blend;
        for (int i = 0; i < n; ++i) result.method.emplace_back(layout_method_name(emethod[e]));
      }
      row += n;
      TargetPartReport& tr = rep.target_parts[t];
      tr.voxel_size = d.voxel_size;
      tr.merged_across_parts = d.merged_across_parts;
      tr.figures = detail::part_figures(d.lights.positions, tdesc[t].area);
      tr.example_figures = rep.example_parts[e].figures;
      ratio(tr.figures.density, tr.example_figures.density, &tr.density_ratio);
      ratio(tr.figures.median_mst_edge, tr.example_figures.median_mst_edge, &tr.mst_edge_ratio);
      ratio(tr.figures.median_nn_distance, tr.example_figures.median_nn_distance,
            &tr.nn_distance_ratio);
      if (n > 0)
        tr.method = layout_method_name(emethod[e]);
      else
        tr.skipped =
            std::string("the ") + layout_method_name(emethod[e]) + " transfer placed no lights";
      t_vox += d.t_voxelize;
      t_align += d.t_align;
      t_mst += d.t_mst;
      t_syn += d.t_synthesis;
      t_ref += d.t_refine;
    }
    for (int t = 0; t < nt; ++t)
      if (match[t] >= 0) rep.target_parts[t].example_figures = rep.example_parts[match[t]].figures;
    rep.timings = {
        {"intake", t_intake},         {"segmentation", t_segment}, {"light_assignment", t_assign},
        {"descriptors", t_describe},  {"matching", t_match},       {"classification", t_classify},
        {"voxelization", t_vox},      {"alignment", t_align},      {"mst", t_mst},
        {"synthesis", t_syn},         {"refinement", t_ref},       {"cross_part_merge", t_dedupe},
        {"report", seconds_since(t0)}};
  });
  report(1.0, "done");
  result.report.seconds = seconds_since(t_start);
  return result;
}

}  // namespace light_transfer
