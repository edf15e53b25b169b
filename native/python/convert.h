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
#include <type_traits>
#include <vector>

#include "parameter_ranges.h"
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
  // As intake_mesh: beyond 1e100 normals and volumes overflow, and Embree aborts on such rays.
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
    if (mesh.V.row(i).allFinite() && mesh.V.row(i).cwiseAbs().maxCoeff() > 1e100)
      throw std::invalid_argument(stage + ": " + prefix + "V: vertex " + std::to_string(i) +
                                  " has a coordinate beyond +-1e100");
  mesh.F = faces_arg(F, mesh.V.rows(), stage, prefix + "F");
  return mesh;
}

/// The message for a scalar argument `name` of `stage` that is not a `kind` in `range` (the
/// table's range where kParameterRanges has `name`, else `type_range`).
inline std::invalid_argument scalar_error(const pybind11::handle& obj, const std::string& stage,
                                          const std::string& name, const char* kind,
                                          const std::string& type_range) {
  std::string range = type_range;
  for (const ParameterRange& r : kParameterRanges)
    if (r.name == name) range = range_text(r);
  std::string got = pybind11::repr(obj);
  if (got.size() > 60) got = got.substr(0, 57) + "...";
  return std::invalid_argument(stage + ": " + name + " must be " + kind + " in " + range +
                               " (got " + got + ")");
}

/// A Python int, or any object with __index__ (numpy integers; not floats, NaN or bools), as the
/// integer type T, so that a value past T's range is an error, never wrapped or a TypeError.
/// @throws std::invalid_argument "<stage>: <name> must be an integer in <range> (got <repr>)";
///         the range is kParameterRanges' where it has `name` (the core checks that range).
template <class T>
T int_arg(const pybind11::handle& obj, const std::string& stage, const std::string& name) {
  static_assert(std::is_integral_v<T> && !std::is_same_v<T, bool>);
  std::ostringstream type_range;
  type_range << "[" << +std::numeric_limits<T>::min() << ", " << +std::numeric_limits<T>::max()
             << "]";
  const auto fail = [&] { return scalar_error(obj, stage, name, "an integer", type_range.str()); };
  if (PyFloat_Check(obj.ptr()) || PyBool_Check(obj.ptr())) throw fail();
  pybind11::object index = pybind11::reinterpret_steal<pybind11::object>(PyNumber_Index(obj.ptr()));
  if (!index) {
    PyErr_Clear();
    throw fail();
  }
  if constexpr (std::is_signed_v<T>) {
    int overflow = 0;
    const long long v = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
    if (PyErr_Occurred()) PyErr_Clear();
    if (overflow != 0 || v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max())
      throw fail();
    return static_cast<T>(v);
  } else {
    const unsigned long long v = PyLong_AsUnsignedLongLong(index.ptr());
    if (PyErr_Occurred()) {  // negative or past 2^64
      PyErr_Clear();
      throw fail();
    }
    if (v > std::numeric_limits<T>::max()) throw fail();
    return static_cast<T>(v);
  }
}

/// A Python real number (float, int, numpy scalars: anything with __float__) as a double; NaN
/// and infinities pass (the core refuses them where they are wrong).
/// @throws std::invalid_argument "<stage>: <name> must be a real number in <range> (got <repr>)"
///         for strings, None, complex numbers and ints past the double range.
inline double real_arg(const pybind11::handle& obj, const std::string& stage,
                       const std::string& name) {
  const double v = PyFloat_AsDouble(obj.ptr());
  if (v == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    throw scalar_error(obj, stage, name, "a real number", "[-inf, inf]");
  }
  return v;
}

/// True or False (Python or numpy booleans only: not 0, 1, None or "no").
/// @throws std::invalid_argument "<stage>: <name> must be True or False (got <repr>)".
inline bool bool_arg(const pybind11::handle& obj, const std::string& stage,
                     const std::string& name) {
  if (obj.ptr() == Py_True) return true;
  if (obj.ptr() == Py_False) return false;
  const std::string type = pybind11::str(pybind11::type::handle_of(obj).attr("__name__"));
  if (type == "bool_" || type == "bool") return pybind11::cast<bool>(obj);
  std::string got = pybind11::repr(obj);
  if (got.size() > 60) got = got.substr(0, 57) + "...";
  throw std::invalid_argument(stage + ": " + name + " must be True or False (got " + got + ")");
}

/// A sequence of Python integers (list, tuple, 1-D integer array) as int, each by int_arg.
/// @throws std::invalid_argument "<stage>: <name> must be a sequence of integers" or int_arg's
///         error for element i, named "<name>[i]".
inline std::vector<int> int_list_arg(const pybind11::handle& obj, const std::string& stage,
                                     const std::string& name) {
  if (PyUnicode_Check(obj.ptr()) || PyBytes_Check(obj.ptr()) || !PySequence_Check(obj.ptr()))
    throw std::invalid_argument(stage + ": " + name + " must be a sequence of integers");
  std::vector<int> out;
  const auto seq = pybind11::reinterpret_borrow<pybind11::sequence>(obj);
  for (std::size_t i = 0; i < seq.size(); ++i)
    out.push_back(int_arg<int>(seq[i], stage, name + "[" + std::to_string(i) + "]"));
  return out;
}

/// int_arg, real_arg or bool_arg by T.
template <class T>
T scalar_arg(const pybind11::handle& obj, const std::string& stage, const std::string& name) {
  if constexpr (std::is_same_v<T, bool>)
    return bool_arg(obj, stage, name);
  else if constexpr (std::is_integral_v<T>)
    return int_arg<T>(obj, stage, name);
  else
    return real_arg(obj, stage, name);
}

}  // namespace light_transfer::python
