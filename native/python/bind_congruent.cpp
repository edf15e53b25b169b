#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <vector>

#include "bind.h"
#include "congruent_meshes.h"
#include "convert.h"

namespace py = pybind11;

namespace light_transfer::python {

void bind_congruent(py::module_& m) {
  const CongruenceParameters defaults;
  m.def(
      "find_congruent_meshes",
      [](const std::vector<std::pair<py::object, py::object>>& meshes,
         const py::object& tolerance_arg, const py::object& allow_reflection_arg,
         const py::object& progress) {
        const double tolerance =
            scalar_arg<double>(tolerance_arg, "find_congruent_meshes", "tolerance");
        const bool allow_reflection =
            scalar_arg<bool>(allow_reflection_arg, "find_congruent_meshes", "allow_reflection");
        std::vector<TriangleMesh> input;
        input.reserve(meshes.size());
        for (const auto& [V, F] : meshes)
          input.push_back(
              mesh_arg(V, F, "congruent meshes", "meshes[" + std::to_string(input.size()) + "]"));
        CongruenceParameters params;
        params.tolerance = tolerance;
        params.allow_reflection = allow_reflection;
        const ProgressCallback callback = wrap_progress(progress);
        std::vector<Congruence> found;
        {
          py::gil_scoped_release release;
          found = find_congruent_meshes(input, params, callback);
        }
        py::list out;
        for (const Congruence& c : found) {
          out.append(py::dict(py::arg("representative") = c.representative,
                              py::arg("rotation") = c.transform.rotation,
                              py::arg("scale") = c.transform.scale,
                              py::arg("translation") = c.transform.translation,
                              py::arg("mirrored") = c.mirrored, py::arg("error") = c.error));
        }
        return out;
      },
      py::arg("meshes"), py::arg("tolerance") = defaults.tolerance,
      py::arg("allow_reflection") = defaults.allow_reflection, py::arg("progress") = py::none(),
      "Groups meshes [(V, F), ...] (after intake) equal up to a similarity, vertex i to vertex i.\n"
      "Returns one dict per mesh: representative (lowest index of its class), rotation (3x3,\n"
      "det -1 if mirrored), scale, translation, mirrored, error (largest vertex deviation), with\n"
      "mesh ~= scale * rotation @ rep + translation.");
}

}  // namespace light_transfer::python
