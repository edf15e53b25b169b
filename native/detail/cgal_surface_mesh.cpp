#include "detail/cgal_surface_mesh.h"

#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

namespace light_transfer::detail {

CgalSurfaceMesh to_surface_mesh(const MatrixX3d& V, const MatrixX3i& F, const char* stage) {
  const std::string prefix = std::string(stage) + ": ";
  if (V.rows() == 0 || F.rows() == 0) throw std::invalid_argument(prefix + "empty mesh");
  std::vector<CgalPoint> points;
  points.reserve(static_cast<std::size_t>(V.rows()));
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    if (!V.row(i).allFinite()) {
      throw std::invalid_argument(prefix + "vertex " + std::to_string(i) + " is not finite");
    }
    points.emplace_back(V(i, 0), V(i, 1), V(i, 2));
  }
  std::vector<std::array<std::size_t, 3>> polygons(static_cast<std::size_t>(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      if (F(f, c) < 0 || F(f, c) >= V.rows()) {
        throw std::invalid_argument(prefix + "face " + std::to_string(f) +
                                    " has a vertex index out of range");
      }
      polygons[static_cast<std::size_t>(f)][c] = static_cast<std::size_t>(F(f, c));
    }
  }
  if (!CGAL::Polygon_mesh_processing::is_polygon_soup_a_polygon_mesh(polygons)) {
    throw std::runtime_error(prefix + "the faces do not form a manifold mesh (use mesh intake)");
  }
  CgalSurfaceMesh mesh;
  CGAL::Polygon_mesh_processing::polygon_soup_to_polygon_mesh(points, polygons, mesh);
  if (mesh.number_of_faces() != polygons.size()) {
    throw std::runtime_error(prefix + "the surface mesh refused " +
                             std::to_string(polygons.size() - mesh.number_of_faces()) + " faces");
  }
  return mesh;
}

}  // namespace light_transfer::detail
