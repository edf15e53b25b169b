// Inputs whose size or shape made a stage quadratic: a vertex shared by 10^5 faces (the
// Surface_mesh build), needle triangles (the SDF rays), 200k lights (the MST and the classifier).
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/cgal_surface_mesh.h"
#include "detail/match_point_stats.h"
#include "detail/point_neighbours.h"
#include "detail/sdf_rays.h"
#include "layout_classifier.h"
#include "mesh_intake.h"
#include "mesh_io.h"
#include "run_budgets.h"
#include "sdf_segmentation.h"
#include "test_meshes.h"

namespace lt = light_transfer;

namespace {

using Mesh = lt::detail::CgalSurfaceMesh;
constexpr double kPi = 3.14159265358979323846;

/// CGAL's own build (Euler::add_face per face), the reference for ours.
Mesh cgal_build(const lt::MatrixX3d& V, const lt::MatrixX3i& F) {
  std::vector<lt::detail::CgalPoint> points;
  for (Eigen::Index i = 0; i < V.rows(); ++i) points.emplace_back(V(i, 0), V(i, 1), V(i, 2));
  std::vector<std::array<std::size_t, 3>> polygons;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    polygons.push_back({static_cast<std::size_t>(F(f, 0)), static_cast<std::size_t>(F(f, 1)),
                        static_cast<std::size_t>(F(f, 2))});
  Mesh mesh;
  CGAL::Polygon_mesh_processing::polygon_soup_to_polygon_mesh(points, polygons, mesh);
  return mesh;
}

void expect_same_mesh(const lt::MatrixX3d& V, const lt::MatrixX3i& F) {
  const Mesh ours = lt::detail::to_surface_mesh(V, F, "test");
  const Mesh theirs = cgal_build(V, F);
  ASSERT_TRUE(ours.is_valid(false));
  ASSERT_EQ(ours.number_of_vertices(), theirs.number_of_vertices());
  ASSERT_EQ(ours.number_of_halfedges(), theirs.number_of_halfedges());
  ASSERT_EQ(ours.number_of_faces(), theirs.number_of_faces());
  for (auto f : ours.faces()) ASSERT_EQ(ours.halfedge(f), theirs.halfedge(f));
  for (auto h : ours.halfedges()) {
    ASSERT_EQ(ours.target(h), theirs.target(h));
    ASSERT_EQ(ours.face(h), theirs.face(h));
    ASSERT_EQ(ours.next(h), theirs.next(h));
  }
  for (auto v : ours.vertices()) {
    ASSERT_EQ(ours.is_border(v), theirs.is_border(v));
    if (ours.is_border(v)) ASSERT_EQ(ours.halfedge(v), theirs.halfedge(v));
  }
}

/// One polygon of n corners on the unit circle (z = height(i)), fanned around corner 0 as the
/// readers fan it: n - 2 needle triangles meeting at one vertex.
lt::TriangleMesh fanned_polygon(int n, double wave = 0.0) {
  lt::TriangleMesh m;
  m.V.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * kPi * i / n;
    m.V.row(i) << std::cos(a), std::sin(a), wave * ((i % 2) ? 1.0 : -1.0);
  }
  m.F.resize(n - 2, 3);
  for (int i = 0; i < n - 2; ++i) m.F.row(i) << 0, i + 1, i + 2;
  return m;
}

/// A closed cone of n sides: the apex and the base's centre are each shared by n faces.
lt::TriangleMesh cone(int n) {
  lt::TriangleMesh m;
  m.V.resize(n + 2, 3);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * kPi * i / n;
    m.V.row(i) << std::cos(a), std::sin(a), 0.0;
  }
  m.V.row(n) << 0, 0, 2;
  m.V.row(n + 1) << 0, 0, 0;
  m.F.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    m.F.row(i) << i, (i + 1) % n, n;
    m.F.row(n + i) << (i + 1) % n, i, n + 1;
  }
  return m;
}

std::vector<unsigned> all_faces(const lt::MatrixX3i& F) {
  std::vector<unsigned> faces(static_cast<std::size_t>(F.rows()));
  for (std::size_t f = 0; f < faces.size(); ++f) faces[f] = static_cast<unsigned>(f);
  return faces;
}

}  // namespace

TEST(LargeInputs, SurfaceMeshBuildEqualsCgalsOnClosedOpenAndFannedMeshes) {
  const lt::TriangleMesh cactus = lt::intake_mesh(lt::test::shared_mesh("cgal/cactus.off").V,
                                                  lt::test::shared_mesh("cgal/cactus.off").F)
                                      .mesh;
  expect_same_mesh(cactus.V, cactus.F);
  // open: every third face of the cactus left out (holes, border vertices, isolated vertices)
  std::vector<int> keep;
  for (Eigen::Index f = 0; f < cactus.F.rows(); ++f)
    if (f % 3 != 0) keep.push_back(static_cast<int>(f));
  lt::MatrixX3i open(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t i = 0; i < keep.size(); ++i)
    open.row(static_cast<Eigen::Index>(i)) = cactus.F.row(keep[i]);
  // leaving faces out can make bow-tie vertices; keep only the soups CGAL calls a mesh
  std::vector<std::array<std::size_t, 3>> polygons;
  for (Eigen::Index f = 0; f < open.rows(); ++f)
    polygons.push_back({static_cast<std::size_t>(open(f, 0)), static_cast<std::size_t>(open(f, 1)),
                        static_cast<std::size_t>(open(f, 2))});
  if (CGAL::Polygon_mesh_processing::is_polygon_soup_a_polygon_mesh(polygons)) {
    expect_same_mesh(cactus.V, open);
  } else {
    EXPECT_THROW(lt::detail::to_surface_mesh(cactus.V, open, "test"), std::invalid_argument);
  }
  const lt::TriangleMesh fan = fanned_polygon(500);
  expect_same_mesh(fan.V, fan.F);
  const lt::TriangleMesh c = cone(300);
  expect_same_mesh(c.V, c.F);
}

