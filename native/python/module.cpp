// The private compiled module light_transfer._native: one bind_<area> per area of the core.
#include <pybind11/pybind11.h>

#include "argument_types.h"
#include "bind.h"
#include "progress.h"

namespace py = pybind11;

PYBIND11_MODULE(_native, m) {
  m.doc() = "Native core of Light Transfer (use the light_transfer package, not this module).";
  m.attr("__version__") = LIGHT_TRANSFER_VERSION;
  py::register_exception<light_transfer::Cancelled>(m, "Cancelled", PyExc_RuntimeError);
  light_transfer::python::bind_mesh(m);
  light_transfer::python::bind_segmentation(m);
  light_transfer::python::bind_voxels(m);
  light_transfer::python::bind_transfer(m);
  light_transfer::python::bind_mst(m);
  light_transfer::python::bind_synthesis(m);
  light_transfer::python::bind_congruent(m);
  light_transfer::python::bind_ranges(m);
  light_transfer::python::check_argument_types(m);  // after every binding
  py::module_::import("atexit").attr("register")(
      py::cpp_function(&light_transfer::python::stop_native_calls_at_exit));
}
