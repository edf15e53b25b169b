// Parts from per-face segment ids: connected components and small-part merging (no CGAL).
#pragma once

#include <vector>

#include "types.h"

namespace light_transfer::detail {

/// Connected components of faces with equal segment id, where faces connect through a shared
/// edge (two vertex indices).  Labels are 0..P-1 in order of first face.
/// @param[in] F  #F x 3 vertex indices.
/// @param[in] segment  #F segment id per face.
/// @param[out] part_count  P.
VectorXi connected_parts(const MatrixX3i& F, const std::vector<int>& segment, int& part_count);

/// Repeatedly merges the smallest part whose area is below min_share x total area into the
/// edge-adjacent part it shares the longest boundary with (ties: the larger part, then the lower
/// label); parts without neighbours stay.  Labels are then renumbered 0..P-1 in first-face order.
/// @param[in] V, F  the mesh (world units).
/// @param[in,out] labels  #F part labels 0..part_count-1.
/// @param[in,out] part_count  the number of parts.
void merge_small_parts(const MatrixX3d& V, const MatrixX3i& F, double min_share, VectorXi& labels,
                       int& part_count);

/// Repeatedly merges the two edge-adjacent parts whose cost is least while it is below
/// max_cost, where cost = |difference of the parts' area-weighted mean log SDF| +
/// concavity_weight x the boundary's length-weighted mean concave dihedral angle in radians
/// (convex and flat edges count 0, so they neither part nor join): parts of one thickness stay
/// apart only along a concave crease, where people cut (the minimum rule), and parts across a
/// flat or convex boundary (a building's walls, a box's faces) merge unless their thickness
/// differs by more than max_cost in log SDF.  Labels are then renumbered 0..P-1 in first-face
/// order.
/// @param[in] V, F  the mesh (world units), outward oriented.
/// @param[in] sdf  #F SDF values >= 0 (any unit: only ratios matter; 0 counts as 1e-12).
/// @param[in,out] labels  #F part labels 0..part_count-1.
/// @param[in,out] part_count  the number of parts.
void merge_similar_parts(const MatrixX3d& V, const MatrixX3i& F, const VectorXd& sdf,
                         double max_cost, double concavity_weight, VectorXi& labels,
                         int& part_count);

/// Renumbers labels 0..P-1 in order of first face; returns P.
int renumber_by_first_face(VectorXi& labels);

}  // namespace light_transfer::detail
