// Bindings for the voxel shell, PCA frames and shell geodesics (numpy in, numpy out).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "argument_types.h"
#include "bind.h"
#include "convert.h"
#include "facade_turn.h"
#include "pca_frame.h"
#include "shell_geodesics.h"
#include "voxel_shell.h"

namespace py = pybind11;

namespace light_transfer::python {
namespace {

/// Converts an (N, 3) array-like of numbers into a MatrixX3d, with a ValueError naming `what`.
MatrixX3d points_from(const py::object& obj, const std::string& stage, const char* what) {
  py::array arr = py::array::ensure(obj);
  if (!arr) throw std::invalid_argument(stage + ": " + what + " must be an array of numbers");
  const char kind = arr.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw std::invalid_argument(stage + ": " + what + " must hold numbers");
  if (arr.ndim() != 2 || arr.shape(1) != 3) {
    std::ostringstream msg;
    msg << stage << ": " << what << " must have shape (N, 3), got (";
    for (py::ssize_t d = 0; d < arr.ndim(); ++d) msg << (d ? ", " : "") << arr.shape(d);
    msg << ")";
    throw std::invalid_argument(msg.str());
  }
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(arr);
  MatrixX3d out(a.shape(0), 3);
  if (a.shape(0) > 0) std::copy(a.data(), a.data() + a.size(), out.data());
  return out;
}

/// Converts an (F, 3) integer array into a MatrixX3i, checking the indices against nv.
MatrixX3i faces_from(const py::object& obj, Eigen::Index nv, const std::string& stage) {
  py::array arr = py::array::ensure(obj);
  if (!arr) throw std::invalid_argument(stage + ": F must be an array of integers");
  const char kind = arr.dtype().kind();
  if (kind != 'i' && kind != 'u')
    throw std::invalid_argument(stage + ": F must hold integer vertex indices");
  if (arr.ndim() != 2 || arr.shape(1) != 3)
    throw std::invalid_argument(stage + ": F must have shape (F, 3)");
  auto a = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(arr);
  MatrixX3i out(a.shape(0), 3);
  const std::int64_t* p = a.data();
  for (py::ssize_t i = 0; i < a.size(); ++i) {
    if (p[i] < 0 || p[i] >= nv) {
      std::ostringstream msg;
      msg << stage << ": face " << i / 3 << " has vertex index " << p[i] << " outside [0, " << nv
          << ")";
      throw std::invalid_argument(msg.str());
    }
    out.data()[i] = static_cast<int>(p[i]);
  }
  return out;
}

}  // namespace

void bind_voxels(py::module_& m) {
  m.attr("DEFAULT_VOXEL_BUDGET") = kDefaultVoxelBudget;

  py::class_<VoxelShell>(m, "VoxelShell",
                         "Surface-shell voxels: centres within h*sqrt(3)/2 of the surface, sorted "
                         "by (i, j, k); voxel (i, j, k) is centred at (i, j, k) * voxel_size.")
      .def_readonly("voxel_size", &VoxelShell::voxel_size, "h, world units")
      .def_readonly("ijk", &VoxelShell::ijk, "(N, 3) int32 voxel coordinates")
      .def_readonly("centers", &VoxelShell::centers, "(N, 3) world-space voxel centres")
      .def_readonly("closest_face", &VoxelShell::closest_face,
                    "(N,) index of the closest input triangle")
      .def_readonly("closest_point", &VoxelShell::closest_point,
                    "(N, 3) closest surface point, world units")
      .def_readonly("normal", &VoxelShell::normal, "(N, 3) unit normal of the closest triangle")
      .def("__len__", [](const VoxelShell& s) { return s.ijk.rows(); })
      .def(
          "find",
          [](const VoxelShell& s, const py::object& i, const py::object& j, const py::object& k) {
            return s.find(scalar_arg<int>(i, "VoxelShell.find", "i"),
                          scalar_arg<int>(j, "VoxelShell.find", "j"),
                          scalar_arg<int>(k, "VoxelShell.find", "k"));
          },
          py::arg("i"), py::arg("j"), py::arg("k"),
          "Index of voxel (i, j, k), or -1 when it is not a shell voxel.")
      .def("__repr__", [](const VoxelShell& s) {
        std::ostringstream o;
        o << "<VoxelShell " << s.ijk.rows() << " voxels, voxel_size=" << s.voxel_size << ">";
        return o.str();
      });

  m.def(
      "voxelize_shell",
      [](const py::object& V, const py::object& F, const py::object& voxel_size_arg,
         const py::object& voxel_budget_arg, const py::object& progress) {
        const double voxel_size =
            scalar_arg<double>(voxel_size_arg, "voxelize_shell", "voxel_size");
        const std::int64_t voxel_budget =
            scalar_arg<std::int64_t>(voxel_budget_arg, "voxelize_shell", "voxel_budget");
        TriangleMesh mesh;
        mesh.V = points_from(V, "voxelize", "V");
        mesh.F = faces_from(F, mesh.V.rows(), "voxelize");
        ProgressCallback callback = wrap_progress(progress);
        py::gil_scoped_release release;
        return voxelize_shell(mesh, voxel_size, voxel_budget, callback);
      },
      py::arg("V"), py::arg("F"), py::arg("voxel_size"),
      py::arg("voxel_budget") = kDefaultVoxelBudget, py::arg("progress") = py::none(),
      "Voxelizes the surface shell of the triangles (V: (N, 3) floats, F: (F, 3) ints) at voxel "
      "size h (world units): every voxel whose centre lies within h*sqrt(3)/2 of the surface. "
      "Raises ValueError for bad input or when about more than voxel_budget voxels would be made, "
      "Cancelled when progress(fraction, stage) returns False.");

  m.def(
      "facade_turn",
      [](const py::object& V, const py::object& F) {
        TriangleMesh mesh;
        mesh.V = points_from(V, "facade turn", "V");
        mesh.F = faces_from(F, mesh.V.rows(), "facade turn");
        return facade_turn(mesh);
      },
      py::arg("V"), py::arg("F"),
      "The 3 x 3 rotation about +Z that turns the mesh's walls square to the axes (the facing of "
      "the most vertical-face area onto x and y); the identity where no facing holds 0.3 of that "
      "area or the mesh stands square already (native/facade_turn.h).");

  m.def(
      "voxel_size_for",
      [](const py::object& V, const py::object& resolution_arg) {
        const int resolution = scalar_arg<int>(resolution_arg, "voxel_size_for", "resolution");
        return voxel_size_for(points_from(V, "voxel size", "V"), resolution);
      },
      py::arg("V"), py::arg("resolution"),
      "Voxel size h = longest bounding-box side of the points V / resolution.");
  m.def(
      "voxel_size_for_pair",
      [](const py::object& A, const py::object& B, const py::object& resolution_arg) {
        const int resolution = scalar_arg<int>(resolution_arg, "voxel_size_for_pair", "resolution");
        return voxel_size_for(points_from(A, "voxel size", "A"), points_from(B, "voxel size", "B"),
                              resolution);
      },
      py::arg("A"), py::arg("B"), py::arg("resolution"),
      "Voxel size for a pair of parts: the longest bounding-box side of the larger part / "
      "resolution (each box on its own).");

  py::class_<ShellGraph>(m, "ShellGraph",
                         "26-neighbour graph of a voxel shell with edge lengths h, h*sqrt(2), "
                         "h*sqrt(3), for geodesic distances and paths (Dijkstra).")
      .def(py::init([](const py::object& shell_arg) {
             if (!py::isinstance<VoxelShell>(shell_arg))
               throw std::invalid_argument("ShellGraph: shell must be a VoxelShell (got " +
                                           argument_types::got_text(shell_arg) + ")");
             const VoxelShell& shell = shell_arg.cast<const VoxelShell&>();
             py::gil_scoped_release release;
             return std::make_unique<ShellGraph>(shell);
           }),
           py::arg("shell"))
      .def_property_readonly("voxel_count", &ShellGraph::voxel_count)
      .def(
          "distances",
          [](const ShellGraph& g, const py::object& source_arg) {
            const int source = scalar_arg<int>(source_arg, "ShellGraph.distances", "source");
            py::gil_scoped_release release;
            return g.distances(source);
          },
          py::arg("source"),
          "(N,) geodesic distances in world units from voxel `source` (inf where unreachable).")
      .def(
          "distances_multi",
          [](const ShellGraph& g, const py::object& sources_arg) {
            const std::vector<int> sources =
                int_list_arg(sources_arg, "ShellGraph.distances_multi", "sources");
            std::vector<int> nearest;
            VectorXd d;
            {
              py::gil_scoped_release release;
              d = g.distances(sources, &nearest);
            }
            return py::make_tuple(
                d, VectorXi(Eigen::Map<VectorXi>(nearest.data(),
                                                 static_cast<Eigen::Index>(nearest.size()))));
          },
          py::arg("sources"),
          "(dist, nearest): distance to the nearest of the source voxels and the index into "
          "`sources` of that source (-1 where unreachable).")
      .def(
          "path",
          [](const ShellGraph& g, const py::object& a_arg, const py::object& b_arg) {
            const int a = scalar_arg<int>(a_arg, "ShellGraph.path", "a");
            const int b = scalar_arg<int>(b_arg, "ShellGraph.path", "b");
            double length = 0.0;
            std::vector<int> p;
            {
              py::gil_scoped_release release;
              p = g.path(a, b, &length);
            }
            return py::make_tuple(
                VectorXi(Eigen::Map<VectorXi>(p.data(), static_cast<Eigen::Index>(p.size()))),
                length);
          },
          py::arg("a"), py::arg("b"),
          "(indices, length): the shortest voxel path from a to b (both included; empty when "
          "unreachable) and its length in world units (inf when unreachable).");

  py::class_<PartFrame>(m, "PartFrame",
                        "A part's PCA frame: p_local = axes^T (p - centroid); "
                        "unit = (p_local - lo) / (hi - lo).")
      .def(py::init<>())
      .def_readwrite("centroid", &PartFrame::centroid, "(3,) centroid, world units")
      .def_readwrite("axes", &PartFrame::axes,
                     "(3, 3) columns: principal axes by decreasing variance, det +1")
      .def_readwrite("variances", &PartFrame::variances, "(3,) variances along the axes")
      .def_readwrite("lo", &PartFrame::lo, "(3,) per-axis minimum in the local frame")
      .def_readwrite("hi", &PartFrame::hi, "(3,) per-axis maximum in the local frame")
      .def_readwrite("ambiguous", &PartFrame::ambiguous,
                     "(3,) 1 where an axis sign (or order) is unsure")
      .def("__repr__", [](const PartFrame& f) {
        std::ostringstream o;
        o << "<PartFrame centroid=(" << f.centroid.transpose() << ") variances=("
          << f.variances.transpose() << ") ambiguous=(" << f.ambiguous.transpose() << ")>";
        return o.str();
      });

  m.def(
      "pca_frame",
      [](const py::object& points, const py::object& skew_tolerance_arg) {
        const double skew_tolerance =
            scalar_arg<double>(skew_tolerance_arg, "pca_frame", "skew_tolerance");
        const MatrixX3d p = points_from(points, "pca frame", "points");
        py::gil_scoped_release release;
        return pca_frame(p, skew_tolerance);
      },
      py::arg("points"), py::arg("skew_tolerance") = 0.05,
      "PCA frame of (N, 3) points: axes by decreasing variance, each signed by its third "
      "moment; weakly skewed or tied axes are flagged in `ambiguous`.");
  m.def(
      "to_unit_cube",
      [](const PartFrame& frame, const py::object& world) {
        return to_unit_cube(frame, points_from(world, "unit cube", "world"));
      },
      py::arg("frame"), py::arg("world"), "Maps (N, 3) world points into the frame's unit cube.");
  m.def(
      "from_unit_cube",
      [](const PartFrame& frame, const py::object& unit) {
        return from_unit_cube(frame, points_from(unit, "unit cube", "unit"));
      },
      py::arg("frame"), py::arg("unit"), "Inverse of to_unit_cube.");
  m.def(
      "align_frame",
      [](const PartFrame& example, const py::object& example_points, const PartFrame& target,
         const py::object& target_points) {
        const MatrixX3d e = points_from(example_points, "align frame", "example_points");
        const MatrixX3d t = points_from(target_points, "align frame", "target_points");
        py::gil_scoped_release release;
        return align_frame(example, e, target, t);
      },
      py::arg("example"), py::arg("example_points"), py::arg("target"), py::arg("target_points"),
      "Re-orients the target frame to match the example: where a frame is ambiguous, tries the "
      "allowed proper signed axis permutations and keeps the smallest unit-cube Chamfer distance.");
  m.def(
      "align_frames",
      [](const PartFrame& example, const py::object& example_points, const PartFrame& target,
         const py::object& target_points) {
        const MatrixX3d e = points_from(example_points, "align frames", "example_points");
        const MatrixX3d t = points_from(target_points, "align frames", "target_points");
        py::gil_scoped_release release;
        return align_frames(example, e, target, t);
      },
      py::arg("example"), py::arg("example_points"), py::arg("target"), py::arg("target_points"),
      "align_frame for both frames: where the example's variances tie, the example frame is also "
      "turned in the tied plane; returns (example frame, target frame).");
  m.def(
      "chamfer_distance",
      [](const py::object& a, const py::object& b) {
        const MatrixX3d pa = points_from(a, "chamfer distance", "a");
        const MatrixX3d pb = points_from(b, "chamfer distance", "b");
        py::gil_scoped_release release;
        return chamfer_distance(pa, pb);
      },
      py::arg("a"), py::arg("b"),
      "Symmetric Chamfer distance: the mean of the two directed mean nearest-neighbour "
      "distances.");
}

}  // namespace light_transfer::python
