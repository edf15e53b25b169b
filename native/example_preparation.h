// The example side of a pair, built once per (example part, voxel size) and shared by every
// target part matched to that example part (METHOD.md 3-6): its frame, and the MST tree or the
// light texture on its shell at that voxel size.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

#include "layout_classifier.h"
#include "lights.h"
#include "mst_transfer.h"
#include "patch_synthesis.h"
#include "pca_frame.h"
#include "progress.h"
#include "transfer_parameters.h"
#include "types.h"

namespace light_transfer {

/// Surface samples per part for its alignment (align_frame compares an even-stride 2,048 of
/// them; the frame's moments come from an exact quadrature, not from these).
constexpr int kFrameSamples = 4096;

/// A part's frame and the surface samples it was computed from (kFrameSamples area-weighted
/// samples drawn per face in barycentric coordinates with one seed, so a rigidly moved part gets
/// exactly the moved frame); the frame's unit cube spans the exact vertex extremes.  METHOD.md 4
/// takes the PCA of the shell voxels; the surface has the same distribution without the voxel
/// quantisation (rigid-motion errors of voxel-centre frames reached 1.7 voxels in tests).
struct SurfaceFrame {
  PartFrame frame;
  MatrixX3d samples;  ///< kFrameSamples x 3, world units.
};

/// The surface frame of a part (deterministic for a seed).
/// @throws std::invalid_argument for an empty or zero-area mesh.
SurfaceFrame surface_frame(const TriangleMesh& part, std::uint64_t seed);

/// The target's surface frame re-oriented to the example's by align_frame (Chamfer distance of
/// the surface samples where an axis sign or order is ambiguous).
/// @param[in] progress  passed to align_frame (a cancel between candidate orientations).
PartFrame aligned_target_frame(const SurfaceFrame& example, const TriangleMesh& target,
                               std::uint64_t seed, const ProgressCallback& progress = {});
/// aligned_target_frame from the target's surface frame already sampled (surface_frame(target,
/// seed)), for callers that use its samples too.
PartFrame aligned_target_frame(const SurfaceFrame& example, const SurfaceFrame& target_frame,
                               const TriangleMesh& target, const ProgressCallback& progress = {});

/// Voxel sizes per octave of the pair voxel-size ladder (see pair_voxel_size).
constexpr int kVoxelStepsPerOctave = 8;

/// The synthesis resolves an example's light pattern when its lights lie at least this many
/// voxels apart (median nearest-neighbour spacing / h).  Measured (lights on a lattice, target
/// stretched 1.5x, resolution swept): below about 1.3 the quilted texture loses lights (the
/// paper's castle wall at 0.62: 8 of about 372; a plate, a round tower and a box building at
/// 0.86-0.93: 64-70 % of theirs; the tower and the building at 1.08: 96 % and 93 %); at 1.31-1.36
/// the castle wall gets 346-380 and the tower 96-100 %; at 1.4-1.53 every one keeps its count
/// (castle wall 374, tower 99-100 %).  Rounding down onto the ladder gives 1.4 to 1.53.
constexpr double kSynthesisVoxelsPerSpacing = 1.4;

/// Below this many voxels per spacing the synthesis loses most of the pattern (a third of the
/// lights and more at 0.9 voxels); voxel_spacing_note says so.
constexpr double kSynthesisMinVoxelsPerSpacing = 1.0;

/// A synthesis pair's voxel is refined at most this many times below the METHOD's h (16 x the
/// shell voxels), whatever the budgets allow: an example whose lights come in tight clusters (two
/// lights a few centimetres apart in each window) would otherwise ask for shells of millions of
/// voxels and minutes of work.  The castle wall needs 2.4.
constexpr double kMaxSpacingRefinement = 4.0;

/// What bounds a pair's voxel size besides METHOD.md's rule.
struct VoxelLimits {
  /// Light spacing the pair must resolve (world units): h <= spacing / kSynthesisVoxelsPerSpacing.
  /// 0 = none (the MST, which measures geodesics between lights, keeps the METHOD's h).
  double spacing = 0.0;
  /// Finest h the run's budgets allow for the pair (finest_voxel_size); 0 = no bound.
  double min_h = 0.0;
};

/// The voxel size of a pair and its step on the ladder (the cache key beside the example part).
struct PairVoxelSize {
  int step = 0;           ///< h = example_h * 2^(step / kVoxelStepsPerOctave); < 0 when refined.
  double h = 0.0;         ///< world units.
  double method_h = 0.0;  ///< METHOD.md's h on the ladder (step >= 0), world units.
  double spacing_voxels = 0.0;  ///< limits.spacing / h (0 without a spacing).
  /// The budgets (or kMaxSpacingRefinement) kept h above spacing / kSynthesisVoxelsPerSpacing.
  bool budget_bound = false;
};

/// h of an (example part, target part) pair.  METHOD.md 3: h = longest bounding-box side of the
/// larger part / resolution, both parts in the same world units.  When the example part is the
/// larger one (or as large), that is exactly example_side / resolution, the same for every such
/// target, so all of them share one preparation.  When the target is larger, h is rounded up to
/// the next step of a geometric ladder above the example's h (8 steps per octave): at most 9 %
/// coarser than the METHOD's h (the longer side gets between resolution / 1.09 and resolution
/// voxels), never finer (so the voxel count never exceeds the METHOD's), and targets of similar
/// sizes share a preparation.  Both shells of the pair still use the one h, so the METHOD's
/// invariant (both parts measured in the same units) holds.
/// With limits.spacing: where that h is coarser than spacing / kSynthesisVoxelsPerSpacing, h is
/// that bound rounded down onto the ladder (negative steps; 1.4 to 1.53 voxels per spacing), so
/// an example whose lights lie closer than the METHOD's voxels keeps its pattern; the bound
/// depends on the example part only, so every target of it that needs refining shares one
/// preparation.  h never goes below limits.min_h nor below the METHOD's h / kMaxSpacingRefinement
/// (rounded up onto the ladder; budget_bound says so), nor above the METHOD's h.
/// @param[in] example_side, target_side  longest bounding-box sides, world units, > 0.
/// @throws std::invalid_argument for resolution < 1, sides that are not positive and finite, or
///         limits that are negative or not finite.
PairVoxelSize pair_voxel_size(double example_side, double target_side, int resolution,
                              const VoxelLimits& limits = {});

/// Finest h at which a shell of the given surface area stays well within the run's budgets:
/// estimate_shell_voxels(area, h) at most half of voxel_budget (voxelize_shell's own estimate
/// counts folds too, up to 1.7x the real count) and area / h^2 at most a quarter of
/// kMaxQuiltTexels (a quilting canvas of that shell, run_budgets.h).
/// @param[in] area  world units^2, >= 0 (0 gives 0: no bound).
double finest_voxel_size(double area, std::int64_t voxel_budget);

/// The median nearest-neighbour spacing of an example part's lights (world units; 0 for fewer
/// than two lights): what VoxelLimits::spacing asks a synthesis pair to resolve.
double light_spacing(const MatrixX3d& lights);

/// What a target part's report says about its pair's voxels: empty, or (when the budgets or
/// kMaxSpacingRefinement kept h above spacing / kSynthesisVoxelsPerSpacing) a warning that lights
/// may be lost, or most of them below kSynthesisMinVoxelsPerSpacing, naming what to raise.  The
/// pair still runs at that h: part of a pattern (or a clustered pattern's one light per cluster)
/// is more than none.
/// @param[in] voxel_budget  the run's, named in the text.
std::string voxel_spacing_note(const PairVoxelSize& voxel, double spacing,
                               std::int64_t voxel_budget);

/// Longest bounding-box side of a mesh, world units (0 for no vertices).
double longest_side(const MatrixX3d& V);

/// What one example part at one voxel size hands to every target part matched to it.
struct ExamplePreparation {
  int example_part = 0;
  PairVoxelSize voxel;
  LayoutMethod method = LayoutMethod::mst;
  /// The example's surface frame (for synthesis, in the turned coordinates below).
  PartFrame frame;
  /// For synthesis, the rotation the part, its lights and its frame were turned by before the
  /// shell was voxelized (facade_turn: walls square to the voxel axes); identity for the MST.
  Matrix3d turn = Matrix3d::Identity();
  std::optional<MstExample> mst;              ///< set for method mst.
  std::optional<SynthesisExample> synthesis;  ///< set for method synthesis.
  std::int64_t shell_voxels = 0;              ///< voxels of the example shell it was built from.
  /// K x 3 unit direction from each light's closest point on the part to the light (zero on the
  /// surface), for refine_lights_along.
  MatrixX3d light_directions;
  double seconds_voxelize = 0.0, seconds_prepare = 0.0;
};

/// Voxelizes the example part at voxel.h (within voxel_budget) and prepares its layout method.
/// The example shell is freed on return; what remains is O(lights + texels).
/// @throws std::invalid_argument from the stages (voxel budget, no lights...); Cancelled.
ExamplePreparation prepare_example(int example_part, const TriangleMesh& part,
                                   const SurfaceFrame& frame, const MatrixX3d& lights,
                                   LayoutMethod method, const PairVoxelSize& voxel,
                                   const TransferParameters& params, std::int64_t voxel_budget,
                                   const ProgressCallback& progress);

/// Preparations keyed by (example part, voxel step): a caller may keep one across runs of the
/// same example part with the same parameters and targets of the same sizes.  Thread-safe.
class PreparationCache {
 public:
  using Key = std::pair<int, int>;  ///< (example part, PairVoxelSize::step)
  /// The stored preparation, or null.
  std::shared_ptr<const ExamplePreparation> find(const Key& key) const;
  /// Stores a preparation (replaces one with the same key).
  void store(std::shared_ptr<const ExamplePreparation> prep);
  std::size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::map<Key, std::shared_ptr<const ExamplePreparation>> items_;
};

}  // namespace light_transfer
