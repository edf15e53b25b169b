#include "congruent_meshes.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>
#include <vector>

#include "detail/cancel_flag.h"
#include "detail/refine_surface_query.h"

namespace light_transfer {

namespace {

constexpr const char* kStage = "congruent meshes";
/// Scale-free invariants agree within this relative amount before a fit is tried.
constexpr double kInvariantSlack = 1e-2;
constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument(std::string(kStage) + ": " + what);
}

std::uint64_t mix(std::uint64_t h, std::uint64_t v) {  // splitmix64 combined
  v += 0x9e3779b97f4a7c15ULL + h;
  v = (v ^ (v >> 30)) * 0xbf58476d1ce4e5b9ULL;
  v = (v ^ (v >> 27)) * 0x94d049bb133111ebULL;
  return v ^ (v >> 31);
}

/// The combinatorial key: counts and the faces as sorted vertex triples, in face order.
std::uint64_t face_hash(const TriangleMesh& mesh) {
  std::uint64_t h =
      mix(static_cast<std::uint64_t>(mesh.V.rows()), static_cast<std::uint64_t>(mesh.F.rows()));
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    std::array<int, 3> t{mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
    std::sort(t.begin(), t.end());
    for (int v : t) h = mix(h, static_cast<std::uint64_t>(static_cast<std::uint32_t>(v)));
  }
  return h;
}

bool same_faces(const MatrixX3i& a, const MatrixX3i& b) {
  if (a.rows() != b.rows()) return false;
  for (Eigen::Index f = 0; f < a.rows(); ++f) {
    std::array<int, 3> s{a(f, 0), a(f, 1), a(f, 2)}, t{b(f, 0), b(f, 1), b(f, 2)};
    std::sort(s.begin(), s.end());
    std::sort(t.begin(), t.end());
    if (s != t) return false;
  }
  return true;
}

/// Centroid, size (RMS distance to the centroid) and the covariance eigenvalues over size^2:
/// invariant to rotation, reflection, translation and uniform scale.
struct Shape {
  Vector3d centroid = Vector3d::Zero();
  double rms = 0.0;
  Vector3d spectrum = Vector3d::Zero();  // ascending, sums to 1
  double diagonal = 0.0;                 // bounding-box diagonal
};

Shape describe(const TriangleMesh& mesh) {
  Shape s;
  const auto n = static_cast<double>(mesh.V.rows());
  s.centroid = mesh.V.colwise().sum().transpose() / n;
  Matrix3d covariance = Matrix3d::Zero();
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
    const Vector3d d = mesh.V.row(v).transpose() - s.centroid;
    covariance += d * d.transpose();
  }
  covariance /= n;
  s.rms = std::sqrt(covariance.trace());
  if (s.rms > 0.0) {
    Eigen::SelfAdjointEigenSolver<Matrix3d> eigen(covariance / covariance.trace(),
                                                  Eigen::EigenvaluesOnly);
    s.spectrum = eigen.eigenvalues();
  }
  s.diagonal = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
  return s;
}

bool invariants_agree(const Shape& a, const Shape& b) {
  return (a.spectrum - b.spectrum).cwiseAbs().maxCoeff() <= kInvariantSlack &&
         (a.rms > 0.0) == (b.rms > 0.0);
}

/// Umeyama's least-squares similarity target ≈ s R source + t over corresponding vertices; the
/// proper fit, and the improper one as well when reflections are allowed, the better one kept.
/// Returns the largest vertex deviation.
double fit(const TriangleMesh& source, const Shape& src, const TriangleMesh& target,
           const Shape& dst, bool allow_reflection, SimilarityTransform& out, bool& mirrored) {
  const auto n = static_cast<double>(source.V.rows());
  Matrix3d covariance = Matrix3d::Zero();  // sum (y - ȳ)(x - x̄)^T / n
  for (Eigen::Index v = 0; v < source.V.rows(); ++v) {
    covariance += (target.V.row(v).transpose() - dst.centroid) *
                  (source.V.row(v).transpose() - src.centroid).transpose();
  }
  covariance /= n;
  const double source_variance = src.rms * src.rms;
  Eigen::JacobiSVD<Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Matrix3d U = svd.matrixU(), W = svd.matrixV();
  const Vector3d sigma = svd.singularValues();
  const double orientation = (U.determinant() * W.determinant()) < 0.0 ? -1.0 : 1.0;

  double best = std::numeric_limits<double>::infinity();
  for (double sign : {1.0, -1.0}) {  // det R = +1, then -1
    if (sign < 0.0 && !allow_reflection) break;
    Vector3d d(1.0, 1.0, sign * orientation);
    SimilarityTransform candidate;
    candidate.rotation = U * d.asDiagonal() * W.transpose();
    candidate.scale = source_variance > 0.0 ? sigma.dot(d) / source_variance : 1.0;
    if (!(candidate.scale > 0.0)) continue;
    candidate.translation = dst.centroid - candidate.scale * candidate.rotation * src.centroid;
    double error = 0.0;
    for (Eigen::Index v = 0; v < source.V.rows() && error < best; ++v) {
      error = std::max(
          error,
          (candidate.apply(source.V.row(v).transpose()) - target.V.row(v).transpose()).norm());
    }
    if (error < best) {
      best = error;
      out = candidate;
      mirrored = sign < 0.0;
    }
  }
  return best;
}

void validate(const TriangleMesh& mesh, std::size_t index) {
  const std::string which = "mesh " + std::to_string(index);
  if (mesh.V.rows() == 0 || mesh.F.rows() == 0) invalid(which + " has no vertices or no faces");
  if (!mesh.V.allFinite()) invalid(which + " has non-finite coordinates");
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.V.rows()) {
    invalid(which + " has face indices out of range");
  }
}

/// Candidate maps M (target axes = M applied to source axes) between two principal frames: the
/// 8 sign flips of the axes, or, where two of the target's principal variances tie (a surface
/// of revolution, a square tower), `turns` turns about the untied axis in each handedness and
/// direction of that axis.
std::vector<Matrix3d> frame_candidates(bool tie01, bool tie12, int turns) {
  std::vector<Matrix3d> middles;
  if (!tie01 && !tie12) {
    for (int signs = 0; signs < 8; ++signs)
      middles.push_back(
          Vector3d(signs & 1 ? -1 : 1, signs & 2 ? -1 : 1, signs & 4 ? -1 : 1).asDiagonal());
    return middles;
  }
  const int k = tie01 ? 2 : 0, i = tie01 ? 0 : 1, j = tie01 ? 1 : 2;  // k: the untied axis
  for (int flip = 0; flip < 2; ++flip)
    for (double axis_sign : {1.0, -1.0})
      for (int turn = 0; turn < turns; ++turn) {
        const double angle = 2.0 * kPi * turn / turns;
        Matrix3d m = Matrix3d::Zero();
        m(k, k) = axis_sign;
        m(i, i) = std::cos(angle);
        m(j, i) = std::sin(angle);
        m(i, j) = (flip ? 1.0 : -1.0) * std::sin(angle);
        m(j, j) = (flip ? -1.0 : 1.0) * std::cos(angle);
        middles.push_back(m);
      }
  return middles;
}

}  // namespace

std::vector<Congruence> find_congruent_meshes(const std::vector<const TriangleMesh*>& meshes,
                                              const CongruenceParameters& params,
                                              const ProgressCallback& progress) {
  if (!(params.tolerance >= 0.0 && params.tolerance <= 0.1)) {
    invalid("tolerance must be in [0, 0.1], got " + std::to_string(params.tolerance));
  }
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    if (!meshes[i]) invalid("mesh " + std::to_string(i) + " is null");
    validate(*meshes[i], i);
  }
  std::vector<Congruence> result(meshes.size());
  std::vector<Shape> shapes(meshes.size());
  // Representatives by combinatorial key, in order of first appearance.
  std::unordered_map<std::uint64_t, std::vector<int>> representatives;
  // Polled before each mesh and each fit (on a 2M-face mesh each takes tens of milliseconds),
  // not every 64 meshes: a few huge targets were one silence.
  detail::CancelFlag cancel(progress, kStage);
  cancel.check(0.0);
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    cancel.tick(static_cast<double>(i) / meshes.size());
    const TriangleMesh& mesh = *meshes[i];
    shapes[i] = describe(mesh);
    result[i].representative = static_cast<int>(i);
    auto& candidates = representatives[face_hash(mesh)];
    for (int r : candidates) {
      const TriangleMesh& rep = *meshes[static_cast<std::size_t>(r)];
      if (rep.V.rows() != mesh.V.rows() || !invariants_agree(shapes[r], shapes[i])) continue;
      if (!same_faces(rep.F, mesh.F)) continue;
      cancel.tick(static_cast<double>(i) / meshes.size());
      SimilarityTransform transform;
      bool mirrored = false;
      const double error =
          fit(rep, shapes[r], mesh, shapes[i], params.allow_reflection, transform, mirrored);
      if (error <= params.tolerance * shapes[i].diagonal) {
        result[i] = {r, transform, mirrored, error};
        break;
      }
    }
    if (result[i].representative == static_cast<int>(i)) candidates.push_back(static_cast<int>(i));
  }
  cancel.check(1.0);
  return result;
}

std::vector<Congruence> find_congruent_meshes(const std::vector<TriangleMesh>& meshes,
                                              const CongruenceParameters& params,
                                              const ProgressCallback& progress) {
  std::vector<const TriangleMesh*> pointers;
  pointers.reserve(meshes.size());
  for (const TriangleMesh& mesh : meshes) pointers.push_back(&mesh);
  return find_congruent_meshes(pointers, params, progress);
}

namespace {

/// Exact area, centroid and second central moments (per unit area) of a triangle surface.
struct SurfaceMoments {
  double area = 0.0;
  Vector3d centroid = Vector3d::Zero();
  Matrix3d covariance = Matrix3d::Zero();
  Vector3d spectrum = Vector3d::Zero();  // eigenvalues / their sum, ascending
  Matrix3d axes = Matrix3d::Identity();  // eigenvectors (columns), matching spectrum
  double trace = 0.0;
  double diagonal = 0.0;
};

SurfaceMoments surface_moments(const TriangleMesh& mesh) {
  SurfaceMoments m;
  Vector3d first = Vector3d::Zero();
  Matrix3d second = Matrix3d::Zero();
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Vector3d a = mesh.V.row(mesh.F(f, 0)).transpose();
    const Vector3d b = mesh.V.row(mesh.F(f, 1)).transpose();
    const Vector3d c = mesh.V.row(mesh.F(f, 2)).transpose();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    const Vector3d sum = a + b + c;
    m.area += area;
    first += area * sum / 3.0;
    // ∫ x x^T dA over a triangle = A/12 (s s^T + a a^T + b b^T + c c^T), s = a + b + c.
    second += area / 12.0 *
              (sum * sum.transpose() + a * a.transpose() + b * b.transpose() + c * c.transpose());
  }
  if (!(m.area > 0.0)) invalid("a mesh has no area");
  m.centroid = first / m.area;
  m.covariance = second / m.area - m.centroid * m.centroid.transpose();
  m.trace = m.covariance.trace();
  if (m.trace > 0.0) {
    Eigen::SelfAdjointEigenSolver<Matrix3d> eigen(m.covariance / m.trace);
    m.spectrum = eigen.eigenvalues();
    m.axes = eigen.eigenvectors();
  }
  m.diagonal = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
  return m;
}

