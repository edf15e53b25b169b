#include "detail/sdf_graph_cut.h"

#include <CGAL/boost/graph/Alpha_expansion_MaxFlow_tag.h>
#include <CGAL/mesh_segmentation.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>

#include "detail/abandonable_call.h"

namespace light_transfer::detail {

namespace {

using Face = CgalSurfaceMesh::Face_index;
using Halfedge = CgalSurfaceMesh::Halfedge_index;

// CGAL 5.5's constants of Surface_mesh_segmentation.h (macros it #undefs at its end).
constexpr double kNormalizationAlpha = 5.0;  // kNormalizationAlpha
constexpr double kConvexFactor = 0.08;       // CGAL_CONVEX_FACTOR
constexpr double kLambdaMultiplier = 100.0;  // CGAL_SMOOTHING_LAMBDA_MULTIPLIER

/// CGAL's Bilateral_filtering::operator() (Filters.h) for one face, its expressions kept so
/// that the values are CGAL's to the last bit.
double bilateral(const CgalSurfaceMesh& mesh, Face f, std::size_t window, double spatial,
                 const std::vector<double>& values, std::map<Face, std::size_t>& neighbors) {
  neighbors.clear();
  CGAL::internal::Neighbor_selector_by_edge<CgalSurfaceMesh>()(mesh, f, window, neighbors);
  const double current = values[f.idx()];
  double deviation = 0.0;
  for (const auto& [g, level] : neighbors) deviation += CGAL::square(values[g.idx()] - current);
  deviation = std::sqrt(deviation / neighbors.size());
  if (deviation == 0.0) return current;
  const double range = 1.5 * deviation;
  const auto gaussian = [](double value, double sigma) {
    return std::exp(-0.5 * (CGAL::square(value / sigma)));
  };
  double total = 0.0, total_weight = 0.0;
  for (const auto& [g, level] : neighbors) {
    const double weight =
        gaussian(static_cast<double>(level), spatial) * gaussian(values[g.idx()] - current, range);
    total += values[g.idx()] * weight;
    total_weight += weight;
  }
  return total / total_weight;
}

/// CGAL's Surface_mesh_segmentation::calculate_dihedral_angle_of_edge (private there).
double dihedral_cost_angle(const CgalSurfaceMesh& mesh, Halfedge edge) {
  const CgalPoint& a = mesh.point(mesh.target(edge));
  const CgalPoint& b = mesh.point(mesh.target(mesh.prev(edge)));
  const CgalPoint& c = mesh.point(mesh.target(mesh.next(edge)));
  const CgalPoint& d = mesh.point(mesh.target(mesh.next(mesh.opposite(edge))));
  double n_angle = CGAL::to_double(CGAL::approximate_dihedral_angle(a, b, c, d));
  n_angle /= 180.0;
  const bool concave = n_angle > 0;
  double angle = 1 + ((concave ? -1 : +1) * n_angle);
  if (!concave) angle *= kConvexFactor;
  return angle;
}

}  // namespace

std::pair<double, double> postprocess_sdf(CgalSurfaceMesh& mesh, std::vector<double>& values,
                                          CancelFlag& cancel) {
  using Postprocess = CGAL::internal::Postprocess_sdf_values<CgalSurfaceMesh>;
  auto map = mesh.add_property_map<Face, double>("f:light_transfer_postprocess", 0.0).first;
  for (Face f : mesh.faces()) map[f] = values[f.idx()];
  Postprocess post;
  post.check_missing_sdf_values(mesh, map);
  for (Face f : mesh.faces()) values[f.idx()] = map[f];
  cancel.check(0.1);

  const std::size_t window = post.get_window_size(mesh);
  const double spatial = window / 2.0;
  const std::size_t m = mesh.number_of_faces();
  std::vector<double> smoothed(m);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, m, 256),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      std::map<Face, std::size_t> neighbors;
                      for (std::size_t f = range.begin(); f != range.end(); ++f) {
                        if (!cancel.poll(0.1 + 0.8 * static_cast<double>(range.begin()) / m)) {
                          return;
                        }
                        smoothed[f] =
                            bilateral(mesh, Face(static_cast<CgalSurfaceMesh::size_type>(f)),
                                      window, spatial, values, neighbors);
                      }
                    });
  cancel.check(0.9);
  for (Face f : mesh.faces()) map[f] = smoothed[f.idx()];
  const auto min_max = post.linear_normalize_sdf_values(mesh, map);
  for (Face f : mesh.faces()) values[f.idx()] = map[f];
  mesh.remove_property_map(map);
  return min_max;
}

