// PLY header and list-count guard (see ply_bounds.h).
#include "detail/ply_bounds.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

namespace light_transfer::detail {
namespace {

/// Bytes of a PLY scalar type, 0 for an unknown name.
int type_size(const std::string& type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "int32" || type == "uint32" || type == "float" ||
      type == "float32")
    return 4;
  if (type == "double" || type == "float64") return 8;
  return 0;
}

struct Property {
  int size = 0;               // scalar size, or the list's item size
  int count_size = 0;         // > 0 for a list: the size of its count
  bool count_signed = false;  // a signed count type: a negative count becomes huge in CGAL
};

struct Element {
  std::string name;
  std::uintmax_t count = 0;
  std::vector<Property> properties;
};

/// The value of an n-byte binary count as CGAL's static_cast<std::size_t> sees it (a negative
/// signed count becomes huge).
std::uint64_t binary_count(const unsigned char* bytes, int n, bool big_endian, bool is_signed) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) {
    const int k = big_endian ? i : n - 1 - i;
    v = (v << 8) | bytes[k];
  }
  if (is_signed && n < 8 && (bytes[big_endian ? 0 : n - 1] & 0x80u))
    v |= ~std::uint64_t{0} << (8 * n);
  return v;
}

std::string too_many(const Element& e, std::uint64_t count, std::uintmax_t bytes) {
  std::ostringstream s;
  s << "PLY element '" << e.name << "' has a list of " << count << " entries, more than the "
    << bytes << " bytes left in the file can hold";
  return s.str();
}

}  // namespace

std::string ply_list_problem(const std::string& path, std::uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) return "";
  std::string format;
  std::vector<Element> elements;
  bool wide_list = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "end_header") break;
    if (word == "format") {
      words >> format;
    } else if (word == "element") {
      Element e;
      words >> e.name >> e.count;
      if (!words) return "";  // CGAL reports a broken header
      if (e.count > size) {
        std::ostringstream s;
        s << "PLY element '" << e.name << "' declares " << e.count << " items, more than the "
          << size << " bytes of the file can hold";
        return s.str();
      }
      elements.push_back(e);
    } else if (word == "property" && !elements.empty()) {
      std::string type;
      words >> type;
      Property p;
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type;
        p.count_size = type_size(count_type);
        p.count_signed =
            count_type == "char" || count_type == "short" || count_type.rfind("int", 0) == 0;
        p.size = type_size(item_type);
        if (p.count_size == 0 || p.size == 0) return "";
        wide_list = wide_list || p.count_size > 2;
      } else {
        p.size = type_size(type);
        if (p.size == 0) return "";
      }
      elements.back().properties.push_back(p);
    }
  }
  if (!wide_list || !in) return "";

  // Walk the data: only the list counts are decoded.
  const auto remaining = [&]() -> std::uintmax_t {
    const auto at = in.tellg();
    return at < 0 ? 0 : size - std::min<std::uintmax_t>(size, static_cast<std::uintmax_t>(at));
  };
  if (format == "ascii") {
    std::string token;
    for (const Element& e : elements)
      for (std::uintmax_t item = 0; item < e.count; ++item)
        for (const Property& p : e.properties) {
          if (!(in >> token)) return "";
          if (p.count_size == 0) continue;
          std::uint64_t count = 0;
          if (token.empty() || token[0] == '-') return too_many(e, ~std::uint64_t{0}, remaining());
          if (!(std::istringstream(token) >> count)) return "";
          if (count > remaining() / 2) return too_many(e, count, remaining());
          for (std::uint64_t k = 0; k < count; ++k)
            if (!(in >> token)) return "";
        }
    return "";
  }
  const bool big_endian = format == "binary_big_endian";
  if (!big_endian && format != "binary_little_endian") return "";
  std::array<unsigned char, 8> bytes{};
  for (const Element& e : elements)
    for (std::uintmax_t item = 0; item < e.count; ++item)
      for (const Property& p : e.properties) {
        if (p.count_size == 0) {
          if (!in.ignore(p.size)) return "";
          continue;
        }
        if (!in.read(reinterpret_cast<char*>(bytes.data()), p.count_size)) return "";
        const std::uint64_t count =
            binary_count(bytes.data(), p.count_size, big_endian, p.count_signed);
        const std::uintmax_t left = remaining();
        if (count > left / static_cast<std::uintmax_t>(p.size)) return too_many(e, count, left);
        if (!in.ignore(static_cast<std::streamsize>(count * static_cast<std::uint64_t>(p.size))))
          return "";
      }
  return "";
}

}  // namespace light_transfer::detail
