// Orientation of open target parts against their example parts (issue 10 item 3, API side).
#pragma once

#include <cstdint>
#include <vector>

#include "transfer_stages.h"

namespace light_transfer {

/// Whether a mesh has a boundary edge (an edge used by one face only).
bool has_boundary(const TriangleMesh& mesh);

/// Turns every open, matched target part to face the way its example part faces.  Intake turns
/// closed components outward, but an open part (a single-sided facade, a sign board) keeps the
/// winding it came with, and refinement offsets each light along the target's normal: with the
/// winding reversed, a facade's lights would land behind it.  For each matched target part whose
/// mesh has a boundary edge (a segment of a closed mesh is left alone: intake made it outward),
/// the part is aligned to its example part as the pair stage aligns it
/// (aligned_target_frame), each of up to `max_faces` target faces (an even stride) is mapped into
/// the example, and the normal of the example's closest face is carried back (through the inverse
/// transpose of the frames' linear map); when the area-weighted vote says the target's normals
/// point against the example's, all faces of the part are reversed.  Deterministic for a seed.
/// The geometric side can only be told where the shape is not symmetric across its sheet: a flat
/// rectangle lit on one side is aligned to either side by the frame, and keeps its winding's.
/// @param[in]     example_parts  the example parts (split_into_parts).
/// @param[in,out] target_parts   the target parts; open ones may have their faces reversed.
/// @param[in]     matches        match_target_parts (after take_whole_matches).
/// @param[in]     progress       told "orienting open parts" between parts (may be empty).
/// @return the number of parts reversed.
/// @throws std::invalid_argument from the frames for empty or zero-area parts; Cancelled when
///         progress says stop.
int orient_open_parts(const std::vector<TransferPart>& example_parts,
                      std::vector<TransferPart>& target_parts, const PartMatches& matches,
                      std::uint64_t seed, int max_faces = 4096,
                      const ProgressCallback& progress = {});

}  // namespace light_transfer
