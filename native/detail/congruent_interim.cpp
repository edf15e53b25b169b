// Interim implementation of congruent_meshes.h (the contract of helper "kernels"), so that the
// pipeline links and is tested until their detector lands; removed when it does.  Same contract,
// less reach: same vertex and face order only, proper rotations (mirrored copies stay their own
// representatives), verified by Eigen's Umeyama fit.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>
#include <tuple>

#include "congruent_meshes.h"

namespace light_transfer {
namespace {

std::size_t face_hash(const MatrixX3i& F) {
  std::size_t h = static_cast<std::size_t>(F.rows());
  for (Eigen::Index i = 0; i < F.size(); ++i)
    h = h * 1099511628211ULL ^ static_cast<std::size_t>(F.data()[i]);
  return h;
}

bool fit(const TriangleMesh& rep, const TriangleMesh& mesh, double tolerance,
         Congruence* out) {
  const Eigen::Matrix3Xd src = rep.V.transpose();
  const Eigen::Matrix3Xd dst = mesh.V.transpose();
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, true);
  const Matrix3d sR = T.topLeftCorner<3, 3>();
  const double scale = std::cbrt(sR.determinant());
  if (!(scale > 0.0)) return false;
  const Vector3d t = T.topRightCorner<3, 1>();
  const Eigen::Matrix3Xd moved = (sR * src).colwise() + t;
  const double error = (moved - dst).colwise().norm().maxCoeff();
  const double diagonal = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
  if (!(error <= tolerance * diagonal)) return false;
  out->transform.rotation = sR / scale;
  out->transform.scale = scale;
  out->transform.translation = t;
  out->error = error;
  return true;
}

}  // namespace

std::vector<Congruence> find_congruent_meshes(const std::vector<const TriangleMesh*>& meshes,
                                              const CongruenceParameters& params,
                                              const ProgressCallback& progress) {
  if (!(params.tolerance >= 0.0 && params.tolerance <= 0.1))
    throw std::invalid_argument("congruent meshes: tolerance must be in [0, 0.1]");
  std::vector<Congruence> out(meshes.size());
  std::map<std::tuple<Eigen::Index, Eigen::Index, std::size_t>, std::vector<int>> classes;
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    const TriangleMesh& mesh = *meshes[m];
    if (mesh.V.rows() == 0 || mesh.F.rows() == 0)
      throw std::invalid_argument("congruent meshes: a mesh has no vertices or faces");
    if (!mesh.V.allFinite())
      throw std::invalid_argument("congruent meshes: non-finite coordinates");
    if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.V.rows())
      throw std::invalid_argument("congruent meshes: a face index is out of range");
    report_progress(progress, static_cast<double>(m) / meshes.size(), "finding copies");
    out[m].representative = static_cast<int>(m);
    auto& reps = classes[{mesh.V.rows(), mesh.F.rows(), face_hash(mesh.F)}];
    for (int r : reps)
      if (meshes[r]->F == mesh.F && fit(*meshes[r], mesh, params.tolerance, &out[m])) {
        out[m].representative = r;
        break;
      }
    if (out[m].representative == static_cast<int>(m)) reps.push_back(static_cast<int>(m));
  }
  return out;
}

std::vector<Congruence> find_congruent_meshes(const std::vector<TriangleMesh>& meshes,
                                              const CongruenceParameters& params,
                                              const ProgressCallback& progress) {
  std::vector<const TriangleMesh*> p;
  for (const auto& m : meshes) p.push_back(&m);
  return find_congruent_meshes(p, params, progress);
}

int count_representatives(const std::vector<Congruence>& congruences) {
  int n = 0;
  for (std::size_t i = 0; i < congruences.size(); ++i)
    n += congruences[i].representative == static_cast<int>(i);
  return n;
}

}  // namespace light_transfer
