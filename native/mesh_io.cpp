#include "mesh_io.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/OBJ.h>
#include <CGAL/IO/polygon_soup_io.h>

#include <atomic>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "detail/abandonable_call.h"
#include "detail/cancel_flag.h"
#include "detail/obj_text.h"
#include "detail/off_bounds.h"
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

/// Thrown inside a reading whose caller was cancelled and has returned (nobody catches it but
/// the abandoned call's thread, which drops it).
struct ReadingAbandoned {};

/// The file size behind the reading on this thread, in bytes (0 = no reading).
thread_local std::uintmax_t reading_file_size = 0;
/// Set once the caller of the reading on this thread has returned on a cancel (null = never).
thread_local const std::atomic<bool>* reading_abandoned = nullptr;

/// Throws ReadingAbandoned when the reading on this thread was abandoned.
void stop_if_abandoned() {
  if (reading_abandoned != nullptr && reading_abandoned->load(std::memory_order_relaxed))
    throw ReadingAbandoned{};
}

/// A std::vector whose resize() and reserve() refuse more elements than the file being read has
/// bytes over `kBytesPerElement`: CGAL's readers size their containers from counts in the file
/// (OFF: the header's vertex and face counts and each face's vertex count; PLY and OBJ: each
/// face's), which a broken or hostile file may set to 2^31 for a few bytes of text.  Each of
/// these and push_back / emplace_back (CGAL's readers grow the soup with them, a point, a
/// polygon or an index at a time) stop an abandoned reading (stop_if_abandoned).
template <class T, std::uintmax_t kBytesPerElement>
class BoundedVector : public std::vector<T> {
 public:
  using std::vector<T>::vector;
  void push_back(const T& value) {
    stop_if_abandoned();
    std::vector<T>::push_back(value);
  }
  template <class... Args>
  T& emplace_back(Args&&... args) {
    stop_if_abandoned();
    return std::vector<T>::emplace_back(std::forward<Args>(args)...);
  }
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
    stop_if_abandoned();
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

/// Sets reading_file_size and reading_abandoned for the lifetime of a reading.
struct ReadingFileSize {
  ReadingFileSize(std::uintmax_t size, const std::atomic<bool>& abandoned) {
    reading_file_size = size;
    reading_abandoned = &abandoned;
  }
  ~ReadingFileSize() {
    reading_file_size = 0;
    reading_abandoned = nullptr;
  }
  ReadingFileSize(const ReadingFileSize&) = delete;
  ReadingFileSize& operator=(const ReadingFileSize&) = delete;
};

/// The extension CGAL::IO::read_polygon_soup chooses the reader by: what follows the last '.'
/// of the whole path, lower-cased (CGAL's get_file_extension; "dir/.off" is OFF).
std::string cgal_extension(const std::string& path) {
  const auto dot = path.rfind('.');
  std::string extension = dot == std::string::npos ? "" : path.substr(dot + 1);
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension;
}

/// What obj_reader_problem finds in an OBJ file ("" when nothing).
std::string obj_problem(const std::string& path) {
  std::ifstream raw(path, std::ios::binary);
  return detail::obj_reader_problem(raw, stop_if_abandoned);
}

/// Reads an OBJ file with CGAL's OBJ reader through ObjNormalizedBuffer (byte order mark, tabs,
/// CR line ends, continued lines, comments and 'l' lines as the format means them); false when
/// the reader refuses it.  Run after obj_problem has found nothing wrong.
bool read_obj(const std::string& path, FilePoints& points, FilePolygons& polygons) {
  std::ifstream raw(path, std::ios::binary);
  detail::ObjNormalizedBuffer text(raw, stop_if_abandoned);
  std::istream in(&text);
  return CGAL::IO::read_OBJ(in, points, polygons, CGAL::parameters::verbose(false));
}

/// The reading of a regular, non-empty file of `size` bytes, on the thread that runs it;
/// `abandoned` stops it (ReadingAbandoned) once its caller has gone.
MeshFile read_file(const std::string& path, std::uintmax_t size,
                   const std::atomic<bool>& abandoned) {
  const ReadingFileSize bound(size, abandoned);
  // CGAL 5.5's OFF and PLY readers crash, read out of bounds, convert with undefined behaviour
  // or allocate from a count before reading on some broken files, and its OBJ reader misreads
  // some: refused first.
  const std::string extension = cgal_extension(path);
  const std::string problem = extension == "ply"   ? detail::ply_reader_problem(path, size)
                              : extension == "off" ? detail::off_reader_problem(path, size)
                              : extension == "obj" ? obj_problem(path)
                                                   : "";
  if (!problem.empty()) fail(path, "cannot read (" + problem + ")");

  FilePoints points;
  FilePolygons polygons;
  bool ok = false;
  try {
    ok = extension == "obj" ? read_obj(path, points, polygons)
                            : CGAL::IO::read_polygon_soup(path, points, polygons,
                                                          CGAL::parameters::verbose(false));
  } catch (const ReadingAbandoned&) {
    throw;
  } catch (const CountPastFileSize& e) {
    fail(path, std::string("cannot read (") + e.what() + ")");
  } catch (const std::bad_alloc&) {
    fail(path, "cannot read (out of memory)");
  } catch (const std::exception& e) {
    fail(path, std::string("cannot read (") + e.what() + ")");
  }
  if (!ok) fail(path, "cannot read (unknown format or broken file)");
  if (points.empty() || polygons.empty()) fail(path, "no vertices or no faces");

  stop_if_abandoned();
  // PLY and STL store NaN and infinity as any other float (OBJ's guard names its line).
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Point& p = points[i];
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z()))
      fail(path, "vertex " + std::to_string(i) + " has a coordinate that is not finite");
  }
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

}  // namespace

MeshFile read_mesh_file(const std::string& path, const ProgressCallback& progress) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) fail(path, "no such file");
  if (!std::filesystem::is_regular_file(path, error)) fail(path, "not a regular file");
  if (!std::ifstream(path).good()) fail(path, "cannot open");

  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (error) fail(path, "cannot open");
  if (size == 0) fail(path, "the file is empty");
  // The guards' scans and CGAL's reader have no hook: with a callback they run as an abandonable
  // call (a 1 GB file took its reader's whole time to notice a cancel).
  detail::CancelFlag cancel(progress, "reading mesh file");
  cancel.check(0.0);
  MeshFile file =
      detail::abandonable_call(cancel, 0.0, [path, size](const std::atomic<bool>& abandoned) {
        return read_file(path, size, abandoned);
      });
  cancel.check(1.0);
  return file;
}

}  // namespace light_transfer
