#include "detail/refine_surface_query.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

namespace light_transfer::detail {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using TriangleIterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleIterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

/// Triangles per AABB tree: CGAL builds a tree in one call (about 1 s per million triangles
/// idle, 4.6 s for 2M at load 13), so a larger mesh gets one tree per chunk of triangles along its
/// longest side, and the cancel flag is checked between the builds.
constexpr std::size_t kTreeChunk = std::size_t{1} << 18;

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
  std::vector<std::unique_ptr<Tree>> trees;                 // one per kTreeChunk triangles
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
  const std::size_t count = m.triangles.size();
  if (count > kTreeChunk) {
    // Chunks along the longest side of the box, so that a query's first tree bounds the others
    // (a tree whose box is farther than the best point so far is left at its root).
    Vector3d lo = Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    std::vector<double> key(count);
    for (std::size_t t = 0; t < count; ++t) {
      const Vector3d c(CGAL::to_double(CGAL::centroid(m.triangles[t]).x()),
                       CGAL::to_double(CGAL::centroid(m.triangles[t]).y()),
                       CGAL::to_double(CGAL::centroid(m.triangles[t]).z()));
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    Eigen::Index axis = 0;
    (hi - lo).maxCoeff(&axis);
    for (std::size_t t = 0; t < count; ++t)
      key[t] = CGAL::to_double(CGAL::centroid(m.triangles[t])[static_cast<int>(axis)]);
    std::vector<std::size_t> order(count);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(),
                     [&key](std::size_t a, std::size_t b) { return key[a] < key[b]; });
    auto permute = [&order](auto& v) {
      std::remove_reference_t<decltype(v)> out;
      out.reserve(v.size());
      for (std::size_t t : order) out.push_back(v[t]);
      v = std::move(out);
    };
    permute(m.triangles);
    permute(m.face_of);
    permute(m.corners);
    permute(m.face_normal);
  }
  for (std::size_t begin = 0; begin < count; begin += kTreeChunk) {
    const std::size_t end = std::min(count, begin + kTreeChunk);
    auto tree = std::make_unique<Tree>();
    tree->insert(m.triangles.cbegin() + static_cast<std::ptrdiff_t>(begin),
                 m.triangles.cbegin() + static_cast<std::ptrdiff_t>(end));
    tree->build();
    tree->accelerate_distance_queries();
    (void)tree->closest_point(m.triangles[begin].vertex(0));  // builds the lazy search tree now
    m.trees.push_back(std::move(tree));
    if (cancel && count > kTreeChunk) cancel->check(0.1);
  }
}

SurfaceQuery::~SurfaceQuery() = default;
SurfaceQuery::SurfaceQuery(SurfaceQuery&&) noexcept = default;
SurfaceQuery& SurfaceQuery::operator=(SurfaceQuery&&) noexcept = default;

namespace {

/// The closest point of the trees (the first tree's, unless a later one is strictly closer) and
/// its triangle.
template <class Trees>
auto nearest_in(const Trees& trees, const Point& query) {
  auto best = trees.front()->closest_point_and_primitive(query);
  for (std::size_t k = 1; k < trees.size(); ++k) {
    const auto other = trees[k]->closest_point_and_primitive(query, best);
    if (CGAL::squared_distance(query, other.first) < CGAL::squared_distance(query, best.first))
      best = other;
  }
  return best;
}

}  // namespace

Vector3d SurfaceQuery::closest_point(const Vector3d& p) const {
  const Point cp = nearest_in(impl_->trees, Point(p.x(), p.y(), p.z())).first;
  return Vector3d(cp.x(), cp.y(), cp.z());
}

SurfaceHit SurfaceQuery::closest(const Vector3d& p) const {
  const auto& m = *impl_;
  const Point query(p.x(), p.y(), p.z());
  const auto best = nearest_in(m.trees, query);
  const auto& [cp, primitive] = best;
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
