// nanoflann Kd-tree nearest-neighbour queries, parallel over the queries with TBB.
#include "detail/pca_nearest.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "detail/point_cloud_tree.h"

namespace light_transfer::detail {
namespace {

/// Queries per chunk between early-exit checks.
constexpr Eigen::Index kChunk = 512;

}  // namespace

struct NearestNeighbours::Impl {
  PointCloud cloud;
  PointCloudTree tree;
  explicit Impl(const MatrixX3d& points)
      : cloud{points}, tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {}
};

NearestNeighbours::NearestNeighbours(const MatrixX3d& points)
    : impl_(std::make_unique<Impl>(points)) {}

NearestNeighbours::~NearestNeighbours() = default;

double NearestNeighbours::mean_distance(const MatrixX3d& queries, double stop_at) const {
  const Eigen::Index n = queries.rows();
  if (n == 0) return 0.0;
  // Chunks interleave the queries (chunk c holds c, c + C, c + 2C, ...), so that each chunk
  // samples the whole set and a partial sum soon shows a hopeless comparison.  The result is the
  // sum in query order, as without the early exit.
  const Eigen::Index chunks = (n + kChunk - 1) / kChunk;
  std::vector<double> d(static_cast<std::size_t>(n));
  const auto count = static_cast<double>(n);
  const bool bounded = stop_at < std::numeric_limits<double>::infinity();
  double partial = 0.0;
  for (Eigen::Index c = 0; c < chunks; ++c) {
    const Eigen::Index size = (n - c + chunks - 1) / chunks;
    tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, size, 256),
                      [&](const tbb::blocked_range<Eigen::Index>& r) {
                        for (Eigen::Index k = r.begin(); k != r.end(); ++k) {
                          const Eigen::Index i = c + k * chunks;
                          const double q[3] = {queries(i, 0), queries(i, 1), queries(i, 2)};
                          std::uint32_t index = 0;
                          double squared = 0.0;
                          impl_->tree.knnSearch(q, 1, &index, &squared);
                          d[static_cast<std::size_t>(i)] = std::sqrt(squared);
                        }
                      });
    if (!bounded || c + 1 == chunks) continue;
    for (Eigen::Index k = 0; k < size; ++k) partial += d[static_cast<std::size_t>(c + k * chunks)];
    if (partial / count >= stop_at) return partial / count;
  }
  double sum = 0.0;
  for (double x : d) sum += x;
  return sum / count;
}

}  // namespace light_transfer::detail
