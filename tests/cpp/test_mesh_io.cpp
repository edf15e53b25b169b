#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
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

namespace {

/// Reads `path` expecting an invalid_argument within a second whose message holds `what`.
void expect_fast_refusal(const std::string& path, const std::string& what) {
  const auto start = std::chrono::steady_clock::now();
  try {
    lt::read_mesh_file(path);
    FAIL() << "no exception for " << path;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0);
}

}  // namespace

TEST(MeshIo, OffCountsPastTheFileSizeAreRefusedBeforeAllocating) {
  // One face declaring 2^31 vertices took ~50 s and ~17 GB before "cannot read".
  expect_fast_refusal(write_temp("huge_face.off",
                                 "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n"
                                 "2147483648 0 1 2\n"),
                      "more than its");
  // CGAL's scanner or the bound refuses these: fast either way.
  expect_fast_refusal(write_temp("huge_header.off", "OFF\n1099511627776 1 0\n0 0 0\n"),
                      "cannot read");
  expect_fast_refusal(write_temp("huge_faces.off", "OFF\n3 4000000000 0\n0 0 0\n"), "cannot read");
}

TEST(MeshIo, PlyListCountsPastTheFileSizeAreRefusedBeforeAllocating) {
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n";
  EXPECT_EQ(lt::read_mesh_file(write_temp("ok.ply", header + "3 0 1 2\n")).mesh.F.rows(), 1);
  expect_fast_refusal(write_temp("huge_list.ply", header + "4000000000 0 1 2\n"),
                      "list of 4000000000 entries");
  std::string binary =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list int int vertex_indices\nend_header\n";
  binary.append(36, '\0');               // three vertices at the origin
  binary.append("\x00\x00\x00\x80", 4);  // a list of 2^31 (int32 -2^31) entries
  binary.append(12, '\0');
  expect_fast_refusal(write_temp("huge_list_binary.ply", binary), "entries");
  expect_fast_refusal(write_temp("huge_element.ply",
                                 "ply\nformat ascii 1.0\nelement vertex 1000000000000\n"
                                 "property float x\nend_header\n0\n"),
                      "declares 1000000000000 items");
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

// Found by tests/fuzz/fuzz_read_off (corpus/read_off/crash-coff-short-vertex-line): CGAL's OFF
// scanner read a vertex colour past the end of a COFF vertex line that has none.
TEST(MeshIo, CoffVertexLineWithoutColourIsRefused) {
  const std::string bad =
      write_temp("short.off", "COFF\n3 1 0\n0 0 0\n1 0 0 1 0 0\n0 1 0 0 1 0\n3 0 1 2\n");
  try {
    lt::read_mesh_file(bad);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("line 3: vertex 0 of a COFF file has no colour"),
              std::string::npos)
        << e.what();
  }
  // The corpus input: junk after the counts, which the scanner reads as the first vertex line.
  const std::string junk = write_temp("junk.off",
                                      "COFF\n3 1 0\x06\x06\n0 0 0 1 0 0 1\n1 0 0 0 1 0 1\n"
                                      "0 1 0 0 0 1 1\n3 0 1 2\n");
  EXPECT_THROW(lt::read_mesh_file(junk), std::invalid_argument);
  // The same file with a colour on every line (RGB, RGBA or a colour-map index) is read.
  for (const char* colour : {" 1 0 0", " 1 0 0 1", " 7"}) {
    const std::string c(colour);
    const std::string ok = write_temp(
        "ok.off", "COFF\n3 1 0\n0 0 0" + c + "\n1 0 0" + c + "\n0 1 0" + c + "\n3 0 1 2\n");
    EXPECT_EQ(lt::read_mesh_file(ok).mesh.F.rows(), 1) << colour;
  }
}

// Found by tests/fuzz/fuzz_read_ply (corpus/read_ply/crash-coordinate-of-another-type): CGAL's PLY
// reader called through a failed cast when a coordinate is not float or double.
TEST(MeshIo, PlyIntegerCoordinateIsRefused) {
  const std::string ply = write_temp(
      "uchar_z.ply",
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property uchar z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  try {
    lt::read_mesh_file(ply);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("coordinate 'z' that is not float or double"),
              std::string::npos)
        << e.what();
  }
}

