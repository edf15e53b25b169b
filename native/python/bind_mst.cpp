// Bindings for the MST transfer (METHOD.md 6a) and the refinement (METHOD.md 7).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>

#include <sstream>
#include <stdexcept>
#include <string>

#include "bind.h"
#include "convert.h"
#include "mst_transfer.h"
#include "pca_frame.h"
#include "refine_lights.h"
#include "voxel_shell.h"

namespace py = pybind11;

namespace light_transfer::python {
namespace {

/// An (N, cols) array-like of numbers as a row-major double matrix; ValueError naming `what`.
Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> matrix_from(
    const py::handle& obj, const std::string& stage, const char* what, py::ssize_t cols) {
  py::array arr = py::array::ensure(obj);
  if (!arr) throw std::invalid_argument(stage + ": " + what + " must be an array of numbers");
  const char kind = arr.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw std::invalid_argument(stage + ": " + what + " must hold numbers");
  const bool ok = cols > 0 ? arr.ndim() == 2 && arr.shape(1) == cols : arr.ndim() == 1;
  if (!ok) {
    std::ostringstream msg;
    msg << stage << ": " << what << " must have shape " << (cols > 0 ? "(N, 3)" : "(N,)")
        << ", got (";
    for (py::ssize_t d = 0; d < arr.ndim(); ++d) msg << (d ? ", " : "") << arr.shape(d);
    msg << ")";
    throw std::invalid_argument(msg.str());
  }
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(arr);
  const py::ssize_t n = a.shape(0);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> out(n,
                                                                             cols > 0 ? cols : 1);
  if (n > 0) std::copy(a.data(), a.data() + a.size(), out.data());
  return out;
}

MatrixX3d points_from(const py::handle& obj, const std::string& stage, const char* what) {
  return matrix_from(obj, stage, what, 3);
}

VectorXd vector_from(const py::handle& obj, const std::string& stage, const char* what) {
  return matrix_from(obj, stage, what, 0).col(0);
}

VectorXi indices_from(const py::handle& obj, const std::string& stage, const char* what) {
  py::array arr = py::array::ensure(obj);
  if (!arr || (arr.dtype().kind() != 'i' && arr.dtype().kind() != 'u') || arr.ndim() != 1)
    throw std::invalid_argument(stage + ": " + what + " must be a 1-D array of integers");
  auto a = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(arr);
  VectorXi out(a.shape(0));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    if (a.data()[i] < INT32_MIN || a.data()[i] > INT32_MAX)
      throw std::invalid_argument(stage + ": " + what + " holds an index out of range");
    out[i] = static_cast<int>(a.data()[i]);
  }
  return out;
}

TriangleMesh mesh_from(const py::object& V, const py::object& F, const std::string& stage) {
  TriangleMesh mesh;
  mesh.V = points_from(V, stage, "V");
  py::array arr = py::array::ensure(F);
  if (!arr || (arr.dtype().kind() != 'i' && arr.dtype().kind() != 'u') || arr.ndim() != 2 ||
      arr.shape(1) != 3)
    throw std::invalid_argument(stage + ": F must be an (F, 3) array of integers");
  auto a = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(arr);
  mesh.F.resize(a.shape(0), 3);
  for (py::ssize_t i = 0; i < a.size(); ++i) {
    if (a.data()[i] < 0 || a.data()[i] >= mesh.V.rows())
      throw std::invalid_argument(stage + ": F holds a vertex index outside [0, #V)");
    mesh.F.data()[i] = static_cast<int>(a.data()[i]);
  }
  return mesh;
}

py::object item(const py::object& mapping, const char* key, const std::string& stage,
                const char* what) {
  if (!py::hasattr(mapping, "__getitem__"))
    throw std::invalid_argument(stage + ": " + what + " must be a mapping of arrays");
  try {
    py::object value = mapping[key];
    return value;
  } catch (py::error_already_set&) {
    throw std::invalid_argument(stage + ": " + what + " has no '" + key + "'");
  }
}

}  // namespace

