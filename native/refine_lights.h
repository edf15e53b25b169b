// Refinement of placed lights onto the target surface (METHOD.md 7).
#pragma once

#include "lights.h"
#include "progress.h"
#include "types.h"

namespace light_transfer {

/// Signed distance of each point to the closest point of `mesh`, positive on the side the
/// closest triangle's normal points to.  Used for the example lights' offsets.  Where the closest
/// point lies on an edge or a vertex, the sign comes from the angle-weighted pseudo-normal there
/// (Baerentzen & Aanaes), so points off an edge or corner of a closed mesh are signed correctly.
/// @param[in] mesh    triangles in world units (degenerate triangles are ignored).
/// @param[in] points  #P x 3 world positions (finite).
/// @param[out] closest_face  if not null, #P closest triangle per point.
/// @return #P signed distances, world units.
/// @throws std::invalid_argument "refine: ..." for an empty or broken mesh or non-finite points.
VectorXd signed_surface_offsets(const TriangleMesh& mesh, const MatrixX3d& points,
                                VectorXi* closest_face = nullptr);

struct RefineParameters {
  /// Lights closer than this (world units) merge; 0 = no merging. [0, inf).  METHOD.md 7 suggests
  /// a quarter of the example's smallest light spacing.
  double merge_distance = 0.0;
};

/// Snaps each placement to the closest point of the target surface, offsets it along the normal
/// by the signed offset of its example light(s), merges near-duplicates and inherits colour,
/// energy and radius (blended for placements between two example lights).
/// The offset o = (1 - blend) * offset[a] + blend * offset[b] is applied along the pseudo-normal
/// at the closest point; if the light would then sit on the other side of the surface than o says
/// (a thin wall), o is halved until it does not.  Merging runs in placement order: a light within
/// merge_distance of an earlier kept light is dropped (the lower index is kept, nothing averaged).
/// @param[in] target           the target part's mesh, world units.
/// @param[in] placements       from transfer_mst or the synthesis transfer.
/// @param[in] example_lights   the example part's lights (attributes are read from here).
/// @param[in] example_offsets  signed_surface_offsets of the example lights on their part.
/// @param[out] kept  if not null, for each output light the placement index it came from.
/// @param[in] progress  called as ("refine", 0..1) at least every 0.05 s of work (from the
///            placement loop's threads, serialised); returning false stops within that time.
/// @throws std::invalid_argument "refine: ..." for mismatched array lengths, sources out of range,
///         blends outside [0, 1], non-finite values or a broken target mesh; Cancelled (or the
///         callback's exception) when progress says stop.
Lights refine_lights(const TriangleMesh& target, const Placements& placements,
                     const Lights& example_lights, const VectorXd& example_offsets,
                     const RefineParameters& params = {}, VectorXi* kept = nullptr,
                     const ProgressCallback& progress = {});

/// The directions from each example light's closest point on its part to the light (unit, world
/// units of the example; zero for a light on the surface), with a map carrying them into the
/// target (the frames' normal transform), for refine_lights_along.
struct OffsetDirections {
  MatrixX3d example;                          ///< K x 3, rows of unit length or zero.
  Matrix3d to_target = Matrix3d::Identity();  ///< example direction -> target direction.
};

/// The unit directions from each point's closest point on `mesh` to the point (zero on it).
/// @param[out] closest  if not null, #P x 3 closest points (world units).
/// @throws std::invalid_argument as signed_surface_offsets.
MatrixX3d surface_offset_directions(const TriangleMesh& mesh, const MatrixX3d& points,
                                    MatrixX3d* closest = nullptr);

/// refine_lights, but a light is offset from its closest target point along its example light's
/// own direction carried over (where the closest point lies on an edge or a vertex, e.g. a light
/// floating above a fence's spike, that direction is not the pseudo-normal, and the offset along
/// the pseudo-normal would put a copy's light elsewhere).  Where the carried direction leaves the
/// surface on the wrong side, or the point it gives lies nearer another part of the surface than
/// the offset (a thin wall), the light is offset as refine_lights does.  Cancelled as
/// refine_lights.
Lights refine_lights_along(const TriangleMesh& target, const Placements& placements,
                           const Lights& example_lights, const VectorXd& example_offsets,
                           const OffsetDirections& directions, const RefineParameters& params = {},
                           VectorXi* kept = nullptr, const ProgressCallback& progress = {});

}  // namespace light_transfer
