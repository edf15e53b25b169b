// ASCII OFF guard (see off_bounds.h).  Every rule names the CGAL 5.5 line it stands in for.
#include "detail/off_bounds.h"

#include <CGAL/IO/OFF/File_scanner_OFF.h>
#include <CGAL/IO/io.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "detail/file_position.h"

namespace light_transfer::detail {
namespace {

constexpr double kTwoTo64 = 18446744073709551616.0;
constexpr double kTwoTo31 = 2147483648.0;

/// static_cast<std::size_t>(d) is defined (the truncated value fits).
bool fits_size_t(double d) { return d > -1.0 && d < kTwoTo64; }

std::string number(double d) {
  std::ostringstream s;
  s << d;
  return s.str();
}

/// One line as File_scanner_OFF reads it in scan_vertex and scan_facet: comment lines and blank
/// space skipped (skip_comment_OFF), the rest of the line up to '#' split into numbers with
/// CGAL's own iformat.
struct ScannerLine {
  std::vector<double> entries;
  std::streamoff offset = 0;  // where the line starts
  bool at_end = false;        // nothing left to read: CGAL sees no numbers
};

ScannerLine next_line(std::istream& in, std::uintmax_t size) {
  ScannerLine l;
  in >> CGAL::skip_comment_OFF;
  const auto at = in.tellg();
  // At the end of the file: its last line.
  const auto last = static_cast<std::streamoff>(size) - 1;
  l.offset = at < 0 ? last : std::min(static_cast<std::streamoff>(at), last);
  std::string line;
  if (!std::getline(in, line)) {
    l.at_end = true;
    return l;
  }
  if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
  std::istringstream words(line);
  for (double d; words >> CGAL::IO::iformat(d);) l.entries.push_back(d);
  return l;
}

/// What File_scanner_OFF::scan_color would convert with undefined behaviour in `colour` numbers
/// from entries[first], or "": one number is a colour-map index (static_cast<int>, then an index
/// into a table of 149 that is clamped above only), three or more an RGB triple (each
/// static_cast<unsigned char>, of value × 255 when any is fractional).  Fewer than three but one
/// are read past the line's numbers.
std::string colour_problem(const std::vector<double>& entries, std::size_t first,
                           std::size_t colour) {
  if (colour == 1) {
    const double id = entries[first];
    if (id > -1.0 && id < kTwoTo31) return "";
    return "a colour-map index " + number(id) + " outside 0.." + number(kTwoTo31 - 1);
  }
  if (colour < 3 || first + 2 >= entries.size()) return "no colour of 1, 3 or 4 numbers";
  const double* rgb = &entries[first];
  const bool integral = std::all_of(rgb, rgb + 3, [](double c) { return std::floor(c) == c; });
  for (int k = 0; k < 3; ++k) {
    const double byte = integral ? rgb[k] : rgb[k] * 255.0;
    if (!(byte > -1.0 && byte < 256.0))
      return "a colour (" + number(rgb[0]) + ", " + number(rgb[1]) + ", " + number(rgb[2]) +
             ") outside 0..255 (0..1 when fractional)";
  }
  return "";
}

/// The header as CGAL 5.5's operator>>(std::istream&, File_header_OFF&) reads it
/// (File_header_OFF_impl.h, lines 239-396), step for step on the same kind of stream, up to the
/// arithmetic it then does on the counts (lines 397-418).
struct OffHeader {
  bool binary = false;   // the second keyword is BINARY (line 332): counts from raw bytes follow
  bool counted = false;  // every count was read and the stream is good: lines 402-418 run
  bool off = true;       // OFF rather than SKEL: a third count (the halfedges' n_h) is read
  long long vertices = 0, facets = 0, halfedges = 0;  // the ints read (facets >= 0)
  std::streamoff offset = 0;                          // where the second keyword or counts begin
};

OffHeader scan_header(std::istream& in) {
  OffHeader h;
  char c = 0;
  while ((in >> c) && c == '#') in >> CGAL::skip_until_EOL;
  if (!in) return h;
  // A keyword is its first character and the alphanumeric ones after it (std::isalnum, as
  // CGAL calls it): "BINARY\x0e30" is BINARY.  Words are not split on whitespace.
  constexpr std::size_t kMaxKeyword = 41;
  const auto read_keyword = [&] {
    std::string keyword(1, c);
    while (keyword.size() < kMaxKeyword && in.get(c) && std::isalnum(c)) keyword += c;
    return keyword;
  };
  const std::string keyword = read_keyword();
  const auto digit = [](char k) { return k >= 0 && std::isdigit(k); };
  if (keyword.size() < 2 || (digit(keyword[0]) && keyword[0] != '4') || digit(keyword[1]))
    return h;  // "Missing header."
  // Prefixes, each at most once and in this order: ST, C, N, 4, n (n: a dimension comes first).
  std::size_t j = keyword.compare(0, 2, "ST") == 0 ? 2 : 0;
  bool dimensional = false;
  for (const char prefix : {'C', 'N', '4', 'n'}) {
    if (j < keyword.size() && keyword[j] == prefix) {
      ++j;
      dimensional = prefix == 'n';
    }
  }
  const std::string rest = keyword.substr(j);
  if (rest != "OFF" && rest != "SKEL") return h;  // "neither OFF nor SKEL"
  h.off = rest == "OFF";
  in >> CGAL::skip_comment_OFF;
  h.offset = in.tellg();
  in >> c;
  if (!digit(c)) {
    h.binary = read_keyword() == "BINARY";
    return h;  // binary, or "neither OFF nor SKEL"
  }
  in.putback(c);
  int n = 0;
  in >> n;
  h.vertices = n;
  if (dimensional) {  // the first count was the dimension
    in >> n;
    h.vertices = n;
  }
  in >> n;
  if (n < 0) return h;  // "File contains < 0 facets."
  h.facets = n;
  if (h.off) {
    in >> n;
    h.halfedges = n;
  }
  h.counted = static_cast<bool>(in);
  return h;
}

/// What CGAL's header parser would compute with undefined behaviour from h's counts, or "":
/// set_halfedges(2 * n_h) in int (line 404), then, unless that count is plausible for V + F,
/// int(double(V + F - 2 + 12) * 2.1) with V and F as std::size_t (line 415; V is negative in an
/// nOFF file whose second count is).
std::string count_problem(const OffHeader& h) {
  constexpr long long kIntMax = std::numeric_limits<int>::max();
  if (2 * h.halfedges > kIntMax || 2 * h.halfedges < -kIntMax - 1)
    return "the header's third count " + std::to_string(h.halfedges) +
           " is past what CGAL's OFF reader can double (2^30)";
  const auto halfedges = static_cast<std::size_t>(static_cast<int>(2 * h.halfedges));
  const auto vertices = static_cast<std::size_t>(h.vertices);
  const auto faces = static_cast<std::size_t>(h.facets);
  const double estimate = static_cast<double>(vertices + faces - 2 + 12) * 2.1;
  const bool estimated = halfedges == 0 || static_cast<double>(halfedges) > estimate ||
                         halfedges < (vertices + faces - 2) * 2;
  if (estimated && !(estimate < kTwoTo31))
    return "the header declares " + std::to_string(h.vertices) + " vertices and " +
           std::to_string(h.facets) +
           " faces, more than CGAL's OFF reader can count the halfedges of (2.1 (V + F + 10) < "
           "2^31)";
  return "";
}

}  // namespace

std::string off_reader_problem(const std::string& path, std::uintmax_t size) {
  {
    std::ifstream header_in(path);
    const OffHeader header = scan_header(header_in);
    const auto at = [&](std::streamoff offset, const std::string& what) {
      return "line " + std::to_string(line_at(path, static_cast<std::uintmax_t>(offset))) + ": " +
             what;
    };
    // A binary file's counts are any four bytes, and its vertices and faces are read unchecked.
    if (header.binary) return at(header.offset, "binary OFF files are not read");
    if (header.counted) {
      if (const std::string problem = count_problem(header); !problem.empty())
        return at(header.offset, problem);
    }
  }
  std::ifstream in(path);  // as CGAL::IO::read_OFF opens it
  const CGAL::File_scanner_OFF scanner(in, false);
  if (!in || scanner.binary()) return "";  // CGAL refuses it, or reads binary (no such casts)
  const std::size_t vertices = scanner.size_of_vertices();
  const std::size_t faces = scanner.size_of_facets();
  // Counts the file cannot hold are refused by read_mesh_file's bound on CGAL's resize().
  if (vertices > size || faces > size) return "";

  auto at = [&](const ScannerLine& l, const std::string& what) {
    return "line " + std::to_string(line_at(path, static_cast<std::uintmax_t>(l.offset))) + ": " +
           what;
  };
  const bool colours = scanner.has_colors();
  const std::size_t h = scanner.is_homogeneous() ? 1 : 0;
  const std::size_t coordinates = 3 + h;
  const std::size_t normals = scanner.has_normals() ? 3 + h : 0;
  const std::size_t textures = scanner.has_textures() ? 2 + h : 0;
  const std::string format = std::string(scanner.has_textures() ? "ST" : "") +
                             (colours ? "C" : "") + (normals ? "N" : "") + (h ? "4" : "") + "OFF";

  for (std::size_t v = 0; v < vertices; ++v) {
    const ScannerLine l = next_line(in, size);
    // Named only when refused: the guard runs over every line of the file.
    const auto vertex = [v] { return "vertex " + std::to_string(v); };
    if (l.at_end)
      return at(l, "the file ends before " + vertex() + " of the " + std::to_string(vertices) +
                       " its header declares");
    const std::size_t n = l.entries.size();
    // scan_texture reads entries[first_color_index + color_entries], both set only for colours.
    if (textures && !colours)
      return at(l, "texture coordinates without colours (" + format +
                       "), which CGAL's OFF reader cannot read");
    // scan_vertex, scan_normal: fewer numbers than the coordinates (and normals) they take.
    if (n < coordinates + normals)
      return at(l, vertex() + " has " + std::to_string(n) + " numbers, fewer than its " +
                       std::to_string(coordinates + normals) + " (" + format + ")");
    if (colours) {
      // scan_vertex: color_entries = what is left after coordinates, normals and textures.
      if (n < coordinates + normals + textures)
        return at(l, vertex() + " has " + std::to_string(n) + " numbers, fewer than its " + format +
                         " coordinates");
      const std::size_t colour = n - coordinates - normals - textures;
      if (const std::string problem = colour_problem(l.entries, coordinates + normals, colour);
          !problem.empty())
        return at(l, vertex() + " of a " + format + " file has " + problem);
    }
  }

  bool face_colours = false;  // the scanner's m_has_fcolors: once set, every face's colour is read
  for (std::size_t f = 0; f < faces; ++f) {
    const ScannerLine l = next_line(in, size);
    const auto face = [f] { return "face " + std::to_string(f); };
    if (l.at_end)
      return at(l, "the file ends before " + face() + " of the " + std::to_string(faces) +
                       " its header declares");
    const std::size_t n = l.entries.size();
    if (n == 0) return at(l, face() + " has no vertex count");
    // scan_facet: size = static_cast<std::size_t>(entries[0]).
    // A fractional count or index is not one (CGAL would truncate it silently).
    if (!fits_size_t(l.entries[0]) || std::floor(l.entries[0]) != l.entries[0])
      return at(l, face() + " declares " + number(l.entries[0]) + " vertices");
    const auto count = static_cast<std::size_t>(l.entries[0]);
    if (count > size) return "";  // the bound on CGAL's resize refuses it
    // scan_facet_vertex_index: index = static_cast<std::size_t>(entries[j + 1]).
    for (std::size_t j = 0; j < count; ++j) {
      if (j + 1 >= n)
        return at(l, face() + " declares " + std::to_string(count) + " vertices and lists " +
                         std::to_string(n - 1));
      const double index = l.entries[j + 1];
      if (!fits_size_t(index) || std::floor(index) != index ||
          static_cast<std::size_t>(index) < scanner.index_offset() ||
          static_cast<std::size_t>(index) - scanner.index_offset() >= vertices)
        return at(l, face() + " refers to vertex " + number(index) + "; the file has " +
                         std::to_string(vertices));
    }
    if (!colours) continue;
    // scan_facet: color_entries = entries.size() - (size + 1); a face colour is read from then on.
    const std::size_t colour = n - (count + 1);
    face_colours = face_colours || colour > 0;
    if (!face_colours) continue;
    if (const std::string problem = colour_problem(l.entries, count + 1, colour); !problem.empty())
      return at(l, face() + " of a " + format + " file has " + problem);
  }
  return "";
}

}  // namespace light_transfer::detail
