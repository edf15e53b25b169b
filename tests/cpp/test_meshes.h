// Small meshes shared by the C++ tests: boxes, joins, and the meshes of tests/data.
#pragma once

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "lights.h"
#include "mesh_io.h"
#include "types.h"

namespace light_transfer::test {

/// Lights at `p`: white, 10 W, radius 0.1 (the tests that only need positions).
inline Lights white_lights(const MatrixX3d& p) {
  const auto k = p.rows();
  return {p, MatrixX3d::Ones(k, 3), VectorXd::Constant(k, 10.0), VectorXd::Constant(k, 0.1)};
}

/// Closed box [lo, hi] with outward normals (12 triangles), or inward ones when `inward`.
inline TriangleMesh box(const Vector3d& lo, const Vector3d& hi, bool inward = false) {
  TriangleMesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.V.row(i) << ((i & 1) ? hi.x() : lo.x()), ((i & 2) ? hi.y() : lo.y()),
        ((i & 4) ? hi.z() : lo.z());
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6,
      1, 3, 5, 3, 7, 5;
  if (inward) m.F.col(1).swap(m.F.col(2));
  return m;
}

/// Two meshes as one.
inline TriangleMesh join(const TriangleMesh& a, const TriangleMesh& b) {
  TriangleMesh m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, b.V;
  m.F.resize(a.F.rows() + b.F.rows(), 3);
  m.F << a.F, (b.F.array() + static_cast<int>(a.V.rows())).matrix();
  return m;
}

/// A mesh of tests/data (CC0 copies of ../shared/data, same relative paths), triangulated by
/// the project's reader.
inline TriangleMesh shared_mesh(const std::string& relative) {
  return read_mesh_file(std::string(LIGHT_TRANSFER_SHARED_DATA) + "/" + relative).mesh;
}

/// The research-only data folder (the Princeton benchmark is never copied into the project):
/// $LIGHT_TRANSFER_DATA, else ../shared/data beside the clone, else "" (the test is left out).
/// A set LIGHT_TRANSFER_DATA is returned even when it is wrong, so that CI fails loudly.
inline std::string research_data_dir() {
  if (const char* env = std::getenv("LIGHT_TRANSFER_DATA"); env && *env) return env;
  const std::filesystem::path beside(LIGHT_TRANSFER_RESEARCH_DATA_BESIDE);
  return std::filesystem::is_directory(beside / "princeton_segbench") ? beside.string() : "";
}

/// A UV sphere of about 2 n^2 faces, outward, its radius radius(polar angle, azimuth) (a
/// bumpy one gives the SDF several clusters).
template <class Radius>
TriangleMesh uv_sphere(int n, Radius radius) {
  TriangleMesh m;
  const int cols = 2 * n;
  m.V.resize(2 + (n - 1) * cols, 3);
  m.V.row(0) << 0, 0, radius(0.0, 0.0);
  for (int i = 1; i < n; ++i)
    for (int j = 0; j < cols; ++j) {
      const double t = M_PI * i / n, p = 2 * M_PI * j / cols, r = radius(t, p);
      m.V.row(1 + (i - 1) * cols + j) << r * std::sin(t) * std::cos(p),
          r * std::sin(t) * std::sin(p), r * std::cos(t);
    }
  const int south = static_cast<int>(m.V.rows()) - 1;
  m.V.row(south) << 0, 0, -radius(M_PI, 0.0);
  std::vector<Eigen::Vector3i> f;
  for (int j = 0; j < cols; ++j) f.emplace_back(0, 1 + j, 1 + (j + 1) % cols);
  for (int i = 0; i + 2 < n; ++i)
    for (int j = 0; j < cols; ++j) {
      const int a = 1 + i * cols + j, b = 1 + i * cols + (j + 1) % cols;
      f.emplace_back(a, a + cols, b);
      f.emplace_back(b, a + cols, b + cols);
    }
  const int last = 1 + (n - 2) * cols;
  for (int j = 0; j < cols; ++j) f.emplace_back(last + j, south, last + (j + 1) % cols);
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = f[i];
  return m;
}

}  // namespace light_transfer::test
