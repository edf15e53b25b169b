// OpenVDB candidate search for the voxel shell (internal to voxel_shell.cpp).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "progress.h"
#include "types.h"

namespace light_transfer::detail {

/// Voxels near a triangle set, found by OpenVDB's unsigned-distance meshToVolume, with the
/// closest-polygon candidates of each voxel (its own and its 26 neighbours' closest polygons).
struct VoxelCandidates {
  std::vector<std::array<std::int32_t, 3>> ijk;  ///< sorted lexicographically.
  std::vector<std::int64_t> offsets;             ///< #ijk + 1 offsets into triangles.
  std::vector<std::int32_t> triangles;           ///< candidate triangle ids (into the input list).
};

/// Runs meshToVolume (unsigned distance, 2-voxel band, closest-polygon index grid) on the
/// triangles `tris` (rows of F, all non-degenerate) and returns every voxel whose OpenVDB distance
/// is at most `max_distance_voxels` (index units) with its candidate triangles (ids into `tris`).
/// Reports progress in [fraction_lo, fraction_hi]; throws Cancelled when asked to stop.
VoxelCandidates vdb_shell_candidates(const MatrixX3d& V,
                                     const std::vector<std::array<int, 3>>& tris, double voxel_size,
                                     double max_distance_voxels, const ProgressCallback& progress,
                                     double fraction_lo, double fraction_hi);

}  // namespace light_transfer::detail
