// Neighbour queries on large point sets (light positions) in O(K log K): the Euclidean MST from
// CGAL's Delaunay triangulation, nearest and k-nearest neighbours from a nanoflann Kd-tree.
// match_point_stats and the layout classifier switch to these above kExactPairsLimit points,
// where their O(K^2) loops (200k lights: minutes without a progress call) would be too slow.
#pragma once

#include <memory>
#include <utility>
#include <vector>

#include "types.h"

namespace light_transfer::detail {

/// Point counts up to which the O(K^2) loops run as before (their results are kept bit for bit
/// on every set of this size; 8192^2 pairs take about 0.1 s).
constexpr Eigen::Index kExactPairsLimit = 8192;

/// Euclidean minimum spanning tree of K finite points: the MST of the Delaunay edges (CGAL
/// Delaunay_triangulation_3, any dimension), a repeated point joined to its first copy by an
/// edge of length 0.  Among equal lengths the pair of lower indices goes first (Kruskal), so the
/// result is deterministic; it is a minimum tree, but where lengths tie it may differ from the
/// tree Prim's algorithm in euclidean_mst picks.  K - 1 edges (i, j); empty for K < 2.
std::vector<std::pair<int, int>> delaunay_mst(const MatrixX3d& points);

/// A Kd-tree over a fixed point set (thread-safe queries).
class PointNeighbours {
 public:
  /// @param points #K x 3 finite, K >= 1; the tree keeps a copy.
  explicit PointNeighbours(const MatrixX3d& points);
  ~PointNeighbours();
  PointNeighbours(const PointNeighbours&) = delete;
  PointNeighbours& operator=(const PointNeighbours&) = delete;

  /// Distance from point i to the nearest other point (infinity when K = 1), computed as
  /// (p_j - p_i).norm() so that it equals the brute-force value bit for bit.
  double nearest_other(Eigen::Index i) const;

  /// The indices j != i, ascending, with (p_j - p_i).norm() <= r: all of them when at most
  /// `limit` lie within r, else `limit` of them (not necessarily the nearest).
  std::vector<int> within(Eigen::Index i, double r, int limit) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace light_transfer::detail
