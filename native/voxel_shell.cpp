// Surface-shell voxelization: exact lattice points within half a voxel diagonal, in double
// precision.
#include "voxel_shell.h"

#include <openvdb/math/Proximity.h>
#include <openvdb/openvdb.h>
#include <openvdb/tree/ValueAccessor.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "detail/voxel_raster.h"

namespace light_transfer {

// ---------------------------------------------------------------------------------------------
// Lookup: the shell's voxel indices in a sparse OpenVDB grid (background -1), the structure
// OpenVDB keeps for exactly this: a few cached tree levels per query instead of a hash per voxel.

struct VoxelShell::Index {
  openvdb::Int32Grid::Ptr grid;
  std::uint64_t id = 0;  // unique per index built: a thread's cached accessor is matched on it
};

namespace {
std::atomic<std::uint64_t> next_index_id{1};
}  // namespace

void VoxelShell::build_index() {
  auto index = std::make_shared<Index>();
  index->grid = openvdb::Int32Grid::create(-1);
  index->id = next_index_id.fetch_add(1, std::memory_order_relaxed);
  auto& tree = index->grid->tree();
  openvdb::tree::ValueAccessor<openvdb::Int32Tree, false> access(tree);
  for (Eigen::Index v = 0; v < ijk.rows(); ++v) {
    const openvdb::Coord c(ijk(v, 0), ijk(v, 1), ijk(v, 2));
    if (access.isValueOn(c))
      throw std::invalid_argument("voxel shell: duplicate voxel coordinates");
    access.setValueOn(c, static_cast<std::int32_t>(v));
  }
  index_ = std::move(index);
}

int VoxelShell::find(int i, int j, int k) const {
  if (!index_) return -1;
  // Each thread keeps an accessor to the last grid it read, so neighbour queries hit its cached
  // nodes.  The accessor is not registered with the tree (safe: the grid never changes after
  // build_index) and owns nothing, so a grid freed since is never touched: its id no longer
  // matches, and destroying a stale accessor reads nothing.
  using Accessor = openvdb::tree::ValueAccessor<const openvdb::Int32Tree, false>;
  thread_local std::uint64_t cached_id = 0;
  thread_local std::optional<Accessor> access;
  if (cached_id != index_->id) {
    access.emplace(index_->grid->constTree());
    cached_id = index_->id;
  }
  return access->getValue(openvdb::Coord(i, j, k));
}

// ---------------------------------------------------------------------------------------------

namespace {

constexpr double kHalfDiagonal = 0.86602540378443864676;  // sqrt(3) / 2
constexpr double kPi = 3.14159265358979323846;
// Voxels whose distance equals the half diagonal up to rounding still count as inside.
constexpr double kInclusiveTolerance = 1e-9;

void validate_mesh(const TriangleMesh& mesh) {
  if (mesh.V.rows() == 0) throw std::invalid_argument("voxelize: the mesh has no vertices");
  if (mesh.F.rows() == 0) throw std::invalid_argument("voxelize: the mesh has no triangles");
  if (!mesh.V.allFinite())
    throw std::invalid_argument("voxelize: vertex coordinates must be finite (found NaN or inf)");
  const int n = static_cast<int>(mesh.V.rows());
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (mesh.F(f, c) < 0 || mesh.F(f, c) >= n) {
        std::ostringstream msg;
        msg << "voxelize: face " << f << " has vertex index " << mesh.F(f, c) << " outside [0, "
            << n << ")";
        throw std::invalid_argument(msg.str());
      }
}

struct Triangle {
  Vector3d a, b, c;
};

Triangle triangle_of(const TriangleMesh& mesh, int f) {
  return {mesh.V.row(mesh.F(f, 0)).transpose(), mesh.V.row(mesh.F(f, 1)).transpose(),
          mesh.V.row(mesh.F(f, 2)).transpose()};
}

/// Estimated shell voxel count: the volume of the surface's h*sqrt(3)/2 tube over h^3, by the
/// polyhedral tube (Steiner) formula 2 r A + sum over edges of (exterior angle / 2) r^2 L + a
/// ball, capped by the per-triangle sum of tube volumes and by the lattice points of the box.
/// Boundary and non-manifold edges count as folds of pi (conservative for unwelded soups).
double estimate_shell_voxels(const TriangleMesh& mesh, const std::vector<std::array<int, 3>>& tris,
                             double h) {
  const double r = kHalfDiagonal * h;
  const double h3 = h * h * h;
  std::vector<Vector3d> normal(tris.size());
  double area = 0.0, per_triangle = 0.0;
  struct HalfEdge {
    int a, b, face;
    bool forward;
  };
  std::vector<HalfEdge> edges;
  edges.reserve(3 * tris.size());
  for (std::size_t t = 0; t < tris.size(); ++t) {
    const Vector3d a = mesh.V.row(tris[t][0]), b = mesh.V.row(tris[t][1]),
                   c = mesh.V.row(tris[t][2]);
    const Vector3d n = (b - a).cross(c - a);
    normal[t] = n.normalized();
    area += 0.5 * n.norm();
    const double perimeter = (b - a).norm() + (c - b).norm() + (a - c).norm();
    per_triangle += r * n.norm() + 0.5 * kPi * r * r * perimeter + 4.0 / 3.0 * kPi * r * r * r;
    for (int e = 0; e < 3; ++e) {
      const int u = tris[t][static_cast<std::size_t>(e)],
                v = tris[t][static_cast<std::size_t>((e + 1) % 3)];
      edges.push_back({std::min(u, v), std::max(u, v), static_cast<int>(t), u < v});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return std::tie(x.a, x.b, x.face) < std::tie(y.a, y.b, y.face);
  });
  double folds = 0.0;  // sum of exterior angle / 2 * length
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].a == edges[i].a && edges[j].b == edges[i].b) ++j;
    const double length = (mesh.V.row(edges[i].a) - mesh.V.row(edges[i].b)).norm();
    double angle = 0.5 * kPi * static_cast<double>(j - i);  // boundary or non-manifold
    if (j - i == 2) {
      const double dot = normal[static_cast<std::size_t>(edges[i].face)].dot(
          normal[static_cast<std::size_t>(edges[i + 1].face)]);
      const double oriented = edges[i].forward != edges[i + 1].forward ? dot : -dot;
      angle = std::acos(std::clamp(oriented, -1.0, 1.0));
    }
    folds += 0.5 * angle * length;
    i = j;
  }
  const double tube = (2.0 * r * area + folds * r * r + 4.0 / 3.0 * kPi * r * r * r) / h3;
  const Vector3d lo = mesh.V.colwise().minCoeff().transpose();
  const Vector3d hi = mesh.V.colwise().maxCoeff().transpose();
  double box = 1.0;
  for (int a = 0; a < 3; ++a) box *= std::floor((hi[a] - lo[a]) / h + 2.0 * kHalfDiagonal) + 1.0;
  return std::min({tube, per_triangle / h3, box});
}

