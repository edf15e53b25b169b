// A guard run before CGAL's PLY reader: counts in a PLY file that its size cannot hold.
#pragma once

#include <cstdint>
#include <string>

namespace light_transfer::detail {

/// Checks a PLY file's element counts against its size, and, where a list property has a count
/// type wider than 16 bits (CGAL's reader allocates each list from its count before reading it),
/// every list count against the bytes left in the file.  This reads the header and, only in that
/// case, walks the data without decoding values; it is not a reader.
/// @param[in] path  any file: one that does not start with "ply" is not checked ("").
/// @param[in] size  the file's size in bytes.
/// @return "" when nothing is wrong or the file is not PLY (CGAL reports other problems), else a
///         sentence naming the element and the count.
std::string ply_list_problem(const std::string& path, std::uintmax_t size);

}  // namespace light_transfer::detail
