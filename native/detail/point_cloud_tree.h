// nanoflann's dataset interface over an #N x 3 matrix of points, and the 3-D Kd-tree on it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nanoflann.hpp>

#include "types.h"

namespace light_transfer::detail {

/// The points a PointCloudTree indexes (owned: the tree keeps a reference to this struct, so
/// it must outlive the tree and not move).
struct PointCloud {
  MatrixX3d points;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(points.rows()); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const {
    return points(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(d));
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;  // nanoflann computes the box itself
  }
};

/// A static 3-D Kd-tree over a PointCloud, squared Euclidean distances, 32-bit indices.
using PointCloudTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloud>,
                                        PointCloud, 3, std::uint32_t>;

}  // namespace light_transfer::detail
