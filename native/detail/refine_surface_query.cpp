#include "detail/refine_surface_query.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <unordered_map>
#include <vector>

namespace light_transfer::detail {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using TriangleIterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleIterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}
}  // namespace

struct SurfaceQuery::Impl {
  std::vector<Triangle> triangles;
  std::vector<int> face_of;                                 // triangle -> mesh face
  std::vector<Eigen::Vector3i> corners;                     // triangle -> vertex indices
  std::vector<Vector3d> face_normal;                        // unit normal per triangle
  std::vector<Vector3d> vertex_normal;                      // angle-weighted, per mesh vertex
  std::unordered_map<std::uint64_t, Vector3d> edge_normal;  // sum of incident face normals
  double tolerance = 0.0;                                   // feature classification, world units
  Tree tree;
};

SurfaceQuery::SurfaceQuery(const TriangleMesh& mesh, CancelFlag* cancel)
    : impl_(std::make_unique<Impl>()) {
  const auto nv = mesh.V.rows();
  if (nv == 0 || mesh.F.rows() == 0)
    throw std::invalid_argument("refine: the target mesh is empty");
  if (!mesh.V.allFinite()) throw std::invalid_argument("refine: mesh vertices must be finite");
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= nv)
    throw std::invalid_argument("refine: face indices out of range");
  auto& m = *impl_;
  const double diag = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
  m.tolerance = 1e-9 * std::max(diag, 1e-300);
  m.vertex_normal.assign(static_cast<std::size_t>(nv), Vector3d::Zero());
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    if (cancel && (f & 4095) == 0) cancel->tick(0.1 * static_cast<double>(f) / mesh.F.rows());
    const Eigen::Vector3i c = mesh.F.row(f).transpose();
    const Vector3d p[3] = {mesh.V.row(c[0]).transpose(), mesh.V.row(c[1]).transpose(),
                           mesh.V.row(c[2]).transpose()};
    const Vector3d cross = (p[1] - p[0]).cross(p[2] - p[0]);
    const double len = cross.norm();
    if (!(len > 1e-14 * diag * diag)) continue;  // degenerate: no normal, no closest point
    const Vector3d n = cross / len;
    for (int i = 0; i < 3; ++i) {
      const Vector3d e1 = (p[(i + 1) % 3] - p[i]).normalized();
      const Vector3d e2 = (p[(i + 2) % 3] - p[i]).normalized();
      const double angle = std::acos(std::clamp(e1.dot(e2), -1.0, 1.0));
      m.vertex_normal[static_cast<std::size_t>(c[i])] += angle * n;
      auto [it, inserted] = m.edge_normal.try_emplace(edge_key(c[i], c[(i + 1) % 3]), n);
      if (!inserted) it->second += n;
    }
    m.triangles.emplace_back(Point(p[0].x(), p[0].y(), p[0].z()),
                             Point(p[1].x(), p[1].y(), p[1].z()),
                             Point(p[2].x(), p[2].y(), p[2].z()));
    m.face_of.push_back(static_cast<int>(f));
    m.corners.push_back(c);
    m.face_normal.push_back(n);
  }
  if (m.triangles.empty())
    throw std::invalid_argument("refine: the target mesh has no non-degenerate triangle");
  m.tree.insert(m.triangles.cbegin(), m.triangles.cend());
  m.tree.build();
  m.tree.accelerate_distance_queries();
  (void)m.tree.closest_point(m.triangles.front().vertex(0));  // builds the lazy search tree now
}

SurfaceQuery::~SurfaceQuery() = default;
SurfaceQuery::SurfaceQuery(SurfaceQuery&&) noexcept = default;
SurfaceQuery& SurfaceQuery::operator=(SurfaceQuery&&) noexcept = default;

SurfaceHit SurfaceQuery::closest(const Vector3d& p) const {
  const auto& m = *impl_;
  const auto [cp, primitive] = m.tree.closest_point_and_primitive(Point(p.x(), p.y(), p.z()));
  const auto t = static_cast<std::size_t>(primitive - m.triangles.cbegin());
  SurfaceHit hit;
  hit.point = Vector3d(cp.x(), cp.y(), cp.z());
  hit.face = m.face_of[t];
  // Which feature holds the closest point: distances to the three edges' lines decide.
  const Eigen::Vector3i& c = m.corners[t];
  const auto& tri = m.triangles[t];
  Vector3d q[3];
  for (int i = 0; i < 3; ++i)
    q[i] = Vector3d(tri.vertex(i).x(), tri.vertex(i).y(), tri.vertex(i).z());
  int near_vertex = -1;
  for (int i = 0; i < 3; ++i)
    if ((hit.point - q[i]).norm() <= m.tolerance) near_vertex = i;
  Vector3d normal = m.face_normal[t];
  if (near_vertex >= 0) {
    normal = m.vertex_normal[static_cast<std::size_t>(c[near_vertex])];
  } else {
    for (int i = 0; i < 3; ++i) {
      const Vector3d a = q[i];
      const Vector3d b = q[(i + 1) % 3];
      const Vector3d ab = b - a;
      const double s = std::clamp((hit.point - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      if ((a + s * ab - hit.point).norm() <= m.tolerance) {
        normal = m.edge_normal.at(edge_key(c[i], c[(i + 1) % 3]));
        break;
      }
    }
  }
  const double len = normal.norm();
  hit.normal = len > 0.0 ? Vector3d(normal / len) : m.face_normal[t];
  const Vector3d d = p - hit.point;
  hit.signed_distance = d.dot(hit.normal) < 0.0 ? -d.norm() : d.norm();
  return hit;
}

}  // namespace light_transfer::detail