TEST(LargeInputs, SurfaceMeshBuildRefusesWhatCgalCallsNoMesh) {
  lt::MatrixX3d V(7, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, -1, 0, 0, 0, -1;
  const auto refuses = [&V](std::vector<std::array<int, 3>> faces) {
    lt::MatrixX3i F(static_cast<Eigen::Index>(faces.size()), 3);
    for (std::size_t f = 0; f < faces.size(); ++f)
      F.row(static_cast<Eigen::Index>(f)) << faces[f][0], faces[f][1], faces[f][2];
    EXPECT_THROW(lt::detail::to_surface_mesh(V, F, "test"), std::invalid_argument);
  };
  refuses({{0, 1, 2}, {0, 1, 3}});             // one directed edge twice
  refuses({{0, 1, 2}, {1, 0, 3}, {0, 1, 4}});  // three faces on one edge
  refuses({{0, 1, 2}, {0, 4, 5}});             // two fans at one vertex (bow tie)
  refuses({{0, 1, 1}});                        // a repeated corner
  // two closed umbrellas at vertex 0: two tetrahedra sharing only that vertex
  refuses({{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}, {0, 5, 4}, {0, 4, 6}, {0, 6, 5}, {4, 5, 6}});
  // and one that is a mesh: a closed tetrahedron
  lt::MatrixX3i tet(4, 3);
  tet << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  expect_same_mesh(V, tet);
}

TEST(LargeInputs, RayOverlapIsZeroOnOrdinaryMeshesAndQuadraticOnNeedleFans) {
  for (const char* name :
       {"cgal/cactus.off", "cgal/man.off", "kenney_castle_kit/obj/towerSquare.obj"}) {
    const lt::TriangleMesh m = lt::test::shared_mesh(name);
    EXPECT_LT(lt::detail::ray_box_overlap(m.V, m.F, all_faces(m.F)),
              0.02 * lt::kMaxRayBoxTests / 25)
        << name;
  }
  const lt::TriangleMesh small = fanned_polygon(1000), large = fanned_polygon(4000);
  const double a = lt::detail::ray_box_overlap(small.V, small.F, all_faces(small.F));
  const double b = lt::detail::ray_box_overlap(large.V, large.F, all_faces(large.F));
  EXPECT_GT(a, 0.9e6);
  EXPECT_GT(b / a, 12.0);  // n^2: 16x for 4x the corners
}

TEST(LargeInputs, NeedleMeshesAreRefusedBeforeAnyRayIsCast) {
  // A 10^5-gon took about 15 minutes of rays; these are refused at once.  Each progress call
  // before the refusal is counted: none may come from the ray loop (the first call is the
  // stage's start).
  for (const lt::TriangleMesh& m :
       {fanned_polygon(100000), fanned_polygon(100000, 0.05), cone(100000)}) {
    int calls = 0;
    const lt::ProgressCallback count = [&calls](double, const std::string&) {
      ++calls;
      return true;
    };
    try {
      lt::segment_sdf(m, {}, count);
      ADD_FAILURE() << "not refused";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("segmentation: the mesh's triangles are too long"),
                std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find("limit"), std::string::npos);
    }
    EXPECT_LE(calls, 1);
  }
  // a fan of 2,000 needles is cast as before
  const lt::TriangleMesh fine = fanned_polygon(2000);
  EXPECT_NO_THROW(lt::segment_sdf(fine, {}));
}

