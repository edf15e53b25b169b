#include "pair_placement.h"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "congruent_meshes.h"
#include "detail/match_point_stats.h"
#include "facade_turn.h"
#include "refine_lights.h"
#include "voxel_shell.h"

namespace light_transfer {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Refines the placements onto the target and maps their sources to the example's whole set.
void refine_into(PairPlacement& out, const TriangleMesh& target, const Placements& placed,
                 const Lights& example_lights, const VectorXd& example_offsets,
                 const std::vector<int>& example_rows, const OffsetDirections& directions,
                 const ProgressCallback& progress) {
  RefineParameters rp;
  if (example_lights.size() >= 2) {
    const VectorXd nn = detail::nearest_neighbour_distances(example_lights.positions);
    rp.merge_distance = 0.25 * nn.minCoeff();
  }
  out.merge_radius = std::max(rp.merge_distance, 0.5 * out.voxel_size);
  if (placed.size() == 0) return;
  VectorXi kept;
  out.lights = refine_lights_along(target, placed, example_lights, example_offsets, directions, rp,
                                   &kept, progress);
  const auto n = static_cast<Eigen::Index>(out.lights.size());
  if (kept.size() != n) throw std::runtime_error("transfer: refinement lost track of its lights");
  out.source_a.resize(n);
  out.source_b.resize(n);
  out.blend.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int q = kept[i];
    out.source_a[i] = example_rows[placed.source_a[q]];
    out.source_b[i] = example_rows[placed.source_b[q]];
    out.blend[i] = placed.blend[q];
  }
}

/// The example part's lights carried onto a congruent target part by the similarity.
void map_congruent(PairPlacement& out, const SimilarityTransform& t, const Lights& example_lights,
                   const std::vector<int>& example_rows) {
  const Eigen::Index n = example_lights.size();
  out.congruent = true;
  out.lights = example_lights;
  for (Eigen::Index i = 0; i < n; ++i)
    out.lights.positions.row(i) = t.apply(example_lights.positions.row(i).transpose()).transpose();
  out.lights.radii *= t.scale;
  out.lights.energies *= t.scale * t.scale;
  out.source_a.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) out.source_a[i] = example_rows[static_cast<std::size_t>(i)];
  out.source_b = out.source_a;
  out.blend = VectorXd::Zero(n);
  double merge = 0.0;
  if (n >= 2) merge = 0.25 * detail::nearest_neighbour_distances(out.lights.positions).minCoeff();
  out.merge_radius = std::max(merge, 0.5 * out.voxel_size);
}

/// Whether transfer_mst would give `t`(example part) the example's own lights, one per example
/// light: every chain of the example tree (cut as the MST cuts it, at nodes of degree other than
/// 2 and at non-geodesic edges), its edges measured by their feet's chords under t, keeps its
/// count by the MST's rounding, and no chain or join collapses.  Where it would not (a string on
/// a facade twice as wide gets more lights at the example's spacing, METHOD 6a), the stretched
/// copy is left to the MST.
bool mst_keeps_the_lights(const MstExample& mst, const AffineTransform& t,
                          const MstParameters& params) {
  const MstTree& tree = mst.tree;
  const auto k = static_cast<int>(mst.feet.rows());
  const auto n_edges = static_cast<int>(tree.edges.rows());
  VectorXd ratio = VectorXd::Ones(n_edges);
  std::vector<std::vector<std::pair<int, int>>> adj(static_cast<std::size_t>(k));
  for (int e = 0; e < n_edges; ++e) {
    const int a = tree.edges(e, 0), b = tree.edges(e, 1);
    const Vector3d d = (mst.feet.row(a) - mst.feet.row(b)).transpose();
    if (d.norm() > 0.0) ratio[e] = (t.linear * d).norm() / d.norm();
    adj[static_cast<std::size_t>(a)].emplace_back(b, e);
    adj[static_cast<std::size_t>(b)].emplace_back(a, e);
  }
  const auto geodesic = [&](int e) {
    return tree.kind[e] == static_cast<int>(MstEdgeKind::kGeodesic);
  };
  std::vector<char> end(static_cast<std::size_t>(k), 0), used(static_cast<std::size_t>(n_edges), 0);
  for (int v = 0; v < k; ++v) {
    const auto& nb = adj[static_cast<std::size_t>(v)];
    end[static_cast<std::size_t>(v)] =
        nb.size() != 2 || !geodesic(nb[0].second) || !geodesic(nb[1].second);
  }
  const double alpha = params.insertion_factor;
  for (int start = 0; start < k; ++start) {
    if (!end[static_cast<std::size_t>(start)]) continue;
    for (const auto& [first, first_edge] : adj[static_cast<std::size_t>(start)]) {
      if (used[static_cast<std::size_t>(first_edge)]) continue;
      if (!geodesic(first_edge)) {
        used[static_cast<std::size_t>(first_edge)] = 1;
        if (tree.kind[first_edge] == static_cast<int>(MstEdgeKind::kJoin) &&
            ratio[first_edge] < params.merge_ratio)
          return false;
        continue;
      }
      double spans = 0.0;
      int segments = 0, cur = start, e = first_edge;
      while (true) {
        used[static_cast<std::size_t>(e)] = 1;
        spans += ratio[e];
        ++segments;
        const int next = tree.edges(e, 0) == cur ? tree.edges(e, 1) : tree.edges(e, 0);
        if (end[static_cast<std::size_t>(next)]) break;
        const auto& nb = adj[static_cast<std::size_t>(next)];
        e = nb[0].second == e ? nb[1].second : nb[0].second;
        cur = next;
      }
      if (spans < params.merge_ratio) return false;
      const MstChainCount count = mst_chain_count(alpha, segments, spans, spans);
      if (std::max(1L, std::lround(count.count)) != segments) return false;
    }
  }
  return true;
}

