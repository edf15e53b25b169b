// Value types shared by every stage of the core.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace light_transfer {

/// #V x 3 vertex positions, world units.
using MatrixX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// #F x 3 triangle vertex indices.
using MatrixX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// #N x 3 integer voxel coordinates.
using MatrixX3c = Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;
using VectorXd = Eigen::VectorXd;
using VectorXi = Eigen::VectorXi;
using Vector3d = Eigen::Vector3d;
using Matrix3d = Eigen::Matrix3d;

/// A triangle mesh in world units.
struct TriangleMesh {
  MatrixX3d V;
  MatrixX3i F;
};

}  // namespace light_transfer
