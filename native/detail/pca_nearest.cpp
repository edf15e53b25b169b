// CGAL Kd-tree nearest-neighbour queries, parallel over the queries with TBB.
#include "detail/pca_nearest.h"

#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Simple_cartesian.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <vector>

namespace light_transfer::detail {
namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Traits = CGAL::Search_traits_3<Kernel>;
using Search = CGAL::Orthogonal_k_neighbor_search<Traits>;
using Tree = Search::Tree;
}  // namespace

struct NearestNeighbours::Impl {
  Tree tree;
};

NearestNeighbours::NearestNeighbours(const MatrixX3d& points) : impl_(std::make_unique<Impl>()) {
  std::vector<Point> p;
  p.reserve(static_cast<std::size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    p.emplace_back(points(i, 0), points(i, 1), points(i, 2));
  impl_->tree.insert(p.begin(), p.end());
  impl_->tree.build();
}

NearestNeighbours::~NearestNeighbours() = default;

double NearestNeighbours::mean_distance(const MatrixX3d& queries) const {
  const Eigen::Index n = queries.rows();
  if (n == 0) return 0.0;
  std::vector<double> d(static_cast<std::size_t>(n));
  tbb::parallel_for(
      tbb::blocked_range<Eigen::Index>(0, n, 256), [&](const tbb::blocked_range<Eigen::Index>& r) {
        for (Eigen::Index i = r.begin(); i != r.end(); ++i) {
          Search search(impl_->tree, Point(queries(i, 0), queries(i, 1), queries(i, 2)), 1);
          d[static_cast<std::size_t>(i)] = std::sqrt(search.begin()->second);
        }
      });
  double sum = 0.0;
  for (double x : d) sum += x;
  return sum / static_cast<double>(n);
}

}  // namespace light_transfer::detail