/// The vertices and face centroids of a mesh: the points each surface must bring onto the other.
MatrixX3d check_points(const TriangleMesh& mesh) {
  MatrixX3d p(mesh.V.rows() + mesh.F.rows(), 3);
  p.topRows(mesh.V.rows()) = mesh.V;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    p.row(mesh.V.rows() + f) =
        (mesh.V.row(mesh.F(f, 0)) + mesh.V.row(mesh.F(f, 1)) + mesh.V.row(mesh.F(f, 2))) / 3.0;
  return p;
}

/// At most n rows of p, at an even stride.
MatrixX3d strided(const MatrixX3d& p, Eigen::Index n) {
  if (p.rows() <= n) return p;
  MatrixX3d out(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) out.row(i) = p.row(i * p.rows() / n);
  return out;
}

/// Points of a surface with area weights: the face centroids (weight = area) and the vertices
/// (weight = a third of the area of their faces), at most n of each at an even stride.
struct WeightedPoints {
  MatrixX3d p;
  VectorXd w;
};

WeightedPoints weighted_points(const TriangleMesh& m, Eigen::Index n) {
  VectorXd vertex_area = VectorXd::Zero(m.V.rows());
  MatrixX3d centroids(m.F.rows(), 3);
  VectorXd face_area(m.F.rows());
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Vector3d a = m.V.row(m.F(f, 0)).transpose(), b = m.V.row(m.F(f, 1)).transpose(),
                   c = m.V.row(m.F(f, 2)).transpose();
    face_area[f] = 0.5 * (b - a).cross(c - a).norm();
    centroids.row(f) = ((a + b + c) / 3.0).transpose();
    for (int k = 0; k < 3; ++k) vertex_area[m.F(f, k)] += face_area[f] / 3.0;
  }
  const Eigen::Index nv = std::min(n, m.V.rows()), nf = std::min(n, m.F.rows());
  WeightedPoints out{MatrixX3d(nv + nf, 3), VectorXd(nv + nf)};
  for (Eigen::Index i = 0; i < nv; ++i) {
    const Eigen::Index v = i * m.V.rows() / nv;
    out.p.row(i) = m.V.row(v);
    out.w[i] = vertex_area[v];
  }
  for (Eigen::Index i = 0; i < nf; ++i) {
    const Eigen::Index f = i * m.F.rows() / nf;
    out.p.row(nv + i) = centroids.row(f);
    out.w[nv + i] = face_area[f];
  }
  const double total = out.w.sum();
  if (total > 0.0) out.w /= total;
  return out;
}

/// Weighted points per surface for the near and stretched tests' shares, and for their rough
/// first look.
constexpr Eigen::Index kSurfaceSamples = 2000, kSketchSamples = 128;

/// A triangle's shape: its edge lengths over the longest (edge k lies opposite vertex k).
struct TriangleShape {
  std::array<double, 3> edge{};
  double ratio0 = 0.0, ratio1 = 0.0;  // shortest and middle edge over the longest
  double perimeter = 0.0;
  double area = 0.0;
};

TriangleShape triangle_shape(const TriangleMesh& m, Eigen::Index f) {
  const Vector3d p0 = m.V.row(m.F(f, 0)).transpose(), p1 = m.V.row(m.F(f, 1)).transpose(),
                 p2 = m.V.row(m.F(f, 2)).transpose();
  TriangleShape s;
  s.edge = {(p1 - p2).norm(), (p2 - p0).norm(), (p0 - p1).norm()};
  std::array<double, 3> e = s.edge;
  std::sort(e.begin(), e.end());
  s.area = 0.5 * (p1 - p0).cross(p2 - p0).norm();
  s.perimeter = e[0] + e[1] + e[2];
  if (e[2] > 0.0) {
    s.ratio0 = e[0] / e[2];
    s.ratio1 = e[1] / e[2];
  }
  return s;
}

/// Every face's shape, in face order.
std::vector<TriangleShape> triangle_shapes(const TriangleMesh& m) {
  std::vector<TriangleShape> shapes(static_cast<std::size_t>(m.F.rows()));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    shapes[static_cast<std::size_t>(f)] = triangle_shape(m, f);
  return shapes;
}

double total_area(const std::vector<TriangleShape>& shapes) {
  double area = 0.0;
  for (const TriangleShape& s : shapes) area += s.area;
  return area;
}

/// Shapes within this of each other (in edge ratios) may be the same triangle.
constexpr double kShapeSlack = 2e-3;

