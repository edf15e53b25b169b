#include "detail/file_position.h"

#include <fstream>
#include <iterator>

namespace light_transfer::detail {

std::size_t line_at(const std::string& path, std::uintmax_t offset) {
  std::ifstream in(path, std::ios::binary);
  std::size_t line = 1;
  std::istreambuf_iterator<char> it(in), end;
  for (std::uintmax_t i = 0; i < offset && it != end; ++i, ++it) line += *it == '\n';
  return line;
}

}  // namespace light_transfer::detail
