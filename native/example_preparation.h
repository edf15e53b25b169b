// The example side of a pair, built once per (example part, voxel size) and shared by every
// target part matched to that example part (METHOD.md 3-6): its frame, and the MST tree or the
// light texture on its shell at that voxel size.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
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

/// Voxel sizes per octave of the pair voxel-size ladder (see pair_voxel_size).
constexpr int kVoxelStepsPerOctave = 8;

/// The voxel size of a pair and its step on the ladder (the cache key beside the example part).
struct PairVoxelSize {
  int step = 0;    ///< h = example_h * 2^(step / kVoxelStepsPerOctave), step >= 0.
  double h = 0.0;  ///< world units.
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
/// @param[in] example_side, target_side  longest bounding-box sides, world units, > 0.
/// @throws std::invalid_argument for resolution < 1 or sides that are not positive and finite.
PairVoxelSize pair_voxel_size(double example_side, double target_side, int resolution);

/// Longest bounding-box side of a mesh, world units (0 for no vertices).
double longest_side(const MatrixX3d& V);

/// What one example part at one voxel size hands to every target part matched to it.
struct ExamplePreparation {
  int example_part = 0;
  PairVoxelSize voxel;
  LayoutMethod method = LayoutMethod::mst;
  PartFrame frame;                            ///< the example's surface frame.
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
