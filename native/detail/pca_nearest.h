// Nearest-neighbour distances with a nanoflann Kd-tree (internal to pca_frame.cpp).
#pragma once

#include <limits>
#include <memory>

#include "types.h"

namespace light_transfer::detail {

/// A Kd-tree over a fixed point set, answering nearest-neighbour distances (thread-safe queries).
class NearestNeighbours {
 public:
  /// @param[in] points #N x 3, N >= 1.  The tree keeps a copy.
  explicit NearestNeighbours(const MatrixX3d& points);
  ~NearestNeighbours();
  NearestNeighbours(const NearestNeighbours&) = delete;
  NearestNeighbours& operator=(const NearestNeighbours&) = delete;

  /// Mean over the queries of the distance to the nearest tree point (summed in query order,
  /// the queries answered in parallel).  With stop_at, the queries go in interleaved chunks and
  /// stop early once the partial sum / #queries >= stop_at; the value returned is then that
  /// partial mean, >= stop_at and (up to rounding) <= the full mean, so a caller that treats a
  /// result >= stop_at (with a small relative margin) as a loss decides as with the full mean.
  double mean_distance(const MatrixX3d& queries,
                       double stop_at = std::numeric_limits<double>::infinity()) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace light_transfer::detail
