// A guard run before CGAL's OFF reader: what in an ASCII OFF file CGAL 5.5's File_scanner_OFF
// would read out of bounds, or convert with undefined behaviour.
#pragma once

#include <cstdint>
#include <string>

namespace light_transfer::detail {

/// Walks an ASCII OFF file as CGAL 5.5's reader (CGAL::IO::read_OFF, File_scanner_OFF) will: its
/// own header parser, then each vertex and face line split into numbers as that scanner splits
/// them.  Nothing is kept; it is not a reader.  It reports what the scanner would do wrong:
///  - a face's vertex count or vertex index that is negative or past 2^64 (converted from a
///    double to std::size_t: undefined behaviour);
///  - in a colour file (C…OFF), a vertex or face line without a colour of 1, 3 or 4 numbers once
///    the scanner expects one (it reads the colour past the end of the line's numbers), a colour
///    outside 0..255 (0..1 for a fractional one) or a colour-map index outside 0..2^31
///    (converted with undefined behaviour; a negative index is read before CGAL's colour map);
///  - texture coordinates without colours (ST…OFF): the scanner reads them from an index it
///    never sets;
///  - a file that ends before its declared vertices or faces, or a vertex line with fewer
///    numbers than its coordinates (CGAL refuses these too; this names the line).
/// Before any of that, the header is read as CGAL's header parser reads it (keywords are runs of
/// std::isalnum characters, so "OFF\nBINARY\x0e30" is binary) and refused where that parser
/// would compute with undefined behaviour: a binary file (its counts are any four bytes), a third
/// count past +-2^30 (doubled as an int), or counts for which int(2.1 * (V + F + 10)) overflows
/// (V + F past about 1.02e9, or a negative vertex count in an nOFF file).
/// @param[in] path  any file: one CGAL does not take for OFF gives "".
/// @param[in] size  the file's size in bytes: counts the size cannot hold are left to the
///            caller's allocation bound ("").
/// @return "" when nothing is wrong, else "line N: ..." naming the vertex or face.
std::string off_reader_problem(const std::string& path, std::uintmax_t size);

}  // namespace light_transfer::detail