void bind_mst(py::module_& m) {
  m.def(
      "transfer_mst",
      [](const VoxelShell& example_shell, const PartFrame& example_frame,
         const py::object& example_lights, const VoxelShell& target_shell,
         const PartFrame& target_frame, const py::object& insertion_factor_arg,
         const py::object& merge_ratio_arg, const py::object& progress) {
        const double insertion_factor =
            scalar_arg<double>(insertion_factor_arg, "transfer_mst", "insertion_factor");
        const double merge_ratio =
            scalar_arg<double>(merge_ratio_arg, "transfer_mst", "merge_ratio");
        const MatrixX3d lights = points_from(example_lights, "mst transfer", "example_lights");
        MstParameters params;
        params.insertion_factor = insertion_factor;
        params.merge_ratio = merge_ratio;
        ProgressCallback callback = wrap_progress(progress);
        Placements out;
        MstTree tree;
        {
          py::gil_scoped_release release;
          out = transfer_mst(example_shell, example_frame, lights, target_shell, target_frame,
                             params, callback, &tree);
        }
        py::dict t;
        t["edges"] = tree.edges;
        t["example_length"] = tree.example_length;
        t["target_length"] = tree.target_length;
        t["kind"] = tree.kind;
        t["attach"] = tree.attach;
        t["mapped"] = tree.mapped;
        py::dict d = placements_dict(out);
        d["tree"] = t;
        return d;
      },
      py::arg("example_shell"), py::arg("example_frame"), py::arg("example_lights"),
      py::arg("target_shell"), py::arg("target_frame"), py::arg("insertion_factor") = 1.0,
      py::arg("merge_ratio") = 0.5, py::arg("progress") = py::none(),
      "Transfers the example lights ((K, 3) world positions) from the example shell onto the "
      "target "
      "shell by the geodesic MST pattern (METHOD.md 6a); the frames must be aligned (align_frame). "
      "Returns a dict of numpy arrays: voxel (target shell voxel per light), positions (M, 3), "
      "source_a, source_b (example light indices), blend (arc-length fraction from a to b), and "
      "tree (edges, example_length, target_length, kind 0 geodesic / 1 join / 2 coincident, "
      "attach, mapped).  Raises ValueError for bad input, Cancelled when progress returns False.");

  m.def(
      "signed_surface_offsets",
      [](const py::object& V, const py::object& F, const py::object& points) {
        const TriangleMesh mesh = mesh_from(V, F, "refine");
        const MatrixX3d p = points_from(points, "refine", "points");
        py::gil_scoped_release release;
        return signed_surface_offsets(mesh, p);
      },
      py::arg("V"), py::arg("F"), py::arg("points"),
      "(P,) signed distance of each point to the triangles (V, F), positive on the side the "
      "surface normal (the angle-weighted pseudo-normal at edges and corners) points to.");

  m.def(
      "refine_lights",
      [](const py::object& V, const py::object& F, const py::object& placements,
         const py::object& example_lights, const py::object& example_offsets,
         const py::object& merge_distance_arg, const py::object& progress) {
        const double merge_distance =
            scalar_arg<double>(merge_distance_arg, "refine_lights", "merge_distance");
        const std::string stage = "refine";
        ProgressCallback callback = wrap_progress(progress);
        const TriangleMesh target = mesh_from(V, F, stage);
        Placements pl;
        pl.positions = points_from(item(placements, "positions", stage, "placements"), stage,
                                   "placements['positions']");
        pl.source_a = indices_from(item(placements, "source_a", stage, "placements"), stage,
                                   "placements['source_a']");
        pl.source_b = indices_from(item(placements, "source_b", stage, "placements"), stage,
                                   "placements['source_b']");
        pl.blend = vector_from(item(placements, "blend", stage, "placements"), stage,
                               "placements['blend']");
        Lights ex;
        ex.positions = points_from(item(example_lights, "positions", stage, "example_lights"),
                                   stage, "example_lights['positions']");
        ex.colors = points_from(item(example_lights, "colors", stage, "example_lights"), stage,
                                "example_lights['colors']");
        ex.energies = vector_from(item(example_lights, "energies", stage, "example_lights"), stage,
                                  "example_lights['energies']");
        ex.radii = vector_from(item(example_lights, "radii", stage, "example_lights"), stage,
                               "example_lights['radii']");
        const VectorXd offsets = vector_from(example_offsets, stage, "example_offsets");
        RefineParameters params;
        params.merge_distance = merge_distance;
        Lights out;
        VectorXi kept;
        {
          py::gil_scoped_release release;
          out = refine_lights(target, pl, ex, offsets, params, &kept, callback);
        }
        py::dict d;
        d["positions"] = out.positions;
        d["colors"] = out.colors;
        d["energies"] = out.energies;
        d["radii"] = out.radii;
        d["kept"] = kept;
        return d;
      },
      py::arg("V"), py::arg("F"), py::arg("placements"), py::arg("example_lights"),
      py::arg("example_offsets"), py::arg("merge_distance") = 0.0, py::arg("progress") = py::none(),
      "Refines placements (a mapping with positions, source_a, source_b, blend, e.g. the result "
      "of transfer_mst) onto the target triangles (V, F) (METHOD.md 7): snap to the closest "
      "surface point, offset along the normal by the blended example_offsets, merge lights closer "
      "than merge_distance (the lower index is kept), and inherit colours, energies and radii "
      "from example_lights (a mapping with positions, colors, energies, radii).  Returns a dict "
      "with positions, colors, energies, radii and kept (placement index of each light).  Raises "
      "ValueError for bad input, Cancelled when progress returns False.");
}

}  // namespace light_transfer::python
