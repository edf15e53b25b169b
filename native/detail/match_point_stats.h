// Small statistics of point sets (light positions) used by matching, the classifier and the report.
#pragma once

#include <vector>

#include "types.h"

namespace light_transfer::detail {

/// Euclidean minimum spanning tree of K points by Prim's algorithm, O(K^2) time, O(K) memory,
/// up to kExactPairsLimit points; above, delaunay_mst (O(K log K); ties may go another way).
/// Returns K-1 edges as (i, j) pairs (empty for K < 2); ties broken by the lower index.
std::vector<std::pair<int, int>> euclidean_mst(const MatrixX3d& points);

/// #K distance from each point to its nearest other point (infinity for K = 1); a Kd-tree above
/// kExactPairsLimit points (same values).
VectorXd nearest_neighbour_distances(const MatrixX3d& points);

/// Median of the values (0 for none); the mean of the two middle values for an even count.
double median(std::vector<double> values);

}  // namespace light_transfer::detail
