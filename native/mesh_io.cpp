#include "mesh_io.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/polygon_soup_io.h>

#include <cctype>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/ply_bounds.h"

namespace light_transfer {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::invalid_argument("mesh file: " + what + ": '" + path + "'");
}

/// Thrown by BoundedVector when a count read from the file cannot fit in the file.
struct CountPastFileSize : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The file size behind the reading on this thread, in bytes (0 = no reading).
thread_local std::uintmax_t reading_file_size = 0;

/// A std::vector whose resize() and reserve() refuse more elements than the file being read has
/// bytes over `kBytesPerElement`: CGAL's readers size their containers from counts in the file
/// (OFF: the header's vertex and face counts and each face's vertex count; PLY and OBJ: each
/// face's), which a broken or hostile file may set to 2^31 for a few bytes of text.
template <class T, std::uintmax_t kBytesPerElement>
class BoundedVector : public std::vector<T> {
 public:
  using std::vector<T>::vector;
  void resize(std::size_t n) {
    check(n);
    std::vector<T>::resize(n);
  }
  void resize(std::size_t n, const T& value) {
    check(n);
    std::vector<T>::resize(n, value);
  }
  void reserve(std::size_t n) {
    check(n);
    std::vector<T>::reserve(n);
  }

 private:
  static void check(std::size_t n) {
    if (reading_file_size > 0 && n > reading_file_size / kBytesPerElement)
      throw CountPastFileSize("the file declares " + std::to_string(n) +
                              " elements, more than its " + std::to_string(reading_file_size) +
                              " bytes can hold");
  }
};

// The fewest bytes any format spends per element: a point (three 1-byte PLY coordinates), a
// polygon (a 1-byte PLY count and 1-byte indices, over 2) and an index (a 1-byte PLY index).
using FilePoints = BoundedVector<Point, 3>;
using FilePolygon = BoundedVector<std::size_t, 1>;
using FilePolygons = BoundedVector<FilePolygon, 2>;

/// Sets reading_file_size for the lifetime of a reading.
struct ReadingFileSize {
  explicit ReadingFileSize(std::uintmax_t size) { reading_file_size = size; }
  ~ReadingFileSize() { reading_file_size = 0; }
  ReadingFileSize(const ReadingFileSize&) = delete;
  ReadingFileSize& operator=(const ReadingFileSize&) = delete;
};

/// What in a PLY header CGAL 5.5's PLY_reader would crash on, or "": a "property" line before
/// any "element" line (it adds to m_elements.back() of an empty vector), or a vertex coordinate
/// x, y or z of an integer type (PLY_element::assign calls through a failed cast to a float
/// property).  Both found by tests/fuzz/fuzz_read_ply.  Lines are split as that reader splits them.
std::string ply_header_problem(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line, keyword, element;
  bool any_element = false;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    if (!(words >> keyword)) continue;
    if (keyword == "end_header") break;
    if (keyword == "element") {
      any_element = true;
      words >> element;
    } else if (keyword == "property") {
      if (!any_element) return "a PLY property before any element";
      std::string type, name;
      words >> type >> name;
      const bool coordinate = name == "x" || name == "y" || name == "z";
      const bool floating =
          type == "float" || type == "float32" || type == "double" || type == "float64";
      if (element == "vertex" && coordinate && !floating)
        return "a PLY vertex coordinate '" + name + "' of type " + type + " (float or double only)";
    }
  }
  return "";
}

