// Nearest-neighbour index over a fixed point set (CGAL Kd-tree), used by the MST transfer to
// attach lights to shell voxels and to map attach voxels into the target.
#pragma once

#include <memory>

#include "types.h"

namespace light_transfer::detail {

/// A Kd-tree over #P points.  Built once; const queries are safe from several threads.
class NearestPointIndex {
 public:
  /// @param[in] points  #P x 3 points (P >= 1), any units.
  /// @throws std::invalid_argument when points is empty.
  explicit NearestPointIndex(const MatrixX3d& points);
  ~NearestPointIndex();
  NearestPointIndex(NearestPointIndex&&) noexcept;
  NearestPointIndex& operator=(NearestPointIndex&&) noexcept;

  /// Row of the point nearest to q (Euclidean).
  int nearest(const Vector3d& q) const;
  /// Nearest row for each query row (parallel, deterministic).
  VectorXi nearest(const MatrixX3d& queries) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace light_transfer::detail