std::vector<std::size_t> sdf_cluster_ids(const CgalSurfaceMesh& mesh,
                                         const std::vector<double>& normalized,
                                         std::size_t clusters, double smoothing,
                                         CancelFlag& cancel) {
  // Surface_mesh_segmentation::partition, step by step.
  const double lambda = std::max(0.0, smoothing) * kLambdaMultiplier;
  std::vector<double> log_values;
  log_values.reserve(normalized.size());
  for (double v : normalized) {
    log_values.push_back(std::log(v * kNormalizationAlpha + 1) / std::log(kNormalizationAlpha + 1));
  }
  // CGAL's k-means++ seeding loops for ever once every point is a centre (boost's
  // uniform_real(0, 0)), which happens as soon as there are fewer values than centres whose
  // squared distances are non-zero (e.g. values 1e-170 apart, or values that the log above
  // maps to one double): use at most as many centres as there are groups of values separated
  // by gaps over 1e-6 (then a group without a centre is at least that far from every centre).
  std::vector<double> sorted = log_values;
  std::sort(sorted.begin(), sorted.end());
  std::size_t separated = sorted.empty() ? 0 : 1;
  for (std::size_t i = 1; i < sorted.size(); ++i) separated += sorted[i] - sorted[i - 1] > 1e-6;
  clusters = std::max<std::size_t>(1, std::min(clusters, separated));
  // CGAL's k-means and EM fit has no hook either (1.6 s on 359k faces at load 13): an abandonable
  // call on a copy of the values.
  using Fit = std::pair<std::vector<std::size_t>, std::vector<std::vector<double>>>;
  cancel.check(0.05);
  Fit fit = abandonable_call(cancel, 0.1, [clusters, log_values] {
    using EM = CGAL::internal::Expectation_maximization;
    EM fitter(clusters, log_values, EM::K_MEANS_INITIALIZATION, 1);
    Fit out;
    fitter.fill_with_center_ids(out.first);
    fitter.fill_with_probabilities(out.second);
    return out;
  });
  std::vector<std::size_t> labels = std::move(fit.first);
  std::vector<std::vector<double>> cost = std::move(fit.second);  // [label][face]: -log probability
  for (auto& row : cost) {
    for (double& p : row) {
      p = std::max(-std::log(std::max(p, 5e-6)), std::numeric_limits<double>::epsilon());
    }
  }
  // A face that no centre explains (every density underflowed to 0: CGAL gives it the id
  // SIZE_MAX and NaN probabilities, and its max-flow never settles): label 0 and equal costs,
  // so that only the smoothing decides.
  for (std::size_t i = 0; i < labels.size(); ++i) {
    bool finite = labels[i] < cost.size();
    for (const auto& row : cost) finite = finite && std::isfinite(row[i]);
    if (finite) continue;
    labels[i] = 0;
    for (auto& row : cost) row[i] = 1.0;
  }
  cancel.check(0.2);

  std::vector<std::pair<std::size_t, std::size_t>> edges;
  std::vector<double> edge_cost;
  for (auto e : mesh.edges()) {
    const Halfedge h = mesh.halfedge(e), o = mesh.opposite(h);
    if (mesh.is_border(h) || mesh.is_border(o)) continue;
    edges.emplace_back(mesh.face(h).idx(), mesh.face(o).idx());
    edge_cost.push_back(-std::log(std::max(dihedral_cost_angle(mesh, h), 5e-6)) * lambda);
  }
  cancel.check(0.3);

  // CGAL's alpha_expansion_graphcut (alpha_expansion_graphcut.h) with its MaxFlow
  // implementation, the cancel checked around every cut.  One max-flow has no hook (0.9 s on 102k
  // faces at load 14, seconds on a million): it runs as an abandonable call, so that a cancel
  // returns within a poll while the flow finishes on its own thread and frees its graph.
  using Cut = CGAL::Alpha_expansion_MaxFlow_impl;
  const auto shared_cut = std::make_shared<Cut>();
  Cut& cut = *shared_cut;
  const std::size_t n = labels.size(), label_count = cost.size();
  std::vector<Cut::Vertex_descriptor> inserted(n);
  constexpr double kTolerance = 1e-10;
  double min_cut = std::numeric_limits<double>::max();
  int round = 0;
  bool success = true;
  while (success) {
    success = false;
    for (std::size_t alpha = 0; alpha < label_count; ++alpha) {
      const double at = 0.3 + 0.7 * (1.0 - std::pow(0.5, round + double(alpha) / label_count));
      cut.clear_graph();
      for (std::size_t i = 0; i < n; ++i) {
        inserted[i] = cut.add_vertex();
        const double sink =
            labels[i] == alpha ? std::numeric_limits<double>::max() : cost[labels[i]][i];
        cut.add_tweight(inserted[i], cost[alpha][i], sink);
      }
      cancel.tick(at);
      for (std::size_t e = 0; e < edges.size(); ++e) {
        const auto [i, j] = edges[e];
        const double weight = edge_cost[e];
        if (labels[i] == labels[j]) {
          if (labels[i] != alpha) cut.add_edge(inserted[i], inserted[j], weight, weight);
        } else {
          Cut::Vertex_descriptor between = cut.add_vertex();
          const double wi = labels[i] == alpha ? 0 : weight;
          const double wj = labels[j] == alpha ? 0 : weight;
          cut.add_edge(between, inserted[i], wi, wi);
          cut.add_edge(between, inserted[j], wj, wj);
          cut.add_tweight(between, 0., weight);
        }
      }
      cancel.tick(at);
      const double flow =
          abandonable_call(cancel, at, [shared_cut] { return shared_cut->max_flow(); });
      cancel.check(at);
      if (!std::isfinite(flow) || min_cut - flow <= flow * kTolerance) continue;
      min_cut = flow;
      success = true;
      auto label_map = CGAL::make_property_map(labels);
      for (std::size_t i = 0; i < n; ++i) cut.update(label_map, inserted, i, i, alpha);
    }
    ++round;
  }
  return labels;
}

}  // namespace light_transfer::detail
