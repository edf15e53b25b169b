#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bind.h"
#include "convert.h"
#include "sdf_segmentation.h"

namespace py = pybind11;

namespace light_transfer::python {

namespace {

SegmentationParameters make_parameters(double cone_angle, int rays, int clusters, double smoothing,
                                       double min_part_area) {
  SegmentationParameters params;
  params.cone_angle = cone_angle;
  params.rays = rays;
  params.clusters = clusters;
  params.smoothing = smoothing;
  params.min_part_area = min_part_area;
  return params;
}

py::tuple to_tuple(const Segmentation& s) { return py::make_tuple(s.labels, s.sdf, s.part_count); }

}  // namespace

void bind_segmentation(py::module_& m) {
  const SegmentationParameters defaults;
  m.attr("SEGMENTATION_DEFAULTS") =
      py::dict(py::arg("cone_angle") = defaults.cone_angle, py::arg("rays") = defaults.rays,
               py::arg("clusters") = defaults.clusters, py::arg("smoothing") = defaults.smoothing,
               py::arg("min_part_area") = defaults.min_part_area);

  m.def(
      "segment_sdf",
      [](const py::object& V, const py::object& F, const py::object& cone_angle_arg,
         const py::object& rays_arg, const py::object& clusters_arg,
         const py::object& smoothing_arg, const py::object& min_part_area_arg,
         const py::object& progress) {
        const double cone_angle = scalar_arg<double>(cone_angle_arg, "segment_sdf", "cone_angle");
        const int rays = scalar_arg<int>(rays_arg, "segment_sdf", "rays");
        const int clusters = scalar_arg<int>(clusters_arg, "segment_sdf", "clusters");
        const double smoothing = scalar_arg<double>(smoothing_arg, "segment_sdf", "smoothing");
        const double min_part_area =
            scalar_arg<double>(min_part_area_arg, "segment_sdf", "min_part_area");
        const TriangleMesh mesh = mesh_arg(V, F, "segmentation");
        const SegmentationParameters params =
            make_parameters(cone_angle, rays, clusters, smoothing, min_part_area);
        const ProgressCallback callback = wrap_progress(progress);
        Segmentation result;
        {
          py::gil_scoped_release release;
          result = segment_sdf(mesh, params, callback);
        }
        return to_tuple(result);
      },
      py::arg("V"), py::arg("F"), py::arg("cone_angle") = defaults.cone_angle,
      py::arg("rays") = defaults.rays, py::arg("clusters") = defaults.clusters,
      py::arg("smoothing") = defaults.smoothing, py::arg("min_part_area") = defaults.min_part_area,
      py::arg("progress") = py::none(),
      "SDF segmentation of a clean mesh (from intake_mesh) with CGAL: returns (labels int32 (m,),\n"
      "sdf float64 (m,) world units, part_count).  Parts are connected components of one CGAL\n"
      "segment; parts below min_part_area of the total area merge into their neighbour.");

  m.def(
      "shape_diameter",
      [](const py::object& V, const py::object& F, const py::object& cone_angle_arg,
         const py::object& rays_arg, const py::object& progress) {
        const double cone_angle =
            scalar_arg<double>(cone_angle_arg, "shape_diameter", "cone_angle");
        const int rays = scalar_arg<int>(rays_arg, "shape_diameter", "rays");
        const TriangleMesh mesh = mesh_arg(V, F, "shape diameter");
        SegmentationParameters params;
        params.cone_angle = cone_angle;
        params.rays = rays;
        const ProgressCallback callback = wrap_progress(progress);
        VectorXd sdf;
        {
          py::gil_scoped_release release;
          sdf = shape_diameter(mesh, params, callback);
        }
        return sdf;
      },
      py::arg("V"), py::arg("F"), py::arg("cone_angle") = defaults.cone_angle,
      py::arg("rays") = defaults.rays, py::arg("progress") = py::none(),
      "Post-processed SDF per face in world units (sdf_ray_values + CGAL "
      "sdf_values_postprocessing).");

  m.def(
      "segment_from_sdf",
      [](const py::object& V, const py::object& F, const Eigen::Ref<const VectorXd>& sdf,
         const py::object& clusters_arg, const py::object& smoothing_arg,
         const py::object& min_part_area_arg, const py::object& merge_contrast_arg,
         const py::object& concavity_weight_arg, const py::object& progress) {
        const int clusters = scalar_arg<int>(clusters_arg, "segment_from_sdf", "clusters");
        const double smoothing = scalar_arg<double>(smoothing_arg, "segment_from_sdf", "smoothing");
        const double min_part_area =
            scalar_arg<double>(min_part_area_arg, "segment_from_sdf", "min_part_area");
        const double merge_contrast =
            scalar_arg<double>(merge_contrast_arg, "segment_from_sdf", "merge_contrast");
        const double concavity_weight =
            scalar_arg<double>(concavity_weight_arg, "segment_from_sdf", "concavity_weight");
        const TriangleMesh mesh = mesh_arg(V, F, "segmentation");
        const VectorXd values = sdf;
        SegmentationParameters params =
            make_parameters(SegmentationParameters{}.cone_angle, SegmentationParameters{}.rays,
                            clusters, smoothing, min_part_area);
        params.merge_contrast = merge_contrast;
        params.concavity_weight = concavity_weight;
        const ProgressCallback callback = wrap_progress(progress);
        Segmentation result;
        {
          py::gil_scoped_release release;
          result = segment_from_sdf(mesh, values, params, callback);
        }
        return to_tuple(result);
      },
      py::arg("V"), py::arg("F"), py::arg("sdf"), py::arg("clusters") = defaults.clusters,
      py::arg("smoothing") = defaults.smoothing, py::arg("min_part_area") = defaults.min_part_area,
      py::arg("merge_contrast") = defaults.merge_contrast,
      py::arg("concavity_weight") = defaults.concavity_weight, py::arg("progress") = py::none(),
      "Segmentation from given per-face SDF values (e.g. from shape_diameter, to try several\n"
      "clusters/smoothing without recomputing SDF).  Returns (labels, sdf, part_count).");

  m.def(
      "sdf_ray_values",
      [](const py::object& V, const py::object& F, const py::object& cone_angle_arg,
         const py::object& rays_arg, const py::object& progress) {
        const double cone_angle =
            scalar_arg<double>(cone_angle_arg, "sdf_ray_values", "cone_angle");
        const int rays = scalar_arg<int>(rays_arg, "sdf_ray_values", "rays");
        const TriangleMesh mesh = mesh_arg(V, F, "sdf");
        const MatrixX3d& vertices = mesh.V;
        const MatrixX3i& faces = mesh.F;
        const ProgressCallback callback = wrap_progress(progress);
        VectorXd sdf;
        {
          py::gil_scoped_release release;
          sdf = sdf_ray_values(vertices, faces, cone_angle, rays, callback);
        }
        return sdf;
      },
      py::arg("V"), py::arg("F"), py::arg("cone_angle") = defaults.cone_angle,
      py::arg("rays") = defaults.rays, py::arg("progress") = py::none(),
      "Raw SDF values (no post-processing; -1 = no value) with CGAL's definition, the rays cast\n"
      "in parallel with Embree: the fast equivalent of cgal_sdf_values.");

  m.def(
      "cgal_sdf_values",
      [](const py::object& V, const py::object& F, const py::object& cone_angle_arg,
         const py::object& rays_arg) {
        const double cone_angle =
            scalar_arg<double>(cone_angle_arg, "cgal_sdf_values", "cone_angle");
        const int rays = scalar_arg<int>(rays_arg, "cgal_sdf_values", "rays");
        const TriangleMesh mesh = mesh_arg(V, F, "sdf");
        const MatrixX3d& vertices = mesh.V;
        const MatrixX3i& faces = mesh.F;
        VectorXd sdf;
        {
          py::gil_scoped_release release;
          sdf = cgal_sdf_values(vertices, faces, cone_angle, rays);
        }
        return sdf;
      },
      py::arg("V"), py::arg("F"), py::arg("cone_angle") = defaults.cone_angle,
      py::arg("rays") = defaults.rays,
      "A plain CGAL::sdf_values call (no post-processing; -1 = no value) on the mesh V, F as\n"
      "given: the benchmark baseline.");
}

}  // namespace light_transfer::python
