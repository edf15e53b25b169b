#include "layout_classifier.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include "detail/abandonable_call.h"
#include "detail/cancel_flag.h"
#include "detail/match_point_stats.h"
#include "detail/point_neighbours.h"

namespace light_transfer {
namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("layout classifier: " + what);
}

}  // namespace

const char* layout_method_name(LayoutMethod method) {
  return method == LayoutMethod::mst ? "mst" : "synthesis";
}

LayoutMethod parse_layout_method(const std::string& text, const std::string& what) {
  if (text == "mst") return LayoutMethod::mst;
  if (text == "synthesis") return LayoutMethod::synthesis;
  throw std::invalid_argument(what + ": expected 'mst' or 'synthesis', got '" + text + "'");
}

LayoutClassification classify_layout(const MatrixX3d& lights,
                                     const LayoutClassifierParameters& params,
                                     const ProgressCallback& progress) {
  if (!(params.neighbourhood >= 1.0 && params.neighbourhood <= 10.0))
    fail("neighbourhood must be in [1, 10]");
  if (!(params.min_linearity > 0.0 && params.min_linearity < 1.0))
    fail("min_linearity must be in (0, 1)");
  if (!(params.min_chain_share >= 0.0 && params.min_chain_share <= 1.0))
    fail("min_chain_share must be in [0, 1]");
  if (params.min_lattice_lights < 1 || params.min_lattice_lights > 100)
    fail("min_lattice_lights must be in [1, 100]");
  if (!(params.min_planarity > 0.0 && params.min_planarity < 1.0))
    fail("min_planarity must be in (0, 1)");
  if (!(params.min_regularity > 0.0 && params.min_regularity <= 1.0))
    fail("min_regularity must be in (0, 1]");
  if (!(params.regular_tolerance > 0.0 && params.regular_tolerance < 1.0))
    fail("regular_tolerance must be in (0, 1)");
  if (!(params.min_neighbours >= 1.0 && params.min_neighbours <= 50.0))
    fail("min_neighbours must be in [1, 50]");
  const int n = static_cast<int>(lights.rows());
  if (n == 0) fail("no lights");
  if (!lights.allFinite()) fail("non-finite light positions");
  // Squared distances past 1e308 are infinite (the MST then had no nearest light): the bound of
  // mesh coordinates (mesh_intake.h), far inside a double's range.
  if (lights.cwiseAbs().maxCoeff() > 1e100) fail("light positions beyond +-1e100");

  LayoutClassification out;
  if (n < 2) return out;

  // Past kExactPairsLimit lights every step below is checked for a cancel: CGAL's Delaunay MST
  // (one call, seconds at 100k lights on a loaded machine) runs as an abandonable call.
  const bool large = n > detail::kExactPairsLimit;
  const ProgressCallback none;
  detail::CancelFlag cancel(large ? progress : none, "classifying light layouts");
  cancel.check(0.0);

  // Chains of the Euclidean MST.
  std::vector<int> degree(n, 0);
  const std::vector<std::pair<int, int>> mst =
      large ? detail::abandonable_call(cancel, 0.1,
                                       [points = lights] { return detail::euclidean_mst(points); })
            : detail::euclidean_mst(lights);
  for (const auto& [a, b] : mst) {
    ++degree[a];
    ++degree[b];
  }
  int chain_nodes = 0;
  for (int d : degree) chain_nodes += d <= 2 ? 1 : 0;
  out.chain_share = static_cast<double>(chain_nodes) / n;

  // Local PCA of the neighbourhood of each light (radius in median spacings).
  cancel.check(0.5);
  const VectorXd nn = detail::nearest_neighbour_distances(lights);
  cancel.check(0.6);
  out.median_spacing = detail::median(std::vector<double>(nn.data(), nn.data() + n));
  int regular = 0;
  for (int i = 0; i < n; ++i)
    regular += std::abs(nn[i] - out.median_spacing) <= params.regular_tolerance * out.median_spacing
                   ? 1
                   : 0;
  out.regularity = static_cast<double>(regular) / n;
  const double r = params.neighbourhood * out.median_spacing;
  // Above kExactPairsLimit lights the neighbours come from a Kd-tree (200k lights: O(K^2) was
  // minutes), at most kMaxNeighbours each (all lights at one point would be K^2 again).
  constexpr int kMaxNeighbours = 256;
  std::unique_ptr<detail::PointNeighbours> tree;
  if (n > detail::kExactPairsLimit) tree = std::make_unique<detail::PointNeighbours>(lights);
  // Per light: its neighbour count and, where it has 2 or more neighbours and spreads, its
  // linearity and planarity; summed below in light order (the same sums with any thread count).
  struct Local {
    long neighbours = 0;
    bool counted = false;
    double linearity = 0.0, planarity = 0.0;
  };
  auto local = [&](int i) {
    Local l;
    std::vector<int> near{i};
    if (tree) {  // the same neighbours, at most kMaxNeighbours of them
      const std::vector<int> within = tree->within(i, r, kMaxNeighbours);
      near.insert(near.end(), within.begin(), within.end());
    } else {
      for (int j = 0; j < n; ++j)
        if (j != i && (lights.row(j) - lights.row(i)).norm() <= r) near.push_back(j);
    }
    l.neighbours = static_cast<long>(near.size()) - 1;
    if (near.size() < 3) return l;  // a lone light or a pair says nothing about the layout
    Vector3d mean = Vector3d::Zero();
    for (int j : near) mean += lights.row(j).transpose();
    mean /= static_cast<double>(near.size());
    Matrix3d cov = Matrix3d::Zero();
    for (int j : near) {
      const Vector3d d = lights.row(j).transpose() - mean;
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Matrix3d> eig(cov);
    const Vector3d s = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();  // increasing
    if (!(s[2] > 0.0)) return l;
    l.counted = true;
    l.linearity = (s[2] - s[1]) / s[2];
    l.planarity = (s[1] - s[0]) / s[2];
    return l;
  };
  std::vector<Local> locals(static_cast<std::size_t>(n));
  if (tree) {
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 256), [&](const tbb::blocked_range<int>& b) {
      if (!cancel.poll(0.6 + 0.4 * b.begin() / n)) return;
      for (int i = b.begin(); i != b.end(); ++i) locals[static_cast<std::size_t>(i)] = local(i);
    });
    cancel.check(1.0);
  } else {
    for (int i = 0; i < n; ++i) locals[static_cast<std::size_t>(i)] = local(i);
  }
  double lin_sum = 0.0, plan_sum = 0.0;
  int counted = 0;
  long neighbours = 0;
  for (const Local& l : locals) {
    neighbours += l.neighbours;
    if (!l.counted) continue;
    lin_sum += l.linearity;
    plan_sum += l.planarity;
    ++counted;
  }
  if (counted > 0) {
    out.linearity = lin_sum / counted;
    out.planarity = plan_sum / counted;
  }
  out.mean_neighbours = static_cast<double>(neighbours) / n;
  const bool lines = out.linearity >= params.min_linearity &&
                     out.chain_share >= params.min_chain_share &&
                     out.mean_neighbours < params.min_neighbours;
  const bool lattice = out.planarity >= params.min_planarity &&
                       out.regularity >= params.min_regularity &&
                       out.mean_neighbours >= params.min_neighbours;
  out.method = (n >= params.min_lattice_lights && !lines && lattice) ? LayoutMethod::synthesis
                                                                     : LayoutMethod::mst;
  return out;
}

}  // namespace light_transfer
