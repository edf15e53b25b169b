// PLY guard (see ply_bounds.h).  Every rule names the CGAL 5.5 code it stands in for.
#include "detail/ply_bounds.h"

#include <CGAL/IO/PLY/PLY_reader.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "detail/file_position.h"

namespace light_transfer::detail {
namespace {

namespace ply = CGAL::IO::internal;

/// A "property" line before any "element" line, split as PLY_reader::init splits lines (the
/// signature on line 1, the format on line 2, then one keyword a line), or "".
std::string property_before_element(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line, keyword;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    std::istringstream words(line);
    if (number <= 2) continue;
    if (!(words >> keyword)) return "";  // init stops here
    if (keyword == "end_header") return "";
    if (keyword == "element") return "";
    if (keyword == "property")
      return "header line " + std::to_string(number) + ": a PLY property before any element";
  }
  return "";
}

template <class... T>
struct Types {};
// The count and item types PLY_reader::init makes lists of (TRY_TO_GENERATE_LIST_PROPERTY).
using CountTypes =
    Types<std::int8_t, std::uint8_t, std::int16_t, std::uint16_t, std::int32_t, std::uint32_t>;
using ItemTypes = Types<std::int8_t, std::uint8_t, std::int16_t, std::uint16_t, std::int32_t,
                        std::uint32_t, float, double>;

template <class S, class I, class F>
bool visit_as(ply::PLY_read_number* p, F& f) {
  if (dynamic_cast<ply::PLY_read_typed_list_with_typed_size<S, I>*>(p) == nullptr) return false;
  f(S{}, I{});
  return true;
}
template <class S, class F, class... I>
bool visit_items(ply::PLY_read_number* p, F& f, Types<I...>) {
  return (visit_as<S, I>(p, f) || ...);
}
template <class F, class... S>
bool visit_counts(ply::PLY_read_number* p, F& f, Types<S...>) {
  return (visit_items<S>(p, f, ItemTypes{}) || ...);
}
/// Calls f(S{}, I{}) when `p` is a list with count type S and item type I; false for a scalar.
template <class F>
bool visit_list(ply::PLY_read_number* p, F&& f) {
  return visit_counts(p, f, CountTypes{});
}

/// `name` for a message: bytes outside printable ASCII as '?', at most 40 characters.
std::string shown(const std::string& name) {
  std::string out;
  for (char c : name.substr(0, 40)) out += (c >= 32 && c < 127) ? c : '?';
  return name.size() > 40 ? out + "..." : out;
}

/// The first property named `name` (the one PLY_element::has_property and assign look at).
ply::PLY_read_number* find(ply::PLY_element& e, const std::string& name) {
  for (std::size_t k = 0; k < e.number_of_properties(); ++k)
    if (e.property(k)->name() == name) return e.property(k);
  return nullptr;
}

/// A property PLY_element::assign<T>(…, name) would call through a failed cast, or "".
template <class T>
std::string wrong_type(ply::PLY_element& e, const std::string& name, const char* wanted) {
  ply::PLY_read_number* p = find(e, name);
  if (p == nullptr || dynamic_cast<ply::PLY_read_typed_number<T>*>(p) != nullptr) return "";
  return "PLY element '" + e.name() + "' has a property '" + name + "' that is not " + wanted;
}

/// What CGAL's read_PLY (PLY.h, read_PLY_faces) would assign through a failed cast, or "".
std::string assign_problem(ply::PLY_element& e) {
  const std::string& name = e.name();
  std::string problem;
  auto check = [&](const std::string& p) { return problem.empty() && !(problem = p).empty(); };
  const bool vertex = name == "vertex" || name == "vertices";
  const bool face = name == "face" || name == "faces";
  if (vertex) {  // assign(double&, "x"): a double or a float property
    for (const char* c : {"x", "y", "z"}) {
      ply::PLY_read_number* p = find(e, c);
      if (p != nullptr && dynamic_cast<ply::PLY_read_typed_number<double>*>(p) == nullptr &&
          dynamic_cast<ply::PLY_read_typed_number<float>*>(p) == nullptr)
        check("PLY element '" + name + "' has a coordinate '" + c +
              "' that is not float or double");
    }
  }
  if (vertex || face) {  // colours: has_colors picks red/green/blue or r/g/b, each read as uchar
    auto has = [&](const char* tag) { return e.has_property<std::uint8_t>(tag); };
    if ((has("red") || has("r")) && (has("green") || has("g")) && (has("blue") || has("b"))) {
      static const char* const kLong[] = {"red", "green", "blue"};
      static const char* const kShort[] = {"r", "g", "b"};
      for (const char* c : has("red") ? kLong : kShort)
        check(wrong_type<std::uint8_t>(e, c, "uchar, as its other colours are"));
    }
  }
  if (name == "halfedge") {  // without u and v, source and target are still read as uint
    const bool uv = e.has_property<unsigned int>("source") &&
                    e.has_property<unsigned int>("target") && e.has_property<float>("u") &&
                    e.has_property<float>("v");
    if (!uv) {
      check(wrong_type<unsigned int>(e, "source", "uint"));
      check(wrong_type<unsigned int>(e, "target", "uint"));
    }
  }
  if (face) {  // read_PLY: a list of int32 or uint32 named vertex_indices or vertex_index
    bool read = false;
    for (const char* tag : {"vertex_indices", "vertex_index"})
      read = read || e.has_property<std::vector<std::int32_t>>(tag) ||
             e.has_property<std::vector<std::uint32_t>>(tag);
    const char* tag = find(e, "vertex_indices") != nullptr ? "vertex_indices"
                      : find(e, "vertex_index") != nullptr ? "vertex_index"
                                                           : nullptr;
    if (!read && tag != nullptr)
      check("PLY element '" + name + "' has a list '" + tag +
            "' whose indices are not int or uint (the only ones CGAL reads)");
    else if (!read && e.number_of_properties() > 0)
      check("PLY element '" + name + "' has no list 'vertex_indices' or 'vertex_index'");
  }
  if ((vertex || face) && e.number_of_items() > 0 && e.number_of_properties() == 0)
    check("PLY element '" + name + "' has " + std::to_string(e.number_of_items()) +
          " items and no property of a type CGAL reads");
  return problem;
}

}  // namespace

