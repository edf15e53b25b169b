// Helpers of the one-call pipeline: splitting meshes into parts and measuring light layouts.
#pragma once

#include <vector>

#include "transfer_lights.h"
#include "types.h"

namespace light_transfer::detail {

/// The faces of `mesh` with label l as a compact mesh of their own, for l in [0, count).
/// @param[out] faces  per part, the indices of its faces in `mesh`.
std::vector<TriangleMesh> split_parts(const TriangleMesh& mesh, const VectorXi& labels, int count,
                                      std::vector<std::vector<int>>* faces);

/// Light count, density and spacing figures of lights on a part of the given area.
PartFigures part_figures(const MatrixX3d& positions, double area);

}  // namespace light_transfer::detail