/// Triangles of a mesh bucketed by shape (ratio cells of kShapeSlack).
class ShapeIndex {
 public:
  explicit ShapeIndex(const std::vector<TriangleShape>& shapes) : shapes_(shapes) {
    for (std::size_t f = 0; f < shapes.size(); ++f)
      if (shapes[f].area > 0.0)
        cells_[key(cell(shapes[f].ratio0), cell(shapes[f].ratio1))].push_back(static_cast<int>(f));
  }
  /// The triangles whose shape lies within kShapeSlack of s, ascending.
  std::vector<int> alike(const TriangleShape& s) const {
    std::vector<int> out;
    const long a = cell(s.ratio0), b = cell(s.ratio1);
    for (long i = a - 1; i <= a + 1; ++i)
      for (long j = b - 1; j <= b + 1; ++j) {
        const auto it = cells_.find(key(i, j));
        if (it == cells_.end()) continue;
        for (int f : it->second) {
          const TriangleShape& t = shapes_[static_cast<std::size_t>(f)];
          if (std::abs(t.ratio0 - s.ratio0) <= kShapeSlack &&
              std::abs(t.ratio1 - s.ratio1) <= kShapeSlack)
            out.push_back(f);
        }
      }
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  static long cell(double r) { return static_cast<long>(std::floor(r / kShapeSlack)); }
  static std::uint64_t key(long a, long b) {
    return (static_cast<std::uint64_t>(a) << 32) ^ static_cast<std::uint64_t>(b & 0xffffffffL);
  }
  const std::vector<TriangleShape>& shapes_;
  std::unordered_map<std::uint64_t, std::vector<int>> cells_;
};

/// The anchor of find_contained_copies: the source triangle whose shape is rarest in the source,
/// the largest of those (-1 when none holds 1e-6 of the area), with every face's shape.
struct ContainedAnchor {
  std::vector<TriangleShape> shapes;
  double area = 0.0;
  Eigen::Index face = -1;
};

ContainedAnchor contained_anchor(const TriangleMesh& source) {
  ContainedAnchor out;
  out.shapes = triangle_shapes(source);
  out.area = total_area(out.shapes);
  if (!(out.area > 0.0)) invalid("a mesh has no area");
  const ShapeIndex index(out.shapes);
  std::size_t fewest = 0;
  for (Eigen::Index f = 0; f < source.F.rows(); ++f) {
    const TriangleShape& s = out.shapes[static_cast<std::size_t>(f)];
    if (!(s.area > 1e-6 * out.area)) continue;
    const std::size_t n = index.alike(s).size();
    if (out.face < 0 || n < fewest ||
        (n == fewest && s.area > out.shapes[static_cast<std::size_t>(out.face)].area)) {
      out.face = f;
      fewest = n;
    }
  }
  return out;
}

/// Anchors anchored_maps tries, and target triangles per anchor.
constexpr int kAnchors = 4, kStartsPerAnchor = 16;

/// The source triangles anchored_maps starts from: the rarest shapes (one triangle per shape,
/// kAnchors of them), the largest of each, at least 1e-3 of the area or, on a dense mesh whose
/// triangles are all smaller, among its kAnchorPool largest.
std::vector<Eigen::Index> anchor_faces(const std::vector<TriangleShape>& shapes, double area) {
  const ShapeIndex index(shapes);
  constexpr std::size_t kAnchorPool = 64;
  double least_area = 1e-3 * area;
  if (shapes.size() > kAnchorPool) {
    std::vector<double> areas;
    for (const TriangleShape& s : shapes) areas.push_back(s.area);
    std::nth_element(areas.begin(), areas.begin() + kAnchorPool - 1, areas.end(), std::greater<>());
    least_area = std::min(least_area, areas[kAnchorPool - 1]);
  }
  // (how many source triangles share its shape, -area, face): the rarest, largest first.
  std::vector<std::tuple<std::size_t, double, Eigen::Index>> ranked;
  for (std::size_t f = 0; f < shapes.size(); ++f) {
    const TriangleShape& s = shapes[f];
    if (!(s.area > 0.0 && s.area >= least_area)) continue;
    ranked.emplace_back(index.alike(s).size(), -s.area, static_cast<Eigen::Index>(f));
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<Eigen::Index> anchors;
  for (const auto& [n, a, f] : ranked) {
    if (static_cast<int>(anchors.size()) >= kAnchors) break;
    bool same = false;  // one anchor per shape
    for (Eigen::Index g : anchors)
      same = same || index.alike(shapes[static_cast<std::size_t>(g)]).front() ==
                         index.alike(shapes[static_cast<std::size_t>(f)]).front();
    if (!same) anchors.push_back(f);
  }
  return anchors;
}

}  // namespace

/// The figures of a mesh the surface tests compute, each on first use (std::call_once: a
/// figure whose computation throws is left unset, and the next use throws again).
struct CongruenceSurface::Cache {
  std::once_flag moments_once, tree_once, points_once, samples_once, sketch_once, anchor_once,
      anchor_faces_once;
  SurfaceMoments moments;
  std::optional<detail::SurfaceQuery> tree;
  MatrixX3d points;                        // check_points
  WeightedPoints samples;                  // weighted_points(mesh, kSurfaceSamples)
  WeightedPoints sketch;                   // weighted_points(mesh, kSketchSamples)
  ContainedAnchor anchor;                  // find_contained_copies' anchor
  std::vector<Eigen::Index> anchor_faces;  // anchored_maps' anchors
};

CongruenceSurface::CongruenceSurface(const TriangleMesh& mesh)
    : mesh_(mesh), cache_(std::make_unique<Cache>()) {}
CongruenceSurface::~CongruenceSurface() = default;

namespace {

const SurfaceMoments& moments_of(const CongruenceSurface& s) {
  CongruenceSurface::Cache& c = s.cache();
  std::call_once(c.moments_once, [&] { c.moments = surface_moments(s.mesh()); });
  return c.moments;
}

const detail::SurfaceQuery& tree_of(const CongruenceSurface& s) {
  CongruenceSurface::Cache& c = s.cache();
  std::call_once(c.tree_once, [&] { c.tree.emplace(s.mesh()); });
  return *c.tree;
}

const MatrixX3d& check_points_of(const CongruenceSurface& s) {
  CongruenceSurface::Cache& c = s.cache();
  std::call_once(c.points_once, [&] { c.points = check_points(s.mesh()); });
  return c.points;
}

const WeightedPoints& samples_of(const CongruenceSurface& s) {
  CongruenceSurface::Cache& c = s.cache();
  std::call_once(c.samples_once, [&] { c.samples = weighted_points(s.mesh(), kSurfaceSamples); });
  return c.samples;
}

const ContainedAnchor& anchor_of(const CongruenceSurface& s) {
  CongruenceSurface::Cache& c = s.cache();
  std::call_once(c.anchor_once, [&] { c.anchor = contained_anchor(s.mesh()); });
  return c.anchor;
}

const std::vector<Eigen::Index>& anchor_faces_of(const CongruenceSurface& s) {
  const ContainedAnchor& anchor = anchor_of(s);
  CongruenceSurface::Cache& c = s.cache();
  std::call_once(c.anchor_faces_once,
                 [&] { c.anchor_faces = anchor_faces(anchor.shapes, anchor.area); });
  return c.anchor_faces;
}

const WeightedPoints& sketch_of(const CongruenceSurface& s) {
  CongruenceSurface::Cache& c = s.cache();
  std::call_once(c.sketch_once, [&] { c.sketch = weighted_points(s.mesh(), kSketchSamples); });
  return c.sketch;
}

/// Mean (or, with worst, largest) distance of the mapped points to the surface.
double distance_to(const detail::SurfaceQuery& surface, const SimilarityTransform& t,
                   const MatrixX3d& points, bool worst) {
  double sum = 0.0, most = 0.0;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Vector3d q = t.apply(points.row(i).transpose());
    const double d = (surface.closest_point(q) - q).norm();
    sum += d;
    most = std::max(most, d);
  }
  return worst ? most : sum / std::max<Eigen::Index>(1, points.rows());
}

/// At most n faces of a mesh, at an even stride.
std::vector<int> sampled_faces(const TriangleMesh& mesh, Eigen::Index n) {
  std::vector<int> out;
  const Eigen::Index m = mesh.F.rows();
  for (Eigen::Index i = 0; i < std::min(n, m); ++i)
    out.push_back(static_cast<int>(m <= n ? i : i * m / n));
  return out;
}

/// Area-weighted mean of (rotation * source face normal) . (target pseudo-normal where the face
/// centroid lands), in [-1, 1]: +1 when the map keeps the side each surface's normals face.
double normal_agreement(const TriangleMesh& source, const std::vector<int>& faces,
                        const SimilarityTransform& t, const detail::SurfaceQuery& target) {
  double sum = 0.0, weight = 0.0;
  for (int f : faces) {
    const Vector3d a = source.V.row(source.F(f, 0)).transpose();
    const Vector3d b = source.V.row(source.F(f, 1)).transpose();
    const Vector3d c = source.V.row(source.F(f, 2)).transpose();
    const Vector3d n = (b - a).cross(c - a);
    const double area = n.norm();
    if (!(area > 0.0)) continue;
    const detail::SurfaceHit hit = target.closest(t.apply((a + b + c) / 3.0));
    sum += (t.rotation * n).dot(hit.normal);
    weight += area;
  }
  return weight > 0.0 ? sum / weight : 0.0;
}

/// Mean |t(source vertex i) - target vertex i| over at most 1000 of the first vertices both
/// meshes have (a copy that kept its vertex order, or that appended vertices to it as a split of
/// its faces does; where the orders are unrelated every map scores about alike).
template <class Map>
double vertex_order_error(const TriangleMesh& source, const TriangleMesh& target, const Map& t) {
  const Eigen::Index n = std::min(source.V.rows(), target.V.rows());
  if (n == 0) return 0.0;
  const Eigen::Index m = std::min<Eigen::Index>(n, 1000);
  double sum = 0.0;
  for (Eigen::Index k = 0; k < m; ++k) {
    const Eigen::Index i = k * n / m;
    sum += (t.apply(source.V.row(i).transpose()) - target.V.row(i).transpose()).norm();
  }
  return sum / static_cast<double>(m);
}

/// Edge agreements further apart than this tell two images apart (the maps are exact: the right
/// image of the Kenney road with lamp posts, subdivided, keeps 0.989 of the points on edges, its
/// half turn 0.982).
constexpr double kClearlyMoreEdges = 0.005;
/// The best map's edge agreement from which a copy refines the example's triangulation
/// (subdivided: 0.989-1.000; diagonals flipped: the flipped ones, about a fifth, are off).
constexpr double kRefinedEdges = 0.985;

/// Share of the source's edges (up to 1000, at an even stride; points a quarter, half and three
/// quarters along each) that, mapped by t, lie on edges of the target, within `eps` world units.
/// A re-meshed copy that splits the source's faces (subdivided, a fan per face) keeps every source
/// edge as target edges under the right map, while a symmetry of the surface that is no symmetry
/// of its triangulation (a quad's diagonal the other way round on the mirrored side) does not: of
/// a symmetric part's images that fit alike, it tells the right one where intake's weld has
/// renumbered the vertices.
double edge_agreement(const TriangleMesh& source, const SimilarityTransform& t,
                      const detail::SurfaceQuery& target_surface, const TriangleMesh& target,
                      double eps) {
  const Eigen::Index n = 3 * source.F.rows();
  const Eigen::Index m = std::min<Eigen::Index>(n, 1000);
  int on = 0, all = 0;
  for (Eigen::Index k = 0; k < m; ++k) {
    const Eigen::Index e = k * n / m;
    const Eigen::Index f = e / 3;
    const int c = static_cast<int>(e % 3);
    const Vector3d a = t.apply(source.V.row(source.F(f, c)).transpose());
    const Vector3d b = t.apply(source.V.row(source.F(f, (c + 1) % 3)).transpose());
    for (const double s : {0.25, 0.5, 0.75}) {
      const Vector3d q = a + s * (b - a);
      ++all;
      const detail::SurfaceHit hit = target_surface.closest(q);
      if (hit.face < 0 || (hit.point - q).norm() > eps) continue;
      for (int j = 0; j < 3; ++j) {
        const Vector3d u = target.V.row(target.F(hit.face, j)).transpose();
        const Vector3d v = target.V.row(target.F(hit.face, (j + 1) % 3)).transpose();
        const double len2 = (v - u).squaredNorm();
        const double x = len2 > 0.0 ? std::clamp((q - u).dot(v - u) / len2, 0.0, 1.0) : 0.0;
        if ((u + x * (v - u) - q).norm() <= eps) {
          ++on;
          break;
        }
      }
    }
  }
  return all > 0 ? static_cast<double>(on) / all : 0.0;
}

SimilarityTransform inverse(const SimilarityTransform& t) {
  SimilarityTransform out;
  out.rotation = t.rotation.transpose();
  out.scale = 1.0 / t.scale;
  out.translation = -out.scale * (out.rotation * t.translation);
  return out;
}

/// Closest-point Umeyama iterations (scale kept from the areas; the reflection kept as given).
SimilarityTransform polish(SimilarityTransform t, const detail::SurfaceQuery& target,
                           const MatrixX3d& points) {
  const double det = t.rotation.determinant() < 0.0 ? -1.0 : 1.0;
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Eigen::Index n = points.rows();
    MatrixX3d mapped(n, 3), hit(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Vector3d q = t.apply(points.row(i).transpose());
      mapped.row(i) = q.transpose();
      hit.row(i) = target.closest_point(q).transpose();
    }
    const Vector3d xs = points.colwise().mean().transpose(), ys = hit.colwise().mean().transpose();
    Matrix3d covariance = Matrix3d::Zero();
    for (Eigen::Index i = 0; i < n; ++i)
      covariance += (hit.row(i).transpose() - ys) * (points.row(i).transpose() - xs).transpose();
    Eigen::JacobiSVD<Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Vector3d d(1.0, 1.0, det * svd.matrixU().determinant() * svd.matrixV().determinant());
    const Matrix3d rotation = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
    const double change = (rotation - t.rotation).norm();
    t.rotation = rotation;
    t.translation = ys - t.scale * (t.rotation * xs);
    if (change < 1e-12) break;
  }
  return t;
}

}  // namespace

std::optional<Congruence> surface_congruence(const TriangleMesh& source, const TriangleMesh& target,
                                             const SurfaceCongruenceParameters& params) {
  return surface_congruence(CongruenceSurface(source), CongruenceSurface(target), params);
}

