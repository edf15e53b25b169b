// Shared by the libFuzzer harnesses (README.md, "Tests and benchmarks"): a reader that turns
// the fuzzer's bytes into small meshes and parameters, and the checks every harness makes.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <regex>
#include <stdexcept>
#include <string>

#include "types.h"

namespace fuzz {

/// Reads values from the front of the input; past the end every value is 0.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  std::size_t left() const { return size_ - pos_; }

  std::uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }

  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }

  std::uint32_t u32() { return static_cast<std::uint32_t>(u16()) | (std::uint32_t{u16()} << 16); }

  /// Any float, NaN and infinities included (the raw bits).
  float f32() {
    const std::uint32_t bits = u32();
    float value;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }

  /// A value in [0, 1] in 256 steps.
  double unit() { return u8() / 255.0; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

/// A mesh whose vertices are arbitrary floats (NaN, infinities, 1e38 included): u8 vertex count
/// (at most max_vertices), u8 face count (at most max_faces), the vertices as float32 triples,
/// the faces as u8 index triples taken as they are (an index past the vertices tests validation).
inline light_transfer::TriangleMesh raw_mesh(Bytes& in, int max_vertices, int max_faces) {
  light_transfer::TriangleMesh mesh;
  const int nv = in.u8() % (max_vertices + 1);
  const int nf = in.u8() % (max_faces + 1);
  mesh.V.resize(nv, 3);
  mesh.F.resize(nf, 3);
  for (int i = 0; i < nv; ++i)
    for (int c = 0; c < 3; ++c) mesh.V(i, c) = in.f32();
  for (int f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) mesh.F(f, c) = in.u8();
  return mesh;
}

/// A mesh on a grid: a float32 scale (any: 1e-30 and 1e30 test scale handling; non-finite or 0
/// is read as 1), u8 vertex count (>= 3, at most max_vertices), u8 face count (>= 1, at most
/// max_faces), the vertices as int8 triples times the scale, the faces as u8 triples modulo the
/// vertex count (always in range: the harness exercises the stage, not index validation).
inline light_transfer::TriangleMesh grid_mesh(Bytes& in, int max_vertices, int max_faces) {
  float scale = in.f32();
  if (!std::isfinite(scale) || scale == 0.0f) scale = 1.0f;
  light_transfer::TriangleMesh mesh;
  const int nv = 3 + in.u8() % (max_vertices - 2);
  const int nf = 1 + in.u8() % max_faces;
  mesh.V.resize(nv, 3);
  mesh.F.resize(nf, 3);
  for (int i = 0; i < nv; ++i)
    for (int c = 0; c < 3; ++c) mesh.V(i, c) = static_cast<std::int8_t>(in.u8()) * double{scale};
  for (int f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) mesh.F(f, c) = in.u8() % nv;
  return mesh;
}

/// Stops the fuzzer with a message (libFuzzer saves the input that did it).
[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

inline void check(bool condition, const char* what) {
  if (!condition) fail(std::string("invariant broken: ") + what);
}

/// Runs f; an exception is fine only when it is a documented one: std::invalid_argument or
/// std::runtime_error whose message is one line "stage: ..." (as the headers promise).  Anything
/// else (a CGAL or OpenVDB exception, std::bad_alloc, std::logic_error...) stops the fuzzer.
/// @return whether f returned normally.
template <class F>
bool documented_errors_only(F&& f) {
  static const std::regex kMessage("^[a-z][a-z0-9 _]*: [^\n]+$");
  try {
    f();
    return true;
  } catch (const std::invalid_argument& e) {
    if (!std::regex_match(e.what(), kMessage)) fail(std::string("invalid_argument: ") + e.what());
  } catch (const std::runtime_error& e) {
    if (!std::regex_match(e.what(), kMessage)) fail(std::string("runtime_error: ") + e.what());
  } catch (const std::exception& e) {
    fail(std::string("undocumented exception: ") + e.what());
  }
  return false;
}

}  // namespace fuzz
