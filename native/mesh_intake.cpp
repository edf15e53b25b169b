#include "mesh_intake.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Surface_mesh.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "detail/abandonable_call.h"
#include "detail/cancel_flag.h"
#include "parameter_ranges.h"

namespace light_transfer {

namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Polygon = std::array<std::size_t, 3>;

/// Coordinates beyond this are refused: volumes and normals (products of three and of two
/// coordinates) must stay finite, and Embree aborts on rays from infinite or NaN normals.
constexpr double kMaxCoordinate = 1e100;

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
    if (V.row(i).cwiseAbs().maxCoeff() > kMaxCoordinate) {
      std::ostringstream s;
      s << "vertex " << i << " has a coordinate beyond +-1e100 (" << V.row(i).cwiseAbs().maxCoeff()
        << "): products of three coordinates would overflow a double";
      invalid(s.str());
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
std::vector<int> weld(const MatrixX3d& V, double relative_tolerance, double max_tolerance,
                      detail::CancelFlag& cancel) {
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
      if ((i & 4095) == 0) cancel.tick(0.2 * i / n);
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
  // Each cell's vertices as a list through `next` (one vector per cell took 0.5 s to free for
  // 500k vertices at load 13, with no progress call in between).
  std::unordered_map<Cell, int, CellHash> grid;
  grid.reserve(static_cast<std::size_t>(n));
  std::vector<int> next(static_cast<std::size_t>(n), -1);
  const double squared = tolerance * tolerance;
  for (int i = 0; i < n; ++i) {
    if ((i & 4095) == 0) cancel.tick(0.2 * i / n);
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
          for (int j = it->second; j >= 0; j = next[static_cast<std::size_t>(j)]) {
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
      const auto [head, inserted] = grid.emplace(cell, i);
      if (!inserted) {
        next[static_cast<std::size_t>(i)] = head->second;
        head->second = i;
      }
    }
  }
  return representative;
}

/// Reverses every closed connected component of the (manifold, oriented) soup that encloses a
/// negative volume.  Returns the number of components reversed.
int orient_closed_components_outward(const std::vector<Point>& points,
                                     std::vector<Polygon>& polygons, detail::CancelFlag& cancel) {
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
    if ((p & 4095) == 0) cancel.tick(0.8 + 0.15 * static_cast<double>(p) / static_cast<double>(m));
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

/// Connected components of the soup through shared points (CGAL's orientation and its splitting
/// of non-manifold vertices never cross from one to another): a component id per polygon,
/// numbered in order of first polygon; returns the number of components.
int soup_components(std::size_t point_count, const std::vector<Polygon>& polygons,
                    std::vector<int>& component) {
  std::vector<std::size_t> parent(point_count);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  const auto find = [&parent](std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Polygon& p : polygons) {
    const std::size_t a = find(p[0]);
    for (int c = 1; c < 3; ++c) {
      const std::size_t b = find(p[c]);
      if (a != b) parent[b] = a;
    }
  }
  std::vector<int> id(point_count, -1);
  component.resize(polygons.size());
  int count = 0;
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    int& slot = id[find(polygons[f][0])];
    if (slot < 0) slot = count++;
    component[f] = slot;
  }
  return count;
}

/// Marks the components in which some point is not manifold and consistently oriented, i.e.
/// where CGAL's orient_polygon_soup could change anything: around every point, the polygons'
/// outgoing edges (point -> next) are distinct, their incoming edges (prev -> point) are
/// distinct (so every edge has at most two polygons, of opposite windings), and the polygons
/// form one fan (each is followed by the one across its outgoing edge; at most one has no
/// predecessor, and walking the fan from it, or from any one if it is closed, meets them all).
/// A soup passing this is a polygon mesh as CGAL's is_polygon_soup_a_polygon_mesh defines it
/// (triangles of three distinct points), at O(corners log degree) instead of its set of edges.
std::vector<char> dirty_components(std::size_t point_count, const std::vector<Polygon>& polygons,
                                   const std::vector<int>& component, int component_count,
                                   detail::CancelFlag& cancel) {
  // Corners by point (CSR): (next, prev, polygon) of every polygon at the point.
  std::vector<std::size_t> start(point_count + 1, 0);
  for (const Polygon& p : polygons)
    for (int c = 0; c < 3; ++c) ++start[p[c] + 1];
  for (std::size_t v = 0; v < point_count; ++v) start[v + 1] += start[v];
  struct Corner {
    std::size_t next, prev;
    int polygon;
  };
  std::vector<Corner> corners(3 * polygons.size());
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < polygons.size(); ++f)
      for (int c = 0; c < 3; ++c)
        corners[fill[polygons[f][c]]++] = {polygons[f][(c + 1) % 3], polygons[f][(c + 2) % 3],
                                           static_cast<int>(f)};
  }
  std::vector<char> dirty(static_cast<std::size_t>(component_count), 0);
  std::vector<Corner> by_prev;
  std::vector<char> seen;
  for (std::size_t v = 0; v < point_count; ++v) {
    if ((v & 4095) == 0) cancel.tick(0.4 + 0.1 * static_cast<double>(v) / point_count);
    const auto first = corners.begin() + static_cast<std::ptrdiff_t>(start[v]);
    const auto last = corners.begin() + static_cast<std::ptrdiff_t>(start[v + 1]);
    const std::size_t k = start[v + 1] - start[v];
    if (k == 0) continue;
    if (dirty[static_cast<std::size_t>(component[static_cast<std::size_t>(first->polygon)])])
      continue;
    std::sort(first, last, [](const Corner& a, const Corner& b) { return a.next < b.next; });
    by_prev.assign(first, last);
    std::sort(by_prev.begin(), by_prev.end(),
              [](const Corner& a, const Corner& b) { return a.prev < b.prev; });
    bool ok = true;
    for (std::size_t i = 1; i < k && ok; ++i)
      ok = first[static_cast<std::ptrdiff_t>(i)].next !=
               first[static_cast<std::ptrdiff_t>(i - 1)].next &&
           by_prev[i].prev != by_prev[i - 1].prev;
    // The fan: the corner after c is the one whose prev is c.next.
    const auto after = [&](const Corner& c) -> const Corner* {
      const auto it =
          std::lower_bound(by_prev.begin(), by_prev.end(), c.next,
                           [](const Corner& a, std::size_t value) { return a.prev < value; });
      return it != by_prev.end() && it->prev == c.next ? &*it : nullptr;
    };
    const Corner* open_start = nullptr;
    int starts = 0;
    for (auto it = first; it != last && ok; ++it) {
      // A corner with no predecessor: no corner's next is its prev.
      const auto pred = std::lower_bound(
          first, last, it->prev, [](const Corner& a, std::size_t value) { return a.next < value; });
      if (pred == last || pred->next != it->prev) {
        open_start = &*it;
        ok = ++starts <= 1;
      }
    }
    if (ok) {
      std::size_t visited = 0;
      const Corner* c = open_start ? open_start : &*first;
      const int begin = c->polygon;  // (after() points into by_prev, not into corners)
      do {
        ++visited;
        c = after(*c);
      } while (c != nullptr && c->polygon != begin && visited <= k);
      ok = visited == k;
    }
    if (!ok)
      dirty[static_cast<std::size_t>(component[static_cast<std::size_t>(first->polygon)])] = 1;
  }
  return dirty;
}

