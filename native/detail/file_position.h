// Where in a file a reading stopped, for error messages.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace light_transfer::detail {

/// The 1-based line of byte `offset` of the file at `path` (lines end with '\n'); an offset past
/// the end gives the last line.
std::size_t line_at(const std::string& path, std::uintmax_t offset);

}  // namespace light_transfer::detail