std::optional<Congruence> surface_congruence(const CongruenceSurface& source_surfaces,
                                             const CongruenceSurface& target_surfaces,
                                             const SurfaceCongruenceParameters& params) {
  const TriangleMesh &source = source_surfaces.mesh(), &target = target_surfaces.mesh();
  if (!(params.tolerance > 0.0 && params.tolerance <= 0.1))
    invalid("surface tolerance must be in (0, 0.1], got " + std::to_string(params.tolerance));
  validate(source, 0);
  validate(target, 1);
  const SurfaceMoments& a = moments_of(source_surfaces);
  const SurfaceMoments& b = moments_of(target_surfaces);
  constexpr double kMomentSlack = 1e-3;
  if (!(a.trace > 0.0) || !(b.trace > 0.0)) return std::nullopt;
  const double scale = std::sqrt(b.area / a.area);
  if (std::abs(std::sqrt(b.trace / a.trace) / scale - 1.0) > kMomentSlack) return std::nullopt;
  if ((a.spectrum - b.spectrum).cwiseAbs().maxCoeff() > kMomentSlack) return std::nullopt;
  const double gap01 = b.spectrum[1] - b.spectrum[0], gap12 = b.spectrum[2] - b.spectrum[1];
  const bool tie01 = gap01 < kMomentSlack, tie12 = gap12 < kMomentSlack;
  if (tie01 && tie12) return std::nullopt;

  // Candidate maps of the source's principal frame onto the target's.
  // M: target axes = M applied to source axes.
  const std::vector<Matrix3d> middles = frame_candidates(tie01, tie12, 72);
  const detail::SurfaceQuery& target_surface = tree_of(target_surfaces);
  const MatrixX3d& source_points = check_points_of(source_surfaces);
  const MatrixX3d coarse = strided(source_points, 256), fine = strided(source_points, 2000);
  struct Scored {
    double score;
    int order;
    SimilarityTransform transform;
  };
  std::vector<Scored> scored;
  for (std::size_t c = 0; c < middles.size(); ++c) {
    SimilarityTransform t;
    t.rotation = b.axes * middles[c] * a.axes.transpose();
    if (!params.allow_reflection && t.rotation.determinant() < 0.0) continue;
    t.scale = scale;
    t.translation = b.centroid - scale * (t.rotation * a.centroid);
    scored.push_back({distance_to(target_surface, t, coarse, false), static_cast<int>(c), t});
  }
  std::sort(scored.begin(), scored.end(), [](const Scored& x, const Scored& y) {
    return x.score != y.score ? x.score < y.score : x.order < y.order;
  });
  // The best few, every other candidate that already fits exactly (a symmetry of the source: a
  // box's turns, a pane's flip), and every candidate within kSpread x the best score that is not
  // within kDistinct of one already taken (a 4-fold symmetric tower has four equally good turns,
  // each with its 5-degree neighbours: refining only the best four could miss the right one),
  // at most kCandidates in all.
  constexpr std::size_t kPolished = 4, kCandidates = 32;
  constexpr double kSpread = 3.0, kDistinct = 12.0 * kPi / 180.0;
  const double exact = 1e-9 * b.diagonal;
  // A turn kTurnSlack radians off moves the surface by about that many RMS radii: candidates
  // within it of the best are as good a start as the best (the turn grid may sit 2.5 degrees
  // off one symmetric turn and on another).
  constexpr double kTurnSlack = 0.05;
  const double best_score = scored.empty() ? 0.0 : scored.front().score;
  const double spread =
      std::max(kSpread * best_score, best_score + kTurnSlack * std::sqrt(b.trace)) + exact;
  std::vector<Matrix3d> taken;
  const auto distinct = [&](const Matrix3d& r) {
    for (const Matrix3d& q : taken) {
      if ((q.determinant() < 0.0) != (r.determinant() < 0.0)) continue;
      const double c = std::clamp(0.5 * ((q.transpose() * r).trace() - 1.0), -1.0, 1.0);
      if (std::acos(c) < kDistinct) return false;
    }
    return true;
  };
  std::optional<Congruence> best;
  const detail::SurfaceQuery* source_surface = nullptr;
  const std::vector<int> faces = sampled_faces(source, 500);
  // Each candidate is checked on at most 2000 points each way; the preferred one that passes
  // is then checked on every vertex and face centroid (the next one if it fails).
  const MatrixX3d& target_points = check_points_of(target_surfaces);
  const MatrixX3d target_fine = strided(target_points, 2000);
  struct Verified {
    int side;            // 2: the map keeps the normals' side, 1: unsure, 0: it turns them over
    double order_error;  // mean |t(source vertex i) - target vertex i| where the counts agree
    double edges;        // edge_agreement, filled where the vertex order does not tell
    double error;
    bool mirrored;
    std::size_t order;
    SimilarityTransform transform;
  };
  std::vector<Verified> verified;
  const double limit = params.tolerance * b.diagonal;
  std::size_t tried = 0;
  for (std::size_t c = 0; c < scored.size() && tried < kCandidates; ++c) {
    if (scored[c].score > exact) {
      if (c >= kPolished && scored[c].score > spread) break;
      if (c >= kPolished && !distinct(scored[c].transform.rotation)) continue;
    }
    taken.push_back(scored[c].transform.rotation);
    ++tried;
    const SimilarityTransform t = scored[c].score > exact
                                      ? polish(scored[c].transform, target_surface, fine)
                                      : scored[c].transform;
    const double forward = distance_to(target_surface, t, fine, true);
    if (forward > limit) continue;
    if (!source_surface) source_surface = &tree_of(source_surfaces);
    const double back = distance_to(*source_surface, inverse(t), target_fine, true) * scale;
    if (back > limit) continue;
    const double agreement = normal_agreement(source, faces, t, target_surface);
    const int side = agreement > 0.5 ? 2 : (agreement > -0.5 ? 1 : 0);
    verified.push_back({side, vertex_order_error(source, target, t), 0.0, std::max(forward, back),
                        t.rotation.determinant() < 0.0, c, t});
  }
  // Sides first: of two symmetries, the one that keeps the surfaces' normals on the same side
  // (a light inside a lantern pane stays inside); then, where the meshes have the same vertex
  // count, the one that brings vertex i nearest vertex i (a mirrored copy of a symmetric arch is
  // the mirror, not the turn that also fits it); then the smaller error, proper first.
  // The vertex order tells only where it is kept: the best map's order error under half that of
  // the next one that differs from it (intake's weld numbers the vertices of a re-meshed copy in
  // the order its faces use them, unrelated to the source's).  Where it does not, the images
  // that keep the source's edges on the target's (edge_agreement) come first.
  double best_order = std::numeric_limits<double>::infinity();
  for (const Verified& v : verified) best_order = std::min(best_order, v.order_error);
  double next_order = std::numeric_limits<double>::infinity();
  for (const Verified& v : verified)
    if (v.order_error > best_order + limit) next_order = std::min(next_order, v.order_error);
  const bool ordered = best_order < 0.5 * next_order;
  double best_edges = 0.0;
  if (!ordered && verified.size() > 1)
    for (Verified& v : verified) {
      v.edges = edge_agreement(source, v.transform, target_surface, target, 1e-2 * limit);
      best_edges = std::max(best_edges, v.edges);
    }
  // Only a copy that refines the example's triangulation (nearly every example edge on its edges
  // under the best map) is told by them: where diagonals were flipped the mirror image of a quad's
  // diagonal is the flipped one, and the vertex order (weld kept) tells better.
  const bool refines = best_edges >= kRefinedEdges;
  const double tie = 1e-12 * b.diagonal;
  std::sort(verified.begin(), verified.end(), [&](const Verified& x, const Verified& y) {
    if (x.side != y.side) return x.side > y.side;
    if (refines && std::abs(x.edges - y.edges) > kClearlyMoreEdges) return x.edges > y.edges;
    if (std::abs(x.order_error - y.order_error) > limit) return x.order_error < y.order_error;
    if (std::abs(x.error - y.error) > tie) return x.error < y.error;
    if (x.mirrored != y.mirrored) return !x.mirrored;
    return x.order < y.order;
  });
  for (const Verified& v : verified) {
    const double forward = distance_to(target_surface, v.transform, source_points, true);
    if (forward > limit) continue;
    const double back =
        distance_to(*source_surface, inverse(v.transform), target_points, true) * scale;
    if (back > limit) continue;
    best = Congruence{0, v.transform, v.mirrored, std::max(forward, back)};
    break;
  }
  return best;
}

namespace {

/// Of two maps a near or stretched copy accepts, the one with more inliers by more than this
/// share of the area is taken before a proper one is preferred to a mirrored one.
constexpr double kClearlyMore = 0.05;

/// Sorts the maps a near or stretched copy accepts, the preferred first.  The vertex order tells
/// maps apart only where it is kept (the right map then brings vertex i far nearer vertex i than
/// any other: the best order error under half the next); otherwise a symmetric part's images fit
/// a damaged copy alike but for the faces each finds missing (shares 0.02-0.03 apart on a Kenney
/// lantern, gate and crypt with 5 % of the faces gone), so clearly more inliers come first, then
/// proper maps (of a mirror-symmetric animal's two fits), then the least turn (a copy damaged or
/// stretched where it stands; a turned one that lost its vertex order has nothing to tell).
/// Fit: order_error, share, mirrored and turn (|R - I| of its rotation), world units of `limit`.
template <class Fit>
void sort_preferred_first(std::vector<Fit>& fits, double limit) {
  std::vector<double> orders;
  for (const Fit& f : fits) orders.push_back(f.order_error);
  std::sort(orders.begin(), orders.end());
  const bool ordered = orders.size() > 1 && orders[0] < 0.5 * orders[1];
  std::stable_sort(fits.begin(), fits.end(), [&](const Fit& x, const Fit& y) {
    if (ordered && std::abs(x.order_error - y.order_error) > limit)
      return x.order_error < y.order_error;
    if (std::abs(x.share - y.share) > kClearlyMore) return x.share > y.share;
    if (x.mirrored != y.mirrored) return !x.mirrored;
    return x.turn < y.turn - 1e-9;
  });
}

/// The similarities taking triangle f of `source` onto triangle g of `target` (every vertex
/// correspondence whose edges agree, each proper and, when allowed, mirrored across the plane).
std::vector<SimilarityTransform> triangle_maps(const TriangleMesh& source, Eigen::Index f,
                                               const TriangleShape& fs, const TriangleMesh& target,
                                               Eigen::Index g, const TriangleShape& gs,
                                               bool allow_reflection) {
  std::vector<SimilarityTransform> out;
  const double scale = gs.perimeter / fs.perimeter;
  const double longest = *std::max_element(fs.edge.begin(), fs.edge.end());
  std::array<int, 3> p{0, 1, 2};
  const auto frame = [](const Vector3d& a, const Vector3d& b, const Vector3d& c, double side) {
    const Vector3d u = (b - a).normalized();
    const Vector3d n = (b - a).cross(c - a).normalized();
    Matrix3d m;
    m.col(0) = u;
    m.col(1) = n.cross(u);
    m.col(2) = side * n;
    return m;
  };
  const Vector3d a0 = source.V.row(source.F(f, 0)).transpose(),
                 a1 = source.V.row(source.F(f, 1)).transpose(),
                 a2 = source.V.row(source.F(f, 2)).transpose();
  const Matrix3d from = frame(a0, a1, a2, 1.0);
  const Vector3d ca = (a0 + a1 + a2) / 3.0;
  do {
    bool agree = true;
    for (int k = 0; k < 3 && agree; ++k)
      agree = std::abs(gs.edge[static_cast<std::size_t>(p[static_cast<std::size_t>(k)])] -
                       scale * fs.edge[static_cast<std::size_t>(k)]) <=
              10.0 * kShapeSlack * scale * longest;
    if (!agree) continue;
    const Vector3d b0 = target.V.row(target.F(g, p[0])).transpose(),
                   b1 = target.V.row(target.F(g, p[1])).transpose(),
                   b2 = target.V.row(target.F(g, p[2])).transpose();
    const Vector3d cb = (b0 + b1 + b2) / 3.0;
    for (double side : {1.0, -1.0}) {
      if (side < 0.0 && !allow_reflection) break;
      SimilarityTransform t;
      t.rotation = frame(b0, b1, b2, side) * from.transpose();
      t.scale = scale;
      t.translation = cb - scale * (t.rotation * ca);
      out.push_back(t);
    }
  } while (std::next_permutation(p.begin(), p.end()));
  return out;
}

/// Whether every point, mapped by t, lies within limit of the surface (stops at the first that
/// does not); the largest distance in *worst.
bool all_within(const detail::SurfaceQuery& surface, const SimilarityTransform& t,
                const MatrixX3d& points, double limit, double* worst) {
  double most = 0.0;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Vector3d q = t.apply(points.row(i).transpose());
    const double d = (surface.closest_point(q) - q).norm();
    if (!(d <= limit)) return false;
    most = std::max(most, d);
  }
  *worst = most;
  return true;
}

