// The target side of a pair: place a prepared example's lights on one target part and refine
// them onto its surface (METHOD.md 3-7).
#pragma once

#include <vector>

#include "congruent_meshes.h"
#include "example_preparation.h"
#include "lights.h"
#include "progress.h"
#include "transfer_parameters.h"
#include "types.h"

namespace light_transfer {

/// The lights one target part received from its example part.
struct PairPlacement {
  Lights lights;
  /// Per light, the example lights (rows of the example's whole light set) it inherits from,
  /// blended by `blend` (0 = all a).
  VectorXi source_a, source_b;
  VectorXd blend;
  double voxel_size = 0.0;    ///< h of the pair, world units.
  double merge_radius = 0.0;  ///< lights of other parts of the target closer than this merge.
  int merged_across_parts = 0;
  bool congruent = false;         ///< the target part is a similarity copy of the example part.
  std::int64_t shell_voxels = 0;  ///< voxels of the target shell.
  double t_voxelize = 0.0, t_align = 0.0, t_mst = 0.0, t_synthesis = 0.0, t_refine = 0.0;
};

/// A target part that is the example part up to a similarity (surface_congruence: moved,
/// rotated, mirrored, uniformly scaled by s, re-triangulated) gets the example part's lights
/// mapped by it: positions by the similarity, radii x s, energies x s^2, colours as they are
/// (the lights a copy scaled with its example would have; PairPlacement::congruent says so).
/// A near copy (near_congruence) likewise.  Where the preparation's method is the MST, a target
/// part with the example part's own triangles under an affine map (stretched_by_vertex_order: a
/// prop made taller or wider, moved) on which the MST lays one light per example light
/// (predicted from the example tree's chords under the map, else as transfer_mst turns out) gets
/// each light at the map's image of its foot, refined with its own offset in world units along
/// its direction carried as a normal (congruent too); otherwise the MST's lights stand.
/// Any other target part: voxelizes it at the preparation's h, aligns its frame to the example's,
/// places the lights by the preparation's method and refines them onto the target surface with the
/// example offsets (merge distance a quarter of the example part's smallest light spacing).
/// @param[in] example_part     the example part's geometry (after intake), as the congruence
///                             tests read it (one for every target part matched to it).
/// @param[in] example_lights   the example part's lights (as ExampleLights::lights[e]).
/// @param[in] example_offsets  their signed offsets to the example part.
/// @param[in] example_rows     their rows in the example's whole light set.
/// @param[in] example_frame    the example part's surface frame (prep.frame's samples).
/// @param[in] voxel_budget     most voxels of the target shell.
/// @throws std::invalid_argument from the stages; std::runtime_error when refinement loses
///         lights; Cancelled when progress says stop.
PairPlacement place_on_target(const ExamplePreparation& prep, const SurfaceFrame& example_frame,
                              const CongruenceSurface& example_part, const Lights& example_lights,
                              const VectorXd& example_offsets, const std::vector<int>& example_rows,
                              const TriangleMesh& target, const TransferParameters& params,
                              std::int64_t voxel_budget, const ProgressCallback& progress = {});

}  // namespace light_transfer
