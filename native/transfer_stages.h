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
/// @param[in,out] target_parts  parts of every target, grouped by mesh in mesh order.
/// @param[in,out] matches       match_target_parts of those parts; updated to the new parts.
/// @return the number of targets taken as a whole.
/// @throws Cancelled when `progress` (polled between targets) says stop.
int take_whole_matches(std::vector<TransferPart>& target_parts, PartMatches& matches,
                       double max_distance, std::uint64_t seed,
                       const ProgressCallback& progress = {},
                       const std::vector<TransferPart>* example_parts = nullptr);

/// The layout method of each example part and how it was chosen.
struct ExampleMethod {
  LayoutMethod method = LayoutMethod::mst;
  std::string source;  ///< "auto" | "option" | "override" ("" for a part without lights).
  LayoutClassification classification;
};

/// The method of each example part: the option, or the part's override, or the classifier.
/// @throws std::invalid_argument for an override naming a part that does not exist.
std::vector<ExampleMethod> choose_methods(const ExampleLights& lights,
                                          const TransferParameters& params);

}  // namespace light_transfer
