// Patch-synthesis (image quilting) transfer of a 2-D light pattern (METHOD.md 6b).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "facade_lattice.h"
#include "image_quilting.h"
#include "lights.h"
#include "pca_frame.h"
#include "progress.h"
#include "surface_parameterization.h"
#include "voxel_shell.h"

namespace light_transfer {

struct SynthesisParameters {
  int block_size = 0;             ///< B in texels; 0 = 4 x median light spacing clamped to [8, 64].
  double overlap = 1.0 / 6.0;     ///< overlap as a share of B. (0, 0.5]
  double tolerance = 0.1;         ///< candidates within (1 + tolerance) x best error. [0, 10]
  double threshold = 0.5;         ///< light-texture threshold for peaks. (0, 1)
  std::uint64_t seed = 0;         ///< seeds the random candidate choice.
  double footprint_sigma = 0.75;  ///< Gaussian footprint of a light, texels. [0.3, 4]
  /// Cost per squared texel of deviating from the aligned source position (the target texel
  /// shifted by the normal-registration offset), where that position exists in the example; keeps
  /// an example on itself an exact copy and window rows on floors.  [0, 1]; 0 = plain quilting. One
  /// light's footprint mismatch costs about pi sigma^2 = 1.8, so the default only breaks near-ties.
  double align_weight = 2e-3;
  /// Non-maximum suppression distance between light positions, texels; 0 = automatic
  /// (half the 10th percentile of the example's nearest-neighbour spacing, at least 0.5). [0, 64]
  double nms_distance = 0.0;
};

/// Everything transfer_synthesis computes, for diagnostics and tests.
struct SynthesisReport {
  Placements placements;
  TexelGrid example_grid, target_grid;  ///< the two parameterisations (same kind and axis).
  MaskedImage example_texture;          ///< painted light texture; label = example light index.
  MaskedImage target_texture;           ///< the quilted texture.
  int block_size = 0, overlap = 0;      ///< texels, as used.
  double nms_distance = 0.0;            ///< texels, as used.
  double median_spacing = 0.0;          ///< median nearest-neighbour light spacing, texels.
  Eigen::Vector2i align_offset = Eigen::Vector2i::Zero();  ///< (rows, cols) target -> example.
  int lights_painted = 0;  ///< example lights represented in the texture (not on caps).
  /// True when the facade lattices placed the lights (see transfer_synthesis); the grids and
  /// textures are then empty.
  bool facade = false;
  int facade_regions = 0;  ///< the target's major planar regions (facade path only).
};

/// The example side of the synthesis, computed once per (example part, voxel size) and shared by
/// every target: the parameterisation, the example's grid, its painted light texture and the
/// per-light figures the peaks are matched with (see transfer_synthesis for what each is).
struct SynthesisExample {
  ParameterizationParameters parameterization;  ///< kind and axis (the target gets the same).
  TexelGrid grid;                               ///< the example's grid.
  PartFrame frame;                              ///< the example frame it was built in.
  MaskedImage texture;                          ///< painted light texture; label = light index.
  std::vector<Eigen::Vector3f> texel_normals;   ///< per texel, for registration (align_weight).
  std::vector<Eigen::Vector2d> fraction;        ///< K sub-texel offset of each light's impulse.
  std::vector<Vector3d> light_normal;           ///< K frame-local normal of each light's surface.
  std::vector<double> light_depth;              ///< K depth below the facade, world units.
  double median_spacing = 0.0;                  ///< median nearest-neighbour spacing, texels.
  double spacing_q10 = 0.0;                     ///< its 10th percentile, texels.
  int lights_painted = 0;                       ///< lights represented (not on caps).
  /// Set when the example is a building (is_building on facade_regions with up = +Z) whose lit
  /// region kinds hold lattices (FacadeLightModel::lattice_like) carrying at least 80 % of its
  /// lights: targets that are buildings too get the lattices region by region.
  std::optional<FacadeLightModel> facade;
  /// With a facade model: the example's principal axes lie on its major regions' normals
  /// (axes_on_regions), so a target's principal frame tells its up only where the target's axes
  /// do too.
  bool facade_axes_on_regions = false;
  /// With a facade model: the example's end_width_ratio along its up (its top's width over its
  /// base's), which tells a target lying on its side which end is its top.
  double facade_top_to_base = 1.0;
  /// With a facade model: the example's principal extents (PartFrame hi - lo, but a square
  /// footprint's tied axes measured on its least-area rectangle), for like_proportioned.
  Vector3d facade_extents = Vector3d::Ones();
  /// With a facade model on world up and a grid whose rows run within 25 degrees of it: the
  /// continuous row of the example's base (its lowest surface point), so that a target taking
  /// the texture path (no building itself: a round tower) gets its rows counted from its base.
  std::optional<double> base_row;
  /// False when the texture side could not be built (every light on a tower unwrap's caps) but
  /// the facade model holds: every target then takes the facade path.
  bool quilting = true;
};

/// World up for the facade regions (Blender's +Z).
inline const Vector3d kFacadeUp = Vector3d::UnitZ();
/// A target's up read from its principal frame within this cosine of world up (10 degrees)
/// gives way to world up where the target stands on it as a building.
inline constexpr double kUpSnapCosine = 0.98480775301220806;

/// The example half of transfer_synthesis (parameterisation, light texture).
/// @throws std::invalid_argument "synthesis: ..." as transfer_synthesis; Cancelled on request.
SynthesisExample prepare_synthesis_example(const VoxelShell& example_shell,
                                           const PartFrame& example_frame,
                                           const MatrixX3d& example_lights,
                                           const SynthesisParameters& params = {},
                                           const ProgressCallback& progress = {});

/// The target half: quilting and peaks on a prepared example (report without example grids).
SynthesisReport transfer_synthesis_report(const SynthesisExample& example,
                                          const VoxelShell& target_shell,
                                          const PartFrame& target_frame,
                                          const SynthesisParameters& params = {},
                                          const ProgressCallback& progress = {});

/// transfer_synthesis on a prepared example.
Placements transfer_synthesis(const SynthesisExample& example, const VoxelShell& target_shell,
                              const PartFrame& target_frame, const SynthesisParameters& params = {},
                              const ProgressCallback& progress = {});

/// Synthesises the target part's lights from the example part's.  Texels and lattices keep world
/// units, so the density in lights per square metre is kept.
///
/// Buildings (facade path): when the example is a building (SynthesisExample::facade) and the
/// target's facade_regions make a building too (is_building), lay_facade_lights places the lights
/// region by region: walls by facing, roofs and undersides each get their kind's lattice, or none
/// where the example leaves that kind unlit.  The target's up is +Z, or, when the two frames
/// correspond along up (a rotated copy: see target_to_example in patch_synthesis.cpp), the
/// target's matching frame axis signed towards +Z.  No random choice: the seed is not used.
///
/// Otherwise (texture path), image quilting:
/// Steps: choose_parameterization on the example shell and lights (the target gets the same kind
/// and axis, the frames being aligned); parameterize_shell both; paint each example light as a
/// Gaussian footprint (peak 1, max-combined) at its continuous texel position (the surface_uv of
/// its nearest usable voxel plus its tangential offset from that voxel's surface point along the
/// grid's chart; where that chart fails, the mean texel position of the usable example voxels
/// within 1.5 h of it on the same face, normals within 25 degrees of the nearest one's), and
/// its index in the label channel at its own texel only (so a light stays one labelled texel where
/// footprints of lights 2 texels apart merge into a ridge); quilt_image at the target's grid size
/// and mask with B, overlap B x overlap, the tolerance, the seed and align_weight (aligned position
/// = same texel offset from the grid origin; the first block and every block of a same-size target
/// are then exact copies); candidates = labelled texels whose value is >= threshold, at the texel
/// plus their source light's sub-texel offset; non-maximum suppression drops a candidate when one
/// of larger value (ties: earlier in raster order) lies within nms_distance of it (continuous
/// positions, so lights two texels apart that rounding put into adjacent texels both stay); each
/// peak goes to the target voxel of its 3 x 3 texels minimising: squared distance from its
/// surface point's surface_uv to the peak's position + 0.25 (distance off the surface / h)^2 + 2 (1
/// - cosine between the frame-local normals of the voxel and of the source light's surface; front
/// and back walls share a plane projection's texels) + 0.5 (difference of depth below the facade /
/// h)^2 (a tower's inner walls and ledges share the facade's texels); one placement per voxel.  A
/// placement's position is the continuous surface point of its peak (the voxel's closest surface
/// point moved along the chart by the peak's remaining texel offset, up to 1.5 texels), so it does
/// not depend on where the voxels sit on the lattice; source_a = source_b = the example light of
/// the peak's label, blend 0. Lights on the caps of a tower unwrap (roofs) are not represented (see
/// lights_painted).
/// @param[in] example_lights  K x 3 world positions of the example part's lights (K >= 1).
/// @throws std::invalid_argument "synthesis: ..." for empty shells or lights, non-finite
///         positions, or parameters out of range; Cancelled on request.
Placements transfer_synthesis(const VoxelShell& example_shell, const PartFrame& example_frame,
                              const MatrixX3d& example_lights, const VoxelShell& target_shell,
                              const PartFrame& target_frame, const SynthesisParameters& params = {},
                              const ProgressCallback& progress = {});

/// transfer_synthesis with its intermediate grids and textures.  Same arguments and errors.
SynthesisReport transfer_synthesis_report(
    const VoxelShell& example_shell, const PartFrame& example_frame,
    const MatrixX3d& example_lights, const VoxelShell& target_shell, const PartFrame& target_frame,
    const SynthesisParameters& params = {}, const ProgressCallback& progress = {});

}  // namespace light_transfer
