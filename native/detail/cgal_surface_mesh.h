// CGAL Surface_mesh built from the core's triangle arrays (include from .cpp files only).
#pragma once

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

#include "types.h"

namespace light_transfer::detail {

using CgalKernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalPoint = CgalKernel::Point_3;
using CgalSurfaceMesh = CGAL::Surface_mesh<CgalPoint>;

/// Builds a Surface_mesh whose vertex i is V row i and whose face i is F row i (CGAL
/// polygon_soup_to_polygon_mesh, built in time linear in the faces).
/// @throws std::invalid_argument "<stage>: ..." for empty arrays or indices out of range, and
///         "<stage>: ..." if the soup is not a manifold polygon mesh (faces
///         Surface_mesh would refuse; run intake_mesh first).
CgalSurfaceMesh to_surface_mesh(const MatrixX3d& V, const MatrixX3i& F, const char* stage);

}  // namespace light_transfer::detail
