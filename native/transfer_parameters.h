// Every parameter of a run, composed of the stage structs (one source of truth for defaults).
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "mst_transfer.h"
#include "part_descriptor.h"
#include "patch_synthesis.h"
#include "sdf_segmentation.h"
#include "voxel_shell.h"

namespace light_transfer {

/// Voxel size and memory of the pair stage (METHOD.md 3).
struct VoxelizationParameters {
  int resolution = 64;  ///< voxels along the longest side of the larger part of a pair. [4, 1024]
  /// Shell voxels alive at once over the whole run (every example preparation plus every target
  /// shell of the pairs running in parallel; a pair waits for room rather than allocate past it;
  /// a single shell larger than the budget is a clear error). [1000, 2e9]
  std::int64_t voxel_budget = kDefaultVoxelBudget;
};

/// Every parameter of a run.  The stage structs are members, not copies: their defaults are the
/// defaults of the pipeline, the command line, the Python API and the Blender panel.  The flat
/// names of TransferOptions in addon/light_transfer/api.py map onto these members (clusters ->
/// segmentation.clusters, insertion_factor -> mst.insertion_factor, block_size ->
/// synthesis.block_size, resolution -> voxelization.resolution, ...).
struct TransferParameters {
  std::string method = "auto";  ///< "auto" | "mst" | "synthesis", for every example part.
  /// Example part index (in TransferResult::example_parts order) -> "auto" | "mst" | "synthesis";
  /// with segment_example, example mesh index (each of its segments takes the method).
  std::map<int, std::string> method_overrides;
  bool segment_example = false;  ///< split each example mesh into parts by SDF segmentation.
  bool segment_targets = true;   ///< split each target into parts (else each target is one part).
  /// Solve a target that is a copy of an earlier one (rigid motion, reflection, uniform scale)
  /// once and map its lights by the similarity (see transfer_lights; find_congruent_meshes).
  bool reuse_copies = true;
  SegmentationParameters segmentation;  ///< METHOD.md 1 (clusters, smoothing, min_part_area).
  /// Target parts farther than this (descriptor_distance) from every example part get no
  /// lights. [0, inf]; see kDefaultMaxMatchDistance for how the default was measured.
  double max_match_distance = kDefaultMaxMatchDistance;
  VoxelizationParameters voxelization;  ///< METHOD.md 3.
  MstParameters mst;                    ///< METHOD.md 6a.
  SynthesisParameters synthesis;        ///< METHOD.md 6b (its seed is replaced by `seed`).
  std::uint64_t seed = 0;               ///< seeds every random choice.
  int threads = 0;                      ///< worker threads; 0 = all cores. [0, 1024]
};

/// Checks every field of the parameters.
/// @throws std::invalid_argument "transfer: <field> ..." naming the first bad field (flat name).
void validate_transfer_parameters(const TransferParameters& params);

}  // namespace light_transfer
