// Seeded, area-weighted sampling of points on a triangle mesh (platform-independent).
#pragma once

#include <cstdint>

#include "types.h"

namespace light_transfer::detail {

/// `count` points drawn uniformly by area from the mesh's surface with a mt19937_64 seeded by
/// `seed` (face by inverse CDF of the areas, point by the square-root barycentric rule).  The
/// draws depend only on the face order and areas, so a rigidly moved copy of a mesh gets the
/// moved points.  @throws std::invalid_argument for an empty or zero-area mesh.
MatrixX3d sample_surface(const TriangleMesh& mesh, int count, std::uint64_t seed);

}  // namespace light_transfer::detail
