// Facade regions of a building part: planar walls, roofs and undersides of its voxel shell.
#pragma once

#include <vector>

#include "types.h"
#include "voxel_shell.h"

namespace light_transfer {

/// What a facade region is, by its normal against the up direction.
enum class FacadeKind {
  Wall = 0,       ///< normal within 60 degrees of horizontal.
  Roof = 1,       ///< normal within acos(roof_cosine) of up (flat and pitched roofs).
  Underside = 2,  ///< normal within acos(roof_cosine) of down (floors, overhangs).
};

struct FacadeRegionParameters {
  /// Two 26-neighbour voxels join when their normals differ by less than this.  (0, 45] degrees.
  double normal_angle_deg = 20.0;
  /// ... and each one's closest surface point lies within plane_distance x h of the other's
  /// tangent plane (a recess or step deeper than that starts another region).  (0, 2].
  double plane_distance = 0.5;
  /// Roof when normal . up >= roof_cosine, underside when <= -roof_cosine.  (0, 1).
  double roof_cosine = 0.5;
  /// A region is planar when every closest surface point lies within planar_tolerance x h of its
  /// mean plane.  (0, 4].
  double planar_tolerance = 0.5;
  /// Regions with fewer voxels than this share of the shell's are not counted by planar_regions
  /// (window frames, sills).  [0, 0.5].
  double min_share = 0.01;
};

/// One connected, nearly coplanar set of shell voxels.
struct FacadeRegion {
  FacadeKind kind = FacadeKind::Wall;
  Vector3d normal = Vector3d::UnitZ();   ///< unit mean normal (world).
  Vector3d centroid = Vector3d::Zero();  ///< mean closest surface point (world units).
  bool planar = false;                   ///< all closest points within the planar tolerance.
  std::vector<int> voxels;               ///< shell voxel indices, ascending.
};

struct FacadeRegions {
  std::vector<FacadeRegion> regions;  ///< ordered by their smallest voxel index.
  VectorXi voxel_region;              ///< #voxels: region index of each shell voxel.
  /// Indices of the planar regions holding at least min_share of the shell's voxels.
  std::vector<int> major;
};

/// Splits a shell into facade regions: the connected components (union-find over the lattice's
/// 26-neighbour pairs) of the graph joining 26-neighbour voxels whose closest-face normals agree
/// within normal_angle_deg and whose closest points are coplanar within plane_distance x h; each is
/// classified by its mean normal against `up` and tested for planarity.
/// @param[in] shell  a voxel shell (voxelize_shell); normals unit.
/// @param[in] up     the up direction (world; normalised here), e.g. +Z in Blender.
/// @throws std::invalid_argument "facade regions: ..." for an empty shell, arrays of unequal
///         length, a zero or non-finite up, or parameters out of range.
FacadeRegions facade_regions(const VoxelShell& shell, const Vector3d& up,
                             const FacadeRegionParameters& params = {});

/// True when a part reads as a building: at least `min_regions` major planar regions, among them
/// a wall, covering at least `min_coverage` of the shell's voxels.  (A round tower's walls are
/// not planar; a coarse polygonal one, facets over normal_angle_deg apart, is a building.)
bool is_building(const FacadeRegions& regions, int shell_voxels, int min_regions = 4,
                 double min_coverage = 0.6);

/// True when a building stands upright: at least 80 % of its major walls' voxels lie on walls
/// within 10 degrees of vertical (a tilted copy's walls lean), `up` as given to facade_regions.
bool is_upright(const FacadeRegions& regions, const Vector3d& up);

/// True when each principal axis (the columns of `axes`, unit) lies within 10 degrees of the
/// normal of a major planar region (either sign): a plain box's principal axes are its faces'
/// normals, while a box joined to a round tower has axes turned off its walls (27 degrees for a
/// 10 x 8 x 12 box beside a 3 m tower), so its principal frame says nothing of which way is up.
bool axes_on_regions(const FacadeRegions& regions, const Matrix3d& axes);
/// As above, for a principal frame whose `variances` (one per column of `axes`) are given: two
/// axes whose variances tie (within 5 %) are any pair across the third (a tower on a square
/// footprint), so each of them passes where some major region's normal lies within 10 degrees
/// of their plane.  (Without this, a square tower lying on its side read as off its walls where
/// its frame fell 45 degrees between them, and stood on world up as a low block: found 0.00.)
bool axes_on_regions(const FacadeRegions& regions, const Matrix3d& axes, const Vector3d& variances);

/// True when a target building's box is a stretched copy of an example building's, so that the
/// target is read in the example's frame (its up the principal axis the example's up lies along)
/// rather than standing on world up: the per-axis ratios target / example of the principal
/// extents (same axis order: decreasing variance) lie within copy_spread of each other (a rotated,
/// uniformly scaled copy), or within kLikeProportions of each other where both boxes are clearly
/// long or clearly flat along the up axis (its extent at least kClearAxis times each other one,
/// or at most 1 / kClearAxis, the same way in both).  So a 10 x 10 x 30 tower lying on its side
/// is lit as a tower lying down from an 8 x 6 x 18 tower (ratios 1.25-1.67), while a
/// 30 x 14 x 6 block (1.00-1.75), a 16 x 8 x 10 block (0.89-1.33) and an 18 x 12 x 12 L from a
/// 12 x 10 x 21 tower (0.86-1.20, but 21 / 12 < kClearAxis) stand on world up.  No geometry
/// tells a plain box lying down from a long block standing: this is a reading of proportions.
/// @param[in] example_extent  the example's principal extents (hi - lo of its PartFrame), > 0.
/// @param[in] target_extent   the target's, in the same axis order.
/// @param[in] up_axis         0, 1 or 2: the example's principal axis along world up.
/// @param[in] copy_spread     the spread of the ratios read as a copy: kCopySpread, or
///                            kLyingCopySpread where the reading lays the target down (its
///                            axis along the example's up over 45 degrees off world up).  >= 1.
/// @throws std::invalid_argument for extents that are not finite and > 0, an axis out of range
///         or a copy_spread below 1.
bool like_proportioned(const Vector3d& example_extent, const Vector3d& target_extent, int up_axis,
                       double copy_spread);
bool like_proportioned(const Vector3d& example_extent, const Vector3d& target_extent, int up_axis);
inline constexpr double kLikeProportions = 1.4;
inline constexpr double kClearAxis = 2.0;
inline constexpr double kCopySpread = 1.15;
/// A copy read lying down must be a copy within the measurement (closest points' extents): a
/// 10 x 8 x 12 box from a 12 x 8 x 9 example (spread 1.111) is a building standing on world up,
/// not the example lying on its side (its roof-edge lights then ran down a corner: found 0.21,
/// lights on its underside), while a building turned at random reads up to 1.077 in voxel-centre
/// frames (tests/python/test_rigid_motion.py, random2; 1.097 read upright).  Boxes of no clear
/// axis give no other sign of lying.
inline constexpr double kLyingCopySpread = 1.09;

/// How wide a shape is at its `axis` end against its other end: the RMS distance of the shell's
/// closest points in the last kEndSlab of its extent along `axis` from their own centroid (in the
/// plane across `axis`), over the same in the first kEndSlab.  A tower with a penthouse, a setback
/// tower on a plinth or a spire reads under 1 along its up; a plain box about 1.  So a building
/// lying on its side tells its top from its base where its ends differ.
/// @param[in] shell  a non-empty shell (world units).
/// @param[in] axis   a finite direction (normalised here), e.g. a principal axis.
/// @returns the ratio (> 0), or 1 where either slab is a single point.
/// @throws std::invalid_argument for an empty shell or a zero or non-finite axis.
double end_width_ratio(const VoxelShell& shell, const Vector3d& axis);
inline constexpr double kEndSlab = 0.1;
/// Ends whose end_width_ratio is within this factor of 1 are read as alike.
inline constexpr double kEndsAlike = 0.85;

}  // namespace light_transfer
