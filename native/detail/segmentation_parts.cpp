#include "detail/segmentation_parts.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <set>
#include <unordered_map>
#include <utility>
#include <vector>

namespace light_transfer::detail {

namespace {

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}

/// Faces around each undirected edge, edges in first-appearance order (deterministic).
struct EdgeFaces {
  std::vector<std::pair<int, int>> vertices;  // the edge's two vertices
  std::vector<std::vector<int>> faces;        // the faces sharing it
};

EdgeFaces edge_faces(const MatrixX3i& F) {
  EdgeFaces edges;
  std::unordered_map<std::uint64_t, std::size_t> index;
  index.reserve(static_cast<std::size_t>(3 * F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int a = F(f, c), b = F(f, (c + 1) % 3);
      const auto [it, inserted] = index.emplace(edge_key(a, b), edges.faces.size());
      if (inserted) {
        edges.vertices.emplace_back(a, b);
        edges.faces.emplace_back();
      }
      edges.faces[it->second].push_back(static_cast<int>(f));
    }
  }
  return edges;
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace

int renumber_by_first_face(VectorXi& labels) {
  std::unordered_map<int, int> renumbered;
  for (Eigen::Index f = 0; f < labels.size(); ++f) {
    const auto [it, inserted] = renumbered.emplace(labels(f), static_cast<int>(renumbered.size()));
    labels(f) = it->second;
  }
  return static_cast<int>(renumbered.size());
}

VectorXi connected_parts(const MatrixX3i& F, const std::vector<int>& segment, int& part_count) {
  const auto m = static_cast<std::size_t>(F.rows());
  UnionFind components(m);
  const EdgeFaces edges = edge_faces(F);
  for (const auto& faces : edges.faces) {
    for (std::size_t i = 1; i < faces.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (segment[faces[i]] == segment[faces[j]]) components.unite(faces[i], faces[j]);
      }
    }
  }
  VectorXi labels(F.rows());
  for (std::size_t f = 0; f < m; ++f) labels(static_cast<Eigen::Index>(f)) = components.find(f);
  part_count = renumber_by_first_face(labels);
  return labels;
}

void merge_small_parts(const MatrixX3d& V, const MatrixX3i& F, double min_share, VectorXi& labels,
                       int& part_count) {
  if (!(min_share > 0.0) || part_count <= 1) return;
  std::vector<double> area(static_cast<std::size_t>(part_count), 0.0);
  double total = 0.0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vector3d a = V.row(F(f, 0)).transpose();
    const Vector3d b = V.row(F(f, 1)).transpose();
    const Vector3d c = V.row(F(f, 2)).transpose();
    const double face_area = 0.5 * (b - a).cross(c - a).norm();
    area[static_cast<std::size_t>(labels(f))] += face_area;
    total += face_area;
  }
  const double threshold = min_share * total;

  // Shared boundary length between adjacent parts.
  std::vector<std::map<int, double>> boundary(static_cast<std::size_t>(part_count));
  const EdgeFaces edges = edge_faces(F);
  for (std::size_t e = 0; e < edges.faces.size(); ++e) {
    const auto& faces = edges.faces[e];
    if (faces.size() < 2) continue;
    const double length = (V.row(edges.vertices[e].first) - V.row(edges.vertices[e].second)).norm();
    for (std::size_t i = 1; i < faces.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        const int p = labels(faces[i]), q = labels(faces[j]);
        if (p == q) continue;
        boundary[static_cast<std::size_t>(p)][q] += length;
        boundary[static_cast<std::size_t>(q)][p] += length;
      }
    }
  }

  std::vector<int> merged_into(static_cast<std::size_t>(part_count));
  std::iota(merged_into.begin(), merged_into.end(), 0);
  std::set<std::pair<double, int>> small;  // (area, part) of live parts below the threshold
  for (int p = 0; p < part_count; ++p) {
    if (area[p] < threshold && !boundary[p].empty()) small.emplace(area[p], p);
  }
  while (!small.empty()) {
    const int p = small.begin()->second;
    small.erase(small.begin());
    int best = -1;
    for (const auto& [q, length] : boundary[p]) {
      if (best < 0) {
        best = q;
        continue;
      }
      const double best_length = boundary[p][best];
      if (length > best_length || (length == best_length && area[q] > area[best])) best = q;
    }
    // Merge p into best.
    small.erase({area[best], best});
    area[best] += area[p];
    merged_into[p] = best;
    for (const auto& [q, length] : boundary[p]) {
      if (q == best) continue;
      boundary[best][q] += length;
      boundary[q][best] += length;
      boundary[q].erase(p);
    }
    boundary[best].erase(p);
    boundary[p].clear();
    if (area[best] < threshold && !boundary[best].empty()) small.emplace(area[best], best);
  }
  for (Eigen::Index f = 0; f < labels.size(); ++f) {
    int p = labels(f);
    while (merged_into[p] != p) p = merged_into[p];
    labels(f) = p;
  }
  part_count = renumber_by_first_face(labels);
}