/// A stretched copy's lights (METHOD 7 as the MST's own nodes get it): each example light's foot
/// on the example part mapped by the affine map (a point of the target surface), then refined
/// onto the target with the light's own offset in world units along its direction carried as a
/// normal (the inverse transpose); colour, energy and radius as the example light's.
void map_stretched(PairPlacement& out, const AffineTransform& t, const MstExample& mst,
                   const TriangleMesh& target, const Lights& example_lights,
                   const VectorXd& example_offsets, const std::vector<int>& example_rows,
                   const MatrixX3d& example_directions, const ProgressCallback& progress) {
  const Eigen::Index n = example_lights.size();
  std::vector<int> voxels(static_cast<std::size_t>(n), 0), sources(static_cast<std::size_t>(n));
  std::vector<Vector3d> points(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    points[static_cast<std::size_t>(i)] = t.apply(mst.feet.row(i).transpose());
    sources[static_cast<std::size_t>(i)] = static_cast<int>(i);
  }
  OffsetDirections directions;
  directions.example = example_directions;
  directions.to_target = t.linear.inverse().transpose();
  out.congruent = true;
  refine_into(out, target, copied_placements(voxels, points, sources), example_lights,
              example_offsets, example_rows, directions, progress);
}

/// What the MST or the synthesis lays on the target's shell, and the target frame it was laid
/// in, both in world coordinates.
struct ShellPlacement {
  Placements placed;
  PartFrame frame;
};

/// Voxelizes the target, aligns its frame to the example's and lays the example's method on
/// it; the synthesis runs with each side's walls square to the voxel axes (the example's turn
/// was taken by prepare_example), and its placements and frame are turned back to the world.
/// Stage timings go to `out`.
ShellPlacement lay_on_shell(const ExamplePreparation& prep, const SurfaceFrame& example_frame,
                            const TriangleMesh& target, const TransferParameters& params,
                            std::int64_t voxel_budget, const ProgressCallback& progress,
                            PairPlacement& out) {
  ShellPlacement laid;
  auto s = Clock::now();
  const Matrix3d turn =
      prep.method == LayoutMethod::synthesis ? facade_turn(target) : Matrix3d::Identity();
  const bool turning = !turn.isIdentity() || !prep.turn.isIdentity();
  const TriangleMesh turned_target = turning ? turned(target, turn) : TriangleMesh{};
  const TriangleMesh& shell_mesh = turning ? turned_target : target;
  const VoxelShell shell = voxelize_shell(shell_mesh, prep.voxel.h, voxel_budget, progress);
  out.shell_voxels = shell.centers.rows();
  out.t_voxelize = seconds_since(s);
  s = Clock::now();
  if (turning) {
    const SurfaceFrame example_turned{turned(example_frame.frame, prep.turn),
                                      example_frame.samples * prep.turn.transpose()};
    laid.frame = aligned_target_frame(example_turned, shell_mesh, params.seed, progress);
  } else {
    laid.frame = aligned_target_frame(example_frame, target, params.seed, progress);
  }
  out.t_align += seconds_since(s);
  s = Clock::now();
  if (prep.method == LayoutMethod::mst) {
    laid.placed = transfer_mst(*prep.mst, prep.frame, shell, laid.frame, params.mst, progress);
    out.t_mst = seconds_since(s);
  } else {
    SynthesisParameters sp = params.synthesis;
    sp.seed = params.seed;
    laid.placed = transfer_synthesis(*prep.synthesis, shell, laid.frame, sp, progress);
    out.t_synthesis = seconds_since(s);
  }
  if (turning) {
    laid.placed.positions = laid.placed.positions * turn;  // rows: turn^T p
    laid.frame = turned(laid.frame, turn.transpose());
  }
  return laid;
}

}  // namespace