/// CGAL's orient_polygon_soup on one component (its polygons `faces` of the whole soup), which
/// duplicates the points of non-manifold edges and vertices (appended to `points`) and reverses
/// polygons to agree; the component's polygons are written back in place, in order.  CGAL's
/// orientation and its mesh checks (about 12 CPU-s on a 2M-face component) run on copies as an
/// abandonable call: a cancel returns within a poll of `cancel` at `fraction`.
/// @throws std::runtime_error if the result is still not a mesh CGAL's Surface_mesh accepts.
void orient_component(std::vector<Point>& points, std::vector<Polygon>& polygons,
                      const std::vector<std::size_t>& faces, detail::CancelFlag& cancel,
                      double fraction) {
  std::unordered_map<std::size_t, std::size_t> local;
  std::vector<std::size_t> global;
  std::vector<Point> sub_points;
  std::vector<Polygon> sub;
  sub.reserve(faces.size());
  for (std::size_t f : faces) {
    if ((sub.size() & 4095) == 0) cancel.tick(fraction);
    Polygon q;
    for (int c = 0; c < 3; ++c) {
      const auto [it, inserted] = local.emplace(polygons[f][c], global.size());
      if (inserted) {
        global.push_back(polygons[f][c]);
        sub_points.push_back(points[polygons[f][c]]);
      }
      q[c] = it->second;
    }
    sub.push_back(q);
  }
  using Soup = std::pair<std::vector<Point>, std::vector<Polygon>>;
  auto soup = std::make_shared<Soup>(std::move(sub_points), std::move(sub));
  detail::abandonable_call(cancel, fraction, [soup] {
    auto& [soup_points, soup_polygons] = *soup;
    PMP::orient_polygon_soup(soup_points, soup_polygons);
    if (!PMP::is_polygon_soup_a_polygon_mesh(soup_polygons)) {
      throw std::runtime_error("mesh intake: the repaired soup is still not a manifold mesh");
    }
    CGAL::Surface_mesh<Point> check;
    PMP::polygon_soup_to_polygon_mesh(soup_points, soup_polygons, check);
    if (check.number_of_faces() != soup_polygons.size()) {
      throw std::runtime_error(
          "mesh intake: " + std::to_string(soup_polygons.size() - check.number_of_faces()) +
          " faces were refused by the surface mesh");
    }
    return true;
  });
  const auto& [oriented_points, oriented] = *soup;
  for (std::size_t i = global.size(); i < oriented_points.size(); ++i) {  // split points
    global.push_back(points.size());
    points.push_back(oriented_points[i]);
  }
  for (std::size_t i = 0; i < faces.size(); ++i)
    for (int c = 0; c < 3; ++c) polygons[faces[i]][c] = global[oriented[i][c]];
}