void merge_similar_parts(const MatrixX3d& V, const MatrixX3i& F, const VectorXd& sdf,
                         double max_cost, double concavity_weight, VectorXi& labels,
                         int& part_count) {
  if (part_count <= 1) return;
  const auto parts = static_cast<std::size_t>(part_count);
  std::vector<double> area(parts, 0.0), log_sdf(parts, 0.0);
  MatrixX3d normal(F.rows(), 3), centroid(F.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vector3d a = V.row(F(f, 0)).transpose();
    const Vector3d b = V.row(F(f, 1)).transpose();
    const Vector3d c = V.row(F(f, 2)).transpose();
    const Vector3d n = (b - a).cross(c - a);
    const double face_area = 0.5 * n.norm();
    normal.row(f) = (n.norm() > 0 ? Vector3d(n / n.norm()) : Vector3d::Zero()).transpose();
    centroid.row(f) = ((a + b + c) / 3.0).transpose();
    const auto p = static_cast<std::size_t>(labels(f));
    area[p] += face_area;
    log_sdf[p] += face_area * std::log(std::max(sdf(f), 1e-12));
  }
  // Boundary length and length x concave dihedral angle (convex edges add 0) between adjacent
  // parts: a crease is a cut wherever it is concave, whatever convex edges lie beside it.
  std::vector<std::map<int, std::pair<double, double>>> boundary(parts);
  const EdgeFaces edges = edge_faces(F);
  for (std::size_t e = 0; e < edges.faces.size(); ++e) {
    const auto& faces = edges.faces[e];
    if (faces.size() != 2) continue;
    const int f = faces[0], g = faces[1];
    const int p = labels(f), q = labels(g);
    if (p == q) continue;
    const double length = (V.row(edges.vertices[e].first) - V.row(edges.vertices[e].second)).norm();
    const Vector3d nf = normal.row(f).transpose(), ng = normal.row(g).transpose();
    const double angle = std::acos(std::clamp(nf.dot(ng), -1.0, 1.0));
    const bool concave = nf.dot((centroid.row(g) - centroid.row(f)).transpose()) > 0;
    for (const auto& [x, y] : {std::pair{p, q}, std::pair{q, p}}) {
      auto& b = boundary[static_cast<std::size_t>(x)][y];
      b.first += length;
      if (concave) b.second += length * angle;
    }
  }
  std::vector<int> merged_into(parts);
  std::iota(merged_into.begin(), merged_into.end(), 0);
  const auto cost = [&](int p, int q, const std::pair<double, double>& b) {
    const double contrast = std::abs(log_sdf[p] / area[p] - log_sdf[q] / area[q]);
    return contrast + concavity_weight * b.second / b.first;
  };
  for (;;) {
    int best_p = -1, best_q = -1;
    double best = max_cost;
    for (int p = 0; p < part_count; ++p) {
      if (merged_into[p] != p || !(area[p] > 0)) continue;
      for (const auto& [q, b] : boundary[static_cast<std::size_t>(p)]) {
        if (q <= p || !(area[q] > 0) || !(b.first > 0)) continue;
        const double c = cost(p, q, b);
        if (c < best) {
          best = c;
          best_p = p;
          best_q = q;
        }
      }
    }
    if (best_p < 0) break;
    // Merge best_q into best_p.
    area[best_p] += area[best_q];
    log_sdf[best_p] += log_sdf[best_q];
    merged_into[best_q] = best_p;
    for (const auto& [r, b] : boundary[best_q]) {
      boundary[r].erase(best_q);
      if (r == best_p) continue;
      auto& into = boundary[best_p][r];
      into.first += b.first;
      into.second += b.second;
      boundary[r][best_p] = into;
    }
    boundary[best_p].erase(best_q);
    boundary[best_q].clear();
  }
  for (Eigen::Index f = 0; f < labels.size(); ++f) {
    int p = labels(f);
    while (merged_into[p] != p) p = merged_into[p];
    labels(f) = p;
  }
  part_count = renumber_by_first_face(labels);
}

}  // namespace light_transfer::detail
