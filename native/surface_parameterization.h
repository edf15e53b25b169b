// A 2-D texel grid over a part's voxel shell, with texels of the voxels' world size (METHOD.md 6b).
#pragma once

#include <vector>

#include "pca_frame.h"
#include "types.h"
#include "voxel_shell.h"

namespace light_transfer {

/// How a shell is flattened.
enum class ParameterizationKind {
  Plane = 0,     ///< orthogonal projection onto the plane of two frame axes.
  Cylinder = 1,  ///< unwrap around one frame axis: rows = height, columns = contour arc length.
};

struct ParameterizationParameters {
  /// Height is binned along frame axis `axis` (Cylinder) or the plane is spanned by the two other
  /// axes than `axis` (Plane: `axis` is the plane normal).  0, 1 or 2.
  int axis = 2;
  ParameterizationKind kind = ParameterizationKind::Plane;
  /// Cylinder only: shell voxels whose normal makes an angle below acos(cap_cosine) with the axis
  /// (roofs and floors of a tower) are left out of the unwrap.  (0, 1]; 1 keeps every voxel.
  double cap_cosine = 0.8;
};

/// The texel grid of one shell.  Texel (row, col) covers [col, col + 1) x [row, row + 1) in the
/// continuous texel coordinates (u, v) = (column, row) direction, each texel h x h in world units
/// (h = the shell's voxel size), so texel counts measure area: valid texels x h^2 ~ surface area.
struct TexelGrid {
  ParameterizationKind kind = ParameterizationKind::Plane;
  int axis = 2;             ///< the frame axis of ParameterizationParameters.
  int rows = 0, cols = 0;   ///< grid size in texels.
  double texel_size = 0.0;  ///< h, world units.
  Eigen::MatrixX2d uv;      ///< #voxels x 2 continuous (u = column, v = row) texel coordinates.
  /// #voxels x 2 texel coordinates of each voxel's closest surface point in the same (u, v) frame
  /// as uv, but continuous in v too (a Cylinder's uv puts v at its row's middle): where on the
  /// surface a texel position lies, independent of how the voxels sit on the lattice.  Rows
  /// left out of the unwrap (caps) hold their uv.
  Eigen::MatrixX2d surface_uv;
  /// #voxels: Cylinder, world units of the voxel's surface point below the outermost surface
  /// point of its angle bin (0 on the facade, > 0 on inner walls and recesses); Plane, 0.
  VectorXd depth;
  VectorXi voxel_texel;          ///< #voxels texel index row * cols + col, or -1 (left out: a cap).
  std::vector<int> texel_start;  ///< rows * cols + 1 offsets into texel_voxels (CSR).
  std::vector<int> texel_voxels;  ///< shell voxel indices of each texel, ascending.
  /// Cylinder only: layer perimeter in texels per row (0 for empty rows); the u period.
  VectorXd row_perimeter;
  double angular_coverage = 0.0;  ///< Cylinder: mean share of occupied angle bins per layer.
  /// Frame-local coordinates (world units) of (u, v) = (0, 0): (column axis, row axis) for a
  /// Plane; (0, height) for a Cylinder, whose u = 0 is at angle -pi.  Grids of two aligned parts
  /// correspond where their local coordinates agree.
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();

  /// True when at least one shell voxel maps to texel (row, col); false outside the grid.
  bool valid(int row, int col) const {
    if (row < 0 || col < 0 || row >= rows || col >= cols) return false;
    const int t = row * cols + col;
    return texel_start[t + 1] > texel_start[t];
  }
};

/// Parameterises a shell in its (aligned) frame, with local coordinates of the voxels' closest
/// surface points taken from the middle of their box in the frame (not the voxel centroid, which
/// the lattice biases; a rigid copy gets the same centre).  Plane: (u, v) = the local coordinates
/// of the closest surface points along the two axes other than `axis` (the smaller index gives
/// rows), minus their minimum, over h. Cylinder: v = (local coordinate along `axis` - its minimum)
/// / h; each row (layer of height h) orders its voxels' closest surface points by the angle around
/// the axis line through the frame surface centroid (angle 0 along the next frame axis), leaving
/// out points over 1.5 h inside the outermost one of their angle bin (bins at most h long); u = the
/// arc length along that ordered contour (closed by a chord) from angle -pi, over h, at each
/// voxel's angle (inner walls map onto the facade's columns); so a flat wall of a box keeps its
/// metric (an angle x mean-radius unwrap would stretch the middle of a wall against its corners by
/// up to 2x).
/// @throws std::invalid_argument "parameterize: ..." for an empty shell, h <= 0, an axis outside
///         0..2, or a grid over 2^26 texels.
TexelGrid parameterize_shell(const VoxelShell& shell, const PartFrame& frame,
                             const ParameterizationParameters& params = {});

/// Chooses the parameterisation of a shell from its frame and the points that matter on it (e.g.
/// the example's lights; empty = every voxel):
///  - Plane (normal = frame axis 2) when the part is thin (the extent of its closest surface
///    points along axis 2 is at most 1.5 voxels, e.g. a wall panel with two faces; or
///    sqrt(variance_2 / variance_1) < 0.25), or when no axis is closed around: a
///    Cylinder unwrap covers under 75 % of the angle bins of its layers, or under 75 % of its
///    layers (by voxels) have a closed contour, with no gap over 3 bins (an open sheet, a half
///    pipe, two parallel walls);
///  - otherwise Cylinder around the closed axis that keeps the most points on side walls
///    (normal within acos(cap_cosine) of perpendicular to it), ties to the principal axis 0: a
///    tower's windows on all four walls, not on the two walls a horizontal unwrap would see.
/// `points` are world positions; each counts at its nearest shell voxel.
/// @throws std::invalid_argument for an empty shell.
ParameterizationParameters choose_parameterization(const VoxelShell& shell, const PartFrame& frame,
                                                   const MatrixX3d& points);

/// parameterize_shell(shell, frame, choose_parameterization(shell, frame, points)), the same grid
/// (a chosen Cylinder's unwrap is computed once, not again); the choice goes to `chosen` when
/// given.
/// @throws std::invalid_argument as those two.
TexelGrid parameterize_chosen(const VoxelShell& shell, const PartFrame& frame,
                              const MatrixX3d& points,
                              ParameterizationParameters* chosen = nullptr);

}  // namespace light_transfer