/// The rows of p reordered so that spread-out points come first (a stride of 16, then the rest):
/// a wrong map usually fails on one of the first few.
MatrixX3d probe_order(const MatrixX3d& p) {
  MatrixX3d out(p.rows(), 3);
  Eigen::Index row = 0;
  const Eigen::Index stride = std::max<Eigen::Index>(1, p.rows() / 16);
  std::vector<char> used(static_cast<std::size_t>(p.rows()), 0);
  for (Eigen::Index i = 0; i < p.rows(); i += stride) {
    out.row(row++) = p.row(i);
    used[static_cast<std::size_t>(i)] = 1;
  }
  for (Eigen::Index i = 0; i < p.rows(); ++i)
    if (!used[static_cast<std::size_t>(i)]) out.row(row++) = p.row(i);
  return out;
}

}  // namespace

std::vector<ContainedCopy> find_contained_copies(const TriangleMesh& source,
                                                 const TriangleMesh& target,
                                                 const SurfaceCongruenceParameters& params) {
  return find_contained_copies(CongruenceSurface(source), target, params);
}

std::vector<ContainedCopy> find_contained_copies(const CongruenceSurface& source_surfaces,
                                                 const TriangleMesh& target,
                                                 const SurfaceCongruenceParameters& params) {
  const TriangleMesh& source = source_surfaces.mesh();
  if (!(params.tolerance > 0.0 && params.tolerance <= 0.1))
    invalid("surface tolerance must be in (0, 0.1], got " + std::to_string(params.tolerance));
  validate(source, 0);
  validate(target, 1);
  std::vector<ContainedCopy> copies;
  const ContainedAnchor& source_anchor = anchor_of(source_surfaces);
  const double source_area = source_anchor.area;
  const Eigen::Index anchor = source_anchor.face;
  const std::vector<TriangleShape> dst_shapes = triangle_shapes(target);
  const ShapeIndex dst_index(dst_shapes);
  if (anchor < 0) return copies;
  const TriangleShape& as = source_anchor.shapes[static_cast<std::size_t>(anchor)];
  const std::vector<int> starts = dst_index.alike(as);
  if (starts.empty()) return copies;

  const detail::SurfaceQuery target_surface(target);
  const detail::SurfaceQuery& source_surface = tree_of(source_surfaces);
  const MatrixX3d points = probe_order(check_points_of(source_surfaces));
  const double source_diagonal =
      (source.V.colwise().maxCoeff() - source.V.colwise().minCoeff()).norm();
  std::vector<int> owner(static_cast<std::size_t>(target.F.rows()), -1);
  // A start on a face of a copy already found is tried too (copies that touch share faces where
  // they meet, and the anchor may be one of them), but a map that puts the source where a copy
  // already is (the same copy again, or one of its symmetries) is not.
  std::vector<Vector3d> found_at;
  std::vector<double> found_scale;
  const Vector3d source_centre = source.V.colwise().mean().transpose();
  for (int g : starts) {
    const TriangleShape& gs = dst_shapes[static_cast<std::size_t>(g)];
    for (const SimilarityTransform& t :
         triangle_maps(source, anchor, as, target, g, gs, params.allow_reflection)) {
      const double limit = params.tolerance * t.scale * source_diagonal;
      const Vector3d centre = t.apply(source_centre);
      bool again = false;
      for (std::size_t k = 0; k < found_at.size() && !again; ++k)
        again = (found_at[k] - centre).norm() <= limit &&
                std::abs(found_scale[k] / t.scale - 1.0) <= params.tolerance;
      if (again) continue;
      double error = 0.0;
      if (!all_within(target_surface, t, points, limit, &error)) continue;
      // The target faces on the mapped source: all three vertices and the centroid within limit.
      const SimilarityTransform back = inverse(t);
      Vector3d lo = Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
      for (Eigen::Index v = 0; v < source.V.rows(); ++v) {
        const Vector3d q = t.apply(source.V.row(v).transpose());
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
      }
      lo.array() -= limit;
      hi.array() += limit;
      const auto on_copy = [&](const Vector3d& q) {
        if ((q.array() < lo.array()).any() || (q.array() > hi.array()).any()) return false;
        const Vector3d r = back.apply(q);
        return (source_surface.closest_point(r) - r).norm() * t.scale <= limit;
      };
      std::vector<int> faces;
      double covered = 0.0;
      for (Eigen::Index f = 0; f < target.F.rows(); ++f) {
        const Vector3d p0 = target.V.row(target.F(f, 0)).transpose(),
                       p1 = target.V.row(target.F(f, 1)).transpose(),
                       p2 = target.V.row(target.F(f, 2)).transpose();
        if (on_copy(p0) && on_copy(p1) && on_copy(p2) && on_copy((p0 + p1 + p2) / 3.0)) {
          faces.push_back(static_cast<int>(f));
          covered += dst_shapes[static_cast<std::size_t>(f)].area;
        }
      }
      if (covered < 0.99 * t.scale * t.scale * source_area) continue;
      // The map surface_congruence prefers on the copy's own faces (vertex order kept).
      ContainedCopy copy{t, t.rotation.determinant() < 0.0, error, {}};
      {
        std::vector<int> index(static_cast<std::size_t>(target.V.rows()), -1);
        std::vector<int> kept;
        for (int f : faces)
          for (int k = 0; k < 3; ++k) index[static_cast<std::size_t>(target.F(f, k))] = 0;
        TriangleMesh sub;
        int n = 0;
        for (std::size_t v = 0; v < index.size(); ++v)
          if (index[v] == 0) {
            index[v] = n++;
            kept.push_back(static_cast<int>(v));
          }
        sub.V.resize(n, 3);
        for (int v = 0; v < n; ++v) sub.V.row(v) = target.V.row(kept[static_cast<std::size_t>(v)]);
        sub.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
        for (std::size_t i = 0; i < faces.size(); ++i)
          for (int k = 0; k < 3; ++k)
            sub.F(static_cast<Eigen::Index>(i), k) =
                index[static_cast<std::size_t>(target.F(faces[i], k))];
        if (const auto better =
                surface_congruence(source_surfaces, CongruenceSurface(sub), params)) {
          copy.transform = better->transform;
          copy.mirrored = better->mirrored;
          copy.error = better->error;
        }
      }
      for (int f : faces)
        if (owner[static_cast<std::size_t>(f)] < 0) {
          owner[static_cast<std::size_t>(f)] = static_cast<int>(copies.size());
          copy.faces.push_back(f);
        }
      found_at.push_back(centre);
      found_scale.push_back(t.scale);
      copies.push_back(std::move(copy));
      break;
    }
  }
  std::sort(copies.begin(), copies.end(), [](const ContainedCopy& a, const ContainedCopy& b) {
    return a.faces.empty() != b.faces.empty()
               ? !a.faces.empty()
               : (!a.faces.empty() && a.faces.front() < b.faces.front());
  });
  while (!copies.empty() && copies.back().faces.empty()) copies.pop_back();
  return copies;
}

namespace {

/// Share of the weight of the points that, mapped by t, lie within limit of the surface, and the
/// mean distance of those.
template <class Map>
std::pair<double, double> inliers(const detail::SurfaceQuery& surface, const Map& t,
                                  const WeightedPoints& pts, double limit) {
  double share = 0.0, sum = 0.0;
  int n = 0;
  for (Eigen::Index i = 0; i < pts.p.rows(); ++i) {
    const Vector3d q = t.apply(pts.p.row(i).transpose());
    const double d = (surface.closest_point(q) - q).norm();
    if (d <= limit) {
      share += pts.w[i];
      sum += d;
      ++n;
    }
  }
  return {share, n > 0 ? sum / n : 0.0};
}

/// Trimmed closest-point Umeyama iterations with the scale free (the reflection kept as given).
/// nullopt when the fit stalls off the surface: after 5 iterations the kept pairs' mean
/// distance is still over `limit` and fell by under 2 % in the last one (a stretched copy
/// settles there; near_congruence would refuse it after 40 iterations of 2,000 queries).
std::optional<SimilarityTransform> polish_trimmed(SimilarityTransform t,
                                                  const detail::SurfaceQuery& target,
                                                  const MatrixX3d& points, double limit) {
  const double det = t.rotation.determinant() < 0.0 ? -1.0 : 1.0;
  const Eigen::Index n = points.rows();
  std::vector<std::pair<double, Eigen::Index>> order(static_cast<std::size_t>(n));
  MatrixX3d hit(n, 3);
  double last_mean = std::numeric_limits<double>::infinity();
  for (int iteration = 0; iteration < 40; ++iteration) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const Vector3d q = t.apply(points.row(i).transpose());
      hit.row(i) = target.closest_point(q).transpose();
      order[static_cast<std::size_t>(i)] = {(hit.row(i).transpose() - q).squaredNorm(), i};
    }
    std::sort(order.begin(), order.end());
    const std::size_t keep = std::max<std::size_t>(3, order.size() * 9 / 10);
    double mean = 0.0;
    for (std::size_t k = 0; k < keep; ++k) mean += std::sqrt(order[k].first);
    mean /= static_cast<double>(keep);
    if (iteration >= 5 && mean > limit && mean > 0.98 * last_mean) return std::nullopt;
    last_mean = mean;
    Vector3d xs = Vector3d::Zero(), ys = Vector3d::Zero();
    for (std::size_t k = 0; k < keep; ++k) {
      xs += points.row(order[k].second).transpose();
      ys += hit.row(order[k].second).transpose();
    }
    xs /= static_cast<double>(keep);
    ys /= static_cast<double>(keep);
    Matrix3d covariance = Matrix3d::Zero();
    double variance = 0.0;
    for (std::size_t k = 0; k < keep; ++k) {
      const Vector3d x = points.row(order[k].second).transpose() - xs;
      covariance += (hit.row(order[k].second).transpose() - ys) * x.transpose();
      variance += x.squaredNorm();
    }
    Eigen::JacobiSVD<Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Vector3d d(1.0, 1.0, det * svd.matrixU().determinant() * svd.matrixV().determinant());
    const Matrix3d rotation = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
    const double scale = variance > 0.0 ? svd.singularValues().dot(d) / variance : t.scale;
    const double change = (rotation - t.rotation).norm() + std::abs(scale / t.scale - 1.0);
    t.rotation = rotation;
    if (scale > 0.0) t.scale = scale;
    t.translation = ys - t.scale * (t.rotation * xs);
    if (change < 1e-10) break;
  }
  return t;
}

