#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/cancel_flag.h"
#include "mesh_intake.h"
#include "mesh_io.h"
#include "progress.h"

namespace lt = light_transfer;

namespace {

using Point = CGAL::Exact_predicates_inexact_constructions_kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;

double face_area(const lt::MatrixX3d& V, const Eigen::RowVector3i& f) {
  const Eigen::Vector3d a = V.row(f(0)).transpose(), b = V.row(f(1)).transpose(),
                        c = V.row(f(2)).transpose();
  return 0.5 * (b - a).cross(c - a).norm();
}

double signed_volume(const lt::TriangleMesh& mesh) {
  double volume = 0.0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)).transpose();
    const Eigen::Vector3d b = mesh.V.row(mesh.F(f, 1)).transpose();
    const Eigen::Vector3d c = mesh.V.row(mesh.F(f, 2)).transpose();
    volume += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

/// Faces that Surface_mesh::add_face accepts when the triangles are added one by one.
std::size_t faces_accepted_by_add_face(const lt::MatrixX3d& V, const lt::MatrixX3i& F) {
  SurfaceMesh mesh;
  std::vector<SurfaceMesh::Vertex_index> vertices;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    vertices.push_back(mesh.add_vertex(Point(V(i, 0), V(i, 1), V(i, 2))));
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    mesh.add_face(vertices[F(f, 0)], vertices[F(f, 1)], vertices[F(f, 2)]);
  }
  return mesh.number_of_faces();
}

/// Every output face is its input face (same corner positions, up to rotation and reversal),
/// every non-degenerate input face is kept exactly once, and Surface_mesh takes every face.
void expect_accounts_for_every_face(const lt::MatrixX3d& V, const lt::MatrixX3i& F,
                                    const lt::IntakeResult& r, const std::string& name) {
  ASSERT_EQ(r.input_to_face.size(), F.rows()) << name;
  ASSERT_EQ(r.face_to_input.size(), r.mesh.F.rows()) << name;
  int dropped = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int out = r.input_to_face(f);
    if (out < 0) {
      ++dropped;
      EXPECT_LT(face_area(V, F.row(f)), 1e-9 * (1.0 + V.cwiseAbs().maxCoeff()))
          << name << ": dropped a face with area, input face " << f;
      continue;
    }
    ASSERT_LT(out, r.mesh.F.rows());
    EXPECT_EQ(r.face_to_input(out), f) << name;
    // Same triangle: each output corner is within welding distance of an input corner.
    for (int c = 0; c < 3; ++c) {
      double best = std::numeric_limits<double>::infinity();
      for (int d = 0; d < 3; ++d) {
        best = std::min(best, (r.mesh.V.row(r.mesh.F(out, c)) - V.row(F(f, d))).norm());
      }
      EXPECT_LT(best, 1e-5) << name << " face " << f;
    }
  }
  EXPECT_EQ(dropped, r.dropped_degenerate) << name;
  EXPECT_EQ(r.mesh.F.rows() + dropped, F.rows()) << name;
  EXPECT_EQ(faces_accepted_by_add_face(r.mesh.V, r.mesh.F),
            static_cast<std::size_t>(r.mesh.F.rows()))
      << name << ": Surface_mesh refuses faces of the intake's output";
}

}  // namespace

