// Hand-built voxel shells, frames and window lights for the synthesis tests (no voxelizer needed).
#pragma once

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "lights.h"
#include "pca_frame.h"
#include "types.h"
#include "voxel_shell.h"

namespace light_transfer::synth_test {

/// closest(p, &closest_point, &normal) for a surface.
using ClosestFn = std::function<void(const Vector3d&, Vector3d&, Vector3d&)>;

/// Shell voxels (centre = ijk * h) within h sqrt(3) / 2 of the surface inside [lo, hi].
inline VoxelShell shell_of(const ClosestFn& closest, const Vector3d& lo, const Vector3d& hi,
                           double h) {
  std::vector<Eigen::Vector3i> ijk;
  std::vector<Vector3d> cp, nr;
  const Eigen::Vector3i a = (lo / h).array().floor().cast<int>() - 1;
  const Eigen::Vector3i b = (hi / h).array().ceil().cast<int>() + 1;
  for (int i = a.x(); i <= b.x(); ++i)
    for (int j = a.y(); j <= b.y(); ++j)
      for (int k = a.z(); k <= b.z(); ++k) {
        const Vector3d p = Vector3d(i, j, k) * h;
        Vector3d c, n;
        closest(p, c, n);
        if ((p - c).norm() <= h * std::sqrt(3.0) / 2) {
          ijk.emplace_back(i, j, k);
          cp.push_back(c);
          nr.push_back(n);
        }
      }
  VoxelShell s;
  s.voxel_size = h;
  const int n = static_cast<int>(ijk.size());
  s.ijk.resize(n, 3);
  s.centers.resize(n, 3);
  s.closest_point.resize(n, 3);
  s.normal.resize(n, 3);
  s.closest_face = VectorXi::Zero(n);
  for (int q = 0; q < n; ++q) {
    s.ijk.row(q) = ijk[q].transpose();
    s.centers.row(q) = (ijk[q].cast<double>() * h).transpose();
    s.closest_point.row(q) = cp[q].transpose();
    s.normal.row(q) = nr[q].transpose();
  }
  return s;
}

/// The closed surface of the box [lo, hi] (walls, roof and floor).
inline VoxelShell box_shell(const Vector3d& lo, const Vector3d& hi, double h) {
  return shell_of(
      [&](const Vector3d& p, Vector3d& c, Vector3d& n) {
        const Vector3d q = p.cwiseMax(lo).cwiseMin(hi);
        if (q != p) {  // outside: clamp, normal along the largest excess
          c = q;
          Eigen::Index ax;
          (p - q).cwiseAbs().maxCoeff(&ax);
          n = Vector3d::Zero();
          n[ax] = (p - q)[ax] > 0 ? 1 : -1;
          return;
        }
        double best = 1e300;
        for (int ax = 0; ax < 3; ++ax)
          for (int side = 0; side < 2; ++side) {
            const double d = side ? hi[ax] - p[ax] : p[ax] - lo[ax];
            if (d < best) {
              best = d;
              c = p;
              c[ax] = side ? hi[ax] : lo[ax];
              n = Vector3d::Zero();
              n[ax] = side ? 1 : -1;
            }
          }
      },
      lo, hi, h);
}

/// The rectangle [0, w] x [0, l] in the plane z = 0.
inline VoxelShell plate_shell(double w, double l, double h) {
  return shell_of(
      [&](const Vector3d& p, Vector3d& c, Vector3d& n) {
        c = Vector3d(std::clamp(p.x(), 0.0, w), std::clamp(p.y(), 0.0, l), 0.0);
        n = Vector3d::UnitZ();
      },
      Vector3d(0, 0, 0), Vector3d(w, l, 0), h);
}

/// The open tube of radius r around the z axis, z in [0, height].
inline VoxelShell tube_shell(double r, double height, double h) {
  return shell_of(
      [&](const Vector3d& p, Vector3d& c, Vector3d& n) {
        Eigen::Vector2d xy(p.x(), p.y());
        if (xy.norm() < 1e-12) xy = Eigen::Vector2d(1, 0);
        xy.normalize();
        c = Vector3d(r * xy.x(), r * xy.y(), std::clamp(p.z(), 0.0, height));
        n = Vector3d(xy.x(), xy.y(), 0);
      },
      Vector3d(-r, -r, 0), Vector3d(r, r, height), h);
}

/// PCA frame of the shell voxel centres; each axis signed so its largest component is positive
/// (stands in for pca_frame / align_frame on axis-aligned test shapes).
inline PartFrame frame_of(const VoxelShell& s) {
  PartFrame f;
  f.centroid = s.centers.colwise().mean().transpose();
  const MatrixX3d d = s.centers.rowwise() - f.centroid.transpose();
  const Matrix3d cov = d.transpose() * d / double(s.centers.rows());
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(cov);
  for (int q = 0; q < 3; ++q) {
    Vector3d ax = es.eigenvectors().col(2 - q);
    Eigen::Index m;
    ax.cwiseAbs().maxCoeff(&m);
    if (ax[m] < 0) ax = -ax;
    f.axes.col(q) = ax;
    f.variances[q] = es.eigenvalues()[2 - q];
  }
  if (f.axes.determinant() < 0) f.axes.col(2) = -f.axes.col(2);
  const MatrixX3d local = d * f.axes;
  f.lo = local.colwise().minCoeff().transpose();
  f.hi = local.colwise().maxCoeff().transpose();
  return f;
}

/// Window lights on the four walls of the box [0, w] x [0, d] x [0, height]: a grid with
/// `spacing` between windows and half a spacing from every edge, `offset` outside the wall.
inline MatrixX3d window_lights(double w, double d, double height, double spacing,
                               double offset = 0.1) {
  std::vector<Vector3d> out;
  const int floors = static_cast<int>(std::floor(height / spacing + 1e-9));
  auto wall = [&](double len, const std::function<Vector3d(double, double)>& at) {
    const int cols = static_cast<int>(std::floor(len / spacing + 1e-9));
    for (int f = 0; f < floors; ++f)
      for (int c = 0; c < cols; ++c) out.push_back(at((c + 0.5) * spacing, (f + 0.5) * spacing));
  };
  wall(w, [&](double a, double z) { return Vector3d(a, -offset, z); });
  wall(d, [&](double a, double z) { return Vector3d(w + offset, a, z); });
  wall(w, [&](double a, double z) { return Vector3d(w - a, d + offset, z); });
  wall(d, [&](double a, double z) { return Vector3d(-offset, d - a, z); });
  MatrixX3d m(out.size(), 3);
  for (std::size_t q = 0; q < out.size(); ++q) m.row(q) = out[q].transpose();
  return m;
}

/// Example lights matched one-to-one (greedy by distance) to placements within `radius`.
inline int matched_within(const MatrixX3d& expected, const MatrixX3d& got, double radius) {
  struct Pair {
    double d;
    int a, b;
  };
  std::vector<Pair> pairs;
  for (int a = 0; a < expected.rows(); ++a)
    for (int b = 0; b < got.rows(); ++b) {
      const double d = (expected.row(a) - got.row(b)).norm();
      if (d <= radius) pairs.push_back({d, a, b});
    }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) {
    return x.d < y.d || (x.d == y.d && (x.a < y.a || (x.a == y.a && x.b < y.b)));
  });
  std::vector<char> ua(expected.rows(), 0), ub(got.rows(), 0);
  int n = 0;
  for (const Pair& p : pairs)
    if (!ua[p.a] && !ub[p.b]) {
      ua[p.a] = ub[p.b] = 1;
      ++n;
    }
  return n;
}

