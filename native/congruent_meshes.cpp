#include "congruent_meshes.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace light_transfer {

namespace {

constexpr const char* kStage = "congruent meshes";
/// Scale-free invariants agree within this relative amount before a fit is tried.
constexpr double kInvariantSlack = 1e-2;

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
  report_progress(progress, 0.0, kStage);
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    const TriangleMesh& mesh = *meshes[i];
    shapes[i] = describe(mesh);
    result[i].representative = static_cast<int>(i);
    auto& candidates = representatives[face_hash(mesh)];
    for (int r : candidates) {
      const TriangleMesh& rep = *meshes[static_cast<std::size_t>(r)];
      if (rep.V.rows() != mesh.V.rows() || !invariants_agree(shapes[r], shapes[i])) continue;
      if (!same_faces(rep.F, mesh.F)) continue;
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
    if ((i + 1) % 64 == 0) {
      report_progress(progress, static_cast<double>(i + 1) / meshes.size(), kStage);
    }
  }
  report_progress(progress, 1.0, kStage);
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

int count_representatives(const std::vector<Congruence>& congruences) {
  int count = 0;
  for (std::size_t i = 0; i < congruences.size(); ++i) {
    if (congruences[i].representative == static_cast<int>(i)) ++count;
  }
  return count;
}

}  // namespace light_transfer
