// Exact shell rasterization of a triangle set (internal to voxel_shell.cpp).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "progress.h"
#include "types.h"

namespace light_transfer::detail {

/// One shell voxel: its lattice coordinates and the closest triangle (an id into the input list).
struct ShellVoxel {
  std::int32_t i = 0, j = 0, k = 0;
  std::int32_t triangle = -1;
};

/// Every lattice point (i, j, k) * h whose squared distance to the nearest triangle is at most
/// max_squared_distance (world units^2), with that triangle: the lowest id among triangles at the
/// same distance.  Distances are OpenVDB's closestPointOnTriangleToPoint in double precision, so
/// the result is exact up to that rounding.  The lattice is cut into x-slabs (one i each); every
/// triangle is taken to the slabs its box (grown by the radius) meets, clipped to the slab's reach
/// (|x - i| <= radius) when it is more than 4 voxels across in y or z, and within the slab to the
/// columns along its steepest remaining axis: each column takes the range of the clipped part
/// within the radius of its line (or the box's, for a small triangle), cut to the interval where
/// the points are within the radius of the triangle's plane; each slab keeps the nearest per
/// (j, k) in a dense array over its box (at most 2^17 cells) or sorts its candidates.  Work is
/// about the number of (voxel, triangle within the radius) pairs, for any triangle shape (a
/// needle too); memory the voxels plus one slab's array or candidates per thread.  Output sorted
/// lexicographically by (i, j, k); deterministic for any thread count.
/// @param[in] V        #V x 3 vertices, world units, near the origin (|coordinate| / h <= 2^30).
/// @param[in] tris     triangles as rows of vertex indices into V, all non-degenerate.
/// @param[in] h        lattice spacing, world units, > 0.
/// @param[in] max_squared_distance  > 0, world units^2.
/// @param[in] progress called on this thread between chunks of slabs with fractions in
///                     [fraction_lo, fraction_hi] and stage "voxelize: distance field".
/// @param[out] point_tests  if not null, the number of closest-point tests made (the work).
/// @throws Cancelled when progress returns false.
std::vector<ShellVoxel> rasterize_shell(const MatrixX3d& V,
                                        const std::vector<std::array<int, 3>>& tris, double h,
                                        double max_squared_distance,
                                        const ProgressCallback& progress, double fraction_lo,
                                        double fraction_hi, std::uint64_t* point_tests = nullptr);

}  // namespace light_transfer::detail