PairPlacement place_on_target(const ExamplePreparation& prep, const SurfaceFrame& example_frame,
                              const CongruenceSurface& example_part, const Lights& example_lights,
                              const VectorXd& example_offsets, const std::vector<int>& example_rows,
                              const TriangleMesh& target, const TransferParameters& params,
                              std::int64_t voxel_budget, const ProgressCallback& progress) {
  PairPlacement out;
  out.voxel_size = prep.voxel.h;
  auto s = Clock::now();
  // The target's tree and samples, built once for the three tests below.
  const CongruenceSurface target_surface(target);
  if (const auto copy = surface_congruence(example_part, target_surface)) {
    out.voxel_size = prep.voxel.h * copy->transform.scale;
    map_congruent(out, copy->transform, example_lights, example_rows);
    out.t_align = seconds_since(s);
    return out;
  }
  // A near copy (jittered, a few faces missing, open underneath, re-meshed a little coarser):
  // the example's lights mapped by the similarity that fits it.  A copy missing more of its
  // surface (open underneath where the bottom was a third of it) is one when it keeps the place
  // of every light (the surface near each).
  NearCongruenceParameters near_params;
  near_params.lit_places = example_lights.positions;
  if (const auto near = near_congruence(example_part, target_surface, near_params)) {
    out.voxel_size = prep.voxel.h * near->transform.scale;
    map_congruent(out, near->transform, example_lights, example_rows);
    out.t_align = seconds_since(s);
    return out;
  }
  // A stretched copy with the example's own triangles (a prop made taller or wider, moved),
  // where the MST lays one light per example light (predicted from the feet's chords, else as
  // it turns out): the lights at the stretch's image of their feet, their offsets kept in world
  // units (the MST's).  Where the MST keeps the spacing with more or fewer lights (a string on a
  // facade twice as wide, METHOD 6a) it stands; the synthesis repeats its lattice at the
  // example's spacing, so its parts are laid by it.
  std::optional<StretchedCongruence> stretched;
  if (prep.method == LayoutMethod::mst && prep.mst &&
      prep.mst->feet.rows() == example_lights.size())
    stretched = stretched_by_vertex_order(example_part, target_surface);
  const auto lay_stretched = [&] {
    const auto r = Clock::now();
    map_stretched(out, stretched->transform, *prep.mst, target, example_lights, example_offsets,
                  example_rows, prep.light_directions, progress);
    out.t_refine = seconds_since(r);
  };
  if (stretched && mst_keeps_the_lights(*prep.mst, stretched->transform, params.mst)) {
    out.t_align = seconds_since(s);
    lay_stretched();
    return out;
  }
  out.t_align = seconds_since(s);
  const auto [placed, frame] =
      lay_on_shell(prep, example_frame, target, params, voxel_budget, progress, out);
  if (stretched && prep.method == LayoutMethod::mst && placed.size() == example_lights.size()) {
    lay_stretched();
    return out;
  }
  s = Clock::now();
  // Each light's own offset direction, carried from the example into the target like a normal:
  // the inverse transpose of the frames' linear map example -> target.
  OffsetDirections directions;
  directions.example = prep.light_directions;
  const Vector3d scale = (frame.hi - frame.lo).cwiseQuotient(prep.frame.hi - prep.frame.lo);
  directions.to_target = frame.axes * scale.cwiseInverse().asDiagonal() *
                         (prep.turn.transpose() * prep.frame.axes).transpose();
  refine_into(out, target, placed, example_lights, example_offsets, example_rows, directions,
              progress);
  out.t_refine = seconds_since(s);
  return out;
}

}  // namespace light_transfer
