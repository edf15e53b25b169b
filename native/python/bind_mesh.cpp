#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <string>

#include "bind.h"
#include "convert.h"
#include "mesh_intake.h"
#include "mesh_io.h"

namespace py = pybind11;

namespace light_transfer::python {

void bind_mesh(py::module_& m) {
  m.def(
      "read_mesh_file",
      [](const std::string& path, const py::object& progress) {
        const ProgressCallback callback = wrap_progress(progress);
        MeshFile file;
        {
          py::gil_scoped_release release;
          file = read_mesh_file(path, callback);
        }
        return py::make_tuple(file.mesh.V, file.mesh.F, file.face_to_polygon, file.polygon_count);
      },
      py::arg("path"), py::arg("progress") = py::none(),
      "Reads a mesh file (OBJ, OFF, PLY, STL, ...) with CGAL::IO::read_polygon_soup and\n"
      "fan-triangulates its polygons.  Returns (V float64 (n, 3), F int32 (m, 3),\n"
      "face_to_polygon int32 (m,), polygon_count).  Raises ValueError naming the path when the\n"
      "file is missing or unreadable.  progress(fraction, 'reading mesh file') is called at\n"
      "least every 0.05 s while the file is read; returning False raises Cancelled.");

  m.def(
      "intake_mesh",
      [](const py::object& V, const py::object& F, const py::object& weld_tolerance_arg,
         const py::object& progress) {
        const double weld_tolerance =
            scalar_arg<double>(weld_tolerance_arg, "intake_mesh", "weld_tolerance");
        const TriangleMesh mesh = mesh_arg(V, F, "mesh intake");
        const MatrixX3d& vertices = mesh.V;
        const MatrixX3i& faces = mesh.F;
        IntakeParameters params;
        params.weld_tolerance = weld_tolerance;
        const ProgressCallback callback = wrap_progress(progress);
        IntakeResult result;
        {
          py::gil_scoped_release release;
          result = intake_mesh(vertices, faces, params, callback);
        }
        py::dict out;
        out["V"] = result.mesh.V;
        out["F"] = result.mesh.F;
        out["face_to_input"] = result.face_to_input;
        out["input_to_face"] = result.input_to_face;
        out["dropped_degenerate"] = result.dropped_degenerate;
        out["welded_vertices"] = result.welded_vertices;
        out["split_vertices"] = result.split_vertices;
        out["flipped_components"] = result.flipped_components;
        return out;
      },
      py::arg("V"), py::arg("F"), py::arg("weld_tolerance") = IntakeParameters{}.weld_tolerance,
      py::arg("progress") = py::none(),
      "Validates and repairs a triangle soup (weld, drop degenerate faces, CGAL soup repair and\n"
      "orientation, non-manifold vertices split).  Returns a dict with V (n, 3), F (m, 3),\n"
      "face_to_input (m,), input_to_face (#F,; -1 = dropped degenerate face) and counts\n"
      "dropped_degenerate, welded_vertices, split_vertices, flipped_components.  Raises\n"
      "ValueError for empty arrays, NaN/infinite coordinates, out-of-range indices or no\n"
      "non-degenerate triangle.");
}

}  // namespace light_transfer::python