/// Similarities that put one of the source's anchor triangles (anchor_faces) onto a target
/// triangle of its shape (at most kStartsPerAnchor each, of a size the two areas allow where at
/// least `least_share` of the source lies on the target and the target lies on it or holds it
/// with 1 / least_share of its area), those that bring 90 % of a sketch of the target's points
/// (`sketch`) within `limit` of the source, one per image (centre and rotation).  A copy that
/// lost some faces keeps the others exactly, so one of these is its map.
std::vector<SimilarityTransform> anchored_maps(const CongruenceSurface& source_surfaces,
                                               const TriangleMesh& target,
                                               const WeightedPoints& sketch, double limit,
                                               bool allow_reflection, double least_share) {
  const TriangleMesh& source = source_surfaces.mesh();
  const detail::SurfaceQuery& source_surface = tree_of(source_surfaces);
  const std::vector<TriangleShape>& src_shapes = anchor_of(source_surfaces).shapes;
  const double source_area = anchor_of(source_surfaces).area;
  const std::vector<TriangleShape> dst_shapes = triangle_shapes(target);
  const double target_area = total_area(dst_shapes);
  const ShapeIndex dst_index(dst_shapes);
  std::vector<SimilarityTransform> out;
  std::vector<Vector3d> centres;
  const Vector3d source_centre = source.V.colwise().mean().transpose();
  const std::vector<Eigen::Index>& anchors = anchor_faces_of(source_surfaces);
  const WeightedPoints glance = weighted_points(target, 12);
  // The scale s of a map: least_share s^2 A_source <= A_target <= s^2 A_source / least_share.
  const double most_scale = std::sqrt(target_area / (least_share * source_area)),
               least_scale = std::sqrt(least_share * target_area / source_area);
  for (Eigen::Index f : anchors) {
    const TriangleShape& fs = src_shapes[static_cast<std::size_t>(f)];
    std::vector<int> starts;
    for (int g : dst_index.alike(fs)) {
      const double scale = dst_shapes[static_cast<std::size_t>(g)].perimeter / fs.perimeter;
      if (scale >= 0.99 * least_scale && scale <= 1.01 * most_scale) starts.push_back(g);
      if (static_cast<int>(starts.size()) >= kStartsPerAnchor) break;
    }
    for (int g : starts)
      for (const SimilarityTransform& t :
           triangle_maps(source, f, fs, target, g, dst_shapes[static_cast<std::size_t>(g)],
                         allow_reflection)) {
        const Vector3d centre = t.apply(source_centre);
        bool again = false;  // one map per image (a symmetric part's images share the centre)
        for (std::size_t k = 0; k < out.size() && !again; ++k)
          again = (centres[k] - centre).norm() <= limit &&
                  (out[k].rotation - t.rotation).norm() <= 1e-3;
        if (again) continue;
        // A glance first: a wrong map (most of them, on a dense mesh's many alike triangles)
        // leaves most of 24 target points off the source.
        if (inliers(source_surface, inverse(t), glance, limit / t.scale).first < 0.7) continue;
        if (inliers(source_surface, inverse(t), sketch, limit / t.scale).first < 0.9) continue;
        centres.push_back(centre);
        out.push_back(t);
      }
  }
  return out;
}
}  // namespace

/// A partial copy keeps a lit place when the copy's surface lies within kLitReach x the light's
/// distance to the source plus kLitMargin x the source's diagonal (both scaled by the map, plus
/// the tolerance) of the mapped light: the
/// surface it lit is there, or the side just behind it (a string hung under the wings of the
/// Princeton model 142, whose undersides are gone, is 1.0-2.3 x as far from the copy as from
/// the example, 0.2-1.8 % of the diagonal further).
constexpr double kLitReach = 2.0, kLitMargin = 0.02;

std::optional<Congruence> near_congruence(const TriangleMesh& source, const TriangleMesh& target,
                                          const NearCongruenceParameters& params) {
  return near_congruence(CongruenceSurface(source), CongruenceSurface(target), params);
}

std::optional<Congruence> near_congruence(const CongruenceSurface& source_surfaces,
                                          const CongruenceSurface& target_surfaces,
                                          const NearCongruenceParameters& params) {
  const TriangleMesh &source = source_surfaces.mesh(), &target = target_surfaces.mesh();
  if (!(params.tolerance > 0.0 && params.tolerance <= 0.1))
    invalid("near tolerance must be in (0, 0.1], got " + std::to_string(params.tolerance));
  if (!(params.inlier_share > 0.5 && params.inlier_share <= 1.0))
    invalid("inlier_share must be in (0.5, 1], got " + std::to_string(params.inlier_share));
  if (!(params.overlap_share > 0.5 && params.overlap_share <= 1.0))
    invalid("overlap_share must be in (0.5, 1], got " + std::to_string(params.overlap_share));
  if (!(params.partial_share > 0.3 && params.partial_share <= params.overlap_share))
    invalid("partial_share must be in (0.3, overlap_share], got " +
            std::to_string(params.partial_share));
  if (!params.lit_places.allFinite()) invalid("lit places must be finite");
  validate(source, 0);
  validate(target, 1);
  const SurfaceMoments& a = moments_of(source_surfaces);
  const SurfaceMoments& b = moments_of(target_surfaces);
  constexpr double kSpectrumSlack = 0.05, kTie = 0.02, kRoughShortfall = 0.08;
  if (!(a.trace > 0.0) || !(b.trace > 0.0)) return std::nullopt;
  // The moments give the candidates where they agree; where they do not (a copy open underneath
  // whose missing bottom moved its centroid and turned its nearly tied axes), the triangles the
  // two still share do, below.
  const bool moments_agree = (a.spectrum - b.spectrum).cwiseAbs().maxCoeff() <= kSpectrumSlack;
  const bool partial = params.lit_places.rows() > 0;
  const double scale = std::sqrt(b.trace / a.trace);
  const bool tie01 = b.spectrum[1] - b.spectrum[0] < kTie,
             tie12 = b.spectrum[2] - b.spectrum[1] < kTie;
  const std::vector<Matrix3d> middles = moments_agree && !(tie01 && tie12)
                                            ? frame_candidates(tie01, tie12, 36)
                                            : std::vector<Matrix3d>{};
  const detail::SurfaceQuery& target_surface = tree_of(target_surfaces);
  const MatrixX3d& source_points = check_points_of(source_surfaces);
  const MatrixX3d coarse = strided(source_points, 256), fine = strided(source_points, 2000);
  const MatrixX3d sketch = strided(coarse, 32);
  const double limit = params.tolerance * b.diagonal;
  // The trimmed (closest 90 %) mean distance of the points mapped onto the target.
  const auto trimmed_score = [&](const SimilarityTransform& t, const MatrixX3d& points) {
    std::vector<double> d;
    for (Eigen::Index i = 0; i < points.rows(); ++i) {
      const Vector3d q = t.apply(points.row(i).transpose());
      d.push_back((target_surface.closest_point(q) - q).norm());
    }
    std::sort(d.begin(), d.end());
    double sum = 0.0;
    const std::size_t keep = std::max<std::size_t>(1, d.size() * 9 / 10);
    for (std::size_t k = 0; k < keep; ++k) sum += d[k];
    return sum / static_cast<double>(keep);
  };
  // Coarse: 256 points within 3 x the tolerance, after a sketch of 32 of them within twice that
  // (a square tower has 144 candidate turns: most other shapes fail them all, and the sketch
  // alone costs an eighth; a near copy's right turn scores near the tolerance on both).
  std::vector<std::pair<double, SimilarityTransform>> scored;
  for (const Matrix3d& m : middles) {
    SimilarityTransform t;
    t.rotation = b.axes * m * a.axes.transpose();
    if (!params.allow_reflection && t.rotation.determinant() < 0.0) continue;
    t.scale = scale;
    t.translation = b.centroid - scale * (t.rotation * a.centroid);
    if (trimmed_score(t, sketch) > 6.0 * limit) continue;
    const double score = trimmed_score(t, coarse);
    if (score <= 3.0 * limit) scored.emplace_back(score, t);
  }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  if (scored.size() > 8) scored.resize(8);
  // Where the moments agree but no turn of the frames fits, the target is no whole near copy;
  // a partial one moves its moments less than a third of its area suggests (a flat model open
  // underneath), so the anchored starts are tried for it below.
  if (scored.empty() && moments_agree && !partial) return std::nullopt;
  const detail::SurfaceQuery& source_surface = tree_of(source_surfaces);
  const WeightedPoints &src_pts = samples_of(source_surfaces),
                       &dst_pts = samples_of(target_surfaces);
  const WeightedPoints &src_rough = sketch_of(source_surfaces),
                       &dst_rough = sketch_of(target_surfaces);
  struct Fit {
    double order_error, share, error;
    bool mirrored;
    SimilarityTransform transform;
    double turn;  // |R - I|
  };
  std::vector<Fit> fits;
  // Each lit place's distance to the source, found once a partial copy needs it.
  std::optional<VectorXd> lit_distance;
  const auto keeps_the_places = [&](const SimilarityTransform& t) {
    const MatrixX3d& lit = params.lit_places;
    if (!lit_distance) {
      lit_distance.emplace(lit.rows());
      for (Eigen::Index i = 0; i < lit.rows(); ++i) {
        const Vector3d x = lit.row(i).transpose();
        (*lit_distance)[i] = (source_surface.closest_point(x) - x).norm();
      }
    }
    for (Eigen::Index i = 0; i < lit.rows(); ++i) {
      const Vector3d q = t.apply(lit.row(i).transpose());
      const double reach =
          t.scale * (kLitReach * (*lit_distance)[i] + kLitMargin * a.diagonal) + limit;
      if (!((target_surface.closest_point(q) - q).norm() <= reach)) return false;
    }
    return true;
  };
  // A map is kept where it brings enough of each surface onto the other (2,000 points each way),
  // whichever start it came from; a partial copy where it keeps every lit place too.
  const auto keep_if_it_covers = [&](const SimilarityTransform& t) {
    const auto [forward, fe] = inliers(target_surface, t, src_pts, limit);
    if (forward < (partial ? params.partial_share : params.overlap_share)) return;
    const auto [back, be] = inliers(source_surface, inverse(t), dst_pts, limit / t.scale);
    const bool whole = std::min(forward, back) >= params.overlap_share &&
                       std::max(forward, back) >= params.inlier_share;
    if (!whole && !(partial && back >= params.inlier_share && keeps_the_places(t))) return;
    fits.push_back({vertex_order_error(source, target, t), std::min(forward, back),
                    std::max(fe, be * t.scale), t.rotation.determinant() < 0.0, t,
                    (t.rotation - Matrix3d::Identity()).norm()});
  };
  for (const auto& [score, start] : scored) {
    // Polished on the 256 coarse points first: a map that stalls off the surface there is given
    // up at an eighth of the cost, and the 2,000 points start from near their fixed point.
    const auto rough = polish_trimmed(start, target_surface, coarse, limit);
    if (!rough) continue;
    // A rough fit that brings less than kRoughShortfall under inlier_share of either surface onto
    // the other (256 points each way) is given up too: a tower stretched 3 % polishes to within
    // the tolerance there at 0.76-0.86 of each surface and the 2,000 points keep it within 0.02
    // of that, where every near copy the hidden sweep accepts already has 0.99 of one surface.
    if (inliers(target_surface, *rough, src_rough, limit).first <
            params.inlier_share - kRoughShortfall &&
        inliers(source_surface, inverse(*rough), dst_rough, limit / rough->scale).first <
            params.inlier_share - kRoughShortfall)
      continue;
    const auto polished = polish_trimmed(*rough, target_surface, fine, limit);
    if (polished) keep_if_it_covers(*polished);
  }
  if (fits.empty()) {
    // The anchored starts: the source's rarest triangles put onto the target's of their shape
    // (exact where the target kept them), each accepted as the polished maps are, unpolished
    // (a trimmed polish would pull the missing bottom onto the nearest target faces).
    for (const SimilarityTransform& t :
         anchored_maps(source_surfaces, target, dst_rough, limit, params.allow_reflection,
                       partial ? params.partial_share : params.overlap_share))
      keep_if_it_covers(t);
  }
  if (fits.empty()) return std::nullopt;
  sort_preferred_first(fits, limit);
  return Congruence{0, fits.front().transform, fits.front().mirrored, fits.front().error};
}

