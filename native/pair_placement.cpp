#include "pair_placement.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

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

}  // namespace

PairPlacement place_on_target(const ExamplePreparation& prep, const SurfaceFrame& example_frame,
                              const TriangleMesh& example_part, const Lights& example_lights,
                              const VectorXd& example_offsets, const std::vector<int>& example_rows,
                              const TriangleMesh& target, const TransferParameters& params,
                              std::int64_t voxel_budget, const ProgressCallback& progress) {
  PairPlacement out;
  out.voxel_size = prep.voxel.h;
  auto s = Clock::now();
  if (const auto copy = surface_congruence(example_part, target)) {
    out.voxel_size = prep.voxel.h * copy->transform.scale;
    map_congruent(out, copy->transform, example_lights, example_rows);
    out.t_align = seconds_since(s);
    return out;
  }
  // A near copy (jittered, a few faces missing, open underneath, re-meshed a little coarser):
  // the example's lights mapped by the similarity that fits it.
  if (const auto near = near_congruence(example_part, target)) {
    out.voxel_size = prep.voxel.h * near->transform.scale;
    map_congruent(out, near->transform, example_lights, example_rows);
    out.t_align = seconds_since(s);
    return out;
  }
  out.t_align = seconds_since(s);
  s = Clock::now();
  Placements placed;
  PartFrame frame;
  // The synthesis runs with each side's walls square to the voxel axes (the example's turn was
  // taken by prepare_example); its placements and the target frame are turned back to the world.
  const Matrix3d turn =
      prep.method == LayoutMethod::synthesis ? facade_turn(target) : Matrix3d::Identity();
  const bool turning = !turn.isIdentity() || !prep.turn.isIdentity();
  {
    const TriangleMesh turned_target = turning ? turned(target, turn) : TriangleMesh{};
    const TriangleMesh& shell_mesh = turning ? turned_target : target;
    const VoxelShell shell = voxelize_shell(shell_mesh, prep.voxel.h, voxel_budget, progress);
    out.shell_voxels = shell.centers.rows();
    out.t_voxelize = seconds_since(s);
    s = Clock::now();
    if (turning) {
      SurfaceFrame example_turned{turned(example_frame.frame, prep.turn),
                                  example_frame.samples * prep.turn.transpose()};
      frame = aligned_target_frame(example_turned, shell_mesh, params.seed, progress);
    } else {
      frame = aligned_target_frame(example_frame, target, params.seed, progress);
    }
    out.t_align += seconds_since(s);
    s = Clock::now();
    if (prep.method == LayoutMethod::mst) {
      placed = transfer_mst(*prep.mst, prep.frame, shell, frame, params.mst, progress);
      out.t_mst = seconds_since(s);
    } else {
      SynthesisParameters sp = params.synthesis;
      sp.seed = params.seed;
      placed = transfer_synthesis(*prep.synthesis, shell, frame, sp, progress);
      out.t_synthesis = seconds_since(s);
    }
    if (turning) {
      placed.positions = placed.positions * turn;  // rows: turn^T p
      frame = turned(frame, turn.transpose());
    }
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
