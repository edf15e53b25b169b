// Nearest-neighbour distances with CGAL's Kd-tree (internal to pca_frame.cpp).
#pragma once

#include <memory>

#include "types.h"

namespace light_transfer::detail {

/// A Kd-tree over a fixed point set, answering nearest-neighbour distances (thread-safe queries).
class NearestNeighbours {
 public:
  /// @param[in] points #N x 3, N >= 1.
  explicit NearestNeighbours(const MatrixX3d& points);
  ~NearestNeighbours();
  NearestNeighbours(const NearestNeighbours&) = delete;
  NearestNeighbours& operator=(const NearestNeighbours&) = delete;

  /// Mean over the queries of the distance to the nearest tree point (summed in query order).
  double mean_distance(const MatrixX3d& queries) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace light_transfer::detail
