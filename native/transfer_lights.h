// The one-call pipeline: example parts + lights + targets -> lights on every target (METHOD.md).
// Shared by the command line, the Blender operator and headless scripts (via light_transfer.api).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "congruent_meshes.h"
#include "example_preparation.h"
#include "lights.h"
#include "progress.h"
#include "transfer_parameters.h"
#include "transfer_stages.h"
#include "types.h"

namespace light_transfer {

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
  /// What may be wrong with its lights ("" when nothing): e.g. the synthesis could not refine
  /// its voxels to the example's light spacing within the budgets (voxel_spacing_note).
  std::string warning;
  /// The target whose solution this one's lights are moved from (a copy of it up to a similarity,
  /// found after intake; figures scaled with it), or -1 when it was solved itself.
  int copy_of = -1;
};

/// The whole report of a run.
struct TransferReport {
  std::vector<ExamplePartReport> example_parts;
  std::vector<TargetPartReport> target_parts;
  /// Seconds per stage, in pipeline order (stages run per part are summed over parts).
  std::vector<std::pair<std::string, double>> timings;
  double seconds = 0.0;          ///< wall-clock time of the whole call.
  int threads = 0;               ///< worker threads used.
  int solved_targets = 0;        ///< targets solved (the others are copies of these).
  int preparations = 0;          ///< (example part, voxel size) preparations built.
  std::int64_t peak_voxels = 0;  ///< most shell voxels held at once (VoxelBudget).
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

/// What the stages before the pairs produce (METHOD.md 1, 2, 8), ready for execute_plan.
struct TransferPlan {
  std::vector<TransferPart> example_parts, target_parts;
  ExampleLights example_lights;
  PartMatches matches;
  std::vector<ExampleMethod> methods;
  /// Seconds of the stages run so far (intake, segmentation, light_assignment, descriptors...).
  std::vector<std::pair<std::string, double>> timings;
};

/// Checks the example's lights (sizes, finite, non-negative).
/// @throws std::invalid_argument "transfer: ..." for no lights or bad arrays.
void validate_transfer_lights(const Lights& lights);

/// Stages 1-4 on meshes already through intake_for_transfer: parts (segmentation, meshes in
/// parallel), example lights per part, descriptors and matches, layout methods.  Targets with
/// solve[t] == 0 get no parts (their lights come from a copy); an empty solve means all.
/// @throws std::invalid_argument as transfer_lights; Cancelled when progress says stop.
TransferPlan plan_transfer(const std::vector<TriangleMesh>& example_meshes, const Lights& lights,
                           const std::vector<TriangleMesh>& target_meshes,
                           const std::vector<char>& solve, const TransferParameters& params,
                           const ProgressCallback& progress = {});

/// Stages 5-7 on a plan: one preparation per (example part, voxel step) used by a matched target
/// part (taken from `cache` when it holds one, and stored there), every pair placed in parallel
/// within one voxel budget, cross-part merge, then the lights in target-part order.  The
/// result's report lists the plan's target parts.  Deterministic whatever the thread count.
/// @throws std::invalid_argument from the stages; Cancelled when progress says stop.
TransferResult execute_plan(const TransferPlan& plan, const TransferParameters& params,
                            const ProgressCallback& progress = {},
                            PreparationCache* cache = nullptr);

/// The plan restricted to the target parts of the given target meshes (a shard for execute_plan
/// elsewhere: the example side is kept whole).  execute_plan of disjoint shards, merged by
/// merge_results in target order, gives the lights of execute_plan on the whole plan.
/// @throws std::invalid_argument for a negative target index.
TransferPlan select_targets(const TransferPlan& plan, const std::vector<int>& targets);

/// Results of execute_plan on shards of disjoint targets, concatenated in the order given:
/// lights and report rows in order, timings summed by stage, preparations summed, peak voxels
/// and seconds the largest, threads the most.  The example rows come from the first result.
TransferResult merge_results(const std::vector<TransferResult>& shards);

/// intake_for_transfer of every example mesh and of every target with solve[t] != 0 (all when
/// solve is empty; the others are left empty), meshes in parallel, in input order.
/// @throws std::invalid_argument naming the first bad mesh in input order, or for a solve of
///         the wrong length; Cancelled when progress says stop.
/// progress is called as progress(fraction, "mesh intake") over [0, 0.02] of the run and
/// cancels within the meshes' intake pieces (intake_mesh).
void intake_all(const std::vector<TriangleMesh>& example_meshes,
                const std::vector<TriangleMesh>& target_meshes, const std::vector<char>& solve,
                std::vector<TriangleMesh>* examples, std::vector<TriangleMesh>* targets,
                const ProgressCallback& progress = {});

/// Which targets a run solves, and how each other target's lights follow from a solved one.
struct TargetCopies {
  std::vector<char> solve;                ///< per target: 1 when it is solved.
  std::vector<int> source;                ///< per target: the solved target it copies, or -1.
  std::vector<SimilarityTransform> move;  ///< per target: source -> this target (else identity).
};

/// The copies among the targets as given, before intake (find_congruent_meshes on the input
/// arrays, vertex i to vertex i; each copy's source is the representative of its class, the
/// first of them).  Before intake because intake's choices (degenerate faces dropped, welds)
/// depend on float rounding that differs between a mesh and its moved and scaled copy: in
/// bench_city's half-linked 250-building city, 18 of the 125 linked duplicates (4 datablocks of
/// one mesh) were solved when copies were sought after intake, 1 when sought before.  A copy is not
/// taken through intake at all.  Nothing is a copy when params.reuse_copies is false or there is
/// one target; a mesh intake would reject (empty, non-finite, indices out of range) is no copy.
/// @param progress  called with fraction 0 and stage "finding copies" at the start and after
///        every 64 targets (find_congruent_meshes' interval); a false return cancels.
/// @throws std::invalid_argument from find_congruent_meshes; Cancelled when progress says stop.
TargetCopies find_target_copies(const std::vector<TriangleMesh>& targets,
                                const TransferParameters& params,
                                const ProgressCallback& progress = {});

/// The result for every target from the result of the solved ones (execute_plan of a plan made
/// with copies.solve): solved targets as they are, each copy with its source's lights mapped by
/// the similarity (positions s R x + t, radii x s, energies x s^2, see transfer_lights) and its
/// source's report rows (copy_of set, areas x s^2, lengths x s).  Lights in target order.
TransferResult expand_copies(const TransferResult& solved, const TargetCopies& copies);

/// Runs the whole method: targets that are copies of an earlier target up to a similarity
/// (find_target_copies: rigid motion, reflection and uniform scale s) are not solved again: they
/// get the lights of the first target of their class (the representative) mapped by the similarity:
/// positions by x -> s R x + t, radii times s and energies times s^2, so the copy is lit like the
/// representative scaled with it (a point light's irradiance at distance d is E / (4 pi d^2): at s
/// times the distance, s^2 the energy lights its walls as brightly; colours unchanged).  This is
/// what solving the copy gives when the example is scaled by s alike (the pipeline is
/// scale-covariant, tested), and it is deliberately not what METHOD 6a's world spacing gives for a
/// scaled copy of an unscaled example (s times the lights along each chain): a scaled copy's
/// windows and lamps scale with it, so its lights must too.  Set reuse_copies = false to solve
/// every target on its own at the example's world spacing. Intake every other mesh; segment the
/// example meshes (segment_example) and targets (segment_targets) into parts; assign each example
/// light to the nearest example part; describe and match parts; for each matched target part whose
/// example part has lights: voxelize both at the pair's h (pair_voxel_size), align their PCA
/// frames, transfer by the part's layout method and refine onto the target surface with the example
/// offsets (merge distance a quarter of the example part's smallest light spacing).  Target parts
/// are processed in parallel; the output does not depend on the thread count.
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
                               const ProgressCallback& progress = {},
                               PreparationCache* cache = nullptr);

}  // namespace light_transfer