std::string ply_reader_problem(const std::string& path, std::uintmax_t size) {
  {
    std::ifstream in(path, std::ios::binary);
    std::string signature;
    if (!(in >> signature) || signature != "ply") return "";
  }
  if (std::string problem = property_before_element(path); !problem.empty()) return problem;

  std::ifstream in(path, std::ios::binary);  // as CGAL::IO::read_PLY opens it
  ply::PLY_reader reader(false);
  if (!reader.init(in)) return "";  // CGAL refuses the header itself
  std::string format;
  {
    std::ifstream header(path, std::ios::binary);
    std::string line, tag;
    std::getline(header, line);
    std::getline(header, line);
    std::istringstream(line) >> tag >> format;
  }
  const bool ascii = format == "ascii";
  // init stops at the end of the file as at end_header and says yes: read_PLY then reads every
  // element from the spent stream, list counts into uninitialised values (found by
  // fuzz_read_ply: 5.2 GB).
  if (!in) return "the PLY header has no end_header line";

  bool wide_list = false;
  for (std::size_t i = 0; i < reader.number_of_elements(); ++i) {
    ply::PLY_element& e = reader.element(i);
    if (e.number_of_items() > size) {
      std::ostringstream s;
      s << "PLY element '" << e.name() << "' declares " << e.number_of_items()
        << " items, more than the " << size << " bytes of the file can hold";
      return s.str();
    }
    if (std::string problem = assign_problem(e); !problem.empty()) return problem;
    for (std::size_t k = 0; k < e.number_of_properties(); ++k)
      visit_list(e.property(k), [&](auto count, auto) { wide_list |= sizeof(count) > 2; });
  }
  // Lists with counts of 8 or 16 bits allocate at most 64k items, whatever the file says.
  if (!wide_list) return "";

  // Walk the data as read_PLY does (every element's items, every property in order), with
  // PLY_read_number's own readers; lists are counted before their items are read.
  const auto where = [&](std::streamoff at) {
    const auto offset = static_cast<std::uintmax_t>(at < 0 ? 0 : at);
    return ascii ? "line " + std::to_string(line_at(path, offset))
                 : "byte " + std::to_string(offset);
  };
  for (std::size_t i = 0; i < reader.number_of_elements(); ++i) {
    ply::PLY_element& e = reader.element(i);
    for (std::size_t item = 0; item < e.number_of_items(); ++item) {
      if (ascii) in >> std::ws;
      const std::streamoff item_start = in.tellg();
      for (std::size_t k = 0; k < e.number_of_properties(); ++k) {
        ply::PLY_read_number* p = e.property(k);
        std::string problem;
        const bool list = visit_list(p, [&](auto count_type, auto item_type) {
          using S = decltype(count_type);
          using I = decltype(item_type);
          if (ascii) in >> std::ws;  // as the number's own >> would: names its line
          const std::streamoff at = in.tellg();
          // PLY_read_typed_list_with_typed_size::get: resize(static_cast<std::size_t>(count)).
          const auto count = static_cast<std::size_t>(p->template read<S>(in));
          const std::streamoff after = in.tellg();
          const std::uintmax_t left = in && after >= 0 && static_cast<std::uintmax_t>(after) <= size
                                          ? size - static_cast<std::uintmax_t>(after)
                                          : 0;
          // The most items the bytes left can hold: of its size (binary), or a space and a
          // digit each (ASCII).
          const std::uintmax_t most = ascii ? (left + 1) / 2 : left / sizeof(I);
          if (!in) {
            problem = where(at) +
                      ": the file ends or breaks at the count of a list of PLY "
                      "element '" +
                      e.name() + "'";
          } else if (count > most) {
            std::ostringstream s;
            s << where(at) << ": PLY element '" << e.name() << "' has a list of " << count
              << " entries, more than the " << left << " bytes left in the file can hold";
            problem = s.str();
          } else {
            for (std::size_t n = 0; n < count && in; ++n) p->template read<I>(in);
          }
        });
        if (!problem.empty()) return problem;
        if (!list) p->get(in);
        if (!in.fail()) continue;
        // read_PLY stops here, except in a face element (read_PLY_faces' failure is ignored): it
        // goes on to the next elements with the broken stream, where a list count is read into
        // an uninitialised value and allocated (found by fuzz_read_ply: 7.4 GB).
        for (std::size_t later = i + 1; later < reader.number_of_elements(); ++later) {
          ply::PLY_element& next = reader.element(later);
          for (std::size_t q = 0; q < next.number_of_properties(); ++q)
            if (next.number_of_items() > 0 && visit_list(next.property(q), [](auto, auto) {}))
              return where(item_start) + ": the file breaks in item " + std::to_string(item) +
                     " of PLY element '" + shown(e.name()) +
                     "', and CGAL's reader would read the lists of "
                     "element '" +
                     shown(next.name()) + "' after it from the broken file";
        }
        return "";
      }
    }
  }
  return "";
}

}  // namespace light_transfer::detail