TEST(LargeInputs, DelaunayTreeIsAMinimumSpanningTreeLikePrims) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto total = [](const lt::MatrixX3d& p, const std::vector<std::pair<int, int>>& edges) {
    double sum = 0.0;
    for (auto [a, b] : edges) sum += (p.row(a) - p.row(b)).norm();
    return sum;
  };
  const auto spans = [](int n, const std::vector<std::pair<int, int>>& edges) {
    std::vector<int> parent(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) parent[static_cast<std::size_t>(i)] = i;
    std::function<int(int)> find = [&](int i) {
      return parent[i] == i ? i : parent[i] = find(parent[i]);
    };
    for (auto [a, b] : edges) parent[static_cast<std::size_t>(find(a))] = find(b);
    std::set<int> roots;
    for (int i = 0; i < n; ++i) roots.insert(find(i));
    return roots.size() == 1 && static_cast<int>(edges.size()) == n - 1;
  };
  // random (3-D), on a plane (2-D, a wall), on a line, with repeats, and all at one point
  std::vector<lt::MatrixX3d> sets;
  lt::MatrixX3d p(3000, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) << u(rng), u(rng), u(rng);
  sets.push_back(p);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p(i, 0) = 2.0;
  sets.push_back(p);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p(i, 1) = 1.0;
  sets.push_back(p);
  for (Eigen::Index i = 0; i < p.rows(); ++i)
    p.row(i) << std::floor(8 * u(rng)), std::floor(8 * u(rng)), 0;
  sets.push_back(p);
  sets.push_back(lt::MatrixX3d::Constant(3000, 3, 0.5));
  for (const lt::MatrixX3d& s : sets) {
    const auto prim = lt::detail::euclidean_mst(s);  // below kExactPairsLimit: Prim's
    const auto delaunay = lt::detail::delaunay_mst(s);
    EXPECT_TRUE(spans(static_cast<int>(s.rows()), delaunay));
    EXPECT_NEAR(total(s, delaunay), total(s, prim), 1e-9 * (1.0 + total(s, prim)));
  }
}

TEST(LargeInputs, NeighbourQueriesEqualBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  lt::MatrixX3d p(2000, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) << std::round(20 * u(rng)) / 20, u(rng), 0;
  p.row(5) = p.row(6);  // a repeat
  const lt::detail::PointNeighbours tree(p);
  const lt::VectorXd nn = lt::detail::nearest_neighbour_distances(p);  // the sweep
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    ASSERT_EQ(tree.nearest_other(i), nn[i]) << i;
    std::vector<int> brute;
    for (Eigen::Index j = 0; j < p.rows(); ++j)
      if (j != i && (p.row(j) - p.row(i)).norm() <= 0.05) brute.push_back(static_cast<int>(j));
    ASSERT_EQ(tree.within(i, 0.05, 4000), brute) << i;
  }
  EXPECT_EQ(tree.within(0, 10.0, 7).size(), 7u);
}

TEST(LargeInputs, TwoHundredThousandLightsAreClassifiedAndMeasured) {
  // 200k lights of a lattice on a wall (x = 0, where the old x-sweep was also quadratic) and
  // 200k at one point: O(K^2) took minutes; the Kd-tree and Delaunay paths say the same as
  // on 4,000 of them.
  const auto wall = [](int rows, int cols) {
    lt::MatrixX3d p(rows * cols, 3);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) p.row(r * cols + c) << 0.0, c * 0.5, r * 0.5;
    return p;
  };
  const lt::LayoutClassification big = lt::classify_layout(wall(400, 500));
  const lt::LayoutClassification small = lt::classify_layout(wall(40, 100));
  EXPECT_EQ(big.method, small.method);
  EXPECT_EQ(big.method, lt::LayoutMethod::synthesis);
  EXPECT_NEAR(big.median_spacing, 0.5, 1e-12);
  EXPECT_GT(big.planarity, 0.9);
  EXPECT_GT(small.planarity, 0.9);
  const lt::VectorXd nn = lt::detail::nearest_neighbour_distances(wall(400, 500));
  EXPECT_NEAR(nn.maxCoeff(), 0.5, 1e-12);
  EXPECT_NEAR(nn.minCoeff(), 0.5, 1e-12);
  const lt::LayoutClassification point =
      lt::classify_layout(lt::MatrixX3d::Constant(200000, 3, 1.0));
  EXPECT_EQ(point.method, lt::LayoutMethod::mst);
  EXPECT_EQ(lt::detail::euclidean_mst(lt::MatrixX3d::Constant(200000, 3, 1.0)).size(), 199999u);
}

namespace {

std::string write_obj(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("light_transfer_large_" + name);
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

std::string read_error(const std::string& path) {
  try {
    lt::read_mesh_file(path);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "read";
}

}  // namespace

TEST(LargeInputs, AnObjWithoutAFaceLineIsRefusedBeforeCgalReadsIt) {
  // 10^7 'v' lines and no face took 39 s of CGAL's reading (load 13) before it was refused; a
  // byte scan for a face line refuses it at the speed of reading the file.  Here 2 * 10^5 lines.
  std::string cloud;
  for (int i = 0; i < 200'000; ++i) cloud += "v 0.5 0.25 0.125\n";
  cloud += "vn 0 0 1\nvt 0 1\n# f 1 2 3\nfo 1 2 3\n";
  EXPECT_NE(read_error(write_obj("cloud.obj", cloud))
                .find("cannot read (200000 'v' lines and no 'f' line: a point cloud, not a mesh)"),
            std::string::npos);
  // Face lines the scan must see: indented, tab-separated, after CR LF line ends, last line
  // without a newline.
  const std::string triangle = "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\n";
  for (const std::string face : {"  f 1 2 3\n", "\tf\t1 2 3\n", "f 1 2 3"}) {
    const std::string path = write_obj("face.obj", triangle + face);
    EXPECT_EQ(read_error(path), "read") << face;
    EXPECT_EQ(lt::read_mesh_file(path).mesh.F.rows(), 1) << face;
  }
}
