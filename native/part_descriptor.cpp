#include "part_descriptor.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "detail/match_surface_sampling.h"

namespace light_transfer {
namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("part descriptor: " + what);
}

VectorXd normalized(VectorXd h) {
  const double s = h.sum();
  if (s > 0.0) h /= s;
  return h;
}

}  // namespace

PartDescriptor describe_part(const TriangleMesh& part, const VectorXd& sdf,
                             const DescriptorParameters& params) {
  if (params.d2_samples < 64 || params.d2_samples > 1'000'000)
    fail("d2_samples must be in [64, 1e6]");
  if (params.d2_bins < 4 || params.d2_bins > 256) fail("d2_bins must be in [4, 256]");
  if (params.sdf_bins < 4 || params.sdf_bins > 256) fail("sdf_bins must be in [4, 256]");
  const auto& V = part.V;
  const auto& F = part.F;
  if (F.rows() == 0 || V.rows() == 0) fail("empty mesh");
  if (!V.allFinite()) fail("non-finite vertex coordinates");
  if (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()) fail("face index out of range");
  if (sdf.size() != 0 && sdf.size() != F.rows())
    fail("sdf has " + std::to_string(sdf.size()) + " values for " + std::to_string(F.rows()) +
         " faces");

  // Face areas, their cumulative distribution, and the exact area-weighted second moments.
  const Eigen::Index nf = F.rows();
  VectorXd cdf(nf);
  double area = 0.0;
  Vector3d first = Vector3d::Zero();
  Matrix3d second = Matrix3d::Zero();
  // Moments about the box centre: about the world origin, E[x x^T] - mean mean^T loses every
  // digit for a part 1e9 units away (its PCA ratios became 0 and it matched nothing).
  const Vector3d centre = 0.5 * (V.colwise().minCoeff() + V.colwise().maxCoeff()).transpose();
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Vector3d a = V.row(F(f, 0)).transpose() - centre, b = V.row(F(f, 1)).transpose() - centre,
                   c = V.row(F(f, 2)).transpose() - centre;
    const double af = 0.5 * (b - a).cross(c - a).norm();
    area += af;
    cdf[f] = area;
    const Vector3d s = a + b + c;
    first += af * s / 3.0;
    // Uniform density on a triangle: E[x x^T] = (a a^T + b b^T + c c^T + s s^T) / 12.
    second +=
        af * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose()) / 12.0;
  }
  if (!(area > 0.0) || !std::isfinite(area)) fail("the mesh has zero surface area");

  PartDescriptor out;
  out.area = area;

  const Vector3d mean = first / area;
  const Matrix3d cov = second / area - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Matrix3d> eig(cov);
  const Vector3d lambda = eig.eigenvalues().cwiseMax(0.0);  // increasing
  const double s1 = std::sqrt(lambda[2]);
  out.pca = s1 > 0.0 ? Eigen::Vector2d(std::sqrt(lambda[1]) / s1, std::sqrt(lambda[0]) / s1)
                     : Eigen::Vector2d(0.0, 0.0);

  // Seeded area-weighted sampling: independent pairs of surface points.
  const int pairs = params.d2_samples;
  const MatrixX3d samples = detail::sample_surface(part, 2 * pairs, params.seed);
  VectorXd dist(pairs);
  for (int i = 0; i < pairs; ++i) dist[i] = (samples.row(2 * i) - samples.row(2 * i + 1)).norm();
  const double mean_pair = dist.mean();
  out.mean_pair = mean_pair;
  out.d2 = VectorXd::Zero(params.d2_bins);
  if (mean_pair > 0.0) {
    for (int i = 0; i < pairs; ++i) {
      const double x = dist[i] / mean_pair / kD2Range * params.d2_bins;
      const int bin = std::min(params.d2_bins - 1, static_cast<int>(x));
      out.d2[bin] += 1.0;
    }
  } else {
    out.d2[0] = 1.0;
  }
  out.d2 = normalized(out.d2);

  if (sdf.size() != 0) {
    if (!sdf.allFinite()) fail("non-finite SDF values");
    out.sdf = VectorXd::Zero(params.sdf_bins);
    for (Eigen::Index f = 0; f < nf; ++f) {
      const double af = cdf[f] - (f > 0 ? cdf[f - 1] : 0.0);
      const double x =
          mean_pair > 0.0 ? std::max(0.0, sdf[f]) / mean_pair / kSdfRange * params.sdf_bins : 0.0;
      const int bin = std::min(params.sdf_bins - 1, static_cast<int>(x));
      out.sdf[bin] += af;
    }
    out.sdf = normalized(out.sdf);
  }
  return out;
}

double descriptor_distance(const PartDescriptor& a, const PartDescriptor& b,
                           const DescriptorWeights& weights) {
  if (a.d2.size() != b.d2.size()) fail("D2 histograms differ in size");
  double d = weights.d2 * 0.5 * (a.d2 - b.d2).cwiseAbs().sum();
  d += weights.pca * (a.pca - b.pca).cwiseAbs().sum();
  if (a.sdf.size() != 0 && a.sdf.size() == b.sdf.size()) {
    double chi2 = 0.0;
    for (Eigen::Index i = 0; i < a.sdf.size(); ++i) {
      const double s = a.sdf[i] + b.sdf[i];
      if (s > 0.0) chi2 += (a.sdf[i] - b.sdf[i]) * (a.sdf[i] - b.sdf[i]) / s;
    }
    d += weights.sdf * 0.5 * chi2;
  }
  return d;
}

VectorXi match_parts(const std::vector<PartDescriptor>& examples,
                     const std::vector<PartDescriptor>& targets, double max_distance,
                     VectorXd* distances, const DescriptorWeights& weights) {
  if (examples.empty()) fail("no example parts to match against");
  if (!(max_distance >= 0.0)) fail("max_match_distance must be >= 0");
  VectorXi match(static_cast<Eigen::Index>(targets.size()));
  VectorXd best_d(static_cast<Eigen::Index>(targets.size()));
  for (std::size_t t = 0; t < targets.size(); ++t) {
    double best = std::numeric_limits<double>::infinity();
    int arg = -1;
    for (std::size_t e = 0; e < examples.size(); ++e) {
      const double d = descriptor_distance(examples[e], targets[t], weights);
      if (d < best) {
        best = d;
        arg = static_cast<int>(e);
      }
    }
    match[t] = best <= max_distance ? arg : -1;
    best_d[t] = best;
  }
  if (distances) *distances = best_d;
  return match;
}

}  // namespace light_transfer
