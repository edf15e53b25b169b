// OBJ text rewriting and guard (see obj_text.h).  Every rule names the CGAL 5.5 read_OBJ line
// (CGAL/IO/OBJ.h) it stands in for.
#include "detail/obj_text.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string_view>
#include <unordered_set>
#include <utility>

namespace light_transfer::detail {

namespace {

constexpr std::size_t kChunk = std::size_t{1} << 16;

/// The statements read_OBJ skips (its list in CGAL/IO/OBJ.h), besides v, vt, vn and f.
const std::unordered_set<std::string_view>& skipped_statements() {
  static const std::unordered_set<std::string_view> names{
      "vp",       "bevel",    "lod",        "ctech",     "c_interp", "usemap",   "usemtl", "stech",
      "d_interp", "mtllib",   "shadow_obj", "trace_obj", "o",        "g",        "s",      "p",
      "cstype",   "deg",      "step",       "bmat",      "con",      "curv",     "curv2",  "surf",
      "parm",     "trim",     "hole",       "scrv",      "sp",       "end",      "surf_1", "q0_1",
      "q1_1",     "curv2d_1", "surf_2",     "q0_2",      "q1_2",     "curv2d_2", "bsp",    "bzp",
      "cdc",      "cdp",      "res"};
  return names;
}

/// `text` for a message: at most 40 bytes, bytes outside printable ASCII as \xNN.
std::string quoted(std::string_view text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "'";
  for (std::size_t i = 0; i < text.size() && i < 40; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out + (text.size() > 40 ? "...'" : "'");
}

bool is_digit(char c) { return c >= '0' && c <= '9'; }

/// Whether `token` is a decimal number as std::istream reads a double whole: sign, digits with
/// at most one '.', at least one digit, then an optional exponent with digits.
bool decimal_syntax(std::string_view token, bool& has_exponent) {
  std::size_t i = 0, digits = 0;
  if (i < token.size() && (token[i] == '+' || token[i] == '-')) ++i;
  for (; i < token.size() && is_digit(token[i]); ++i) ++digits;
  if (i < token.size() && token[i] == '.')
    for (++i; i < token.size() && is_digit(token[i]); ++i) ++digits;
  if (digits == 0) return false;
  has_exponent = i < token.size() && (token[i] == 'e' || token[i] == 'E');
  if (!has_exponent) return i == token.size();
  ++i;
  if (i < token.size() && (token[i] == '+' || token[i] == '-')) ++i;
  std::size_t exponent_digits = 0;
  for (; i < token.size() && is_digit(token[i]); ++i) ++exponent_digits;
  return exponent_digits > 0 && i == token.size();
}

/// An optionally signed integer part of a face corner: its value clamped to +-2^62, in `value`
/// (clamped before it is multiplied: tests/fuzz found 3444...4 * 10 overflowing); false when
/// `token` is not one.
bool integer_part(std::string_view token, long long& value) {
  std::size_t i = 0;
  const bool negative = !token.empty() && token[0] == '-';
  if (!token.empty() && (token[0] == '+' || token[0] == '-')) ++i;
  if (i == token.size()) return false;
  long long v = 0;
  for (; i < token.size(); ++i) {
    if (!is_digit(token[i])) return false;
    constexpr long long kCap = 1LL << 62;
    v = v <= (kCap - 9) / 10 ? v * 10 + (token[i] - '0') : kCap;
  }
  value = negative ? -v : v;
  return true;
}

class ObjGuard {
 public:
  /// Checks one line of the rewritten text (no '\n', no tab, no comment); "" when fine.
  std::string line(std::string_view text, std::uintmax_t number) {
    std::vector<std::string_view> fields;
    std::size_t i = 0;
    while (i < text.size()) {
      while (i < text.size() && text[i] == ' ') ++i;
      const std::size_t start = i;
      while (i < text.size() && text[i] != ' ') ++i;
      if (i > start) fields.push_back(text.substr(start, i - start));
    }
    if (fields.empty()) return "";
    const std::string where = "line " + std::to_string(number) + ": ";
    const std::string_view keyword = fields[0];
    if (keyword == "v") return vertex(fields, where);
    if (keyword == "f") return face(fields, where, number);
    if (keyword == "vt" || keyword == "vn" || skipped_statements().count(keyword) > 0) return "";
    // read_OBJ: "error: unrecognized line" (the whole file refused); said at the end, after
    // "no 'f' line" (a point cloud with a stray word is a point cloud).
    if (unknown_.empty())
      unknown_ = where + "an OBJ statement " + quoted(keyword) +
                 " that is not read (v, vt, vn, f, l, o, g, s, usemtl, mtllib, ...)";
    return "";
  }

  /// What is wrong once the whole file is walked; "" when fine.
  std::string end() const {
    if (faces_ == 0)
      return std::to_string(vertices_) + " 'v' lines and no 'f' line: a point cloud, not a mesh";
    if (!unknown_.empty()) return unknown_;
    if (largest_index_ > vertices_)
      return "line " + std::to_string(largest_line_) + ": a face corner refers to vertex " +
             std::to_string(largest_index_) + ", the file has " + std::to_string(vertices_);
    return "";
  }

 private:
  std::string vertex(const std::vector<std::string_view>& fields, const std::string& where) {
    // read_OBJ: `iss >> p` reads three doubles; a fourth and more (w, colours) are ignored.
    for (std::size_t k = 1; k <= 3; ++k) {
      if (k >= fields.size())
        return where + "a 'v' line with " + std::to_string(k - 1) + " coordinates, 3 needed";
      bool exponent = false;
      if (!decimal_syntax(fields[k], exponent))
        return where + "'v' coordinate " + quoted(fields[k]) + " is not a number";
      if (exponent || fields[k].size() > 300) {
        const std::string token(fields[k]);
        const double x = std::strtod(token.c_str(), nullptr);
        if (!std::isfinite(x))
          return where + "'v' coordinate " + quoted(fields[k]) + " overflows a double (not finite)";
      }
    }
    ++vertices_;
    return "";
  }

  std::string face(const std::vector<std::string_view>& fields, const std::string& where,
                   std::uintmax_t number) {
    ++faces_;
    constexpr long long kMaxIndex = std::numeric_limits<int>::max();
    for (std::size_t k = 1; k < fields.size(); ++k) {
      const std::string_view corner = fields[k];
      // read_OBJ: `iss >> i` (an int), then `iss.ignore(256, ' ')` to the next corner.
      if (corner.size() > 200)
        return where + "a face corner of " + std::to_string(corner.size()) + " bytes";
      const std::size_t slash = corner.find('/');
      long long index = 0;
      bool ok = integer_part(corner.substr(0, slash), index);
      if (ok && slash != std::string_view::npos) {
        std::string_view rest = corner.substr(slash + 1);
        const std::size_t second = rest.find('/');
        long long unused = 0;
        const std::string_view texture = rest.substr(0, second);
        ok = texture.empty() || integer_part(texture, unused);
        if (ok && second != std::string_view::npos) {
          const std::string_view normal = rest.substr(second + 1);
          ok = normal.empty() || integer_part(normal, unused);
        }
      }
      if (!ok)
        return where + "a face corner " + quoted(corner) +
               " that is not a vertex index (i, i/t, i//n or i/t/n, integers)";
      if (index == 0) return where + "a face corner " + quoted(corner) + ": OBJ counts from 1";
      if (index > kMaxIndex || index < -kMaxIndex)
        return where + "a face corner " + quoted(corner) + " past 2^31 - 1";
      if (index < 0 && static_cast<std::uintmax_t>(-index) > vertices_)
        return where + "a face corner " + quoted(corner) + " refers back past the first vertex (" +
               std::to_string(vertices_) + " so far)";
      if (index > 0 && static_cast<std::uintmax_t>(index) > largest_index_) {
        largest_index_ = static_cast<std::uintmax_t>(index);
        largest_line_ = number;
      }
    }
    return "";
  }

  std::uintmax_t vertices_ = 0, faces_ = 0, largest_index_ = 0, largest_line_ = 0;
  std::string unknown_;  // the first statement read_OBJ does not list, with its line
};

}  // namespace

ObjNormalizedBuffer::ObjNormalizedBuffer(std::istream& raw, std::function<void()> poll)
    : raw_(raw), poll_(std::move(poll)), in_(kChunk) {}

ObjNormalizedBuffer::int_type ObjNormalizedBuffer::underflow() {
  out_.clear();
  const auto push = [this](char c) { out_.push_back(c); };
  while (out_.empty() && !done_) {
    if (poll_) poll_();
    raw_.read(in_.data(), static_cast<std::streamsize>(in_.size()));
    const auto got = static_cast<std::size_t>(raw_.gcount());
    for (std::size_t i = 0; i < got; ++i) normalizer_.feed(in_[i], push);
    if (got == 0) {
      normalizer_.finish(push);
      done_ = true;
    }
  }
  if (out_.empty()) return traits_type::eof();
  setg(out_.data(), out_.data(), out_.data() + out_.size());
  return traits_type::to_int_type(out_[0]);
}

std::string obj_reader_problem(std::istream& text, const std::function<void()>& poll) {
  ObjNormalizer normalizer;
  ObjGuard guard;
  std::string line, problem;
  std::uintmax_t line_number = 1;
  const auto out = [&](char c) {
    if (!problem.empty()) return;
    if (c != '\n') {
      if (line.empty()) line_number = normalizer.lines_ended() + 1;
      line += c;
      return;
    }
    problem = guard.line(line, line_number);
    line.clear();
  };
  std::vector<char> buffer(kChunk);
  bool first = true;
  while (problem.empty() && text) {
    if (poll) poll();
    text.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const auto got = static_cast<std::size_t>(text.gcount());
    if (first && got >= 2 &&
        ((buffer[0] == '\xFF' && buffer[1] == '\xFE') ||
         (buffer[0] == '\xFE' && buffer[1] == '\xFF')))
      return "the file starts with a UTF-16 or UTF-32 byte order mark; save it as UTF-8 or ASCII";
    first = false;
    for (std::size_t i = 0; i < got && problem.empty(); ++i) normalizer.feed(buffer[i], out);
  }
  if (!problem.empty()) return problem;
  normalizer.finish(out);
  out('\n');
  return problem.empty() ? guard.end() : problem;
}

}  // namespace light_transfer::detail
