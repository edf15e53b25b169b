// Part matching, the auto method and the one-call pipeline.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "bind.h"
#include "convert.h"
#include "layout_classifier.h"
#include "part_descriptor.h"
#include "transfer_lights.h"

namespace py = pybind11;

namespace light_transfer::python {
namespace {

/// A flat property `name` of TransferParameters for the field `field` of its member `stage`.
template <class Stage, class T>
void bind_member(py::class_<TransferParameters>& c, const char* name,
                 Stage TransferParameters::*stage, T Stage::*field) {
  c.def_property(
      name, [stage, field](const TransferParameters& p) { return p.*stage.*field; },
      [stage, field](TransferParameters& p, T v) { p.*stage.*field = v; });
}

std::vector<TriangleMesh> to_meshes(const py::sequence& meshes, const char* what) {
  std::vector<TriangleMesh> out;
  out.reserve(py::len(meshes));
  for (const py::handle& item : meshes) {
    auto pair = item.cast<py::tuple>();
    if (pair.size() != 2)
      throw std::invalid_argument(std::string("transfer: each of ") + what +
                                  " must be a (vertices, faces) pair");
    out.push_back(mesh_arg(pair[0], pair[1], "transfer",
                           std::string(what) + "[" + std::to_string(out.size()) + "]"));
  }
  return out;
}

py::dict figures_dict(const PartFigures& f) {
  py::dict d;
  d["light_count"] = f.light_count;
  d["area"] = f.area;
  d["density"] = f.density;
  d["median_mst_edge"] = f.median_mst_edge;
  d["median_nn_distance"] = f.median_nn_distance;
  return d;
}

py::dict report_dict(const TransferReport& r) {
  py::list examples, targets;
  for (std::size_t i = 0; i < r.example_parts.size(); ++i) {
    const ExamplePartReport& e = r.example_parts[i];
    py::dict d;
    d["index"] = i;
    d["mesh"] = e.mesh;
    d["label"] = e.label;
    d["face_count"] = e.face_count;
    d["method"] = e.method.empty() ? py::object(py::none()) : py::object(py::str(e.method));
    d["method_source"] = e.method_source;
    d["chain_share"] = e.chain_share;
    d["linearity"] = e.linearity;
    d["planarity"] = e.planarity;
    d["figures"] = figures_dict(e.figures);
    examples.append(d);
  }
  for (const TargetPartReport& t : r.target_parts) {
    py::dict d;
    d["target"] = t.target;
    d["label"] = t.label;
    d["face_count"] = t.face_count;
    d["example_part"] = t.example_part;
    d["match_distance"] = t.match_distance;
    d["method"] = t.method.empty() ? py::object(py::none()) : py::object(py::str(t.method));
    d["voxel_size"] = t.voxel_size;
    d["merged_across_parts"] = t.merged_across_parts;
    d["figures"] = figures_dict(t.figures);
    d["example_figures"] = figures_dict(t.example_figures);
    py::dict ratios;
    ratios["density"] = t.density_ratio;
    ratios["median_mst_edge"] = t.mst_edge_ratio;
    ratios["median_nn_distance"] = t.nn_distance_ratio;
    d["ratios"] = ratios;
    d["skipped"] = t.skipped.empty() ? py::object(py::none()) : py::object(py::str(t.skipped));
    d["copy_of"] = t.copy_of < 0 ? py::object(py::none()) : py::object(py::int_(t.copy_of));
    targets.append(d);
  }
  py::dict timings;
  for (const auto& [stage, s] : r.timings) timings[py::str(stage)] = s;
  py::dict d;
  d["example_parts"] = examples;
  d["target_parts"] = targets;
  d["timings"] = timings;
  d["seconds"] = r.seconds;
  d["threads"] = r.threads;
  d["solved_targets"] = r.solved_targets;
  d["preparations"] = r.preparations;
  d["peak_voxels"] = r.peak_voxels;
  return d;
}

}  // namespace

void bind_transfer(py::module_& m) {
  py::class_<PartDescriptor>(m, "PartDescriptor",
                             "Position-, rotation- and scale-invariant descriptor of a part.")
      .def_readonly("d2", &PartDescriptor::d2)
      .def_readonly("pca", &PartDescriptor::pca)
      .def_readonly("sdf", &PartDescriptor::sdf)
      .def_readonly("area", &PartDescriptor::area)
      .def_readonly("mean_pair", &PartDescriptor::mean_pair);

  m.def(
      "describe_part",
      [](const py::object& vertices, const py::object& faces, const VectorXd& sdf, int d2_samples,
         int d2_bins, int sdf_bins, std::uint64_t seed) {
        TriangleMesh mesh;
        mesh.V = points_arg(vertices, "part descriptor", "vertices");
        mesh.F = faces_arg(faces, mesh.V.rows(), "part descriptor", "faces");
        DescriptorParameters p;
        p.d2_samples = d2_samples;
        p.d2_bins = d2_bins;
        p.sdf_bins = sdf_bins;
        p.seed = seed;
        py::gil_scoped_release release;
        return describe_part(mesh, sdf, p);
      },
      py::arg("vertices"), py::arg("faces"), py::arg("sdf") = VectorXd(),
      py::arg("d2_samples") = DescriptorParameters{}.d2_samples,
      py::arg("d2_bins") = DescriptorParameters{}.d2_bins,
      py::arg("sdf_bins") = DescriptorParameters{}.sdf_bins, py::arg("seed") = 0,
      "Descriptor of one part (D2, PCA extent ratios, SDF histogram); sdf: per-face SDF or empty.");
  m.def(
      "descriptor_distance",
      [](const PartDescriptor& a, const PartDescriptor& b) { return descriptor_distance(a, b); },
      py::arg("a"), py::arg("b"), "Weighted L1 / chi-squared distance between two descriptors.");
  m.def(
      "match_parts",
      [](const std::vector<PartDescriptor>& examples, const std::vector<PartDescriptor>& targets,
         double max_distance) {
        VectorXd distances;
        VectorXi match = match_parts(examples, targets, max_distance, &distances);
        return py::make_tuple(match, distances);
      },
      py::arg("examples"), py::arg("targets"), py::arg("max_distance") = kDefaultMaxMatchDistance,
      "(match, distances): nearest example per target, -1 past max_distance.");
  m.attr("DEFAULT_MAX_MATCH_DISTANCE") = kDefaultMaxMatchDistance;

  m.def(
      "classify_layout",
      [](const MatrixX3d& lights) {
        const LayoutClassification c = classify_layout(lights);
        py::dict d;
        d["method"] = layout_method_name(c.method);
        d["chain_share"] = c.chain_share;
        d["linearity"] = c.linearity;
        d["planarity"] = c.planarity;
        d["regularity"] = c.regularity;
        d["mean_neighbours"] = c.mean_neighbours;
        d["median_spacing"] = c.median_spacing;
        return d;
      },
      py::arg("lights"),
      "Auto layout method of an example part's lights: dict with method ('mst' | 'synthesis') "
      "and the figures it was chosen from.");

  // The flat names of TransferOptions over the composed stage structs (one source of truth).
  py::class_<TransferParameters> tp(m, "TransferParameters",
                                    "Every parameter of a run (see TransferOptions in api.py); "
                                    "the flat names map onto the stage structs.");
  tp.def(py::init<>())
      .def_readwrite("method", &TransferParameters::method)
      .def_readwrite("method_overrides", &TransferParameters::method_overrides)
      .def_readwrite("segment_example", &TransferParameters::segment_example)
      .def_readwrite("segment_targets", &TransferParameters::segment_targets)
      .def_readwrite("reuse_copies", &TransferParameters::reuse_copies)
      .def_readwrite("max_match_distance", &TransferParameters::max_match_distance)
      .def_readwrite("seed", &TransferParameters::seed)
      .def_readwrite("threads", &TransferParameters::threads)
      .def("validate", &validate_transfer_parameters,
           "Raises ValueError naming the first field out of range.");
  bind_member(tp, "clusters", &TransferParameters::segmentation, &SegmentationParameters::clusters);
  bind_member(tp, "smoothing", &TransferParameters::segmentation,
              &SegmentationParameters::smoothing);
  bind_member(tp, "min_part_area", &TransferParameters::segmentation,
              &SegmentationParameters::min_part_area);
  bind_member(tp, "resolution", &TransferParameters::voxelization,
              &VoxelizationParameters::resolution);
  bind_member(tp, "voxel_budget", &TransferParameters::voxelization,
              &VoxelizationParameters::voxel_budget);
  bind_member(tp, "insertion_factor", &TransferParameters::mst, &MstParameters::insertion_factor);
  bind_member(tp, "merge_ratio", &TransferParameters::mst, &MstParameters::merge_ratio);
  bind_member(tp, "block_size", &TransferParameters::synthesis, &SynthesisParameters::block_size);
  bind_member(tp, "overlap", &TransferParameters::synthesis, &SynthesisParameters::overlap);
  bind_member(tp, "tolerance", &TransferParameters::synthesis, &SynthesisParameters::tolerance);
  bind_member(tp, "threshold", &TransferParameters::synthesis, &SynthesisParameters::threshold);

  m.def(
      "stage_defaults",
      [] {
        const SegmentationParameters seg;
        const VoxelizationParameters vox;
        const MstParameters mst;
        const SynthesisParameters syn;
        py::dict d;
        d["clusters"] = seg.clusters;
        d["smoothing"] = seg.smoothing;
        d["min_part_area"] = seg.min_part_area;
        d["resolution"] = vox.resolution;
        d["voxel_budget"] = vox.voxel_budget;
        d["insertion_factor"] = mst.insertion_factor;
        d["merge_ratio"] = mst.merge_ratio;
        d["block_size"] = syn.block_size;
        d["overlap"] = syn.overlap;
        d["tolerance"] = syn.tolerance;
        d["threshold"] = syn.threshold;
        d["max_match_distance"] = kDefaultMaxMatchDistance;
        return d;
      },
      "The defaults of the stage structs themselves (SegmentationParameters, "
      "VoxelizationParameters, MstParameters, SynthesisParameters), by flat option name: what "
      "every front end must start from.");

  m.def(
      "transfer_lights",
      [](const py::sequence& example_parts, const MatrixX3d& positions, const MatrixX3d& colors,
         const VectorXd& energies, const VectorXd& radii, const py::sequence& targets,
         const TransferParameters& params, const py::object& progress) {
        const std::vector<TriangleMesh> examples = to_meshes(example_parts, "example_parts");
        const std::vector<TriangleMesh> target_meshes = to_meshes(targets, "targets");
        Lights lights{positions, colors, energies, radii};
        const ProgressCallback callback = wrap_progress(progress);
        TransferResult r;
        {
          py::gil_scoped_release release;
          r = transfer_lights(examples, lights, target_meshes, params, callback);
        }
        py::dict d;
        d["positions"] = r.lights.positions;
        d["colors"] = r.lights.colors;
        d["energies"] = r.lights.energies;
        d["radii"] = r.lights.radii;
        d["target"] = r.target;
        d["example_part"] = r.example_part;
        d["method"] = r.method;
        d["source_a"] = r.source_a;
        d["source_b"] = r.source_b;
        d["blend"] = r.blend;
        d["report"] = report_dict(r.report);
        return d;
      },
      py::arg("example_parts"), py::arg("positions"), py::arg("colors"), py::arg("energies"),
      py::arg("radii"), py::arg("targets"), py::arg("params") = TransferParameters{},
      py::arg("progress") = py::none(),
      "Runs the whole pipeline.  example_parts, targets: sequences of (vertices (n, 3) float64, "
      "faces (m, 3) int32); lights: positions (K, 3), colors (K, 3), energies (K,), radii (K,). "
      "Returns a dict with positions, colors, energies, radii, target, example_part, method and "
      "report.  The GIL is released for the whole run; progress(fraction, stage) -> bool|None.");
}

}  // namespace light_transfer::python