namespace {

/// Reads `path` expecting an invalid_argument whose message holds every one of `what`.
void expect_refusal(const std::string& path, std::initializer_list<const char*> what) {
  try {
    lt::read_mesh_file(path);
    ADD_FAILURE() << "no exception for " << path;
  } catch (const std::invalid_argument& e) {
    for (const char* w : what)
      EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what();
  }
}

constexpr const char* kTriangleOff = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";

}  // namespace

// Found by tests/fuzz/fuzz_read_off (corpus/read_off/crash-off-negative-index-cast): CGAL's OFF
// scanner converted a negative (or past 2^64, or infinite) face index or vertex count, read as a
// double, to std::size_t: undefined behaviour (UBSan); the release module then refused the
// wrapped index.  Now refused before CGAL reads, naming the line.
TEST(MeshIo, OffNegativeOrHugeFaceNumbersAreRefusedWithTheirLine) {
  const std::string triangle = kTriangleOff;
  expect_refusal(write_temp("negative_index.off", triangle + "3 0 -2 1\n"),
                 {"line 6: face 0 refers to vertex -2; the file has 3"});
  expect_refusal(write_temp("huge_index.off", triangle + "3 0 1e30 1\n"), {"line 6", "1e+30"});
  expect_refusal(write_temp("infinite_index.off", triangle + "3 0 1 1e999\n"), {"inf"});
  // CGAL would truncate these silently: vertex 2.7 read as 2.
  expect_refusal(write_temp("fractional_index.off", triangle + "3 0 1 2.7\n"),
                 {"face 0 refers to vertex 2.7"});
  expect_refusal(write_temp("fractional_count.off", triangle + "3.5 0 1 2\n"),
                 {"face 0 declares 3.5 vertices"});
  expect_refusal(write_temp("negative_count.off", triangle + "# a comment\n\n-3 0 1 2\n"),
                 {"line 8: face 0 declares -3 vertices"});
  expect_refusal(write_temp("short_face.off", triangle + "4 0 1 2\n"),
                 {"line 6: face 0 declares 4 vertices and lists 3"});
  expect_refusal(write_temp("no_faces.off", triangle), {"the file ends before face 0 of the 1"});
  // The same file with its face right is read.
  EXPECT_EQ(lt::read_mesh_file(write_temp("ok_index.off", triangle + "3 0 2 1\n")).mesh.F.rows(),
            1);
}

