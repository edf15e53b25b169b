#include "detail/point_neighbours.h"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <tuple>

#include "detail/point_cloud_tree.h"

namespace light_transfer::detail {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_3<int, Kernel>;
using DataStructure = CGAL::Triangulation_data_structure_3<VertexBase>;
using Delaunay = CGAL::Delaunay_triangulation_3<Kernel, DataStructure>;

int find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

std::vector<std::pair<int, int>> delaunay_mst(const MatrixX3d& points) {
  const int n = static_cast<int>(points.rows());
  std::vector<std::pair<int, int>> tree;
  if (n < 2) return tree;
  // Repeated points: each is joined to the first of its copies by an edge of length 0, and only
  // that first one goes into the triangulation (with its index as the vertex's info).
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  auto key = [&points](int i) { return std::make_tuple(points(i, 0), points(i, 1), points(i, 2)); };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key(a) < key(b); });
  std::vector<std::tuple<double, int, int>> edges;
  std::vector<std::pair<Kernel::Point_3, int>> input;
  int first = -1;  // the lowest index of the current run of equal points (stable sort)
  for (std::size_t k = 0; k < order.size(); ++k) {
    const int i = order[k];
    if (k > 0 && key(order[k - 1]) == key(i)) {
      edges.emplace_back(0.0, first, i);
      continue;
    }
    first = i;
    input.emplace_back(Kernel::Point_3(points(i, 0), points(i, 1), points(i, 2)), i);
  }
  {
    const Delaunay dt(input.begin(), input.end());
    for (auto e = dt.finite_edges_begin(); e != dt.finite_edges_end(); ++e) {
      const int a = e->first->vertex(e->second)->info();
      const int b = e->first->vertex(e->third)->info();
      const double d = (points.row(a) - points.row(b)).squaredNorm();
      edges.emplace_back(d, std::min(a, b), std::max(a, b));
    }
  }
  std::sort(edges.begin(), edges.end());
  std::vector<int> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  tree.reserve(static_cast<std::size_t>(n - 1));
  for (const auto& [d, a, b] : edges) {
    const int ra = find(parent, a), rb = find(parent, b);
    if (ra == rb) continue;
    parent[ra] = rb;
    tree.emplace_back(a, b);
    if (static_cast<int>(tree.size()) == n - 1) break;
  }
  return tree;
}

// The tree holds each distinct position once (a Kd-tree cannot split repeats: 200k lights at one
// point made every query visit all of them); `members` lists the points at each position.
struct PointNeighbours::Impl {
  MatrixX3d points;
  std::vector<int> position_of;           // point -> distinct position
  std::vector<std::vector<int>> members;  // distinct position -> its points, ascending
  PointCloud cloud;
  std::unique_ptr<PointCloudTree> tree;
  explicit Impl(const MatrixX3d& p) : points(p) {
    const int n = static_cast<int>(p.rows());
    std::vector<int> order(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    auto key = [&p](int i) { return std::make_tuple(p(i, 0), p(i, 1), p(i, 2)); };
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key(a) < key(b); });
    position_of.assign(static_cast<std::size_t>(n), 0);
    for (std::size_t k = 0; k < order.size(); ++k) {
      if (k == 0 || key(order[k - 1]) != key(order[k])) members.emplace_back();
      members.back().push_back(order[k]);
      position_of[static_cast<std::size_t>(order[k])] = static_cast<int>(members.size()) - 1;
    }
    for (auto& m : members) std::sort(m.begin(), m.end());
    cloud.points.resize(static_cast<Eigen::Index>(members.size()), 3);
    for (std::size_t u = 0; u < members.size(); ++u)
      cloud.points.row(static_cast<Eigen::Index>(u)) = p.row(members[u].front());
    tree =
        std::make_unique<PointCloudTree>(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  }
};

PointNeighbours::PointNeighbours(const MatrixX3d& points) : impl_(std::make_unique<Impl>(points)) {}

PointNeighbours::~PointNeighbours() = default;

double PointNeighbours::nearest_other(Eigen::Index i) const {
  const Impl& d = *impl_;
  const int u = d.position_of[static_cast<std::size_t>(i)];
  if (d.members[static_cast<std::size_t>(u)].size() > 1) return 0.0;
  if (d.members.size() < 2) return std::numeric_limits<double>::infinity();
  std::uint32_t index[2];
  double sq[2];
  const double query[3] = {d.points(i, 0), d.points(i, 1), d.points(i, 2)};
  const std::size_t found = d.tree->knnSearch(query, 2, index, sq);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < found; ++k) {
    if (static_cast<int>(index[k]) == u) continue;
    const int j = d.members[index[k]].front();
    best = std::min(best, (d.points.row(j) - d.points.row(i)).squaredNorm());
  }
  return std::sqrt(best);
}

namespace {

/// nanoflann result set of the positions within a squared radius that stops the search once it
/// holds `cap` of them.
struct CappedRadius {
  using DistanceType = double;
  using IndexType = std::uint32_t;
  double radius;
  std::size_t cap;
  std::vector<std::uint32_t> found;
  bool full() const { return true; }
  double worstDist() const { return radius; }
  bool addPoint(double dist, std::uint32_t index) {
    if (dist <= radius) found.push_back(index);
    return found.size() < cap;
  }
};

}  // namespace

std::vector<int> PointNeighbours::within(Eigen::Index i, double r, int limit) const {
  const Impl& d = *impl_;
  // A little beyond r, so that the exact test below decides as the brute-force loop does.
  CappedRadius result{r * r * (1.0 + 1e-9) + std::numeric_limits<double>::min(),
                      static_cast<std::size_t>(limit) + 1,
                      {}};
  const double query[3] = {d.points(i, 0), d.points(i, 1), d.points(i, 2)};
  d.tree->findNeighbors(result, query, nanoflann::SearchParams());
  std::vector<int> out;
  for (std::uint32_t u : result.found) {
    const int first = d.members[u].front();
    if (!((d.points.row(first) - d.points.row(i)).norm() <= r)) continue;
    for (int j : d.members[u]) {
      if (j == i) continue;
      if (static_cast<int>(out.size()) == limit) break;
      out.push_back(j);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace light_transfer::detail
