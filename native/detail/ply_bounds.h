// A guard run before CGAL's PLY reader: what in a PLY file CGAL 5.5's reader would crash on or
// allocate past the file's size for.
#pragma once

#include <cstdint>
#include <string>

namespace light_transfer::detail {

/// Checks a PLY file before CGAL::IO::read_PLY reads it.  The header is parsed by CGAL's own
/// PLY_reader::init (after the one header CGAL's init itself crashes on is refused), so the
/// elements and properties are the ones CGAL will read.  It reports:
///  - a "property" line before any "element" (PLY_reader::init adds to m_elements.back() of an
///    empty vector);
///  - a property CGAL's reader would call through a failed cast (PLY_element::assign): a vertex
///    coordinate x, y or z that is not float or double; a colour red/green/blue (r/g/b) that is
///    not uchar once the element has uchar colours; a halfedge source or target that is not uint;
///  - a face element without a vertex_indices / vertex_index list of int or uint (CGAL reads no
///    other: a ushort or uchar list was "unknown format or broken file");
///  - an element declaring more items than the file has bytes, or a vertex or face element with
///    items and no property CGAL reads;
///  - where a list has a 32-bit count (CGAL allocates each list from its count before reading
///    it), a list count past the bytes left in the file: this walks the data with CGAL's own
///    number readers, without keeping anything.  It is not a reader.
/// @param[in] path  any file: one CGAL does not take for PLY (first word not "ply") gives "".
/// @param[in] size  the file's size in bytes.
/// @return "" when nothing is wrong or CGAL refuses the file itself, else a sentence naming the
///         element, the property or the count, and the header line or data line (ASCII) or byte
///         (binary).
std::string ply_reader_problem(const std::string& path, std::uintmax_t size);

}  // namespace light_transfer::detail
