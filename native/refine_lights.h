// Refinement of placed lights onto the target surface (METHOD.md 7).
#pragma once

#include "lights.h"
#include "types.h"

namespace light_transfer {

/// Signed distance of each point to the closest point of `mesh`, positive on the side the
/// closest triangle's normal points to.  Used for the example lights' offsets.
/// @param[out] closest_face  if not null, #P closest triangle per point.
VectorXd signed_surface_offsets(const TriangleMesh& mesh, const MatrixX3d& points,
                                VectorXi* closest_face = nullptr);

struct RefineParameters {
  double merge_distance = 0.0;  ///< lights closer than this (world units) merge; 0 = no merging.
};

/// Snaps each placement to the closest point of the target surface, offsets it along the normal
/// by the signed offset of its example light(s), merges near-duplicates and inherits colour,
/// energy and radius (blended for placements between two example lights).
/// @param[in] example_lights   the example part's lights (attributes are read from here).
/// @param[in] example_offsets  signed_surface_offsets of the example lights on their part.
/// @param[out] kept  if not null, for each output light the placement index it came from.
Lights refine_lights(const TriangleMesh& target, const Placements& placements,
                     const Lights& example_lights, const VectorXd& example_offsets,
                     const RefineParameters& params = {}, VectorXi* kept = nullptr);

}  // namespace light_transfer