// Found by this session's review of File_scanner_OFF (each crashed or read out of bounds under
// ASan in fuzz_read_off): texture coordinates without colours are read from an index the
// scanner never sets; a colour file ending before its vertices reads a colour from an empty line;
// a face colour of 2 numbers is read one past the line; colours outside 0..255 and negative
// colour-map indices are converted with undefined behaviour.
TEST(MeshIo, OffColoursAndTexturesCgalCannotReadAreRefused) {
  expect_refusal(write_temp("st.off", "STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 0 0\n0 1 0 0 0\n3 0 1 2\n"),
                 {"line 3", "texture coordinates without colours (STOFF)"});
  expect_refusal(write_temp("truncated.off", "COFF\n3 1 0\n0 0 0 1\n"),
                 {"line 3: the file ends before vertex 1 of the 3 its header declares"});
  const std::string coloured = "COFF\n3 1 0\n0 0 0 1 0 0\n1 0 0 1 0 0\n0 1 0 1 0 0\n";
  expect_refusal(write_temp("face_colour_2.off", coloured + "3 0 1 2 255 0\n"),
                 {"line 6: face 0 of a COFF file has no colour"});
  expect_refusal(write_temp("face_colour_300.off", coloured + "3 0 1 2 300 0 0\n"),
                 {"line 6", "colour (300, 0, 0) outside 0..255"});
  expect_refusal(write_temp("face_colour_index.off", coloured + "3 0 1 2 -5\n"),
                 {"colour-map index -5"});
  expect_refusal(write_temp("vertex_colour.off",
                            "COFF\n3 1 0\n0 0 0 1.5 0 0\n1 0 0 1 0 0\n0 1 0 1 0 0\n3 0 1 2\n"),
                 {"line 3: vertex 0 of a COFF file has a colour (1.5, 0, 0)"});
  // Once a face has a colour, the scanner reads one for every later face.
  expect_refusal(write_temp("face_colour_then_none.off",
                            "COFF\n3 2 0\n0 0 0 1 0 0\n1 0 0 1 0 0\n0 1 0 1 0 0\n"
                            "3 0 1 2 0 0 1\n3 0 2 1\n"),
                 {"line 7: face 1 of a COFF file has no colour"});
  // What CGAL reads well is still read: face colours on every face, on none, RGBA, a map index,
  // fractional colours, texture coordinates with colours.
  for (const char* faces : {"3 0 1 2\n3 0 2 1\n", "3 0 1 2 0 0 1\n3 0 2 1 0.5 0.5 0.5 1\n",
                            "3 0 1 2 7\n3 0 2 1 148\n"}) {
    const std::string file =
        write_temp("ok_colours.off",
                   "COFF\n3 2 0\n0 0 0 1 0 0\n1 0 0 1 0 0\n0 1 0 1 0 0\n" + std::string(faces));
    EXPECT_EQ(lt::read_mesh_file(file).mesh.F.rows(), 2) << faces;
  }
  EXPECT_EQ(lt::read_mesh_file(write_temp("stc.off",
                                          "STCOFF\n3 1 0\n0 0 0 1 0 0 0.5 0.5\n"
                                          "1 0 0 1 0 0 1 0\n0 1 0 1 0 0 0 1\n3 0 1 2\n"))
                .mesh.F.rows(),
            1);
}

