#include "detail/cgal_surface_mesh.h"

#include <cstdint>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

namespace light_transfer::detail {

namespace {

using Halfedge = CgalSurfaceMesh::Halfedge_index;
using Vertex = CgalSurfaceMesh::Vertex_index;

[[noreturn]] void not_manifold(const std::string& prefix) {
  throw std::invalid_argument(prefix + "the faces do not form a manifold mesh (use mesh intake)");
}

}  // namespace

// CGAL's is_polygon_soup_a_polygon_mesh and polygon_soup_to_polygon_mesh (Euler::add_face)
// search the neighbours of a face's vertices for each new face: a vertex shared by k faces
// costs O(k^2) (99,998 faces fanned around one vertex: about 35 s before any progress call).
// This builds the same Surface_mesh (vertex i, face i, edges created in the order of their first
// face corner, the face's halfedge ending at its first corner) with one hash map of directed
// edges, and checks the same conditions: no directed edge twice, no face with a repeated vertex,
// every vertex one umbrella.
CgalSurfaceMesh to_surface_mesh(const MatrixX3d& V, const MatrixX3i& F, const char* stage) {
  const std::string prefix = std::string(stage) + ": ";
  if (V.rows() == 0 || F.rows() == 0) throw std::invalid_argument(prefix + "empty mesh");
  const auto n = static_cast<std::size_t>(V.rows());
  const auto m = static_cast<std::size_t>(F.rows());
  CgalSurfaceMesh mesh;
  mesh.reserve(static_cast<CgalSurfaceMesh::size_type>(n),
               static_cast<CgalSurfaceMesh::size_type>(2 * m + 3),
               static_cast<CgalSurfaceMesh::size_type>(m));
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    if (!V.row(i).allFinite()) {
      throw std::invalid_argument(prefix + "vertex " + std::to_string(i) + " is not finite");
    }
    mesh.add_vertex(CgalPoint(V(i, 0), V(i, 1), V(i, 2)));
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      if (F(f, c) < 0 || F(f, c) >= V.rows()) {
        throw std::invalid_argument(prefix + "face " + std::to_string(f) +
                                    " has a vertex index out of range");
      }
    }
    if (F(f, 0) == F(f, 1) || F(f, 1) == F(f, 2) || F(f, 2) == F(f, 0)) not_manifold(prefix);
  }

  // directed edge (u, v) -> the halfedge from u to v
  std::unordered_map<std::uint64_t, Halfedge> directed;
  directed.reserve(3 * m);
  auto key = [n](std::size_t u, std::size_t v) { return static_cast<std::uint64_t>(u) * n + v; };
  std::vector<int> incoming(n, 0);  // halfedges (inner and border) ending at each vertex
  for (std::size_t f = 0; f < m; ++f) {
    Halfedge h[3];
    for (int c = 0; c < 3; ++c) {
      const auto u = static_cast<std::size_t>(F(static_cast<Eigen::Index>(f), c));
      const auto v = static_cast<std::size_t>(F(static_cast<Eigen::Index>(f), (c + 1) % 3));
      if (directed.count(key(u, v)) != 0) not_manifold(prefix);
      const auto opposite = directed.find(key(v, u));
      if (opposite != directed.end()) {
        h[c] = mesh.opposite(opposite->second);
      } else {
        h[c] = mesh.add_edge(Vertex(static_cast<CgalSurfaceMesh::size_type>(u)),
                             Vertex(static_cast<CgalSurfaceMesh::size_type>(v)));
        mesh.set_face(mesh.opposite(h[c]), CgalSurfaceMesh::null_face());
        ++incoming[u];
        ++incoming[v];
      }
      directed.emplace(key(u, v), h[c]);
    }
    const auto face = mesh.add_face();
    mesh.set_halfedge(face, h[2]);
    for (int c = 0; c < 3; ++c) {
      mesh.set_face(h[c], face);
      mesh.set_next(h[c], h[(c + 1) % 3]);
      mesh.set_halfedge(mesh.target(h[c]), h[c]);
    }
  }
  // Border halfedges: one leaving each border vertex (two would be two umbrellas); a border
  // vertex's halfedge is its incoming border halfedge, as Surface_mesh requires.
  std::vector<Halfedge> border_out(n, CgalSurfaceMesh::null_halfedge());
  for (auto h : mesh.halfedges()) {
    if (!mesh.is_border(h)) continue;
    const auto u = mesh.source(h).idx();
    if (border_out[u] != CgalSurfaceMesh::null_halfedge()) not_manifold(prefix);
    border_out[u] = h;
  }
  for (auto h : mesh.halfedges()) {
    if (!mesh.is_border(h)) continue;
    const auto v = mesh.target(h);
    if (border_out[v.idx()] == CgalSurfaceMesh::null_halfedge()) not_manifold(prefix);
    mesh.set_next(h, border_out[v.idx()]);
    mesh.set_halfedge(v, h);
  }
  // One umbrella per vertex: going round it from its halfedge meets every halfedge ending there.
  for (auto v : mesh.vertices()) {
    const Halfedge start = mesh.halfedge(v);
    if (start == CgalSurfaceMesh::null_halfedge()) continue;  // isolated vertex
    int met = 0;
    Halfedge h = start;
    do {
      ++met;
      h = mesh.opposite(mesh.next(h));
    } while (h != start && met <= incoming[v.idx()]);
    if (met != incoming[v.idx()]) not_manifold(prefix);
  }
  return mesh;
}

}  // namespace light_transfer::detail
