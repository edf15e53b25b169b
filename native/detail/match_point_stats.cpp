#include "detail/match_point_stats.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "detail/point_neighbours.h"

namespace light_transfer::detail {

std::vector<std::pair<int, int>> euclidean_mst(const MatrixX3d& points) {
  const int n = static_cast<int>(points.rows());
  std::vector<std::pair<int, int>> edges;
  if (n < 2) return edges;
  if (n > kExactPairsLimit) return delaunay_mst(points);  // O(K^2) is minutes at 200k
  edges.reserve(n - 1);
  constexpr double inf = std::numeric_limits<double>::infinity();
  std::vector<double> best(n, inf);
  std::vector<int> from(n, -1);
  std::vector<char> in_tree(n, 0);
  int current = 0;
  in_tree[0] = 1;
  for (int step = 1; step < n; ++step) {
    int next = -1;
    double next_d = inf;
    for (int j = 0; j < n; ++j) {
      if (in_tree[j]) continue;
      const double d = (points.row(j) - points.row(current)).squaredNorm();
      if (d < best[j] || from[j] < 0) {  // an infinite distance still joins the tree
        best[j] = d;
        from[j] = current;
      }
      if (next < 0 || best[j] < next_d) {
        next_d = best[j];
        next = j;
      }
    }
    in_tree[next] = 1;
    edges.emplace_back(from[next], next);
    current = next;
  }
  return edges;
}

VectorXd nearest_neighbour_distances(const MatrixX3d& points) {
  const int n = static_cast<int>(points.rows());
  VectorXd out = VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  if (n > kExactPairsLimit) {  // the sweep is O(K^2) when the points share an x (a wall)
    const PointNeighbours tree(points);
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 1024), [&](const tbb::blocked_range<int>& b) {
      for (int i = b.begin(); i != b.end(); ++i) out[i] = tree.nearest_other(i);
    });
    return out;
  }
  // Sweep along x: scan outward from each point until the x gap alone exceeds the best distance.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return points(a, 0) < points(b, 0); });
  for (int r = 0; r < n; ++r) {
    const int i = order[r];
    double best = std::numeric_limits<double>::infinity();
    for (int s = r + 1; s < n; ++s) {
      const double dx = points(order[s], 0) - points(i, 0);
      if (dx * dx >= best) break;
      best = std::min(best, (points.row(order[s]) - points.row(i)).squaredNorm());
    }
    for (int s = r - 1; s >= 0; --s) {
      const double dx = points(i, 0) - points(order[s], 0);
      if (dx * dx >= best) break;
      best = std::min(best, (points.row(order[s]) - points.row(i)).squaredNorm());
    }
    out[i] = std::sqrt(best);
  }
  return out;
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t m = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + m, values.end());
  const double hi = values[m];
  if (values.size() % 2 == 1) return hi;
  const double lo = *std::max_element(values.begin(), values.begin() + m);
  return 0.5 * (lo + hi);
}

}  // namespace light_transfer::detail
