#include "bind.h"

namespace py = pybind11;

namespace light_transfer::python {

void bind_synthesis(py::module_& m) { (void)m; }

}  // namespace light_transfer::python
