// The table of parameter ranges (parameter_ranges.h) as data, for every Python front end.
#include <pybind11/pybind11.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "bind.h"
#include "convert.h"
#include "parameter_ranges.h"

namespace py = pybind11;

namespace light_transfer::python {
namespace {

/// An integer bound as a Python int, a real one (or an infinite one) as a float.
py::object bound(const ParameterRange& r, double value) {
  if (r.type == ParameterType::real || std::isinf(value)) return py::float_(value);
  return py::int_(static_cast<std::int64_t>(value));
}

}  // namespace

void bind_ranges(py::module_& m) {
  py::dict table;
  for (const ParameterRange& r : kParameterRanges) {
    py::dict d;
    const bool seed = r.type == ParameterType::seed;
    d["type"] = r.type == ParameterType::real ? "float" : "int";
    d["min"] = seed ? py::int_(0) : bound(r, r.min);
    d["max"] = seed ? py::int_(std::numeric_limits<std::uint64_t>::max()) : bound(r, r.max);
    d["min_exclusive"] = r.min_open;
    d["max_exclusive"] = r.max_open;
    d["zero_allowed"] = r.zero_means_auto;
    const bool soft = r.soft_min != 0.0 || r.soft_max != 0.0;
    d["soft_min"] = soft ? bound(r, r.soft_min) : d["min"];
    d["soft_max"] = soft ? bound(r, r.soft_max) : d["max"];
    d["text"] = range_text(r);
    d["why"] = std::string(r.why);
    d["stage"] = std::string(r.stage);
    table[py::str(std::string(r.name))] = d;
  }
  m.attr("PARAMETER_RANGES") = table;
  m.def(
      "check_parameter",
      [](const std::string& stage, const std::string& name, const py::object& value_arg) {
        const double value = scalar_arg<double>(value_arg, "check_parameter", "value");
        check_parameter(stage, name, value);
      },
      py::arg("stage"), py::arg("name"), py::arg("value"),
      "Raises ValueError '<stage>: <name> must be in <range> (got <value>)' when value is "
      "outside the core's range of the parameter (native/parameter_ranges.h).");
}

}  // namespace light_transfer::python
