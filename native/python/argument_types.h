// Arguments of the wrong type to any native function are a ValueError naming the function and
// the parameter, never pybind11's TypeError "incompatible function arguments" (issue 9).
//
// Every module-level function (and static method) is wrapped once, after the bindings: the
// wrapper reads the parameters' types from the function's pybind11 signature and checks each
// argument against its type before the call (a string, None, a dict, a ragged list, an array of
// the wrong dimension, column count or dtype, a sequence whose element is not the bound class);
// what still fails pybind11's own casting (a dtype it will not copy) is named the same way.
// Arguments typed `object` are the function's own to check (convert.h's helpers).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace light_transfer::python {
namespace argument_types {

struct Parameter {
  std::string name;
  std::string type;  ///< pybind11's annotation, e.g. "light_transfer._native.PartFrame"
  bool none_default = false;
};

/// Splits s at top-level occurrences of `sep` (outside brackets and quotes).
inline std::vector<std::string> split_top(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  int depth = 0;
  char quote = 0;
  for (char c : s) {
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '(' || c == '[' || c == '{') {
      ++depth;
    } else if (c == ')' || c == ']' || c == '}') {
      --depth;
    } else if (c == sep && depth == 0) {
      out.push_back(cur);
      cur.clear();
      continue;
    }
    cur += c;
  }
  out.push_back(cur);
  return out;
}

inline std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(' ');
  const auto b = s.find_last_not_of(' ');
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

/// The parameters of the first line of a pybind11 docstring "name(p: type = default, ...) -> r";
/// empty for an overloaded function or one without a signature.
inline std::vector<Parameter> parse_signature(const std::string& doc) {
  const std::string line = doc.substr(0, doc.find('\n'));
  const auto open = line.find('(');
  const auto close = line.rfind(") ->");
  if (open == std::string::npos || close == std::string::npos || close < open) return {};
  std::vector<Parameter> out;
  for (const std::string& piece : split_top(line.substr(open + 1, close - open - 1), ',')) {
    const auto colon = piece.find(':');
    if (colon == std::string::npos) return {};  // *args, **kwargs
    Parameter p;
    p.name = trim(piece.substr(0, colon));
    const std::vector<std::string> parts = split_top(piece.substr(colon + 1), '=');
    p.type = trim(parts[0]);
    p.none_default = parts.size() > 1 && trim(parts[1]) == "None";
    out.push_back(p);
  }
  return out;
}

inline std::string short_repr(const pybind11::handle& v) {
  std::string r;
  for (char c : std::string(pybind11::repr(v)))  // one line: an array's repr has many
    r.push_back(c == '\n' ? ' ' : c);
  if (r.size() > 60) r = r.substr(0, 57) + "...";
  return r;
}

inline std::string got_text(const pybind11::handle& v) {
  if (pybind11::isinstance<pybind11::array>(v)) {
    const auto a = pybind11::reinterpret_borrow<pybind11::array>(v);
    std::ostringstream s;
    s << "an array of shape (";
    for (pybind11::ssize_t d = 0; d < a.ndim(); ++d) s << (d ? ", " : "") << a.shape(d);
    s << (a.ndim() == 1 ? ",)" : ")") << " and dtype " << std::string(pybind11::str(a.dtype()));
    return s.str();
  }
  const std::string type = pybind11::str(pybind11::type::handle_of(v).attr("__name__"));
  return type + " " + short_repr(v);
}

/// The text between the first `[` after `prefix` and its matching `]`.
inline std::string inner(const std::string& type, std::size_t from) {
  const auto open = type.find('[', from);
  if (open == std::string::npos) return "";
  int depth = 0;
  for (std::size_t i = open; i < type.size(); ++i) {
    if (type[i] == '[') ++depth;
    if (type[i] == ']' && --depth == 0) return type.substr(open + 1, i - open - 1);
  }
  return "";
}

