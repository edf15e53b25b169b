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

/// Splits a shell into facade regions: the connected components (boost::connected_components) of
/// the graph joining 26-neighbour voxels whose closest-face normals agree within
/// normal_angle_deg and whose closest points are coplanar within plane_distance x h; each is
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

}  // namespace light_transfer