/// What in an ASCII OFF file with vertex colours (a header keyword [ST]C[N][4]OFF) CGAL 5.5's
/// OFF scanner would read past the end of a vertex line on, or "": it reads a colour of 1, 3 or
/// 4 numbers after the coordinates and normals of every vertex line, wherever the line ends
/// (File_scanner_OFF::scan_color; found by tests/fuzz/fuzz_read_off).  Numbers are counted as
/// that scanner counts them (up to the first entry that is not one); comments are skipped.
std::string off_color_problem(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::istringstream words;
  auto next_line = [&] {
    while (std::getline(in, line)) {
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.erase(hash);
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      words = std::istringstream(line);
      return true;
    }
    return false;
  };
  if (!next_line()) return "";
  std::string keyword, rest;
  words >> keyword;
  const auto off = keyword.rfind("OFF");
  if (off == std::string::npos || off + 3 != keyword.size()) return "";
  const std::string prefix = keyword.substr(0, off);
  auto has = [&](const char* flag) { return prefix.find(flag) != std::string::npos; };
  if (!has("C") || has("n") || (words >> rest && rest == "BINARY")) return "";
  const int h = has("4") ? 1 : 0;  // homogeneous coordinates
  const int fixed = (3 + h) + (has("N") ? 3 + h : 0) + (has("ST") ? 2 + h : 0);
  long long vertices = 0, faces = 0, edges = 0;
  words = std::istringstream(line.substr(line.find(keyword) + keyword.size()));
  if (!(words >> vertices) && (!next_line() || !(words >> vertices))) return "";
  // The scanner takes what follows the counts on their line as the first vertex line.
  std::string trailing;
  if (!(words >> faces >> edges) || (words >> trailing))
    return "the counts line of a COFF file is not three numbers";
  for (long long v = 0; v < vertices; ++v) {
    if (!next_line()) return "";
    int numbers = 0;
    for (double x; words >> x;) ++numbers;
    const int color = numbers - fixed;
    if (color != 1 && color != 3 && color != 4)
      return "vertex " + std::to_string(v) + " of a COFF file has " + std::to_string(numbers) +
             " numbers, not its coordinates and a colour of 1, 3 or 4";
  }
  return "";
}

}  // namespace

MeshFile read_mesh_file(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) fail(path, "no such file");
  if (!std::filesystem::is_regular_file(path, error)) fail(path, "not a regular file");
  if (!std::ifstream(path).good()) fail(path, "cannot open");

  std::string extension = std::filesystem::path(path).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const std::string header_problem = extension == ".ply"   ? ply_header_problem(path)
                                     : extension == ".off" ? off_color_problem(path)
                                                           : "";
  if (!header_problem.empty()) fail(path, "cannot read (" + header_problem + ")");
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (error) fail(path, "cannot open");
  if (size == 0) fail(path, "the file is empty");
  // CGAL's PLY reader sizes each list from the file before our containers see it.
  if (const std::string problem = detail::ply_list_problem(path, size); !problem.empty())
    fail(path, "cannot read (" + problem + ")");

  FilePoints points;
  FilePolygons polygons;
  bool ok = false;
  try {
    const ReadingFileSize bound(size);
    ok = CGAL::IO::read_polygon_soup(path, points, polygons, CGAL::parameters::verbose(false));
  } catch (const CountPastFileSize& e) {
    fail(path, std::string("cannot read (") + e.what() + ")");
  } catch (const std::bad_alloc&) {
    fail(path, "cannot read (out of memory)");
  } catch (const std::exception& e) {
    fail(path, std::string("cannot read (") + e.what() + ")");
  }
  if (!ok) fail(path, "cannot read (unknown format or broken file)");
  if (points.empty() || polygons.empty()) fail(path, "no vertices or no faces");

  std::size_t triangle_count = 0;
  for (const auto& polygon : polygons) {
    for (std::size_t index : polygon) {
      if (index >= points.size()) fail(path, "a face refers to a vertex the file does not have");
    }
    if (polygon.size() >= 3) triangle_count += polygon.size() - 2;
  }

  constexpr std::size_t kMaxIndex = static_cast<std::size_t>(std::numeric_limits<int>::max());
  if (points.size() > kMaxIndex || polygons.size() > kMaxIndex || triangle_count > kMaxIndex) {
    fail(path, "too many vertices or faces for 32-bit indices");
  }

  MeshFile file;
  file.polygon_count = static_cast<int>(polygons.size());
  file.mesh.V.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    file.mesh.V(row, 0) = points[i].x();
    file.mesh.V(row, 1) = points[i].y();
    file.mesh.V(row, 2) = points[i].z();
  }
  file.mesh.F.resize(static_cast<Eigen::Index>(triangle_count), 3);
  file.face_to_polygon.resize(static_cast<Eigen::Index>(triangle_count));
  Eigen::Index t = 0;
  for (std::size_t p = 0; p < polygons.size(); ++p) {
    const auto& polygon = polygons[p];
    for (std::size_t i = 1; i + 1 < polygon.size(); ++i, ++t) {
      file.mesh.F(t, 0) = static_cast<int>(polygon[0]);
      file.mesh.F(t, 1) = static_cast<int>(polygon[i]);
      file.mesh.F(t, 2) = static_cast<int>(polygon[i + 1]);
      file.face_to_polygon(t) = static_cast<int>(p);
    }
  }
  return file;
}

}  // namespace light_transfer
