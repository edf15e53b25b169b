// PCA frames of voxel sets, with axis signs resolved so that similar parts align.
#pragma once

#include "types.h"

namespace light_transfer {

/// A part's frame: p_local = axes^T (p_world - centroid); unit = (p_local - lo) / (hi - lo).
struct PartFrame {
  Vector3d centroid = Vector3d::Zero();
  Matrix3d axes =
      Matrix3d::Identity();  ///< columns: principal axes by decreasing variance, det +1.
  Vector3d variances = Vector3d::Zero();  ///< eigenvalues matching the columns of axes.
  Vector3d lo = Vector3d::Zero();         ///< per-axis minimum of the points in the local frame.
  Vector3d hi = Vector3d::Ones();  ///< per-axis maximum (hi > lo; flat axes get a tiny span).
  Eigen::Vector3i ambiguous = Eigen::Vector3i::Zero();  ///< 1 where the sign (or order) is unsure.
};

/// PCA frame of points (e.g. shell voxel centres): axes sorted by variance, each sign chosen so
/// that the third moment along it is positive.  Axes whose skewness is below
/// `skew_tolerance` times the spread, or whose variance ties a neighbour's, are marked ambiguous.
/// @throws std::invalid_argument for fewer than 1 point or non-finite points.
PartFrame pca_frame(const MatrixX3d& points, double skew_tolerance = 0.05);

/// Maps world points (#N x 3) into the frame's unit cube (per-axis normalisation, as the paper
/// does): the frame's own points land in [0, 1]^3.
MatrixX3d to_unit_cube(const PartFrame& frame, const MatrixX3d& world);
/// Inverse of to_unit_cube.
MatrixX3d from_unit_cube(const PartFrame& frame, const MatrixX3d& unit);

/// Re-orients `target` to best match `example`: where either frame is ambiguous, tries the proper
/// rotations (signed axis permutations, det = +1) of the target frame and keeps the one with the
/// smallest Chamfer distance between the unit-cube point sets.  Returns the re-oriented frame.
/// Only what the ambiguity allows is tried: an axis may swap with one whose variance ties it
/// (within 5 %) in either frame, and change sign only where either frame flags it ambiguous; the
/// identity is tried first and kept on ties.  At most 8192 points per set (an even stride) are
/// compared.  Deterministic.
/// @throws std::invalid_argument for empty or non-finite point sets.
PartFrame align_frame(const PartFrame& example, const MatrixX3d& example_points,
                      const PartFrame& target, const MatrixX3d& target_points);

/// Symmetric mean nearest-neighbour (Chamfer) distance between two point sets: the mean of the
/// two directed mean nearest-neighbour distances (CGAL Kd-tree), in the points' units.
/// @throws std::invalid_argument for empty or non-finite point sets.
double chamfer_distance(const MatrixX3d& a, const MatrixX3d& b);

}  // namespace light_transfer