/// Throws the budget error, with a resolution whose estimate fits (the count scales as 1/h^2).
[[noreturn]] void throw_over_budget(double count, std::int64_t budget, double resolution,
                                    bool estimated) {
  const int lower =
      std::max(1, static_cast<int>(std::floor(0.9 * resolution *
                                              std::sqrt(static_cast<double>(budget) / count))));
  std::ostringstream msg;
  msg << "voxelize: " << (estimated ? "about " : "");
  if (count < 9e18)
    msg << static_cast<std::int64_t>(count);
  else  // the cast was undefined there (resolution 1e9 printed -9223372036854775808)
    msg << std::setprecision(3) << count;
  msg << " voxels exceed the budget of " << budget << "; lower the resolution to " << lower;
  throw std::invalid_argument(msg.str());
}
}  // namespace

double voxel_size_for(const MatrixX3d& V, int resolution) {
  if (resolution < 1) throw std::invalid_argument("voxel size: resolution must be at least 1");
  if (V.rows() == 0) throw std::invalid_argument("voxel size: no points");
  if (!V.allFinite()) throw std::invalid_argument("voxel size: points must be finite");
  const double side = (V.colwise().maxCoeff() - V.colwise().minCoeff()).maxCoeff();
  if (!(side > 0.0)) throw std::invalid_argument("voxel size: the bounding box is a single point");
  return side / resolution;
}

double voxel_size_for(const MatrixX3d& A, const MatrixX3d& B, int resolution) {
  if (resolution < 1) throw std::invalid_argument("voxel size: resolution must be at least 1");
  double side = 0.0;
  for (const MatrixX3d* V : {&A, &B}) {
    if (V->rows() == 0) throw std::invalid_argument("voxel size: no points");
    if (!V->allFinite()) throw std::invalid_argument("voxel size: points must be finite");
    side = std::max(side, (V->colwise().maxCoeff() - V->colwise().minCoeff()).maxCoeff());
  }
  if (!(side > 0.0)) throw std::invalid_argument("voxel size: both bounding boxes are points");
  return side / resolution;
}

