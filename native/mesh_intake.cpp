#include "mesh_intake.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "parameter_ranges.h"

namespace light_transfer {

namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Polygon = std::array<std::size_t, 3>;

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument("mesh intake: " + what);
}

void validate(const MatrixX3d& V, const MatrixX3i& F, const IntakeParameters& params) {
  check_parameter("mesh intake", "weld_tolerance", params.weld_tolerance);
  if (V.rows() == 0) invalid("the mesh has no vertices");
  if (F.rows() == 0) invalid("the mesh has no faces");
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    if (!V.row(i).allFinite()) {
      invalid("vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or infinity)");
    }
  }
  const auto n = static_cast<int>(V.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int v = F(f, c);
      if (v < 0 || v >= n) {
        invalid("face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                ", out of range [0, " + std::to_string(n) + ")");
      }
    }
  }
}

/// A hundredth of the median edge length of the faces: the weld tolerance never reaches it, so
/// that one stray vertex far away (a diagonal of 1e12 for a part 1 across) does not weld every
/// vertex of the part into one and leave "no non-degenerate triangle".
double weld_cap(const MatrixX3d& V, const MatrixX3i& F) {
  std::vector<double> lengths;
  lengths.reserve(static_cast<std::size_t>(3 * F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const double l = (V.row(F(f, c)) - V.row(F(f, (c + 1) % 3))).norm();
      if (l > 0.0) lengths.push_back(l);
    }
  if (lengths.empty()) return 0.0;
  auto middle = lengths.begin() + static_cast<std::ptrdiff_t>(lengths.size() / 2);
  std::nth_element(lengths.begin(), middle, lengths.end());
  return 0.01 * *middle;
}

/// Maps every vertex to its representative: the first vertex (in index order) within tolerance
/// (relative_tolerance x the bounding-box diagonal, at most max_tolerance).
/// A hash grid of cell size = tolerance finds the candidates in the 27 neighbouring cells.
std::vector<int> weld(const MatrixX3d& V, double relative_tolerance, double max_tolerance) {
  const Eigen::RowVector3d lo = V.colwise().minCoeff();
  const Eigen::RowVector3d hi = V.colwise().maxCoeff();
  const double diagonal = (hi - lo).norm();
  const double tolerance = std::min(relative_tolerance * diagonal, max_tolerance);
  const auto n = static_cast<int>(V.rows());
  std::vector<int> representative(n);

  // Exact welding when the tolerance is too small for a grid (or zero).
  if (!(tolerance > 0.0) || diagonal / tolerance > 1e15) {
    std::map<std::array<double, 3>, int> seen;
    for (int i = 0; i < n; ++i) {
      const auto [it, inserted] = seen.emplace(std::array<double, 3>{V(i, 0), V(i, 1), V(i, 2)}, i);
      representative[i] = it->second;
    }
    return representative;
  }

  using Cell = std::array<std::int64_t, 3>;
  struct CellHash {
    std::size_t operator()(const Cell& c) const {
      // Unsigned: cells reach 1e15 (tolerance 1e-15 of the diagonal), the products overflow.
      const auto u = [&c](int i) { return static_cast<std::uint64_t>(c[i]); };
      return static_cast<std::size_t>(u(0) * 73856093ULL ^ u(1) * 19349663ULL ^ u(2) * 83492791ULL);
    }
  };
  std::unordered_map<Cell, std::vector<int>, CellHash> grid;
  grid.reserve(static_cast<std::size_t>(n));
  const double squared = tolerance * tolerance;
  for (int i = 0; i < n; ++i) {
    Cell cell;
    for (int c = 0; c < 3; ++c) {
      cell[c] = static_cast<std::int64_t>(std::floor((V(i, c) - lo(c)) / tolerance));
    }
    int found = -1;
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find({cell[0] + dx, cell[1] + dy, cell[2] + dz});
          if (it == grid.end()) continue;
          for (int j : it->second) {
            if ((V.row(i) - V.row(j)).squaredNorm() <= squared && (found < 0 || j < found)) {
              found = j;
            }
          }
        }
      }
    }
    if (found >= 0) {
      representative[i] = found;
    } else {
      representative[i] = i;
      grid[cell].push_back(i);
    }
  }
  return representative;
}

/// Reverses every closed connected component of the (manifold, oriented) soup that encloses a
/// negative volume.  Returns the number of components reversed.
int orient_closed_components_outward(const std::vector<Point>& points,
                                     std::vector<Polygon>& polygons) {
  const std::size_t m = polygons.size();
  std::vector<std::size_t> parent(m);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  const auto find = [&parent](std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  // Undirected edge -> (first polygon, count).
  std::unordered_map<std::uint64_t, std::pair<std::size_t, int>> edges;
  edges.reserve(3 * m);
  for (std::size_t p = 0; p < m; ++p) {
    for (int c = 0; c < 3; ++c) {
      std::uint64_t a = polygons[p][c], b = polygons[p][(c + 1) % 3];
      if (a > b) std::swap(a, b);
      const auto [it, inserted] = edges.emplace((a << 32) | b, std::make_pair(p, 1));
      if (!inserted) {
        ++it->second.second;
        parent[find(p)] = find(it->second.first);
      }
    }
  }
  std::vector<char> open(m, 0);
  for (const auto& [key, entry] : edges) {
    if (entry.second != 2) open[find(entry.first)] = 1;
  }
  std::vector<double> volume(m, 0.0);
  for (std::size_t p = 0; p < m; ++p) {
    const Point& a = points[polygons[p][0]];
    const Point& b = points[polygons[p][1]];
    const Point& c = points[polygons[p][2]];
    volume[find(p)] += CGAL::scalar_product(
        a - CGAL::ORIGIN, CGAL::cross_product(b - CGAL::ORIGIN, c - CGAL::ORIGIN));
  }
  int flipped = 0;
  std::vector<char> flip(m, 0);
  for (std::size_t p = 0; p < m; ++p) {
    if (find(p) == p && !open[p] && volume[p] < 0.0) {
      flip[p] = 1;
      ++flipped;
    }
  }
  for (std::size_t p = 0; p < m; ++p) {
    if (flip[find(p)]) std::swap(polygons[p][1], polygons[p][2]);
  }
  return flipped;
}

}  // namespace