TEST(MeshIntake, WeldsDuplicatesAndDropsDegenerateFaces) {
  // A unit square whose two triangles do not share vertex indices, plus three degenerate faces:
  // a repeated index, a collinear triple, and one that degenerates only after welding.
  lt::MatrixX3d V(9, 3);
  V << 0, 0, 0,     //
      1, 0, 0,      //
      1, 1, 0,      //
      0, 0, 0,      // duplicate of 0
      1, 1, 0,      // duplicate of 2
      0, 1, 0,      //
      2, 0, 0,      // collinear with 0 and 1
      1, 1, 1e-12,  // within welding distance of 2
      0.5, 0.5, 7;
  lt::MatrixX3i F(5, 3);
  F << 0, 1, 2,  //
      3, 4, 5,   //
      0, 0, 1,   // repeated index
      0, 1, 6,   // collinear
      2, 7, 8;   // 2 and 7 weld
  const lt::IntakeResult r = lt::intake_mesh(V, F);
  EXPECT_EQ(r.mesh.F.rows(), 2);
  EXPECT_EQ(r.mesh.V.rows(), 4);
  EXPECT_EQ(r.dropped_degenerate, 3);
  EXPECT_EQ(r.welded_vertices, 3);
  EXPECT_EQ(r.input_to_face(0), 0);
  EXPECT_EQ(r.input_to_face(1), 1);
  EXPECT_EQ(r.input_to_face(2), -1);
  EXPECT_EQ(r.input_to_face(3), -1);
  EXPECT_EQ(r.input_to_face(4), -1);
  // Welded: the two triangles share an edge (two vertex indices).
  int shared = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) shared += r.mesh.F(0, a) == r.mesh.F(1, b);
  EXPECT_EQ(shared, 2);

  // With welding off, vertex 7 stays apart and face 4 is kept.
  lt::IntakeParameters exact;
  exact.weld_tolerance = 0.0;
  EXPECT_EQ(lt::intake_mesh(V, F, exact).mesh.F.rows(), 3);
}