// Found by CI's tests/fuzz/fuzz_read_off (corpus/read_off/crash-binary-keyword-ends-at-a-control-
// character): CGAL's OFF header parser reads a keyword as a run of alphanumeric characters, so
// "BINARY\x0e30" is BINARY to it while the guard, splitting on whitespace, saw "BINARY\x0e30" and
// let it through; CGAL then computed int(2.1 * (V + F + 10)) from four raw bytes (UBSan,
// File_header_OFF_impl.h:415).  The same line is reached from ASCII counts (V + F past about
// 1.02e9, a negative vertex count in nOFF), and line 404 doubles the third count as an int.
TEST(MeshIo, OffHeadersCgalWouldCountWithUndefinedBehaviourAreRefused) {
  const std::string found =
      std::string("OFF\nBINARY\x0e") + "30 \n0  100\n0\n\xff\xff\xff\xff\xff\xff";
  expect_refusal(write_temp("binary_control.off", found),
                 {"line 2: binary OFF files are not read"});
  std::string binary = "OFF BINARY\n";
  binary.append("\x7f\xff\xff\xff\x00\x00\x00\x01\x00\x00\x00\x00", 12);
  expect_refusal(write_temp("binary.off", binary), {"line 1: binary OFF files are not read"});
  expect_refusal(write_temp("binary_comment.off", "# a comment\nCOFF\n\n  BINARY\n"),
                 {"line 4: binary OFF files are not read"});
  expect_refusal(write_temp("huge_counts.off", "OFF\n600000000 600000000 0\n0 0 0\n"),
                 {"line 2: the header declares 600000000 vertices and 600000000 faces"});
  expect_refusal(write_temp("huge_skel.off", "SKEL\n2000000000 5\n0 0 0\n"),
                 {"line 2: the header declares 2000000000 vertices and 5 faces"});
  expect_refusal(write_temp("negative_nd.off", "nOFF 3\n-1000 1 0\n0 0 0\n"),
                 {"line 1: the header declares -1000 vertices and 1 faces"});
  expect_refusal(write_temp("huge_third.off", "OFF\n3 1 1500000000\n0 0 0\n1 0 0\n0 1 0\n"),
                 {"line 2: the header's third count 1500000000"});
  expect_refusal(write_temp("negative_third.off", "OFF\n3 1 -1073741825\n0 0 0\n"),
                 {"the header's third count -1073741825"});
  // Just below the bound the header is CGAL's to count (and the file too short for its vertices);
  // a plausible third count keeps CGAL from estimating at all.
  for (const char* header : {"OFF\n1022611250 0 0\n0 0 0\n", "OFF\n1050000000 0 1060000000\n"}) {
    try {
      lt::read_mesh_file(write_temp("near_bound.off", header));
      ADD_FAILURE() << header;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).find("header"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(lt::read_mesh_file(write_temp("third_count.off",
                                          "OFF\n3 1 1073741823\n0 0 0\n1 0 0\n"
                                          "0 1 0\n3 0 1 2\n"))
                .mesh.F.rows(),
            1);
}

// Found by tests/fuzz/fuzz_read_ply (corpus/read_ply/crash-ply-3.5gb-allocation): a property of an
// unknown type ("property \xff..."), which CGAL's header parser skips, stopped the list-count
// guard, so a 32-bit list count behind it made CGAL ask for gigabytes before failing.
TEST(MeshIo, PlyUnknownPropertyTypeDoesNotHideAHugeList) {
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty foo bar\n"
      "property list int int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  expect_fast_refusal(write_temp("unknown_then_huge.ply", header + "2000000000 0 1 2\n"),
                      "line 14: PLY element 'face' has a list of 2000000000 entries");
  EXPECT_EQ(lt::read_mesh_file(write_temp("unknown_ok.ply", header + "3 0 1 2\n")).mesh.F.rows(),
            1);
}

// Found by this session's review of CGAL's PLY reader (each a member call on a null pointer under
// UBSan, a crash in the release module): PLY_element::assign casts the property it finds to the
// type read_PLY asks for and calls it whether or not the cast failed.
TEST(MeshIo, PlyPropertiesOfAnotherTypeThanCgalReadsAreRefused) {
  const std::string xyz = "property float x\nproperty float y\n";
  const std::string face = "element face 1\nproperty list uchar int vertex_indices\n";
  const std::string data = "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  auto ply = [&](const std::string& name, const std::string& header) {
    return write_temp(name, "ply\nformat ascii 1.0\n" + header + data);
  };
  expect_refusal(
      ply("vertices_int_z.ply", "element vertices 3\n" + xyz + "property int z\n" + face),
      {"element 'vertices' has a coordinate 'z' that is not float or double"});
  expect_refusal(
      ply("list_z.ply", "element vertex 3\n" + xyz + "property list uchar float z\n" + face),
      {"coordinate 'z'"});
  expect_refusal(ply("mixed_colour.ply", "element vertex 3\n" + xyz +
                                             "property float z\nproperty uchar red\n"
                                             "property float green\nproperty uchar g\n"
                                             "property uchar blue\n" +
                                             face),
                 {"element 'vertex' has a property 'green' that is not uchar"});
  expect_refusal(ply("halfedge.ply", "element vertex 3\n" + xyz + "property float z\n" + face +
                                         "element halfedge 0\nproperty float source\n"),
                 {"element 'halfedge' has a property 'source' that is not uint"});
  expect_refusal(ply("no_properties.ply", "element vertex 3\n" + face),
                 {"element 'vertex' has 3 items and no property"});
  // Colours CGAL reads (uchar red, green, blue) are fine.
  const std::string colours = write_temp(
      "colours.ply", "ply\nformat ascii 1.0\nelement vertex 3\n" + xyz + "property float z\n" +
                         face + "property uchar red\nproperty uchar green\nproperty uchar blue\n" +
                         data.substr(0, data.size() - 1) + " 255 0 0\n");
  EXPECT_EQ(lt::read_mesh_file(colours).mesh.F.rows(), 1);
}

// CGAL chooses the reader by what follows the last '.' of the whole path, so a file named ".off"
// is read as OFF: the guards must see it too.
TEST(MeshIo, GuardsFollowCgalsChoiceOfReader) {
  const auto dir = std::filesystem::temp_directory_path() / "light_transfer_test_dotfile";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / ".off").string();
  std::ofstream(path) << kTriangleOff << "3 0 -2 1\n";
  expect_refusal(path, {"face 0 refers to vertex -2"});
}

