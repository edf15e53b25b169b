// PCA frames of voxel sets, with axis signs resolved so that similar parts align.
#pragma once

#include <utility>

#include "progress.h"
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

/// PCA frame of points (e.g. shell voxel centres or area-weighted surface samples): axes sorted
/// by decreasing variance.  The two axes whose skewness (third moment / sigma^3) is surest take
/// the sign that makes it positive; the third follows from det = +1.  An axis is marked
/// ambiguous when its |skewness| does not clear its tolerance, when its variance ties a
/// neighbour's (within 5 %), when it is the det-forced axis and either other axis is ambiguous,
/// or when the det-forced sign goes clearly against the forced axis's own skewness (then the
/// weaker of the two others is marked too, so that align_frame may flip that pair).
/// The tolerance is `skew_tolerance`; for points on a cubic lattice of spacing h (voxel centres)
/// it is at least eps * E|x|^3 / sigma^3 + 3 * delta / sigma (eps = 1/3, delta = h / 2), the
/// skewness that voxel layer counts and offsets alone can produce, so that an axis only a few
/// voxels thick is ambiguous (see pca_frame.cpp).
/// @param[in] points          #N x 3, N >= 1, finite.
/// @param[in] skew_tolerance  >= 0: the least |skewness| trusted for a sign (default 0.05).
/// @throws std::invalid_argument for fewer than 1 point, non-finite points or a negative or
///         non-finite skew_tolerance.
PartFrame pca_frame(const MatrixX3d& points, double skew_tolerance = 0.05);

/// pca_frame of weighted points: weighted centroid, covariance and third moments (e.g. the nodes
/// of an exact quadrature rule of a surface, weighted by area, whose moments do not depend on how
/// the surface is triangulated).  pca_frame(points) is this with equal weights.
/// @param[in] weights  #N, finite, >= 0, with a positive sum (normalised here).
/// @throws std::invalid_argument as pca_frame, and for weights of the wrong length or values.
PartFrame pca_frame_weighted(const MatrixX3d& points, const VectorXd& weights,
                             double skew_tolerance = 0.05);

/// Maps world points (#N x 3) into the frame's unit cube (per-axis normalisation, as the paper
/// does): the frame's own points land in [0, 1]^3.
MatrixX3d to_unit_cube(const PartFrame& frame, const MatrixX3d& world);
/// Inverse of to_unit_cube.
MatrixX3d from_unit_cube(const PartFrame& frame, const MatrixX3d& unit);

/// Re-orients `target` to best match `example`: where either frame is ambiguous, tries the proper
/// rotations (signed axis permutations, det = +1) of the target frame and keeps the one with the
/// smallest Chamfer distance between the unit-cube point sets.  Returns the re-oriented frame.
/// Only what the ambiguity allows is tried: an axis may swap with one whose variance ties it
/// (within 5 %) in either frame, and change sign only where either frame flags it ambiguous
/// (pca_frame flags a det-forced axis together with the axis it follows, so every proper
/// rotation consistent with the unsure signs is tried); the identity is tried first and kept on
/// ties.  At most 2048 points per set (an even stride) are
/// compared.  Deterministic.
/// @throws std::invalid_argument for empty or non-finite point sets.
/// @param[in] progress  called (stage "transferring lights: alignment", which the panel
///                      labels as placing lights) before each candidate orientation; Cancelled
///                      is thrown when it returns false.
PartFrame align_frame(const PartFrame& example, const MatrixX3d& example_points,
                      const PartFrame& target, const MatrixX3d& target_points,
                      const ProgressCallback& progress = {});

/// align_frame for both frames: where the example's variances tie (within 5 %), its principal
/// axes in the tied plane are arbitrary (an L with equal arms has its diagonals as axes, and a
/// target stretched along one arm has the arms as axes, 45 degrees away, which no signed
/// permutation reaches).  The example frame is then also turned about the untied axis (12 steps
/// over 90 degrees, refined by golden-section search to about 0.02 degrees) and, for each turn,
/// the target is aligned as align_frame does; the pair with the smallest unit-cube Chamfer
/// distance is returned (example first).  Without a tie, returns {example, align_frame(...)}.
/// Use both returned frames for the pair's mapping.  Deterministic.
/// @throws std::invalid_argument for empty or non-finite point sets.
std::pair<PartFrame, PartFrame> align_frames(const PartFrame& example,
                                             const MatrixX3d& example_points,
                                             const PartFrame& target,
                                             const MatrixX3d& target_points);

/// Symmetric mean nearest-neighbour (Chamfer) distance between two point sets: the mean of the
/// two directed mean nearest-neighbour distances (CGAL Kd-tree), in the points' units.
/// @throws std::invalid_argument for empty or non-finite point sets.
double chamfer_distance(const MatrixX3d& a, const MatrixX3d& b);

}  // namespace light_transfer
