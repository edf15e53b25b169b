// The one-call pipeline: example parts + lights + targets -> lights on every target (METHOD.md).
// Shared by the command line, the Blender operator and headless scripts (via light_transfer.api).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "lights.h"
#include "part_descriptor.h"
#include "progress.h"
#include "sdf_segmentation.h"
#include "types.h"
#include "voxel_shell.h"

namespace light_transfer {

/// Every parameter of a run, with the names of TransferOptions in addon/light_transfer/api.py.
struct TransferParameters {
  std::string method = "auto";  ///< "auto" | "mst" | "synthesis", for every example part.
  /// Example part index (in TransferResult::example_parts order) -> "auto" | "mst" | "synthesis".
  std::map<int, std::string> method_overrides;
  bool segment_example = false;   ///< split each example mesh into parts by SDF segmentation.
  bool segment_targets = true;    ///< split each target into parts (else each target is one part).
  int clusters = 5;               ///< SDF soft clusters k. [1, 20]
  double smoothing = 0.26;        ///< SDF graph-cut smoothing lambda. [0, 1]
  double min_part_area = 0.005;   ///< parts below this share of the area merge. [0, 0.5)
  int resolution = 64;            ///< voxels along the longest side of the larger part. [4, 1024]
  double insertion_factor = 1.0;  ///< MST alpha. (0, 10]
  double merge_ratio = 0.5;       ///< MST collapse ratio. [0, 1)
  /// Target parts farther than this (descriptor_distance) from every example part get no
  /// lights. [0, inf]; see kDefaultMaxMatchDistance for how the default was measured.
  double max_match_distance = kDefaultMaxMatchDistance;
  int block_size = 0;          ///< synthesis block B in texels; 0 = from the spacing. 0 or [4, 256]
  double overlap = 1.0 / 6.0;  ///< synthesis overlap share of B. (0, 0.5]
  double tolerance = 0.1;      ///< synthesis candidate tolerance. [0, 10]
  double threshold = 0.5;      ///< synthesis light-texture threshold. (0, 1)
  std::int64_t voxel_budget = kDefaultVoxelBudget;  ///< shell voxels per part. [1000, 2e9]
  std::uint64_t seed = 0;                           ///< seeds every random choice.
  int threads = 0;                                  ///< worker threads; 0 = all cores. [0, 1024]
};

/// Light count, area and spacing figures of one part (METHOD.md "What a run reports").
struct PartFigures {
  int light_count = 0;
  double area = 0.0;                ///< surface area, world units^2.
  double density = 0.0;             ///< light_count / area, lights per world unit^2.
  double median_mst_edge = 0.0;     ///< median edge of the lights' Euclidean MST (0 for < 2).
  double median_nn_distance = 0.0;  ///< median nearest-neighbour distance (0 for < 2).
};

/// One example part: where it came from, its lights and its layout method.
struct ExamplePartReport {
  int mesh = 0;   ///< index of the example mesh.
  int label = 0;  ///< part label within that mesh (0 when not segmented).
  int face_count = 0;
  std::string method;         ///< "mst" | "synthesis" ("" for a part without lights).
  std::string method_source;  ///< "auto" | "option" | "override" ("" without lights).
  double chain_share = 0.0;   ///< classifier figures (see LayoutClassification).
  double linearity = 0.0;
  double planarity = 0.0;
  PartFigures figures;
};

/// One target part: its match, the method used and its figures beside the example part's.
struct TargetPartReport {
  int target = 0;  ///< index of the target mesh.
  int label = 0;   ///< part label within the target (0 when not segmented).
  int face_count = 0;
  int example_part = -1;        ///< matched example part, -1 for no match.
  double match_distance = 0.0;  ///< descriptor distance to the nearest example part.
  std::string method;           ///< method that placed its lights ("" when it got none).
  double voxel_size = 0.0;      ///< h of the pair, world units (0 when skipped).
  /// Lights dropped because an earlier part of the same target already had one within the
  /// merge radius (the larger of a quarter of the example spacing and half a voxel).
  int merged_across_parts = 0;
  PartFigures figures;
  PartFigures example_figures;
  double density_ratio = 0.0;  ///< target / example (0 when either is 0).
  double mst_edge_ratio = 0.0;
  double nn_distance_ratio = 0.0;
  std::string skipped;  ///< why it got no lights ("" when it got some).
};

/// The whole report of a run.
struct TransferReport {
  std::vector<ExamplePartReport> example_parts;
  std::vector<TargetPartReport> target_parts;
  /// Seconds per stage, in pipeline order (stages run per part are summed over parts).
  std::vector<std::pair<std::string, double>> timings;
  double seconds = 0.0;  ///< wall-clock time of the whole call.
  int threads = 0;       ///< worker threads used.
};

/// The lights of every target, in order of target, target part, then placement.
struct TransferResult {
  Lights lights;
  VectorXi target;                  ///< #K index of the target each light belongs to.
  VectorXi example_part;            ///< #K example part it came from.
  std::vector<std::string> method;  ///< #K "mst" | "synthesis".
  /// #K example lights (indices into example_lights) each light inherits from: source_a and
  /// source_b blended by `blend` (0 = all a); a == b for a light copied from one example light.
  VectorXi source_a, source_b;
  VectorXd blend;
  TransferReport report;
};

/// Checks every field of the parameters.
/// @throws std::invalid_argument "transfer: <field> ..." naming the first bad field.
void validate_transfer_parameters(const TransferParameters& params);

/// Runs the whole method: intake every mesh; segment the example meshes (segment_example) and
/// targets (segment_targets) into parts; assign each example light to the nearest example part;
/// describe and match parts; for each matched target part whose example part has lights:
/// voxelize both at the pair's h, align their PCA frames, transfer by the part's layout method
/// and refine onto the target surface with the example offsets (merge distance a quarter of the
/// example part's smallest light spacing).  Target parts are processed in parallel; the output
/// does not depend on the thread count.
/// @param[in] example_parts  example meshes in world units (each one part unless segmented).
/// @param[in] example_lights the example's lights, world units, K >= 1.
/// @param[in] targets        target meshes in world units.
/// @throws std::invalid_argument "transfer: ..." (or a stage's message) for bad meshes, no
///         lights, no example or target, or bad parameters; Cancelled when progress says stop;
///         std::runtime_error when a stage fails.
TransferResult transfer_lights(const std::vector<TriangleMesh>& example_parts,
                               const Lights& example_lights,
                               const std::vector<TriangleMesh>& targets,
                               const TransferParameters& params = {},
                               const ProgressCallback& progress = {});

}  // namespace light_transfer