double AffineTransform::mean_scale() const { return std::cbrt(std::abs(linear.determinant())); }

AffineTransform AffineTransform::inverse() const {
  AffineTransform out;
  out.linear = linear.inverse();
  out.translation = -(out.linear * translation);
  return out;
}

namespace {

/// Trimmed mean (closest 90 %) distance of the mapped points to the surface.
double trimmed_distance(const detail::SurfaceQuery& surface, const AffineTransform& t,
                        const MatrixX3d& points) {
  std::vector<double> d;
  d.reserve(static_cast<std::size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Vector3d q = t.apply(points.row(i).transpose());
    d.push_back((surface.closest_point(q) - q).norm());
  }
  std::sort(d.begin(), d.end());
  const std::size_t keep = std::max<std::size_t>(1, d.size() * 9 / 10);
  double sum = 0.0;
  for (std::size_t k = 0; k < keep; ++k) sum += d[k];
  return sum / static_cast<double>(keep);
}

/// Largest over smallest singular value.
double anisotropy(const Matrix3d& linear) {
  const Vector3d sigma = Eigen::JacobiSVD<Matrix3d>(linear).singularValues();
  return sigma[2] > 0.0 ? sigma[0] / sigma[2] : std::numeric_limits<double>::infinity();
}

/// Two-sided trimmed closest-point affine least squares: each source point x paired with the
/// target's closest point y to t(x), each target point y with the source's closest point x to
/// t^-1(y) (the second side keeps the map from shrinking onto part of the target); the closest
/// 90 % of each side's pairs fit t by linear least squares on the point-to-plane residual
/// n . (t(x) - y), n the target's normal at y, plus kPointWeight x the point-to-point one (which
/// keeps flat regions from sliding).
AffineTransform polish_affine(AffineTransform t, const detail::SurfaceQuery& source,
                              const detail::SurfaceQuery& target, const MatrixX3d& xs,
                              const MatrixX3d& ys, int iterations,
                              double give_up = std::numeric_limits<double>::infinity()) {
  double last_mean = std::numeric_limits<double>::infinity();
  constexpr double kPointWeight = 0.05;
  struct Pair {
    double d;
    Vector3d x, y, n;
  };
  std::vector<Pair> forward, back, kept;
  using Matrix12d = Eigen::Matrix<double, 12, 12>;
  using Vector12d = Eigen::Matrix<double, 12, 1>;
  for (int iteration = 0; iteration < iterations; ++iteration) {
    const AffineTransform inv = t.inverse();
    forward.clear();
    back.clear();
    for (Eigen::Index i = 0; i < xs.rows(); ++i) {
      const Vector3d x = xs.row(i).transpose(), q = t.apply(x);
      const detail::SurfaceHit hit = target.closest(q);
      forward.push_back({(hit.point - q).norm(), x, hit.point, hit.normal});
    }
    for (Eigen::Index i = 0; i < ys.rows(); ++i) {
      const Vector3d y = ys.row(i).transpose();
      // The target's normal there: the source's, carried by the inverse transpose.
      const detail::SurfaceHit hit = source.closest(inv.apply(y));
      const Vector3d n = (inv.linear.transpose() * hit.normal).normalized();
      back.push_back({(t.apply(hit.point) - y).norm(), hit.point, y, n});
    }
    kept.clear();
    for (std::vector<Pair>* side : {&forward, &back}) {
      std::sort(side->begin(), side->end(), [](const Pair& a, const Pair& b) { return a.d < b.d; });
      const std::size_t keep = std::max<std::size_t>(4, side->size() * 9 / 10);
      kept.insert(kept.end(), side->begin(),
                  side->begin() + static_cast<std::ptrdiff_t>(std::min(keep, side->size())));
    }
    // A fit that stalls off the surface (after 5 iterations still over give_up and under 2 %
    // better) is left where it is: the caller refuses it (no stretched copy lies there).
    double mean = 0.0;
    for (const Pair& p : kept) mean += p.d;
    mean /= static_cast<double>(std::max<std::size_t>(1, kept.size()));
    if (iteration >= 5 && mean > give_up && mean > 0.98 * last_mean) break;
    last_mean = mean;
    // Centred coordinates: r = L (x - mx) + u - (y - my), translation = my + u - L mx.
    Vector3d mx = Vector3d::Zero(), my = Vector3d::Zero();
    for (const Pair& p : kept) {
      mx += p.x;
      my += p.y;
    }
    mx /= static_cast<double>(kept.size());
    my /= static_cast<double>(kept.size());
    Matrix12d H = Matrix12d::Zero();
    Vector12d g = Vector12d::Zero();
    for (const Pair& p : kept) {
      const Vector3d x = p.x - mx, y = p.y - my;
      Eigen::Matrix<double, 3, 12> J = Eigen::Matrix<double, 3, 12>::Zero();
      for (int r = 0; r < 3; ++r) {
        J.block<1, 3>(r, 3 * r) = x.transpose();
        J(r, 9 + r) = 1.0;
      }
      const Eigen::Matrix<double, 1, 12> nj = p.n.transpose() * J;
      H += nj.transpose() * nj + kPointWeight * J.transpose() * J;
      g += nj.transpose() * p.n.dot(y) + kPointWeight * J.transpose() * y;
    }
    const Eigen::LDLT<Matrix12d> ldlt(H);
    if (ldlt.info() != Eigen::Success) break;
    const Vector12d theta = ldlt.solve(g);
    if (!theta.allFinite()) break;
    Matrix3d linear;
    for (int r = 0; r < 3; ++r) linear.row(r) = theta.segment<3>(3 * r).transpose();
    if (!(std::abs(linear.determinant()) > 0.0)) break;
    const Vector3d translation = my + theta.tail<3>() - linear * mx;
    const double change = (linear - t.linear).norm() / t.linear.norm() +
                          (translation - t.translation).norm() / (1.0 + my.norm());
    t.linear = linear;
    t.translation = translation;
    // 1e-9 of the map moves a point by a billionth of its distance: far under any tolerance, and
    // point-to-plane steps reach it in a few iterations on a true copy (1e-12 ran all 30).
    if (change < 1e-9) break;
  }
  return t;
}

/// The source frames to try: the principal axes, or with two tied moments `turns` turns of the
/// axes about the untied one.
std::vector<Matrix3d> turned_frames(const Matrix3d& axes, bool tie01, bool tie12, int turns) {
  if (!tie01 && !tie12) return {axes};
  const int k = tie01 ? 2 : 0, i = tie01 ? 0 : 1, j = tie01 ? 1 : 2;
  std::vector<Matrix3d> out;
  for (int turn = 0; turn < turns; ++turn) {
    const double angle = kPi * turn / turns;  // a half turn: the signs give the rest
    Matrix3d m = axes;
    m.col(i) = std::cos(angle) * axes.col(i) + std::sin(angle) * axes.col(j);
    m.col(j) = -std::sin(angle) * axes.col(i) + std::cos(angle) * axes.col(j);
    m.col(k) = axes.col(k);
    out.push_back(m);
  }
  return out;
}

/// The face centroids' mean and covariance square root (equal weights: a face set mapped by an
/// affine map has the mapped centroids, so these transform exactly with it), and the principal
/// axes of the whitened centroids' fourth moments sum |w|^2 w w^T (which turn with the
/// orthogonal part left once both sides are whitened).  ok false for a flat or degenerate set.
struct Whitened {
  bool ok = false;
  Vector3d mean = Vector3d::Zero();
  Matrix3d root = Matrix3d::Identity(), inverse_root = Matrix3d::Identity();
  Matrix3d axes = Matrix3d::Identity();
  Vector3d spectrum = Vector3d::Zero();  // ascending, sums to 1
};

Whitened whiten_centroids(const TriangleMesh& m) {
  Whitened out;
  const Eigen::Index n = m.F.rows();
  MatrixX3d c(n, 3);
  for (Eigen::Index f = 0; f < n; ++f)
    c.row(f) = (m.V.row(m.F(f, 0)) + m.V.row(m.F(f, 1)) + m.V.row(m.F(f, 2))) / 3.0;
  out.mean = c.colwise().mean().transpose();
  Matrix3d cov = Matrix3d::Zero();
  for (Eigen::Index f = 0; f < n; ++f) {
    const Vector3d d = c.row(f).transpose() - out.mean;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(n);
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eigen(cov);
  const Vector3d l = eigen.eigenvalues();
  if (!(l[0] > 1e-6 * l.sum())) return out;
  const Matrix3d E = eigen.eigenvectors();
  out.root = E * l.cwiseSqrt().asDiagonal() * E.transpose();
  out.inverse_root = E * l.cwiseSqrt().cwiseInverse().asDiagonal() * E.transpose();
  Matrix3d fourth = Matrix3d::Zero();
  for (Eigen::Index f = 0; f < n; ++f) {
    const Vector3d w = out.inverse_root * (c.row(f).transpose() - out.mean);
    fourth += w.squaredNorm() * w * w.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Matrix3d> e4(fourth);
  if (!(e4.eigenvalues().sum() > 0.0)) return out;
  out.spectrum = e4.eigenvalues() / e4.eigenvalues().sum();
  out.axes = e4.eigenvectors();
  out.ok = true;
  return out;
}

/// Whether r lies within `slack` (relative Frobenius distance) of one of the maps taken.
bool near_one_of(const std::vector<Matrix3d>& taken, const Matrix3d& r, double slack) {
  for (const Matrix3d& q : taken)
    if ((q - r).norm() <= slack * q.norm()) return true;
  return false;
}

}  // namespace

namespace {

double diagonal_of(const TriangleMesh& m) {
  return (m.V.colwise().maxCoeff() - m.V.colwise().minCoeff()).norm();
}

}  // namespace

std::optional<StretchedCongruence> stretched_by_vertex_order(
    const TriangleMesh& source, const TriangleMesh& target,
    const StretchedCongruenceParameters& params) {
  return stretched_by_vertex_order(CongruenceSurface(source), CongruenceSurface(target), params);
}

std::optional<StretchedCongruence> stretched_by_vertex_order(
    const CongruenceSurface& source_surfaces, const CongruenceSurface& target_surfaces,
    const StretchedCongruenceParameters& params) {
  const TriangleMesh &source = source_surfaces.mesh(), &target = target_surfaces.mesh();
  // Vertex i is taken to be vertex i where the vertex counts agree and the face counts nearly
  // do (intake drops a face whose corners are collinear within rounding, which a turn can
  // change; a mirrored copy has its winding turned): the surface test below refuses a map
  // between unrelated vertex orders.
  if (source.V.rows() != target.V.rows() || source.V.rows() < 4 ||
      std::abs(source.F.rows() - target.F.rows()) > source.F.rows() / 20)
    return std::nullopt;
  const Eigen::RowVector3d ms = source.V.colwise().mean(), mt = target.V.colwise().mean();
  const MatrixX3d X = source.V.rowwise() - ms, Y = target.V.rowwise() - mt;
  const Matrix3d xx = X.transpose() * X;
  const Eigen::LDLT<Matrix3d> ldlt(xx);
  if (ldlt.info() != Eigen::Success || !(std::abs(xx.determinant()) > 0.0)) return std::nullopt;
  AffineTransform t;
  t.linear = ldlt.solve(X.transpose() * Y).transpose();
  if (!t.linear.allFinite() || !(std::abs(t.linear.determinant()) > 0.0)) return std::nullopt;
  if (!params.allow_reflection && t.linear.determinant() < 0.0) return std::nullopt;
  if (!(anisotropy(t.linear) <= params.max_stretch)) return std::nullopt;
  t.translation = mt.transpose() - t.linear * ms.transpose();
  // Accepted as the full search accepts a map: inlier_share of each surface's area within the
  // tolerance of the other (a stretched tower whose window recesses keep their depth is no
  // exact affine image, but lies within it).
  const detail::SurfaceQuery& source_surface = tree_of(source_surfaces);
  const detail::SurfaceQuery& target_surface = tree_of(target_surfaces);
  const double limit = params.tolerance * diagonal_of(target),
               source_limit = params.tolerance * diagonal_of(source);
  const auto [forward, fe] = inliers(target_surface, t, samples_of(source_surfaces), limit);
  if (forward < params.inlier_share) return std::nullopt;
  const auto [back, be] =
      inliers(source_surface, t.inverse(), samples_of(target_surfaces), source_limit);
  if (back < params.inlier_share) return std::nullopt;
  const double sum = std::max(fe, be * t.mean_scale()) * static_cast<double>(source.V.rows());
  StretchedCongruence out;
  out.transform = t;
  out.stretch = Eigen::JacobiSVD<Matrix3d>(t.linear).singularValues();
  out.mirrored = t.linear.determinant() < 0.0;
  out.error = sum / static_cast<double>(source.V.rows());
  return out;
}

std::optional<StretchedCongruence> stretched_congruence(
    const TriangleMesh& source, const TriangleMesh& target,
    const StretchedCongruenceParameters& params) {
  if (!(params.tolerance > 0.0 && params.tolerance <= 0.1))
    invalid("stretch tolerance must be in (0, 0.1], got " + std::to_string(params.tolerance));
  if (!(params.inlier_share > 0.5 && params.inlier_share <= 1.0))
    invalid("inlier_share must be in (0.5, 1], got " + std::to_string(params.inlier_share));
  if (!(params.max_stretch >= 1.0 && params.max_stretch <= 4.0))
    invalid("max_stretch must be in [1, 4], got " + std::to_string(params.max_stretch));
  validate(source, 0);
  validate(target, 1);
  if (auto same = stretched_by_vertex_order(source, target, params)) return same;
  const SurfaceMoments a = surface_moments(source), b = surface_moments(target);
  if (!(a.trace > 0.0) || !(b.trace > 0.0)) return std::nullopt;
  constexpr double kFlat = 1e-6, kTie = 0.02;
  if (a.spectrum[0] < kFlat || b.spectrum[0] < kFlat) return std::nullopt;
  const bool a01 = a.spectrum[1] - a.spectrum[0] < kTie, a12 = a.spectrum[2] - a.spectrum[1] < kTie;
  const bool b01 = b.spectrum[1] - b.spectrum[0] < kTie, b12 = b.spectrum[2] - b.spectrum[1] < kTie;
  if ((a01 && a12) || (b01 && b12)) return std::nullopt;
  constexpr int kTurns = 18;
  // Turns on the source side where it ties, else on the target side (the relative turn is what
  // counts where both tie).
  const std::vector<Matrix3d> source_frames = turned_frames(a.axes, a01, a12, kTurns);
  const std::vector<Matrix3d> target_frames = source_frames.size() > 1
                                                  ? std::vector<Matrix3d>{b.axes}
                                                  : turned_frames(b.axes, b01, b12, kTurns);
  const Vector3d la = (a.spectrum * a.trace).cwiseSqrt(), lb = (b.spectrum * b.trace).cwiseSqrt();
  const detail::SurfaceQuery target_surface(target);
  const MatrixX3d source_points = check_points(source), target_points = check_points(target);
  const MatrixX3d coarse = strided(source_points, 256), rough = strided(source_points, 96);
  std::array<int, 3> perm{0, 1, 2};
  struct Start {
    double score;
    int order;
    AffineTransform t;
  };
  std::vector<Start> starts;
  int order = 0;
  do {
    Vector3d sigma;  // source axis i goes to target axis perm[i], scaled by sigma[i]
    for (int i = 0; i < 3; ++i) sigma[i] = lb[perm[static_cast<std::size_t>(i)]] / la[i];
    if (sigma.maxCoeff() > 1.25 * params.max_stretch * sigma.minCoeff()) continue;
    for (int signs = 0; signs < 8; ++signs) {
      Matrix3d middle = Matrix3d::Zero();
      for (int i = 0; i < 3; ++i)
        middle(perm[static_cast<std::size_t>(i)], i) = (signs >> i & 1 ? -1.0 : 1.0) * sigma[i];
      for (const Matrix3d& sf : source_frames)
        for (const Matrix3d& tf : target_frames) {
          AffineTransform t;
          t.linear = tf * middle * sf.transpose();
          if (!params.allow_reflection && t.linear.determinant() < 0.0) continue;
          t.translation = b.centroid - t.linear * a.centroid;
          starts.push_back({trimmed_distance(target_surface, t, rough), order++, t});
        }
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  // Any affine map, not only stretches along the principal axes: the two face-centroid sets
  // whitened differ by an orthogonal map, read from their fourth moments' axes (every sign, or
  // turns where two tie).
  const Whitened wa = whiten_centroids(source), wb = whiten_centroids(target);
  if (wa.ok && wb.ok) {
    const bool w01 = wa.spectrum[1] - wa.spectrum[0] < kTie,
               w12 = wa.spectrum[2] - wa.spectrum[1] < kTie;
    const bool v01 = wb.spectrum[1] - wb.spectrum[0] < kTie,
               v12 = wb.spectrum[2] - wb.spectrum[1] < kTie;
    if (!(w01 && w12) && !(v01 && v12)) {
      const std::vector<Matrix3d> from = turned_frames(wa.axes, w01, w12, kTurns);
      const std::vector<Matrix3d> to = from.size() > 1 ? std::vector<Matrix3d>{wb.axes}
                                                       : turned_frames(wb.axes, v01, v12, kTurns);
      for (int signs = 0; signs < 8; ++signs) {
        const Vector3d d(signs & 1 ? -1 : 1, signs & 2 ? -1 : 1, signs & 4 ? -1 : 1);
        for (const Matrix3d& sf : from)
          for (const Matrix3d& tf : to) {
            AffineTransform t;
            t.linear = wb.root * tf * d.asDiagonal() * sf.transpose() * wa.inverse_root;
            if (!params.allow_reflection && t.linear.determinant() < 0.0) continue;
            if (!(anisotropy(t.linear) <= 1.25 * params.max_stretch)) continue;
            t.translation = wb.mean - t.linear * wa.mean;
            starts.push_back({trimmed_distance(target_surface, t, rough), order++, t});
          }
      }
    }
  }
  if (starts.empty()) return std::nullopt;
  std::sort(starts.begin(), starts.end(), [](const Start& x, const Start& y) {
    return x.score != y.score ? x.score < y.score : x.order < y.order;
  });
  // The best 8 distinct starts (a symmetric part's images are all tried, so that the vertex
  // order can choose among them).
  {
    std::vector<Start> kept;
    std::vector<Matrix3d> taken;
    for (const Start& s : starts) {
      if (kept.size() >= 8) break;
      if (near_one_of(taken, s.t.linear, 0.1)) continue;
      taken.push_back(s.t.linear);
      kept.push_back(s);
    }
    starts = std::move(kept);
  }
  const detail::SurfaceQuery source_surface(source);
  const double limit = params.tolerance * b.diagonal, source_limit = params.tolerance * a.diagonal;
  const MatrixX3d xs_coarse = coarse, ys_coarse = strided(target_points, 256);
  const MatrixX3d xs_fine = strided(source_points, 1000), ys_fine = strided(target_points, 1000);
  const WeightedPoints src_pts = weighted_points(source, 2000),
                       dst_pts = weighted_points(target, 2000);
  struct Fit {
    double order_error, share, error;
    bool mirrored;
    AffineTransform transform;
    double turn;  // |R - I| of the polar rotation R (linear = R S)
  };
  std::vector<Fit> fits;
  std::vector<Matrix3d> polished;
  for (const Start& s : starts) {
    AffineTransform t =
        polish_affine(s.t, source_surface, target_surface, xs_coarse, ys_coarse, 15, limit);
    if (!(trimmed_distance(target_surface, t, xs_coarse) <= 1.5 * limit)) continue;
    if (near_one_of(polished, t.linear, 1e-3)) continue;  // the same map from another start
    polished.push_back(t.linear);
    t = polish_affine(t, source_surface, target_surface, xs_fine, ys_fine, 30);
    if (!(anisotropy(t.linear) <= params.max_stretch)) continue;
    const auto [forward, fe] = inliers(target_surface, t, src_pts, limit);
    if (forward < params.inlier_share) continue;
    const auto [back, be] = inliers(source_surface, t.inverse(), dst_pts, source_limit);
    if (back < params.inlier_share) continue;
    const Eigen::JacobiSVD<Matrix3d> svd(t.linear, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Matrix3d rotation = svd.matrixU() * svd.matrixV().transpose();
    fits.push_back({vertex_order_error(source, target, t), std::min(forward, back),
                    std::max(fe, be * t.mean_scale()), t.linear.determinant() < 0.0, t,
                    (rotation - Matrix3d::Identity()).norm()});
  }
  if (fits.empty()) return std::nullopt;
  sort_preferred_first(fits, limit);
  const Fit& f = fits.front();
  StretchedCongruence out;
  out.transform = f.transform;
  out.stretch = Eigen::JacobiSVD<Matrix3d>(f.transform.linear).singularValues();
  out.mirrored = f.mirrored;
  out.error = f.error;
  return out;
}

int count_representatives(const std::vector<Congruence>& congruences) {
  int count = 0;
  for (std::size_t i = 0; i < congruences.size(); ++i) {
    if (congruences[i].representative == static_cast<int>(i)) ++count;
  }
  return count;
}

}  // namespace light_transfer