/// What an argument of pybind11 type `type` must be, or "" when `v` is one.  strict: the dtype
/// must be the annotated one (for arrays that pybind11 refused to copy).
inline std::string expected(const pybind11::handle& v, const Parameter& p,
                            const pybind11::module_& m, bool strict, std::string& where,
                            pybind11::object& item_out) {
  const std::string& t = p.type;
  if (v.is_none() && p.none_default) return "";
  if (t == "object" || t.empty()) return "";
  if (t == "str") return PyUnicode_Check(v.ptr()) ? "" : "a string";
  if (t == "dict") return PyDict_Check(v.ptr()) ? "" : "a dict";
  if (t == "list") return PyList_Check(v.ptr()) ? "" : "a list";
  const std::string ns = "light_transfer._native.";
  if (t.rfind(ns, 0) == 0) {
    const std::string cls = t.substr(ns.size());
    if (!pybind11::hasattr(m, cls.c_str())) return "";
    return pybind11::isinstance(v, m.attr(cls.c_str())) ? "" : "a " + cls;
  }
  if (t.rfind("collections.abc.Sequence", 0) == 0) {
    const std::string item = inner(t, 0);
    const std::string what = item.rfind(ns, 0) == 0 ? "a sequence of " + item.substr(ns.size())
                             : item == "tuple[object, object]"
                                 ? "a sequence of (vertices, faces) pairs"
                                 : "a sequence";
    if (PyUnicode_Check(v.ptr()) || PyBytes_Check(v.ptr()) || PyDict_Check(v.ptr()) ||
        !PySequence_Check(v.ptr()))
      return what;
    const auto seq = pybind11::reinterpret_borrow<pybind11::sequence>(v);
    for (std::size_t i = 0; i < seq.size(); ++i) {
      const pybind11::object e = seq[i];
      std::string bad;
      if (item.rfind(ns, 0) == 0) {
        const std::string cls = item.substr(ns.size());
        if (pybind11::hasattr(m, cls.c_str()) && !pybind11::isinstance(e, m.attr(cls.c_str())))
          bad = "a " + cls;
      } else if (item == "tuple[object, object]") {
        if (PyUnicode_Check(e.ptr()) || !PySequence_Check(e.ptr()) || PySequence_Size(e.ptr()) != 2)
          bad = "a (vertices, faces) pair";
        PyErr_Clear();
      }
      if (!bad.empty()) {
        where = "[" + std::to_string(i) + "]";
        item_out = e;
        return bad;
      }
    }
    return "";
  }
  if (t.find("numpy.typing.") != std::string::npos) {
    std::string dtype = "float64";
    for (const char* d : {"float32", "uint8", "int32", "float64"})
      if (t.find(std::string("numpy.") + d) != std::string::npos) {
        dtype = d;
        break;
      }
    const bool integer = dtype == "uint8" || dtype == "int32";
    const auto q = t.find("\"[");
    const std::string shape = q == std::string::npos ? "" : t.substr(q + 1, t.find(']', q) - q);
    std::string what = shape == "[m, 3]"   ? "an array of shape (n, 3)"
                       : shape == "[m, 1]" ? "a 1-D array"
                       : shape == "[m, n]" ? "a 2-D array"
                                           : "an array " + shape;
    what += integer ? " of integers" : " of real numbers";
    if (strict) what += " (dtype " + dtype + ", C-contiguous)";
    if (PyUnicode_Check(v.ptr()) || PyBytes_Check(v.ptr()) || PyDict_Check(v.ptr()) || v.is_none())
      return what;
    pybind11::array a = pybind11::array::ensure(v);
    if (!a) return what;
    const char kind = a.dtype().kind();
    const bool kind_ok = integer ? (kind == 'i' || kind == 'u' || (kind == 'b' && dtype == "uint8"))
                                 : (kind == 'f' || kind == 'i' || kind == 'u');
    if (!kind_ok) return what;
    if (strict) {
      if (std::string(pybind11::str(a.dtype())) != dtype || !(a.flags() & pybind11::array::c_style))
        return what;
    }
    if (a.size() == 0) return "";
    const auto nd = a.ndim();
    if (shape == "[m, 3]" && !(nd == 2 && a.shape(1) == 3)) return what;
    if (shape == "[m, 1]" && !(nd == 1 || (nd == 2 && a.shape(1) == 1))) return what;
    if (shape == "[m, n]" && nd != 2) return what;
    return "";
  }
  return "";
}

/// Checks every argument bound to a typed parameter; throws std::invalid_argument (ValueError)
/// "<function>: <parameter> must be <what> (got <value>)" for the first that is not.
inline void check(const std::string& function, const std::vector<Parameter>& params,
                  const pybind11::args& args, const pybind11::kwargs& kwargs,
                  const pybind11::module_& m, bool strict) {
  for (std::size_t i = 0; i < params.size(); ++i) {
    pybind11::object v;
    if (i < args.size())
      v = args[i];
    else if (kwargs.contains(params[i].name.c_str()))
      v = kwargs[params[i].name.c_str()];
    else
      continue;
    std::string where;
    pybind11::object item = v;
    const std::string what = expected(v, params[i], m, strict, where, item);
    if (!what.empty())
      throw std::invalid_argument(function + ": " + params[i].name + where + " must be " + what +
                                  " (got " + got_text(item) + ")");
  }
}

/// The wrapped function: check, call, and name a TypeError of pybind11's casting.
inline pybind11::cpp_function wrap(const pybind11::module_& m, const pybind11::object& original,
                                   const std::string& function) {
  const std::string doc = pybind11::str(original.attr("__doc__"));
  const std::vector<Parameter> params = parse_signature(doc);
  const std::string name = pybind11::str(original.attr("__name__"));
  pybind11::options options;
  options.disable_function_signatures();
  return pybind11::cpp_function(
      [m, original, params, function, doc](const pybind11::args& args,
                                           const pybind11::kwargs& kwargs) -> pybind11::object {
        check(function, params, args, kwargs, m, false);
        try {
          return original(*args, **kwargs);
        } catch (pybind11::error_already_set& e) {
          if (!e.matches(PyExc_TypeError) ||
              std::string(e.what()).find("incompatible function arguments") == std::string::npos)
            throw;
          check(function, params, args, kwargs, m, true);
          throw std::invalid_argument(function + ": arguments of the wrong type (expected " +
                                      doc.substr(0, doc.find('\n')) + ")");
        }
      },
      pybind11::name(name.c_str()), pybind11::doc(doc.c_str()));
}

}  // namespace argument_types

/// Wraps every function of the module and every static method `from_state` of its classes.
inline void check_argument_types(pybind11::module_& m) {
  std::vector<std::pair<std::string, pybind11::object>> items;
  for (const auto& item : pybind11::reinterpret_borrow<pybind11::dict>(m.attr("__dict__")))
    items.emplace_back(pybind11::str(item.first),
                       pybind11::reinterpret_borrow<pybind11::object>(item.second));
  for (const auto& [key, value] : items) {
    if (key.rfind("_", 0) == 0) continue;
    if (PyCFunction_Check(value.ptr())) {
      m.attr(key.c_str()) = argument_types::wrap(m, value, key);
    } else if (PyType_Check(value.ptr()) && pybind11::hasattr(value, "from_state")) {
      value.attr("from_state") = pybind11::staticmethod(
          argument_types::wrap(m, value.attr("from_state"), key + ".from_state"));
    }
  }
}

}  // namespace light_transfer::python