/// A closed, outward-wound triangle soup of stacked blocks: cell (i, j) of `floors` (outer index
/// j along y, inner i along x) is a column [i cell, (i + 1) cell] x [j cell, (j + 1) cell] x
/// [0, floors[j][i] floor_height]; only faces between a block and air are emitted, so an L, a U
/// or a setback is one closed surface.
inline TriangleMesh stepped_block(const std::vector<std::vector<int>>& floors, double cell,
                                  double floor_height) {
  const int ny = static_cast<int>(floors.size());
  const int nx = ny ? static_cast<int>(floors[0].size()) : 0;
  auto occupied = [&](int i, int j, int k) {
    return i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < floors[j][i];
  };
  const Vector3d size(cell, cell, floor_height);
  std::vector<Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      for (int k = 0; k < floors[j][i]; ++k)
        for (int a = 0; a < 3; ++a)
          for (int s = -1; s <= 1; s += 2) {
            Eigen::Vector3i q(i, j, k);
            q[a] += s;
            if (occupied(q.x(), q.y(), q.z())) continue;
            const int b = (a + 1) % 3, c = (a + 2) % 3;
            Vector3d base(i, j, k);
            if (s > 0) base[a] += 1;
            const Vector3d eb = Vector3d::Unit(b), ec = Vector3d::Unit(c);
            const int o = static_cast<int>(v.size());
            for (const Vector3d& p :
                 {base, Vector3d(base + eb), Vector3d(base + eb + ec), Vector3d(base + ec)})
              v.push_back(p.cwiseProduct(size));
            if (s > 0) {
              f.emplace_back(o, o + 1, o + 2);
              f.emplace_back(o, o + 2, o + 3);
            } else {
              f.emplace_back(o, o + 2, o + 1);
              f.emplace_back(o, o + 3, o + 2);
            }
          }
  TriangleMesh m;
  m.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t q = 0; q < v.size(); ++q) m.V.row(static_cast<Eigen::Index>(q)) = v[q];
  for (std::size_t q = 0; q < f.size(); ++q) m.F.row(static_cast<Eigen::Index>(q)) = f[q];
  return m;
}

/// A closed gable house: walls [0, w] x [0, d] x [0, eaves], a roof of two slopes meeting in a
/// ridge along x at height `ridge` over y = d / 2 (gables on the x = 0 and x = w walls).
inline TriangleMesh gable_house(double w, double d, double eaves, double ridge) {
  TriangleMesh m;
  m.V.resize(10, 3);
  m.V << 0, 0, 0, w, 0, 0, w, d, 0, 0, d, 0,               // floor corners 0-3
      0, 0, eaves, w, 0, eaves, w, d, eaves, 0, d, eaves,  // eaves corners 4-7
      0, d / 2, ridge, w, d / 2, ridge;                    // ridge 8-9
  const Vector3d centre(w / 2, d / 2, eaves / 2);
  std::vector<std::vector<int>> polygons = {{0, 1, 2, 3},    {0, 1, 5, 4},    {3, 2, 6, 7},
                                            {1, 2, 6, 9, 5}, {0, 3, 7, 8, 4}, {4, 5, 9, 8},
                                            {7, 6, 9, 8}};
  std::vector<Eigen::Vector3i> f;
  for (const std::vector<int>& poly : polygons)
    for (std::size_t q = 1; q + 1 < poly.size(); ++q) {
      Eigen::Vector3i t(poly[0], poly[q], poly[q + 1]);
      const Vector3d a = m.V.row(t[0]), b = m.V.row(t[1]), c = m.V.row(t[2]);
      if ((b - a).cross(c - a).dot((a + b + c) / 3 - centre) < 0) std::swap(t[1], t[2]);
      f.push_back(t);
    }
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t q = 0; q < f.size(); ++q) m.F.row(static_cast<Eigen::Index>(q)) = f[q];
  return m;
}

}  // namespace light_transfer::synth_test
