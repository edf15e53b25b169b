#include "detail/mst_nearest.h"

#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/property_map.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <stdexcept>
#include <tuple>
#include <utility>
#include <vector>

namespace light_transfer::detail {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Entry = std::tuple<Point, int>;
using Traits = CGAL::Search_traits_adapter<Entry, CGAL::Nth_of_tuple_property_map<0, Entry>,
                                           CGAL::Search_traits_3<Kernel>>;
using Search = CGAL::Orthogonal_k_neighbor_search<Traits>;
using Tree = Search::Tree;
}  // namespace

struct NearestPointIndex::Impl {
  Tree tree;
};

NearestPointIndex::NearestPointIndex(const MatrixX3d& points) : impl_(std::make_unique<Impl>()) {
  if (points.rows() == 0) throw std::invalid_argument("nearest point index: no points");
  std::vector<Entry> entries;
  entries.reserve(static_cast<std::size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    entries.emplace_back(Point(points(i, 0), points(i, 1), points(i, 2)), static_cast<int>(i));
  impl_->tree.insert(entries.begin(), entries.end());
  impl_->tree.build();  // queries are const and thread-safe only once the tree is built
}

NearestPointIndex::~NearestPointIndex() = default;
NearestPointIndex::NearestPointIndex(NearestPointIndex&&) noexcept = default;
NearestPointIndex& NearestPointIndex::operator=(NearestPointIndex&&) noexcept = default;

int NearestPointIndex::nearest(const Vector3d& q) const {
  Search search(impl_->tree, Point(q.x(), q.y(), q.z()), 1);
  return std::get<1>(search.begin()->first);
}

VectorXi NearestPointIndex::nearest(const MatrixX3d& queries) const {
  VectorXi out(queries.rows());
  tbb::parallel_for(Eigen::Index(0), queries.rows(), [&](Eigen::Index i) {
    out[i] = nearest(Vector3d(queries(i, 0), queries(i, 1), queries(i, 2)));
  });
  return out;
}

VectorXi nearest_shell_voxels(const VoxelShell& shell, const MatrixX3d& queries) {
  if (shell.centers.rows() == 0) throw std::invalid_argument("nearest shell voxels: empty shell");
  const double h = shell.voxel_size;
  const double margin = 0.5 * h * (1.0 - 1e-9);
  VectorXi out(queries.rows());
  std::vector<Eigen::Index> rest;
  for (Eigen::Index q = 0; q < queries.rows(); ++q) {
    int v = -1;
    const Vector3d p = queries.row(q).transpose();
    if (p.allFinite() && h > 0.0) {
      const Vector3d r = (p / h).array().round();
      if ((r.array().abs() < 2e9).all())
        v = shell.find(static_cast<int>(r.x()), static_cast<int>(r.y()), static_cast<int>(r.z()));
      // The argument needs the centres on the lattice (i, j, k) * h, as voxelize_shell makes them.
      if (v >= 0 && ((shell.centers.row(v).transpose() - r * h).cwiseAbs().maxCoeff() > 1e-9 * h ||
                     (p - shell.centers.row(v).transpose()).cwiseAbs().maxCoeff() >= margin))
        v = -1;
    }
    out[q] = v;
    if (v < 0) rest.push_back(q);
  }
  if (!rest.empty()) {
    const NearestPointIndex index(shell.centers);
    tbb::parallel_for(std::size_t{0}, rest.size(), [&](std::size_t i) {
      const Eigen::Index q = rest[i];
      out[q] = index.nearest(Vector3d(queries(q, 0), queries(q, 1), queries(q, 2)));
    });
  }
  return out;
}

}  // namespace light_transfer::detail
