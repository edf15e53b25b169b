// Copies of the example inside the targets (issue 10 item 1): a target mesh holding one or more
// copies of an example part up to a similarity (several copies joined into one mesh, welded or
// not, of different sizes, or with a base or a sign attached) gets each copy lit exactly as the
// example part, and only the rest of it is matched by descriptors.
#pragma once

#include <cstdint>
#include <vector>

#include "progress.h"
#include "transfer_stages.h"

namespace light_transfer {

/// For every target mesh (its parts grouped by mesh in mesh order, as take_whole_matches leaves
/// them), the copies of each example part with lights (find_contained_copies on the whole mesh,
/// before segmentation; only unsegmented example meshes are looked for, not the parts of a
/// segmented example nor example segments, whose simple pieces recur everywhere) replace its parts:
/// one part per copy, whose geometry is the example part mapped by the copy's similarity (the
/// same surface as the copy's faces within the congruence tolerance, with the example's vertex
/// order, so place_on_target recognises it and maps the lights exactly), matched to that example
/// part at distance 0 and labelled by the copy's number; then the faces of the mesh on no copy,
/// per part they belonged to (or as one part for an unsplit mesh), described and matched to the
/// nearest example part within max_distance, unless they hold less than 0.1 % of the mesh's area
/// or touch a copy (within 2 % of its bounding-box diagonal: a base, a sign's arm, a bracket,
/// which the example shows without them), or touch such a part and are smaller than half the
/// copy's diagonal (a sign's board hung on its arm); such a part stays unlit,
/// TransferPart::unlit_reason says why.
/// Meshes without a copy keep their parts.
/// A face lies on at most one copy; a copy of an earlier example part keeps its faces.
/// @return the number of copies found.
/// @throws Cancelled when `progress` (polled between meshes) says stop.
int split_out_example_copies(const std::vector<TransferPart>& example_parts,
                             const ExampleLights& lights, std::vector<TransferPart>& target_parts,
                             PartMatches& matches, double max_distance, std::uint64_t seed,
                             const ProgressCallback& progress = {});

}  // namespace light_transfer