IntakeResult intake_mesh(const MatrixX3d& V, const MatrixX3i& F, const IntakeParameters& params) {
  validate(V, F, params);
  IntakeResult result;

  const std::vector<int> representative = weld(V, params.weld_tolerance, weld_cap(V, F));
  for (std::size_t i = 0; i < representative.size(); ++i) {
    if (representative[i] != static_cast<int>(i)) ++result.welded_vertices;
  }

  // Compact the welded vertices that a kept face uses; drop degenerate faces.
  std::vector<std::size_t> compact(static_cast<std::size_t>(V.rows()), SIZE_MAX);
  std::vector<Point> points;
  std::vector<Polygon> polygons;
  std::vector<int> polygon_to_input;
  result.input_to_face = VectorXi::Constant(F.rows(), -1);
  // Repeated faces (same welded vertices, same winding; rotated so the smallest index is first).
  std::map<std::array<int, 3>, int> seen;
  std::vector<std::pair<int, int>> repeats;  // (input face, polygon it repeats)
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    std::array<int, 3> v{};
    std::array<Point, 3> p;
    for (int c = 0; c < 3; ++c) {
      v[c] = representative[static_cast<std::size_t>(F(f, c))];
      p[c] = Point(V(v[c], 0), V(v[c], 1), V(v[c], 2));
    }
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2] || CGAL::collinear(p[0], p[1], p[2])) {
      ++result.dropped_degenerate;
      continue;
    }
    const int first = static_cast<int>(std::min_element(v.begin(), v.end()) - v.begin());
    const std::array<int, 3> key{v[first], v[(first + 1) % 3], v[(first + 2) % 3]};
    if (const auto [it, inserted] = seen.emplace(key, static_cast<int>(polygons.size()));
        !inserted) {
      repeats.emplace_back(static_cast<int>(f), it->second);
      ++result.merged_duplicates;
      continue;
    }
    Polygon polygon;
    for (int c = 0; c < 3; ++c) {
      auto& slot = compact[static_cast<std::size_t>(v[c])];
      if (slot == SIZE_MAX) {
        slot = points.size();
        points.push_back(p[c]);
      }
      polygon[c] = slot;
    }
    polygons.push_back(polygon);
    polygon_to_input.push_back(static_cast<int>(f));
  }
  if (polygons.empty()) {
    invalid("no non-degenerate triangle among the " + std::to_string(F.rows()) + " faces");
  }

  // CGAL's soup repair steps that keep every polygon (indices only change), then orientation,
  // which splits non-manifold edges and vertices by duplicating points.
  PMP::merge_duplicate_points_in_polygon_soup(points, polygons);
  PMP::remove_isolated_points_in_polygon_soup(points, polygons);
  const std::size_t points_before = points.size();
  PMP::orient_polygon_soup(points, polygons);
  result.split_vertices = static_cast<int>(points.size() - points_before);
  result.flipped_components = orient_closed_components_outward(points, polygons);

  if (!PMP::is_polygon_soup_a_polygon_mesh(polygons)) {
    throw std::runtime_error("mesh intake: the repaired soup is still not a manifold mesh");
  }
  {
    CGAL::Surface_mesh<Point> check;
    PMP::polygon_soup_to_polygon_mesh(points, polygons, check);
    if (check.number_of_faces() != polygons.size()) {
      throw std::runtime_error(
          "mesh intake: " + std::to_string(polygons.size() - check.number_of_faces()) +
          " faces were refused by the surface mesh");
    }
  }

  result.mesh.V.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    result.mesh.V.row(row) << points[i].x(), points[i].y(), points[i].z();
  }
  const auto m = static_cast<Eigen::Index>(polygons.size());
  result.mesh.F.resize(m, 3);
  result.face_to_input.resize(m);
  for (Eigen::Index f = 0; f < m; ++f) {
    for (int c = 0; c < 3; ++c) {
      result.mesh.F(f, c) = static_cast<int>(polygons[static_cast<std::size_t>(f)][c]);
    }
    result.face_to_input(f) = polygon_to_input[static_cast<std::size_t>(f)];
    result.input_to_face(result.face_to_input(f)) = static_cast<int>(f);
  }
  for (const auto& [input, polygon] : repeats)  // polygons keep their order through the repair
    result.input_to_face(input) = polygon;
  return result;
}

}  // namespace light_transfer