TEST(MeshIntake, RejectsBadInput) {
  lt::MatrixX3d V(3, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  lt::MatrixX3i F(1, 3);
  F << 0, 1, 2;
  EXPECT_NO_THROW(lt::intake_mesh(V, F));
  EXPECT_THROW(lt::intake_mesh(lt::MatrixX3d(0, 3), F), std::invalid_argument);
  EXPECT_THROW(lt::intake_mesh(V, lt::MatrixX3i(0, 3)), std::invalid_argument);
  lt::MatrixX3d nan = V;
  nan(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(lt::intake_mesh(nan, F), std::invalid_argument);
  lt::MatrixX3d inf = V;
  inf(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(lt::intake_mesh(inf, F), std::invalid_argument);
  lt::MatrixX3i out_of_range = F;
  out_of_range(0, 2) = 3;
  EXPECT_THROW(lt::intake_mesh(V, out_of_range), std::invalid_argument);
  out_of_range(0, 2) = -1;
  EXPECT_THROW(lt::intake_mesh(V, out_of_range), std::invalid_argument);
  lt::MatrixX3d line(3, 3);
  line << 0, 0, 0, 1, 1, 1, 2, 2, 2;
  try {
    lt::intake_mesh(line, F);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("non-degenerate"), std::string::npos) << e.what();
  }
  lt::IntakeParameters absurd;
  absurd.weld_tolerance = 0.5;
  EXPECT_THROW(lt::intake_mesh(V, F, absurd), std::invalid_argument);
}

TEST(MeshIntake, KeepsNonManifoldEdgesAndTwoSidedFaces) {
  // Three fins around one edge (non-manifold) and a two-sided triangle (same corners twice).
  lt::MatrixX3d V(7, 3);
  V << 0, 0, 0, 0, 0, 1, 1, 0, 0, -1, 0, 0, 0, 1, 0, 5, 5, 5, 6, 5, 5;
  lt::MatrixX3i F(5, 3);
  F << 0, 1, 2, 0, 1, 3, 0, 1, 4, 2, 5, 6, 2, 6, 5;
  EXPECT_LT(faces_accepted_by_add_face(V, F), 5u);  // the pitfall this intake avoids
  const lt::IntakeResult r = lt::intake_mesh(V, F);
  expect_accounts_for_every_face(V, F, r, "fins");
  EXPECT_EQ(r.mesh.F.rows(), 5);
  EXPECT_GT(r.split_vertices, 0);
}

TEST(MeshIntake, TurnsAnInsideOutClosedMeshOutward) {
  // A tetrahedron with every face reversed.
  lt::MatrixX3d V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  lt::MatrixX3i F(4, 3);
  F << 0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2;  // outward would be 0 2 1, ...
  const lt::IntakeResult r = lt::intake_mesh(V, F);
  EXPECT_EQ(r.flipped_components, 1);
  EXPECT_NEAR(signed_volume(r.mesh), 1.0 / 6.0, 1e-12);
  // Already outward: nothing flipped.
  lt::MatrixX3i outward = F;
  outward.col(1).swap(outward.col(2));
  const lt::IntakeResult s = lt::intake_mesh(V, outward);
  EXPECT_EQ(s.flipped_components, 0);
  EXPECT_NEAR(signed_volume(s.mesh), 1.0 / 6.0, 1e-12);
}

// Found by tests/fuzz/fuzz_intake (corpus/intake/crash-weld-hash-overflow): at a weld tolerance
// of 1e-12 the grid cells reach 1e12 and the cell hash overflowed (signed, undefined behaviour).
TEST(MeshIntake, TinyWeldToleranceWeldsLikeExactWelding) {
  // The lantern as a soup: every face with its own three vertices.
  const std::string path =
      std::string(LIGHT_TRANSFER_SHARED_DATA) + "/kenney_graveyard_kit/obj/lanternSingle.obj";
  const lt::MeshFile file = lt::read_mesh_file(path);
  const auto faces = file.mesh.F.rows();
  lt::MatrixX3d V(3 * faces, 3);
  lt::MatrixX3i F(faces, 3);
  for (Eigen::Index f = 0; f < faces; ++f) {
    for (int c = 0; c < 3; ++c) {
      V.row(3 * f + c) = file.mesh.V.row(file.mesh.F(f, c));
      F(f, c) = static_cast<int>(3 * f + c);
    }
  }
  lt::IntakeParameters tiny, exact;
  tiny.weld_tolerance = 1e-12;
  exact.weld_tolerance = 0.0;
  const lt::IntakeResult a = lt::intake_mesh(V, F, tiny);
  const lt::IntakeResult b = lt::intake_mesh(V, F, exact);
  EXPECT_EQ(a.welded_vertices, b.welded_vertices);
  EXPECT_GE(a.welded_vertices, 3 * faces - file.mesh.V.rows());
  EXPECT_EQ(a.mesh.F, b.mesh.F);
  EXPECT_EQ(a.mesh.V, b.mesh.V);
}

TEST(MeshIntake, KenneyLanternKeepsEveryFace) {
  const std::string path =
      std::string(LIGHT_TRANSFER_SHARED_DATA) + "/kenney_graveyard_kit/obj/lanternSingle.obj";
  const lt::MeshFile file = lt::read_mesh_file(path);
  ASSERT_EQ(file.mesh.F.rows(), 396);
  // Surface_mesh alone refuses some faces of this soup (among them the glass).
  EXPECT_LT(faces_accepted_by_add_face(file.mesh.V, file.mesh.F), 396u - 8u);
  const lt::IntakeResult r = lt::intake_mesh(file.mesh.V, file.mesh.F);
  expect_accounts_for_every_face(file.mesh.V, file.mesh.F, r, "lanternSingle");
  EXPECT_EQ(r.dropped_degenerate, 8);  // 8 zero-area triangles in the file
}

TEST(MeshIntake, EveryKenneyMeshKeepsEveryNonDegenerateFace) {
  int meshes = 0;
  for (const char* kit : {"kenney_graveyard_kit", "kenney_castle_kit", "kenney_city_builder"}) {
    const auto folder = std::filesystem::path(LIGHT_TRANSFER_SHARED_DATA) / kit / "obj";
    ASSERT_TRUE(std::filesystem::is_directory(folder)) << folder;
    for (const auto& entry : std::filesystem::directory_iterator(folder)) {
      if (entry.path().extension() != ".obj") continue;
      const lt::MeshFile file = lt::read_mesh_file(entry.path().string());
      const lt::IntakeResult r = lt::intake_mesh(file.mesh.V, file.mesh.F);
      expect_accounts_for_every_face(file.mesh.V, file.mesh.F, r, entry.path().filename());
      ++meshes;
    }
  }
  EXPECT_GT(meshes, 50);
}

TEST(MeshIntake, AStrayVertexFarAwayDoesNotWeldThePartIntoAPoint) {
  // A box 1 across with one unused vertex 1e12 away: the bounding-box diagonal is 1e12, so the
  // relative weld tolerance alone (1e-7 x 1e12 = 1e5) would weld all 8 corners into one.
  lt::TriangleMesh m;
  m.V.resize(9, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1, 1e12, 0, 0;
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6,
      3, 0, 4, 3, 4, 7;
  const lt::IntakeResult r = lt::intake_mesh(m.V, m.F);
  EXPECT_EQ(r.mesh.F.rows(), 12);
  EXPECT_EQ(r.welded_vertices, 0);
  EXPECT_EQ(r.dropped_degenerate, 0);
}

namespace {

/// A closed torus of k x k quads (2 k^2 triangles), offset by `at`, appended to V / F.
void append_torus(std::vector<Eigen::RowVector3d>& V, std::vector<Eigen::RowVector3i>& F, int k,
                  const Eigen::RowVector3d& at) {
  const int base = static_cast<int>(V.size());
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) {
      const double u = 2 * M_PI * i / k, v = 2 * M_PI * j / k;
      V.push_back(at + Eigen::RowVector3d((2 + std::cos(v)) * std::cos(u),
                                          (2 + std::cos(v)) * std::sin(u), std::sin(v)));
    }
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) {
      const int a = base + i * k + j, b = base + ((i + 1) % k) * k + j,
                c = base + ((i + 1) % k) * k + (j + 1) % k, d = base + i * k + (j + 1) % k;
      F.emplace_back(a, b, c);
      F.emplace_back(a, c, d);
    }
}

lt::TriangleMesh to_mesh(const std::vector<Eigen::RowVector3d>& V,
                         const std::vector<Eigen::RowVector3i>& F) {
  lt::TriangleMesh m;
  m.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  m.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (std::size_t i = 0; i < V.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = V[i];
  for (std::size_t i = 0; i < F.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = F[i];
  return m;
}

/// Points CGAL's orient_polygon_soup adds to the whole soup (the repair intake did before it ran
/// CGAL per unclean component only), and whether CGAL finds the result a polygon mesh.
std::size_t cgal_whole_soup_split_points(const lt::TriangleMesh& m) {
  std::vector<Point> points;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    points.emplace_back(m.V(i, 0), m.V(i, 1), m.V(i, 2));
  std::vector<std::array<std::size_t, 3>> polygons;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    polygons.push_back({static_cast<std::size_t>(m.F(f, 0)), static_cast<std::size_t>(m.F(f, 1)),
                        static_cast<std::size_t>(m.F(f, 2))});
  const std::size_t before = points.size();
  CGAL::Polygon_mesh_processing::orient_polygon_soup(points, polygons);
  return points.size() - before;
}

bool is_cgal_polygon_mesh(const lt::TriangleMesh& m) {
  std::vector<std::array<std::size_t, 3>> polygons;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    polygons.push_back({static_cast<std::size_t>(m.F(f, 0)), static_cast<std::size_t>(m.F(f, 1)),
                        static_cast<std::size_t>(m.F(f, 2))});
  return CGAL::Polygon_mesh_processing::is_polygon_soup_a_polygon_mesh(polygons);
}

}  // namespace

TEST(MeshIntake, CleanComponentsSkipCgalsRepairAndUncleanOnesGetIt) {
  // Soups of several tori, each clean or spoiled (faces reversed, a fin of 5 faces on an edge,
  // a bowtie vertex joining two tori, a face repeated reversed): intake runs CGAL's orientation
  // only where a component is not a consistently oriented manifold.  The result must be what
  // CGAL's repair of the whole soup gives: a polygon mesh by CGAL's own test, every face kept,
  // and as many split points as CGAL adds to the whole soup; clean tori keep their faces as
  // given (up to the outward turn of a closed component, which a torus here already has).
  std::mt19937 rng(9);
  for (int trial = 0; trial < 24; ++trial) {
    std::vector<Eigen::RowVector3d> V;
    std::vector<Eigen::RowVector3i> F;
    std::vector<std::pair<int, int>> ranges;  // each torus's faces
    const int tori = 1 + trial % 4;
    for (int t = 0; t < tori; ++t) {
      const int first = static_cast<int>(F.size());
      append_torus(V, F, 6 + trial % 5, Eigen::RowVector3d(7.0 * t, 0, 0));
      ranges.emplace_back(first, static_cast<int>(F.size()));
    }
    const int spoil = trial % 5;  // 0: clean
    std::uniform_int_distribution<int> pick(0, ranges[0].second - 1);
    if (spoil == 1)
      for (int i = 0; i < 3; ++i) {
        Eigen::RowVector3i& f = F[static_cast<std::size_t>(pick(rng))];
        std::swap(f(1), f(2));
      }
    if (spoil == 2) {  // three more fins on one edge: 5 faces share it
      const Eigen::RowVector3i e = F[static_cast<std::size_t>(pick(rng))];
      for (int i = 0; i < 3; ++i) {
        V.push_back(V[static_cast<std::size_t>(e(0))] + Eigen::RowVector3d(0, 0, 0.3 + 0.2 * i));
        F.emplace_back(e(0), e(1), static_cast<int>(V.size()) - 1);
      }
    }
    if (spoil == 3 && tori > 1) {  // the second torus's first vertex welded onto the first's
      const int a = F[static_cast<std::size_t>(ranges[1].first)](0);
      V[static_cast<std::size_t>(a)] = V[static_cast<std::size_t>(F[0](0))];
    }
    if (spoil == 4) {  // a two-sided face: a face repeated reversed
      Eigen::RowVector3i f = F[static_cast<std::size_t>(pick(rng))];
      std::swap(f(1), f(2));
      F.push_back(f);
    }
    const lt::TriangleMesh soup = to_mesh(V, F);
    const lt::IntakeResult r = lt::intake_mesh(soup.V, soup.F);
    SCOPED_TRACE("trial " + std::to_string(trial) + " spoil " + std::to_string(spoil));
    EXPECT_EQ(r.mesh.F.rows(), soup.F.rows());
    EXPECT_TRUE(is_cgal_polygon_mesh(r.mesh));
    if (spoil != 3) {  // (a welded vertex: the weld, not the soup, decides the points)
      EXPECT_EQ(static_cast<std::size_t>(r.split_vertices), cgal_whole_soup_split_points(soup));
    }
    if (spoil == 0) {
      EXPECT_EQ(r.split_vertices, 0);
      for (Eigen::Index f = 0; f < soup.F.rows(); ++f)
        for (int c = 0; c < 3; ++c)
          EXPECT_EQ(r.mesh.V.row(r.mesh.F(f, c)), soup.V.row(soup.F(f, c)));
    }
  }
}

TEST(MeshIntake, IsCancelledWithinItsPieces) {
  // 160 tori (512k faces) take a few hundred milliseconds, so the first progress call (after
  // kPollInterval) comes mid-way through the pieces (at the weld's start under a sanitizer,
  // whose set-up takes longer); cancelling there must stop the intake before its end.
  std::vector<Eigen::RowVector3d> V;
  std::vector<Eigen::RowVector3i> F;
  for (int t = 0; t < 160; ++t) append_torus(V, F, 40, Eigen::RowVector3d(7.0 * t, 0, 0));
  std::swap(F[5](1), F[5](2));  // one unclean component
  const lt::TriangleMesh soup = to_mesh(V, F);
  int calls = 0;
  double cancelled_at = -1.0;
  const auto started = std::chrono::steady_clock::now();
  auto asked = started;
  EXPECT_THROW(lt::intake_mesh(soup.V, soup.F, {},
                               [&](double fraction, const std::string& stage) {
                                 EXPECT_EQ(stage, "mesh intake");
                                 ++calls;
                                 cancelled_at = fraction;
                                 asked = std::chrono::steady_clock::now();
                                 return false;
                               }),
               lt::Cancelled);
  const double latency =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - asked).count();
  EXPECT_EQ(calls, 1);
  // After a poll interval of work (the flag calls no sooner), and before the end.
  EXPECT_GE(std::chrono::duration<double>(asked - started).count(),
            0.9 * lt::detail::kPollInterval);
  EXPECT_LT(cancelled_at, 0.95);
  EXPECT_LT(latency, 1.0);
}
