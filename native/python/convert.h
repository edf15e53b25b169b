// Checked numpy -> Eigen conversion of mesh arrays for the bindings: a wrong dtype, shape or an
// index that does not fit is a ValueError naming the argument, never a silent cast.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "types.h"

namespace light_transfer::python {

/// (n, 3) float64 from any array-like of real numbers (integers accepted, copied; any strides).
/// @throws std::invalid_argument "<stage>: <what> ..." for bool, complex, object or string data
///         and for a shape other than (n, 3).  Finiteness is the core's check.
inline MatrixX3d points_arg(const pybind11::handle& obj, const std::string& stage,
                            const std::string& what) {
  pybind11::array arr = pybind11::array::ensure(obj);
  if (!arr) throw std::invalid_argument(stage + ": " + what + " must be an array of numbers");
  const char kind = arr.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw std::invalid_argument(stage + ": " + what + " must hold real numbers (got dtype " +
                                std::string(pybind11::str(arr.dtype())) + ")");
  if (arr.ndim() != 2 || arr.shape(1) != 3) {
    std::ostringstream msg;
    msg << stage << ": " << what << " must have shape (n, 3), got (";
    for (pybind11::ssize_t d = 0; d < arr.ndim(); ++d) msg << (d ? ", " : "") << arr.shape(d);
    msg << ")";
    throw std::invalid_argument(msg.str());
  }
  auto a =
      pybind11::array_t<double, pybind11::array::c_style | pybind11::array::forcecast>::ensure(arr);
  MatrixX3d out(a.shape(0), 3);
  // Row-major (n, 3) data into the column-major matrix.
  for (pybind11::ssize_t i = 0; i < a.shape(0); ++i)
    for (int c = 0; c < 3; ++c) out(i, c) = a.data()[3 * i + c];
  return out;
}

/// (m, 3) int32 vertex indices from an integer array-like (any integer dtype, any strides).
/// @param[in] vertex_count  #V: every index must lie in [0, vertex_count).
/// @throws std::invalid_argument "<stage>: <what> ..." for float, bool or object data (no
///         truncation), a shape other than (m, 3), or an index outside [0, vertex_count) (no
///         wrapping of int64 / uint64 values past 2^31).
inline MatrixX3i faces_arg(const pybind11::handle& obj, Eigen::Index vertex_count,
                           const std::string& stage, const std::string& what) {
  pybind11::array arr = pybind11::array::ensure(obj);
  if (!arr) throw std::invalid_argument(stage + ": " + what + " must be an array of integers");
  const char kind = arr.dtype().kind();
  const bool empty = arr.size() == 0;
  if (kind != 'i' && kind != 'u' && !(empty && kind == 'f'))
    throw std::invalid_argument(stage + ": " + what +
                                " must hold integer vertex indices (got dtype " +
                                std::string(pybind11::str(arr.dtype())) + ")");
  if (arr.ndim() != 2 || arr.shape(1) != 3) {
    std::ostringstream msg;
    msg << stage << ": " << what << " must have shape (m, 3), got (";
    for (pybind11::ssize_t d = 0; d < arr.ndim(); ++d) msg << (d ? ", " : "") << arr.shape(d);
    msg << ")";
    throw std::invalid_argument(msg.str());
  }
  MatrixX3i out(arr.shape(0), 3);
  if (empty) return out;
  const auto fail = [&](pybind11::ssize_t i, const std::string& value) {
    std::ostringstream msg;
    msg << stage << ": " << what << ": face " << i / 3 << " has vertex index " << value
        << " outside [0, " << vertex_count << ")";
    throw std::invalid_argument(msg.str());
  };
  if (kind == 'u') {
    auto a = pybind11::array_t<std::uint64_t,
                               pybind11::array::c_style | pybind11::array::forcecast>::ensure(arr);
    for (pybind11::ssize_t i = 0; i < a.size(); ++i) {
      const std::uint64_t v = a.data()[i];
      if (v >= static_cast<std::uint64_t>(vertex_count)) fail(i, std::to_string(v));
      out(i / 3, static_cast<Eigen::Index>(i % 3)) = static_cast<int>(v);
    }
    return out;
  }
  auto a = pybind11::array_t<std::int64_t,
                             pybind11::array::c_style | pybind11::array::forcecast>::ensure(arr);
  for (pybind11::ssize_t i = 0; i < a.size(); ++i) {
    const std::int64_t v = a.data()[i];
    if (v < 0 || v >= static_cast<std::int64_t>(vertex_count)) fail(i, std::to_string(v));
    out(i / 3, static_cast<Eigen::Index>(i % 3)) = static_cast<int>(v);
  }
  return out;
}

/// A checked (V, F) pair: points_arg then faces_arg against #V.
inline TriangleMesh mesh_arg(const pybind11::handle& V, const pybind11::handle& F,
                             const std::string& stage, const std::string& what = "") {
  const std::string prefix = what.empty() ? "" : what + " ";
  TriangleMesh mesh;
  mesh.V = points_arg(V, stage, prefix + "V");
  mesh.F = faces_arg(F, mesh.V.rows(), stage, prefix + "F");
  return mesh;
}

}  // namespace light_transfer::python
