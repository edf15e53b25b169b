#include "facade_regions.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <boost/pending/disjoint_sets.hpp>
#include <cmath>
#include <stdexcept>

#include "detail/synth_voxel_lookup.h"

namespace light_transfer {

namespace {

void check(const VoxelShell& s, const Vector3d& up, const FacadeRegionParameters& p) {
  const auto n = s.centers.rows();
  if (n == 0) throw std::invalid_argument("facade regions: the shell is empty");
  if (s.normal.rows() != n || s.closest_point.rows() != n || s.ijk.rows() != n)
    throw std::invalid_argument("facade regions: the shell's arrays must have one row per voxel");
  if (!(s.voxel_size > 0.0) || !std::isfinite(s.voxel_size))
    throw std::invalid_argument("facade regions: the shell's voxel size must be > 0");
  if (!up.allFinite() || up.norm() == 0.0)
    throw std::invalid_argument("facade regions: up must be a finite non-zero vector");
  if (!(p.normal_angle_deg > 0.0 && p.normal_angle_deg <= 45.0))
    throw std::invalid_argument("facade regions: normal_angle_deg must be in (0, 45]");
  if (!(p.plane_distance > 0.0 && p.plane_distance <= 2.0))
    throw std::invalid_argument("facade regions: plane_distance must be in (0, 2]");
  if (!(p.roof_cosine > 0.0 && p.roof_cosine < 1.0))
    throw std::invalid_argument("facade regions: roof_cosine must be in (0, 1)");
  if (!(p.planar_tolerance > 0.0 && p.planar_tolerance <= 4.0))
    throw std::invalid_argument("facade regions: planar_tolerance must be in (0, 4]");
  if (!(p.min_share >= 0.0 && p.min_share <= 0.5))
    throw std::invalid_argument("facade regions: min_share must be in [0, 0.5]");
}

}  // namespace

FacadeRegions facade_regions(const VoxelShell& shell, const Vector3d& up_in,
                             const FacadeRegionParameters& params) {
  check(shell, up_in, params);
  const Vector3d up = up_in.normalized();
  const int n = static_cast<int>(shell.centers.rows());
  const double h = shell.voxel_size;
  constexpr double kPi = 3.14159265358979323846;
  const double min_cos = std::cos(params.normal_angle_deg * kPi / 180.0);
  const double plane = params.plane_distance * h;

  // The components of the graph joining 26-neighbours (lattice columns walked pairwise) whose
  // normals agree and whose closest points are coplanar, by union-find (boost::disjoint_sets).
  std::vector<int> rank(static_cast<std::size_t>(n)), parent(static_cast<std::size_t>(n));
  boost::disjoint_sets<int*, int*> sets(rank.data(), parent.data());
  for (int v = 0; v < n; ++v) sets.make_set(v);
  const detail::SynthVoxelLookup lookup(shell);
  lookup.for_each_neighbour_pair([&](int a, int b) {
    if (sets.find_set(a) == sets.find_set(b)) return;  // joined already: the edge adds nothing
    const Vector3d na = shell.normal.row(a).transpose();
    const Vector3d nb = shell.normal.row(b).transpose();
    if (na.dot(nb) < min_cos) return;
    const Vector3d d =
        shell.closest_point.row(b).transpose() - shell.closest_point.row(a).transpose();
    if (std::abs(na.dot(d)) > plane || std::abs(nb.dot(d)) > plane) return;
    sets.union_set(a, b);
  });
  // Numbered in order of their smallest voxel, as boost::connected_components numbers them.
  std::vector<int> component(static_cast<std::size_t>(n)), root_id(static_cast<std::size_t>(n), -1);
  int count = 0;
  for (int v = 0; v < n; ++v) {
    int& id = root_id[static_cast<std::size_t>(sets.find_set(v))];
    if (id < 0) id = count++;
    component[static_cast<std::size_t>(v)] = id;
  }

  // Components in order of their smallest voxel (boost numbers them so already, but keep it
  // explicit: the order must not depend on the graph library's traversal).
  std::vector<int> order(static_cast<std::size_t>(count), -1);
  FacadeRegions out;
  out.voxel_region.resize(n);
  for (int v = 0; v < n; ++v) {
    int& r = order[static_cast<std::size_t>(component[static_cast<std::size_t>(v)])];
    if (r < 0) {
      r = static_cast<int>(out.regions.size());
      out.regions.emplace_back();
    }
    out.voxel_region[v] = r;
    out.regions[static_cast<std::size_t>(r)].voxels.push_back(v);
  }
  for (std::size_t r = 0; r < out.regions.size(); ++r) {
    FacadeRegion& reg = out.regions[r];
    Vector3d sum_n = Vector3d::Zero(), sum_p = Vector3d::Zero();
    for (int v : reg.voxels) {
      sum_n += shell.normal.row(v).transpose();
      sum_p += shell.closest_point.row(v).transpose();
    }
    reg.normal = sum_n.norm() > 0 ? Vector3d(sum_n.normalized()) : Vector3d(up);
    reg.centroid = sum_p / static_cast<double>(reg.voxels.size());
    double worst = 0.0;
    for (int v : reg.voxels)
      worst = std::max(
          worst, std::abs(reg.normal.dot(shell.closest_point.row(v).transpose() - reg.centroid)));
    reg.planar = worst <= params.planar_tolerance * h;
    const double c = reg.normal.dot(up);
    reg.kind = c >= params.roof_cosine    ? FacadeKind::Roof
               : c <= -params.roof_cosine ? FacadeKind::Underside
                                          : FacadeKind::Wall;
    if (reg.planar && static_cast<double>(reg.voxels.size()) >= params.min_share * n &&
        reg.voxels.size() >= 4)
      out.major.push_back(static_cast<int>(r));
  }
  return out;
}

bool is_building(const FacadeRegions& regions, int shell_voxels, int min_regions,
                 double min_coverage) {
  if (shell_voxels <= 0 || static_cast<int>(regions.major.size()) < min_regions) return false;
  long covered = 0;
  bool wall = false;
  for (int r : regions.major) {
    const FacadeRegion& reg = regions.regions[static_cast<std::size_t>(r)];
    covered += static_cast<long>(reg.voxels.size());
    wall = wall || reg.kind == FacadeKind::Wall;
  }
  return wall && static_cast<double>(covered) >= min_coverage * shell_voxels;
}

bool is_upright(const FacadeRegions& regions, const Vector3d& up_in) {
  const Vector3d up = up_in.normalized();
  constexpr double kSin10 = 0.17364817766693033;
  long walls = 0, vertical = 0;
  for (int r : regions.major) {
    const FacadeRegion& reg = regions.regions[static_cast<std::size_t>(r)];
    if (reg.kind != FacadeKind::Wall) continue;
    const auto n = static_cast<long>(reg.voxels.size());
    walls += n;
    if (std::abs(reg.normal.dot(up)) <= kSin10) vertical += n;
  }
  return walls > 0 && vertical >= 0.8 * static_cast<double>(walls);
}

bool axes_on_regions(const FacadeRegions& regions, const Matrix3d& axes) {
  return axes_on_regions(regions, axes, Vector3d(3.0, 2.0, 1.0));
}

bool axes_on_regions(const FacadeRegions& regions, const Matrix3d& axes,
                     const Vector3d& variances) {
  constexpr double kCos10 = 0.98480775301220806, kSin10 = 0.17364817766693033;
  auto tie = [&](int a, int b) {
    return std::abs(variances[a] - variances[b]) <= 0.05 * std::max(variances[a], variances[b]);
  };
  for (int a = 0; a < 3; ++a) {
    const Vector3d axis = axes.col(a).normalized();
    int tied = -1;
    for (int b = 0; b < 3; ++b)
      if (b != a && tied < 0 && tie(a, b)) tied = b;
    const Vector3d across = tied < 0 ? Vector3d::Zero() : axes.col(3 - a - tied).normalized();
    bool on = false;
    for (int r : regions.major) {
      const Vector3d& n = regions.regions[static_cast<std::size_t>(r)].normal;
      on |= tied < 0 ? std::abs(n.dot(axis)) >= kCos10 : std::abs(n.dot(across)) <= kSin10;
    }
    if (!on) return false;
  }
  return true;
}

bool like_proportioned(const Vector3d& example_extent, const Vector3d& target_extent, int up_axis) {
  return like_proportioned(example_extent, target_extent, up_axis, kCopySpread);
}

bool like_proportioned(const Vector3d& example_extent, const Vector3d& target_extent, int up_axis,
                       double copy_spread) {
  if (!(example_extent.allFinite() && target_extent.allFinite() &&
        example_extent.minCoeff() > 0.0 && target_extent.minCoeff() > 0.0))
    throw std::invalid_argument("facade regions: extents must be finite and > 0");
  if (up_axis < 0 || up_axis > 2)
    throw std::invalid_argument("facade regions: up_axis must be 0, 1 or 2");
  if (!(copy_spread >= 1.0))
    throw std::invalid_argument("facade regions: copy_spread must be >= 1");
  const Vector3d ratio = target_extent.cwiseQuotient(example_extent);
  const double spread = ratio.maxCoeff() / ratio.minCoeff();
  if (spread <= copy_spread) return true;
  if (spread > kLikeProportions) return false;
  // +1: clearly longer along up than along both others, -1: clearly shorter, 0: neither.
  auto clear = [&](const Vector3d& e) {
    bool longer = true, shorter = true;
    for (int b = 0; b < 3; ++b) {
      if (b == up_axis) continue;
      longer = longer && e[up_axis] >= kClearAxis * e[b];
      shorter = shorter && kClearAxis * e[up_axis] <= e[b];
    }
    return longer ? 1 : shorter ? -1 : 0;
  };
  const int c = clear(example_extent);
  return c != 0 && c == clear(target_extent);
}

double end_width_ratio(const VoxelShell& shell, const Vector3d& axis) {
  if (shell.closest_point.rows() == 0)
    throw std::invalid_argument("facade regions: the shell is empty");
  if (!axis.allFinite() || !(axis.norm() > 0.0))
    throw std::invalid_argument("facade regions: the axis must be finite and non-zero");
  const Vector3d a = axis.normalized();
  const Eigen::VectorXd along = shell.closest_point * a;
  const double lo = along.minCoeff(), hi = along.maxCoeff();
  const double slab = kEndSlab * (hi - lo);
  auto rms = [&](bool top) {
    Vector3d c = Vector3d::Zero();
    int n = 0;
    for (Eigen::Index v = 0; v < along.size(); ++v)
      if (top ? along[v] >= hi - slab : along[v] <= lo + slab) {
        c += shell.closest_point.row(v).transpose();
        ++n;
      }
    c /= std::max(n, 1);
    double sum = 0.0;
    for (Eigen::Index v = 0; v < along.size(); ++v)
      if (top ? along[v] >= hi - slab : along[v] <= lo + slab) {
        Vector3d d = shell.closest_point.row(v).transpose() - c;
        d -= d.dot(a) * a;
        sum += d.squaredNorm();
      }
    return std::sqrt(sum / std::max(n, 1));
  };
  const double top = rms(true), base = rms(false);
  if (!(top > 0.0) || !(base > 0.0)) return 1.0;
  return top / base;
}

}  // namespace light_transfer
