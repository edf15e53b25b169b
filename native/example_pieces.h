// METHOD 2, "the example and the targets are decomposed by the same rules": the pieces of an
// unsegmented example mesh, for the parts of segmented targets that resemble a piece of the
// example more than the target resembles the example as a whole.
#pragma once

#include <vector>

#include "progress.h"
#include "transfer_parameters.h"
#include "transfer_stages.h"

namespace light_transfer {

/// Segments every example part that is a whole mesh (segment_example off) by the targets' rules
/// (params.segmentation) and appends its pieces (two or more) to `example_parts`, after every
/// existing part, so that the indices of the existing parts (method_overrides, reports) stay.
/// Each light of a segmented part also belongs to the nearest of its pieces (no distance limit:
/// the whole part accepted it), with its offset to that piece; the pieces' descriptors are
/// appended to matches.example.  Then every part of a segmented target (a mesh of two or more
/// parts) that lies nearer (descriptor distance, within max_match_distance) to a piece than to
/// its match is matched to the piece instead; targets of one part keep their match, so an
/// unsplit target is lit from the example parts as before.  Run it after match_target_parts and
/// before take_whole_matches, which then weighs a target as a whole against its parts matched to
/// pieces: a double lantern, whose lanterns match the example lantern's lit head nearly exactly,
/// gets a light in each of them instead of the single lantern's one light once.
/// Does nothing unless params.segment_targets is on and params.segment_example off.
/// @return the number of pieces appended.
/// @throws std::invalid_argument from segmentation; Cancelled when progress says stop.
int add_example_pieces(std::vector<TransferPart>& example_parts, ExampleLights& example_lights,
                       const Lights& lights, const std::vector<TransferPart>& target_parts,
                       PartMatches& matches, const TransferParameters& params,
                       const ProgressCallback& progress = {});

}  // namespace light_transfer
