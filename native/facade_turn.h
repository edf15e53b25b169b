// The turn about the vertical that lays a building's walls along the voxel axes, so that a
// voxel-based reading of its facades (regions, lattices, "reads as a building") does not depend on
// how the building stands in the world: a block turned 15 degrees about +Z is voxelized, read and
// lit as the same block standing square.
#pragma once

#include "pca_frame.h"
#include "types.h"

namespace light_transfer {

/// The rotation about +Z (turning the mesh by it) that brings the facing shared by the most
/// area of the mesh's vertical faces (|n_z| < 0.1; azimuths folded to a quarter turn, since a
/// square building's four facings are one) onto the x and y axes.  The facing is that of the
/// faces facing alike to 1e-6 radians (a modelled or generated building's walls), or else within
/// a degree of each other (a scanned one), weighted by area.  Identity where the mesh has no
/// vertical faces, where faces within a degree of the axes hold 0.3 of their area already (a
/// building square to the axes is unchanged to the bit, and so is a hexagon or an octagon with a
/// facet on an axis: the facade rule compares facings in world directions), where the chosen
/// facing holds under 0.3 of it (a round tower, a cactus) or where the turn is under 1e-9
/// radians.
/// @param[in] mesh  any triangle mesh (degenerate and non-finite faces add nothing).
Matrix3d facade_turn(const TriangleMesh& mesh);

/// The mesh turned by its facade_turn: its walls square to the axes.
TriangleMesh squared(const TriangleMesh& mesh);

/// The mesh with every vertex rotated by `turn`.
TriangleMesh turned(const TriangleMesh& mesh, const Matrix3d& turn);

/// The frame of the points rotated by `turn`: centroid and axes rotated, extents, variances and
/// ambiguity unchanged.
PartFrame turned(const PartFrame& frame, const Matrix3d& turn);

}  // namespace light_transfer