VoxelShell voxelize_shell(const TriangleMesh& mesh, double voxel_size, std::int64_t voxel_budget,
                          const ProgressCallback& progress) {
  if (!std::isfinite(voxel_size) || !(voxel_size > 0.0))
    throw std::invalid_argument("voxelize: the voxel size must be finite and > 0");
  if (voxel_budget < 1) throw std::invalid_argument("voxelize: the voxel budget must be >= 1");
  validate_mesh(mesh);
  const double h = voxel_size;
  report_progress(progress, 0.0, "voxelize");

  const Vector3d lo = mesh.V.colwise().minCoeff().transpose();
  const Vector3d hi = mesh.V.colwise().maxCoeff().transpose();
  // Voxel coordinates are 32-bit: a part more than 1e9 voxels from the origin is refused.
  const double farthest = std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
  if (farthest / h > 1e9) {
    std::ostringstream msg;
    msg << "voxelize: a coordinate of " << farthest << " is " << farthest / h << " voxels of " << h
        << " from the origin, past the limit of 1e9; move the model nearer "
        << "the origin or lower the resolution";
    throw std::invalid_argument(msg.str());
  }
  std::vector<std::array<int, 3>> tris;
  std::vector<int> tri_face;
  tris.reserve(static_cast<std::size_t>(mesh.F.rows()));
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Triangle t = triangle_of(mesh, static_cast<int>(f));
    // Degenerate relative to the triangle's own size, not the mesh's: a stray vertex 1e12 away
    // must not make every other triangle "degenerate".
    const double longest =
        std::max({(t.b - t.a).squaredNorm(), (t.c - t.b).squaredNorm(), (t.a - t.c).squaredNorm()});
    if (!((t.b - t.a).cross(t.c - t.a).norm() > 1e-14 * longest)) continue;
    tris.push_back({mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)});
    tri_face.push_back(static_cast<int>(f));
  }
  if (tris.empty()) throw std::invalid_argument("voxelize: every triangle is degenerate");
  const double side = (hi - lo).maxCoeff();
  const double r = kHalfDiagonal * h;
  const double estimate = estimate_shell_voxels(mesh, tris, h);
  if (estimate > static_cast<double>(voxel_budget))
    throw_over_budget(estimate, voxel_budget, side / h, true);

  // Work near the origin: shift by a whole number of voxels so that OpenVDB's float index
  // coordinates (and the double distances) keep their precision far from the world origin.
  const Eigen::Array3d shift_voxels = (lo.array() / h).floor();
  const Eigen::RowVector3d shift = (shift_voxels * h).matrix().transpose();
  const MatrixX3d local = mesh.V.rowwise() - shift;
  // Every lattice point within r of a triangle, with its nearest triangle (exact, in double).
  const std::vector<detail::ShellVoxel> voxels = detail::rasterize_shell(
      local, tris, h, r * r * (1.0 + kInclusiveTolerance), progress, 0.0, 0.8);
  const std::size_t count = voxels.size();
  if (static_cast<std::int64_t>(count) > voxel_budget)
    throw_over_budget(static_cast<double>(count), voxel_budget, side / h, false);
  report_progress(progress, 0.8, "voxelize: closest points");

  const Eigen::Array3i ijk_shift = shift_voxels.cast<int>();
  VoxelShell shell;
  shell.voxel_size = h;
  const auto rows = static_cast<Eigen::Index>(count);
  shell.ijk.resize(rows, 3);
  shell.centers.resize(rows, 3);
  shell.closest_face.resize(rows);
  shell.closest_point.resize(rows, 3);
  shell.normal.resize(rows, 3);
  tbb::parallel_for(
      tbb::blocked_range<Eigen::Index>(0, rows, 4096),
      [&](const tbb::blocked_range<Eigen::Index>& range) {
        for (Eigen::Index o = range.begin(); o != range.end(); ++o) {
          const detail::ShellVoxel& v = voxels[static_cast<std::size_t>(o)];
          const auto& tri = tris[static_cast<std::size_t>(v.triangle)];
          const auto vec = [&](int i) {
            return openvdb::math::Vec3d(local(i, 0), local(i, 1), local(i, 2));
          };
          const openvdb::math::Vec3d p(v.i * h, v.j * h, v.k * h);
          openvdb::math::Vec3d uvw;
          const openvdb::math::Vec3d x = openvdb::math::closestPointOnTriangleToPoint(
              vec(tri[0]), vec(tri[1]), vec(tri[2]), p, uvw);
          const int f = tri_face[static_cast<std::size_t>(v.triangle)];
          shell.ijk.row(o) << v.i + ijk_shift[0], v.j + ijk_shift[1], v.k + ijk_shift[2];
          shell.centers.row(o) = shell.ijk.row(o).cast<double>() * h;
          shell.closest_face[o] = f;
          shell.closest_point.row(o) << x[0] + shift[0], x[1] + shift[1], x[2] + shift[2];
          const Triangle t = triangle_of(mesh, f);
          shell.normal.row(o) = (t.b - t.a).cross(t.c - t.a).normalized().transpose();
        }
      });
  shell.build_index();
  report_progress(progress, 1.0, "voxelize");
  return shell;
}

}  // namespace light_transfer
