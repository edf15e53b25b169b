// The first stages of the pipeline over explicit intermediate results (METHOD.md 1, 2, 8):
// meshes -> parts -> example lights per part -> matches -> layout method per example part.
// transfer_lights chains them; a caller may run them one by one and hand on its own results.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "layout_classifier.h"
#include "lights.h"
#include "part_descriptor.h"
#include "progress.h"
#include "transfer_parameters.h"
#include "types.h"

namespace light_transfer {

/// One part of an example or target mesh, ready for matching.
struct TransferPart {
  int mesh = 0;           ///< index of the mesh it comes from.
  int label = 0;          ///< part label within that mesh (0 when not segmented).
  TriangleMesh geometry;  ///< world units, after intake.
  VectorXd sdf;           ///< #F SDF per face (world units), or empty when nothing needed it.
  /// For a segmented part: the whole mesh it was split from (shared by the mesh's parts) and,
  /// per face of `geometry`, its row in that mesh, so that take_whole_matches restores the
  /// mesh exactly (same faces in the same order: the same surface samples and frame as an
  /// unsegmented copy).  Null / empty for an unsplit part.
  std::shared_ptr<const TriangleMesh> whole;
  VectorXi faces;
  /// For an example segment (ExampleSegments, appended by append_example_segments): the example
  /// part it was cut from, whose method override it inherits; -1 for every other part.
  int parent = -1;
  /// Why a stage left this target part unlit on purpose (match -1), for the report; empty when
  /// the matching decided (split_out_example_copies: geometry attached to a copy of the example).
  std::string unlit_reason;
};

/// intake_mesh with the mesh named in the error ("transfer: target 3: ...").
/// @throws std::invalid_argument for a mesh intake rejects.
TriangleMesh intake_for_transfer(const TriangleMesh& mesh, int index, const char* kind,
                                 const ProgressCallback& progress = {});

/// Whether the run needs the SDF of unsegmented meshes: segmentation needs it, and matching does
/// wherever it can tell parts apart (several example meshes) or reject a target
/// (max_match_distance finite).  Measured on 24 Kenney castle / city parts (552 ordered pairs):
/// without the SDF histogram every distance drops (the SDF term is 0.3 to 0.5 of it) and 23 % of
/// the decisions at the default 1.2 flip, all towards accepting, so the SDF is skipped only with
/// one unsegmented example mesh, no segmentation and no rejection (max_match_distance infinite),
/// where no result reads it.
bool matching_needs_sdf(std::size_t example_meshes, const TransferParameters& params);

/// Splits one mesh (after intake) into parts: SDF segmentation when `segment`, else one part.
/// The SDF is computed when segmenting or when `need_sdf`.
/// @throws std::invalid_argument for bad parameters; Cancelled when progress says stop.
std::vector<TransferPart> split_into_parts(TriangleMesh mesh, int index, bool segment,
                                           bool need_sdf, const SegmentationParameters& params,
                                           const ProgressCallback& progress = {});

/// The example's lights, each given to the nearest example part (distance to its surface).
struct ExampleLights {
  std::vector<Lights> lights;          ///< per example part, its lights.
  std::vector<VectorXd> offsets;       ///< per part, signed offset of each light to the part.
  std::vector<std::vector<int>> rows;  ///< per part, the lights' rows in the example's lights.
};

/// An example light farther from every example part's surface than this many bounding-box
/// diagonals of the nearest part belongs to none of them (a stray light, or the mesh it lights
/// was left out of the example): assign_example_lights refuses it rather than give it to a part
/// it does not light.
constexpr double kMaxLightDistance = 1.0;

/// Assigns every example light to its nearest example part (parts in parallel).
/// @throws std::invalid_argument for no parts, or "transfer: light assignment: example light i
///         ..." naming the first light farther than kMaxLightDistance x the nearest part's
///         bounding-box diagonal from it.
ExampleLights assign_example_lights(const std::vector<TransferPart>& example_parts,
                                    const Lights& lights);

/// Descriptors of every part and the nearest example part of each target part.
struct PartMatches {
  std::vector<PartDescriptor> example, target;
  VectorXi match;     ///< #target parts: example part, -1 past max_match_distance.
  VectorXd distance;  ///< #target parts: descriptor distance to the nearest example part.
  /// Whether the descriptors carry the SDF histogram (only where every part has an SDF, else
  /// descriptor_distance would mix terms); a descriptor added later must follow it.
  bool sdf_term = false;
};

/// Describes every part (in parallel, seeded with `seed`) and matches the targets.
/// @param[in] progress  polled between parts from any one thread at a time.
/// @throws std::invalid_argument for no example parts or a bad max_distance; Cancelled.
PartMatches match_target_parts(const std::vector<TransferPart>& example_parts,
                               const std::vector<TransferPart>& target_parts, double max_distance,
                               std::uint64_t seed, const ProgressCallback& progress = {});

/// Descriptor distance within which moved, rotated, scaled and re-triangulated copies lie
/// (part_descriptor.h, measured on 18 real parts).
constexpr double kCopyDistance = 0.02;

/// The segments of the unsegmented example parts, cut by the same rules as the targets (METHOD 2:
/// "the example and the targets are decomposed by the same rules"), kept aside until a target
/// needs them (take_whole_matches): a double lantern lit from a single one, or several copies of
/// the example in one target mesh, is explained by its parts matching the example's segments far
/// better than by its whole matching the whole example.
struct ExampleSegments {
  std::vector<TransferPart> parts;          ///< segments (label = segment, parent = example part).
  std::vector<PartDescriptor> descriptors;  ///< describe_part of each, as match_target_parts.
  std::vector<char> used;                   ///< set by take_whole_matches for segments matched.
};

/// Segments every unsplit example part that has an SDF (split_into_parts with need_sdf) with
/// segment_from_sdf on that SDF; parts of one segment give none.  Parts in parallel.
/// @param[in] sdf_term  whether the descriptors carry the SDF histogram (PartMatches::sdf_term).
/// @throws std::invalid_argument for bad parameters; Cancelled when progress says stop.
ExampleSegments segment_example_parts(const std::vector<TransferPart>& example_parts,
                                      const SegmentationParameters& params, bool sdf_term,
                                      std::uint64_t seed, const ProgressCallback& progress = {});

/// Appends the used segments to the example parts (their `parent` set), gives each a share of its
/// parent's lights (each light to the nearest segment of its part) and its descriptor, and
/// renumbers the matches of target parts to them (take_whole_matches matched segment j as -2 - j).
/// @return the number of segments appended (0 when no target used one: nothing changes).
int append_example_segments(ExampleSegments segments, std::vector<TransferPart>& example_parts,
                            ExampleLights& lights, PartMatches& matches);

/// A target explained by its parts matching the example's segments is lit part by part only when
/// that explanation (area-weighted mean distance of its parts to their nearest example part or
/// segment) is at most kSegmentGain x the other one's, and the other one's is above
/// kNearExplanation (a near copy whose whole lies that close to the example stays whole: the
/// segments of a fence are alike, and a part matched to one of them gets its lights only).
/// Measured (explanation chosen before -> by segments): the Kenney double lantern lit from the
/// single one 0.45 -> 0.031 (0.07 x); two, three and two (one 1.5x) single lamp posts joined in
/// one mesh 1.00 -> 0.13 (0.13 x), 1.54 -> 0.043 (0.03 x), 0.46 -> 0.042 (0.09 x); but the Kenney
/// city houses small-b and small-c lit from small-a 1.08 -> 0.27 (0.25 x) and 1.17 -> 0.27
/// (0.23 x), where the facade lattice on the whole house is right and parts matched to the
/// example's walls and roofs lose a third of the windows: the margin is thin (0.13 against 0.23).
/// And the target must have at least kMorePieces x as many parts as that example part has
/// segments: the Kenney double lantern has 28 parts against the single one's 18 (1.56 x), two
/// and three joined posts 2 x and 3 x, while a fence stretched 1.5 x (whole 0.40, segments 0.030,
/// as alike as the lantern's) keeps its example's spike count and stays whole.
constexpr double kSegmentGain = 0.2;
constexpr double kMorePieces = 1.25;
constexpr double kNearExplanation = 0.15;

/// A building is matched farther than max_match_distance: a whole target (or unsplit part) whose
/// nearest example part lies within kBuildingReach x max_match_distance is matched to it when
/// both read as upright buildings (facade_regions on a shell of kBuildingResolution voxels along
/// the longest side: four or more large planar regions with vertical walls, +Z up).  Measured: a
/// setback tower (three stacked blocks) lies 1.48 from a plain 6 x 4 x 12 tower, past the
/// default 1.2, and is lit region by region as the facade lattice lays it; a lamp post is no
/// building, so it never matches a tower this way.
constexpr double kBuildingReach = 2.0;
constexpr double kBuildingResolution = 32.0;

/// Whether a mesh reads as an upright building (see kBuildingReach).
/// @throws std::invalid_argument from voxelize_shell for an empty mesh.
bool reads_as_building(const TriangleMesh& mesh);

/// kBuildingReach for the unsplit target parts (a target of one part, or taken whole) left
/// without a match, and for segmented parts holding half their target's area or more whose whole
/// target reads as a building too (a box joined to a round tower): each is matched to its
/// nearest example part when both read as buildings.
/// @return the number of parts matched this way.
int match_far_buildings(const std::vector<TransferPart>& example_parts,
                        const std::vector<TransferPart>& target_parts, PartMatches& matches,
                        double max_distance);

/// METHOD 2, "a target that matches the example as a whole is lit as a whole": a segmented
/// target whose whole mesh lies nearer (descriptor distance) to some example part than every one
/// of its parts lies to theirs, and within max_distance, becomes one part (label 0) matched to
/// that example part.  So a copy of an unsegmented example gets the example's lights once, not
/// the whole pattern once per part, while a lamp post whose head resembles the example's lit head
/// more than the whole post does keeps its parts.  A target taken whole is its mesh as it was
/// before splitting (TransferPart::whole: the faces in their order, so its frame is the frame of
/// the unsegmented mesh), not the parts glued back.  Targets keep their order.
/// A whole within kCopyDistance of an example part is a copy of it and taken whole even where a
/// part ties it (a part of the copy that is a copy of an example part matches it as closely),
/// and so is a whole that is one of `example_parts` (if given) up to a similarity
/// (surface_congruence, which a descriptor can miss: a mirrored copy whose inverted winding
/// turned its SDF inside out), matched to that part.
/// With `segments` (segment_example_parts), a target that is not such a copy is lit part by part
/// against the example parts and segments together when that explains it better (kSegmentGain):
/// each part matched to its nearest example part or segment (segment j written as -2 - j, see
/// append_example_segments; past max_distance -1).
/// @param[in,out] target_parts  parts of every target, grouped by mesh in mesh order.
/// @param[in,out] matches       match_target_parts of those parts; updated to the new parts.
/// @return the number of targets taken as a whole.
/// @throws Cancelled when `progress` (polled between targets) says stop.
int take_whole_matches(std::vector<TransferPart>& target_parts, PartMatches& matches,
                       double max_distance, std::uint64_t seed,
                       const ProgressCallback& progress = {},
                       const std::vector<TransferPart>* example_parts = nullptr,
                       ExampleSegments* segments = nullptr);

/// The layout method of each example part and how it was chosen.
struct ExampleMethod {
  LayoutMethod method = LayoutMethod::mst;
  std::string source;  ///< "auto" | "option" | "override" ("" for a part without lights).
  LayoutClassification classification;
};

/// The method of each example part: the option, or the part's override, or the classifier.
/// @throws std::invalid_argument for an override naming a part that does not exist.
/// An example segment (parent >= 0 in `parents`, one per part, or empty) takes its parent's
/// override.  With `meshes` >= 0 (segment_example: `parents` holds each part's mesh) override
/// keys name the example's meshes, and every segment of a mesh takes its override.  `progress`
/// goes to classify_layout (Cancelled when it says stop).
std::vector<ExampleMethod> choose_methods(const ExampleLights& lights,
                                          const TransferParameters& params,
                                          const std::vector<int>& parents = {}, int meshes = -1,
                                          const ProgressCallback& progress = {});

}  // namespace light_transfer