// Found by tests/fuzz/fuzz_read_ply (corpus/read_ply/crash-face-element-breaks-then-list): CGAL's
// read_PLY ignores read_PLY_faces' failure and reads the next elements from the broken stream,
// where a 32-bit list count is read into an uninitialised value and allocated (7.4 GB under ASan).
TEST(MeshIo, PlyFaceElementThatBreaksBeforeAnotherListIsRefused) {
  const std::string ply =
      write_temp("broken_face.ply",
                 "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                 "property float z\nelement face 2\nproperty list uchar int vertex_indices\n"
                 "element other 1\nproperty list int int values\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                 "3 0 1 2\n3 0 x 2\n5 1 2 3 4 5\n");
  expect_refusal(ply, {"line 16: the file breaks in item 1 of PLY element 'face'",
                       "lists of element 'other'"});
}

// Found by tests/fuzz/fuzz_read_ply (corpus/read_ply/crash-header-without-end): CGAL's header
// parser takes the end of the file for end_header, and read_PLY then reads list counts from the
// spent stream into uninitialised values (5.2 GB under ASan).
TEST(MeshIo, PlyHeaderWithoutEndHeaderIsRefused) {
  expect_refusal(write_temp("no_end_header.ply",
                            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                            "element face 1\nproperty list int int vertex_indices\n"),
                 {"the PLY header has no end_header line"});
}

TEST(MeshIo, ObjRefusalsSayWhichLineOrThatThereIsNoFace) {
  // Session 6's sweep: both were "unknown format or broken file".
  const auto message = [](const std::string& name, const std::string& text) {
    try {
      lt::read_mesh_file(write_temp(name, text));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("read");
  };
  EXPECT_NE(message("two.obj", "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n")
                .find("line 2: a 'v' line with 2 coordinates, 3 needed"),
            std::string::npos);
  EXPECT_NE(message("cloud.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n")
                .find("3 'v' lines and no 'f' line: a point cloud"),
            std::string::npos);
  // six numbers (vertex colours) are a mesh
  EXPECT_EQ(message("colours.obj", "v 0 0 0 1 0 0\nv 1 0 0 1 0 0\nv 0 1 0 1 0 0\nf 1 2 3\n"),
            "read");
}

// Session 9 (issue 9): CGAL 5.5's read_OBJ reads each corner as an int and skips to the next
// ' ' ("3.5" was vertex 3; a tab between corners hid the rest of the face), cannot read a
// coordinate past a double's range (the message said "0 coordinates"), and refused a file that
// starts with a UTF-8 byte order mark.  obj_text.h rewrites the text and names the line.
TEST(MeshIo, ObjFaceCornersThatAreNotVertexIndicesAreRefusedNamingTheLine) {
  const std::string head = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  expect_refusal(write_temp("fraction.obj", head + "f 1 2 3.5\n"),
                 {"line 4: a face corner '3.5' that is not a vertex index"});
  expect_refusal(write_temp("word.obj", head + "f 1 x 3\n"), {"line 4", "'x'"});
  expect_refusal(write_temp("zero.obj", head + "f 1 2 0\n"), {"line 4", "OBJ counts from 1"});
  expect_refusal(write_temp("past.obj", head + "f 1 2 3\n\nf 1 2 4\n"),
                 {"line 6: a face corner refers to vertex 4, the file has 3"});
  expect_refusal(write_temp("back.obj", head + "f -1 -2 -4\n"),
                 {"line 4", "'-4' refers back past the first vertex (3 so far)"});
  expect_refusal(write_temp("huge.obj", head + "f 1 2 99999999999\n"), {"line 4", "2^31 - 1"});
  // Found by tests/fuzz/fuzz_read_obj (corpus/read_obj/crash-corner-index-digits-overflow): the
  // guard's own digit loop overflowed a long long (UBSan) on a corner of 46 digits.
  expect_refusal(write_temp("digits.obj", head + "f 1 2 3" + std::string(45, '4') + "//1\n"),
                 {"line 4", "2^31 - 1"});
  expect_refusal(write_temp("slashes.obj", head + "f 1/1/1/1 2 3\n"), {"line 4", "'1/1/1/1'"});
}

TEST(MeshIo, ObjCoordinatesThatAreNotFiniteNumbersAreRefusedNamingTheLine) {
  const std::string rest = "v 1 0 0\nv 0 1 0\nf 1 2 3\n";
  expect_refusal(write_temp("overflow.obj", "v 0 0 0\nv 1e309 0 0\n" + rest),
                 {"line 2: 'v' coordinate '1e309' overflows a double (not finite)"});
  expect_refusal(write_temp("nan.obj", "v nan 0 0\n" + rest), {"line 1", "'nan' is not a number"});
  expect_refusal(write_temp("comma.obj", "v 0,5 0 0\n" + rest), {"line 1", "'0,5'"});
  expect_refusal(write_temp("unknown.obj", "v 0 0 0\ncall other.obj\n" + rest),
                 {"line 2: an OBJ statement 'call' that is not read"});
}

TEST(MeshIo, ObjTabsByteOrderMarkLineEndsContinuationsCommentsAndPolylinesAreRead) {
  const std::string plain = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
  const lt::MeshFile reference = lt::read_mesh_file(write_temp("plain.obj", plain));
  const std::string variants[] = {
      "v\t0\t0\t0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf\t1\t2\t3\nf 1\t 3\t\t4\n",
      "\xEF\xBB\xBFv 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\nf 1 2 3\r\nf 1 3 4\r\n",
      "v 0 0 0\rv 1 0 0\rv 1 1 0\rv 0 1 0\rf 1 2 3\rf 1 3 4",
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 \\\n 3\nf 1 \\\r\n3 4\n",
      "# a comment\nv 0 0 0 # mid-line\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3#x\nf 1 3 4\n",
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nl 1 2\n \tl 2 3 \\\n 4\nf 1 2 3\nf 1 3 4\n",
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3//1\nf -4 -2 -1\n"};
  int n = 0;
  for (const std::string& text : variants) {
    const lt::MeshFile file =
        lt::read_mesh_file(write_temp("variant" + std::to_string(n++) + ".obj", text));
    EXPECT_EQ(file.mesh.V, reference.mesh.V) << text;
    EXPECT_EQ(file.mesh.F, reference.mesh.F) << text;
  }
}

// Session 9's sweep: a ushort index list was "unknown format or broken file"; NaN and infinite
// PLY / STL coordinates were read and left to later stages.
TEST(MeshIo, PlyIndexListsCgalDoesNotReadAndNonFiniteCoordinatesAreRefused) {
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\n";
  expect_refusal(write_temp("ushort.ply", head + "property list uchar ushort vertex_indices\n"
                                                 "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
                 {"a list 'vertex_indices' whose indices are not int or uint"});
  // Binary: an ASCII "nan" is refused by CGAL's number reader already.
  std::string binary =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float coordinates[9] = {0, 0, 0, 1, nan, 0, 0, 1, 0};
  binary.append(reinterpret_cast<const char*>(coordinates), sizeof coordinates);
  const std::int32_t face[3] = {0, 1, 2};
  binary += '\3';
  binary.append(reinterpret_cast<const char*>(face), sizeof face);
  const auto path = std::filesystem::temp_directory_path() / "light_transfer_test_nan.ply";
  std::ofstream(path, std::ios::binary) << binary;
  expect_refusal(path.string(), {"vertex 1 has a coordinate that is not finite"});
}

TEST(MeshIo, ObjInUtf16IsNamedAndAStrayStatementInAPointCloudIsAPointCloud) {
  expect_refusal(write_temp("utf16.obj", std::string("\xFF\xFEv\0 \0000\0", 9)),
                 {"UTF-16 or UTF-32 byte order mark"});
  expect_refusal(write_temp("stray.obj", "v 0 0 0\nv 1 0 0\nfo 1 2\n"),
                 {"2 'v' lines and no 'f' line: a point cloud"});
  expect_refusal(write_temp("stray_face.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nfo 1 2\nf 1 2 3\n"),
                 {"line 4: an OBJ statement 'fo' that is not read"});
}