/// Whether a face's corners are collinear up to the rounding of their coordinates: corners
/// exactly collinear in a modeller's axis-aligned mesh stop being so once the mesh is turned, so
/// a turned copy kept faces its original dropped (a Kenney lantern turned 37 degrees: 4 of its
/// 8 such faces), and was then cut into other parts.  A turn moves each coordinate by a few
/// units in the last place of its size, so the face's height over its longest edge is compared
/// with 1e-14 of the coordinates' size, some 45 units in the last place (the intake test's
/// needle, 1e-13 high at size 7, is kept).
bool nearly_collinear(const MatrixX3d& V, const std::array<int, 3>& v) {
  const Eigen::Vector3d a = V.row(v[0]), b = V.row(v[1]), c = V.row(v[2]);
  const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
  const double size = std::max(
      {a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff(), c.cwiseAbs().maxCoeff(), longest});
  const double height = (b - a).cross(c - a).norm() / longest;
  return height <= 1e-14 * size;
}

}  // namespace

IntakeResult intake_mesh(const MatrixX3d& V, const MatrixX3i& F, const IntakeParameters& params,
                         const ProgressCallback& progress) {
  validate(V, F, params);
  detail::CancelFlag cancel(progress, "mesh intake");
  IntakeResult result;

  const std::vector<int> representative = weld(V, params.weld_tolerance, weld_cap(V, F), cancel);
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
  struct KeyHash {
    std::size_t operator()(const std::array<int, 3>& k) const {
      const auto u = [&k](int i) {
        return static_cast<std::uint64_t>(static_cast<std::uint32_t>(k[i]));
      };
      return static_cast<std::size_t>((u(0) * 0x9E3779B97F4A7C15ULL) ^
                                      (u(1) * 0xC2B2AE3D27D4EB4FULL) ^
                                      (u(2) * 0x165667B19E3779F9ULL));
    }
  };
  std::unordered_map<std::array<int, 3>, int, KeyHash> seen;
  seen.reserve(static_cast<std::size_t>(F.rows()));
  std::vector<std::pair<int, int>> repeats;  // (input face, polygon it repeats)
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    if ((f & 4095) == 0)
      cancel.tick(0.2 + 0.2 * static_cast<double>(f) / static_cast<double>(F.rows()));
    std::array<int, 3> v{};
    std::array<Point, 3> p;
    for (int c = 0; c < 3; ++c) {
      v[c] = representative[static_cast<std::size_t>(F(f, c))];
      p[c] = Point(V(v[c], 0), V(v[c], 1), V(v[c], 2));
    }
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2] || CGAL::collinear(p[0], p[1], p[2]) ||
        nearly_collinear(V, v)) {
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
  // Freed now, between two checks: a million nodes take 0.3 s to free at load 12, which a cancel
  // further on would otherwise wait for.
  decltype(seen)().swap(seen);
  cancel.tick(0.4);
  if (polygons.empty()) {
    invalid("no non-degenerate triangle among the " + std::to_string(F.rows()) + " faces");
  }

  // CGAL's merge_duplicate_points_in_polygon_soup and remove_isolated_points_in_polygon_soup
  // would change nothing here (and cost more than the rest of intake): the weld maps equal
  // coordinates to one representative, and only points of kept polygons were added.  CGAL's
  // orient_polygon_soup, which splits non-manifold edges and vertices by duplicating points and
  // makes windings agree, runs only on the connected components that are not already a
  // consistently oriented manifold (a clean soup skips it, and its mesh checks), one component
  // at a time between checks of the stop flag.
  std::vector<int> component;
  const int component_count = soup_components(points.size(), polygons, component);
  cancel.tick(0.4);
  const std::vector<char> dirty =
      dirty_components(points.size(), polygons, component, component_count, cancel);
  const std::size_t points_before = points.size();
  const auto dirty_count = std::count(dirty.begin(), dirty.end(), char{1});
  if (dirty_count > 0) {
    std::vector<std::vector<std::size_t>> faces(static_cast<std::size_t>(component_count));
    for (std::size_t f = 0; f < polygons.size(); ++f)
      if (dirty[static_cast<std::size_t>(component[f])])
        faces[static_cast<std::size_t>(component[f])].push_back(f);
    std::ptrdiff_t done = 0;
    for (int c = 0; c < component_count; ++c) {
      if (!dirty[static_cast<std::size_t>(c)]) continue;
      const double at = 0.5 + 0.3 * static_cast<double>(done++) / static_cast<double>(dirty_count);
      cancel.tick(at);
      orient_component(points, polygons, faces[static_cast<std::size_t>(c)], cancel, at);
    }
  }
  result.split_vertices = static_cast<int>(points.size() - points_before);
  result.flipped_components = orient_closed_components_outward(points, polygons, cancel);
  cancel.tick(0.95);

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
