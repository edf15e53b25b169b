#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "mesh_io.h"

namespace lt = light_transfer;

namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("light_transfer_test_" + name);
  std::ofstream(path) << text;
  return path.string();
}

// A unit square as a quad and a pentagon-house on top: 2 polygons, 2 + 3 triangles.
constexpr const char* kObj =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\nv 1 2 0\nv 0 2 0\n"
    "f 1 2 3 4\nf 4 3 6 5 7\n";

}  // namespace

TEST(MeshIo, FanTriangulatesPolygonsAndMapsThemBack) {
  const lt::MeshFile file = lt::read_mesh_file(write_temp("fan.obj", kObj));
  EXPECT_EQ(file.polygon_count, 2);
  ASSERT_EQ(file.mesh.V.rows(), 7);
  ASSERT_EQ(file.mesh.F.rows(), 5);
  const int expected[5][3] = {{0, 1, 2}, {0, 2, 3}, {3, 2, 5}, {3, 5, 4}, {3, 4, 6}};
  const int polygon[5] = {0, 0, 1, 1, 1};
  for (int f = 0; f < 5; ++f) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(file.mesh.F(f, c), expected[f][c]) << f;
    EXPECT_EQ(file.face_to_polygon(f), polygon[f]);
  }
  EXPECT_DOUBLE_EQ(file.mesh.V(4, 1), 1.5);
}

TEST(MeshIo, ReadsOffPlyStl) {
  const std::string off =
      write_temp("t.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n");
  const std::string ply = write_temp(
      "t.ply",
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float "
      "z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 "
      "0\n0 1 0\n4 0 1 2 3\n");
  const std::string stl = write_temp(
      "t.stl",
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nendloop\n"
      "endfacet\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 1 0\nvertex 0 1 0\n"
      "endloop\nendfacet\nendsolid t\n");
  const lt::MeshFile a = lt::read_mesh_file(off);
  const lt::MeshFile b = lt::read_mesh_file(ply);
  const lt::MeshFile c = lt::read_mesh_file(stl);
  EXPECT_EQ(a.mesh.F.rows(), 2);
  EXPECT_EQ(a.polygon_count, 2);
  EXPECT_EQ(b.mesh.F.rows(), 2);
  EXPECT_EQ(b.polygon_count, 1);
  EXPECT_EQ(c.mesh.F.rows(), 2);
  EXPECT_EQ(c.polygon_count, 2);
  EXPECT_EQ(c.mesh.V.rows(), 4);  // CGAL's STL reader merges repeated corners
}

TEST(MeshIo, ReadsRealMeshes) {
  const std::string data = LIGHT_TRANSFER_SHARED_DATA;
  const lt::MeshFile cactus = lt::read_mesh_file(data + "/cgal/cactus.off");
  EXPECT_EQ(cactus.mesh.F.rows(), cactus.polygon_count);
  EXPECT_GT(cactus.mesh.F.rows(), 1000);
  const lt::MeshFile lantern =
      lt::read_mesh_file(data + "/kenney_graveyard_kit/obj/lanternSingle.obj");
  EXPECT_EQ(lantern.mesh.F.rows(), 396);
  EXPECT_EQ(lantern.mesh.V.rows(), 196);
}

TEST(MeshIo, MissingOrBrokenFilesThrowWithThePath) {
  const std::string missing = "/nonexistent/dir/mesh.obj";
  try {
    lt::read_mesh_file(missing);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string broken = write_temp("broken.off", "this is not a mesh\n");
  try {
    lt::read_mesh_file(broken);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(broken), std::string::npos) << e.what();
  }
  const std::string bad_index =
      write_temp("bad_index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  EXPECT_THROW(lt::read_mesh_file(bad_index), std::invalid_argument);
  EXPECT_THROW(lt::read_mesh_file(write_temp("unknown.xyz123", "1 2 3\n")), std::invalid_argument);
}

// Found by tests/fuzz/fuzz_read_ply (corpus/read_ply/crash-property-before-element): CGAL's PLY
// reader crashed (segmentation fault) on a header whose "property" comes before any "element".
TEST(MeshIo, PlyPropertyBeforeAnyElementIsRefused) {
  const std::string ply = write_temp(
      "early_property.PLY",
      "ply\nformat ascii 1.0\nproperty float x\nelement vertex 3\nproperty float y\nend_header\n"
      "0 0\n1 0\n0 1\n");
  try {
    lt::read_mesh_file(ply);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("a PLY property before any element"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(ply), std::string::npos) << e.what();
  }
}
