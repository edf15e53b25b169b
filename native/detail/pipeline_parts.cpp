#include "detail/pipeline_parts.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "detail/match_point_stats.h"

namespace light_transfer::detail {

std::vector<TriangleMesh> split_parts(const TriangleMesh& mesh, const VectorXi& labels, int count,
                                      std::vector<std::vector<int>>* faces) {
  std::vector<std::vector<int>> by_part(count);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const int l = labels[f];
    if (l >= 0 && l < count) by_part[l].push_back(static_cast<int>(f));
  }
  std::vector<TriangleMesh> parts(count);
  std::vector<int> remap(mesh.V.rows(), -1);
  for (int p = 0; p < count; ++p) {
    std::vector<int> used;
    TriangleMesh& part = parts[p];
    part.F.resize(static_cast<Eigen::Index>(by_part[p].size()), 3);
    for (std::size_t i = 0; i < by_part[p].size(); ++i) {
      for (int c = 0; c < 3; ++c) {
        const int v = mesh.F(by_part[p][i], c);
        if (remap[v] < 0) {
          remap[v] = static_cast<int>(used.size());
          used.push_back(v);
        }
        part.F(static_cast<Eigen::Index>(i), c) = remap[v];
      }
    }
    part.V.resize(static_cast<Eigen::Index>(used.size()), 3);
    for (std::size_t i = 0; i < used.size(); ++i) {
      part.V.row(static_cast<Eigen::Index>(i)) = mesh.V.row(used[i]);
      remap[used[i]] = -1;
    }
  }
  if (faces) *faces = std::move(by_part);
  return parts;
}

PartFigures part_figures(const MatrixX3d& positions, double area) {
  PartFigures out;
  out.light_count = static_cast<int>(positions.rows());
  out.area = area;
  out.density = area > 0.0 ? out.light_count / area : 0.0;
  if (out.light_count >= 2) {
    std::vector<double> edges;
    for (const auto& [a, b] : euclidean_mst(positions))
      edges.push_back((positions.row(a) - positions.row(b)).norm());
    out.median_mst_edge = median(edges);
    const VectorXd nn = nearest_neighbour_distances(positions);
    out.median_nn_distance = median(std::vector<double>(nn.data(), nn.data() + nn.size()));
  }
  return out;
}

Lights select_lights(const Lights& all, const std::vector<int>& rows) {
  Lights out;
  const auto n = static_cast<Eigen::Index>(rows.size());
  out.positions.resize(n, 3);
  out.colors.resize(n, 3);
  out.energies.resize(n);
  out.radii.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    out.positions.row(i) = all.positions.row(rows[i]);
    out.colors.row(i) = all.colors.row(rows[i]);
    out.energies[i] = all.energies[rows[i]];
    out.radii[i] = all.radii[rows[i]];
  }
  return out;
}

void VoxelBudget::acquire(std::int64_t n) {
  std::unique_lock<std::mutex> lock(mutex_);
  freed_.wait(lock, [&] { return held_ == 0 || held_ + n <= total_; });
  held_ += n;
  peak_ = std::max(peak_, held_);
}

void VoxelBudget::release(std::int64_t n) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    held_ -= n;
  }
  freed_.notify_all();
}

std::int64_t VoxelBudget::peak() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return peak_;
}

std::int64_t estimate_shell_voxels(double area, double h) {
  if (!(h > 0.0) || !std::isfinite(area)) return 0;
  return static_cast<std::int64_t>(std::ceil(1.3 * std::sqrt(3.0) * area / (h * h))) + 27;
}

double mesh_area(const TriangleMesh& mesh) {
  double a = 0.0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Vector3d p = mesh.V.row(mesh.F(f, 0)).transpose();
    const Vector3d q = mesh.V.row(mesh.F(f, 1)).transpose();
    const Vector3d r = mesh.V.row(mesh.F(f, 2)).transpose();
    a += 0.5 * (q - p).cross(r - p).norm();
  }
  return a;
}

}  // namespace light_transfer::detail
