// Part matching, the auto method and the one-call pipeline.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "argument_types.h"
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
      [stage, field, name](TransferParameters& p, const py::object& v) {
        p.*stage.*field = scalar_arg<T>(v, "TransferParameters", name);
      });
}

/// A scalar property `name` of TransferParameters: ValueError for a value of the wrong kind or
/// past its type (the ranges are validate()'s).
template <class T>
void bind_field(py::class_<TransferParameters>& c, const char* name, T TransferParameters::*field) {
  c.def_property(
      name, [field](const TransferParameters& p) { return p.*field; },
      [field, name](TransferParameters& p, const py::object& v) {
        p.*field = scalar_arg<T>(v, "TransferParameters", name);
      });
}

std::vector<TriangleMesh> to_meshes(const py::sequence& meshes, const char* what) {
  std::vector<TriangleMesh> out;
  out.reserve(py::len(meshes));
  for (const py::handle& item : meshes) {
    if (PyUnicode_Check(item.ptr()) || PyBytes_Check(item.ptr()) || !PySequence_Check(item.ptr()) ||
        PySequence_Size(item.ptr()) != 2) {
      PyErr_Clear();
      throw std::invalid_argument(std::string("transfer: each of ") + what +
                                  " must be a (vertices, faces) pair");
    }
    const auto pair = py::reinterpret_borrow<py::sequence>(item);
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
    d["warning"] = t.warning.empty() ? py::object(py::none()) : py::object(py::str(t.warning));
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

py::dict result_dict(const TransferResult& r) {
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
}

void bind_stages(py::module_& m);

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
      [](const py::object& vertices, const py::object& faces, const VectorXd& sdf,
         const py::object& d2_samples_arg, const py::object& d2_bins_arg,
         const py::object& sdf_bins_arg, const py::object& seed_arg) {
        const int d2_samples = scalar_arg<int>(d2_samples_arg, "describe_part", "d2_samples");
        const int d2_bins = scalar_arg<int>(d2_bins_arg, "describe_part", "d2_bins");
        const int sdf_bins = scalar_arg<int>(sdf_bins_arg, "describe_part", "sdf_bins");
        const std::uint64_t seed = scalar_arg<std::uint64_t>(seed_arg, "describe_part", "seed");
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
         const py::object& max_distance_arg) {
        const double max_distance =
            scalar_arg<double>(max_distance_arg, "match_parts", "max_distance");
        VectorXd distances;
        VectorXi match = match_parts(examples, targets, max_distance, &distances);
        return py::make_tuple(match, distances);
      },
      py::arg("examples"), py::arg("targets"), py::arg("max_distance") = kDefaultMaxMatchDistance,
      "(match, distances): nearest example per target, -1 past max_distance.");
  m.attr("DEFAULT_MAX_MATCH_DISTANCE") = kDefaultMaxMatchDistance;

  m.def(
      "classify_layout",
      [](const MatrixX3d& lights, const py::object& progress) {
        const ProgressCallback callback = wrap_progress(progress);
        LayoutClassification c;
        {
          py::gil_scoped_release release;
          c = classify_layout(lights, {}, callback);
        }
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
      py::arg("lights"), py::arg("progress") = py::none(),
      "Auto layout method of an example part's lights: dict with method ('mst' | 'synthesis') "
      "and the figures it was chosen from.  progress(fraction, stage) is called as \"classifying "
      "light layouts\" past 8,192 lights (at least every 0.05 s); returning False raises "
      "Cancelled.");

  // The flat names of TransferOptions over the composed stage structs (one source of truth).
  py::class_<TransferParameters> tp(m, "TransferParameters",
                                    "Every parameter of a run (see TransferOptions in api.py); "
                                    "the flat names map onto the stage structs.");
  tp.def(py::init<>())
      .def_readwrite("method", &TransferParameters::method)
      .def_readwrite("method_overrides", &TransferParameters::method_overrides)
      .def("validate", &validate_transfer_parameters,
           "Raises ValueError naming the first field out of range.");
  bind_field(tp, "segment_example", &TransferParameters::segment_example);
  bind_field(tp, "segment_targets", &TransferParameters::segment_targets);
  bind_field(tp, "reuse_copies", &TransferParameters::reuse_copies);
  bind_field(tp, "max_match_distance", &TransferParameters::max_match_distance);
  bind_field(tp, "seed", &TransferParameters::seed);
  bind_field(tp, "threads", &TransferParameters::threads);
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
        return result_dict(r);
      },
      py::arg("example_parts"), py::arg("positions"), py::arg("colors"), py::arg("energies"),
      py::arg("radii"), py::arg("targets"), py::arg("params") = TransferParameters{},
      py::arg("progress") = py::none(),
      "Runs the whole pipeline.  example_parts, targets: sequences of (vertices (n, 3) float64, "
      "faces (m, 3) int32); lights: positions (K, 3), colors (K, 3), energies (K,), radii (K,). "
      "Returns a dict with positions, colors, energies, radii, target, example_part, method and "
      "report.  The GIL is released for the whole run; progress(fraction, stage) -> bool|None.");
  bind_stages(m);
}

}  // namespace light_transfer::python

// The stage API (issue 8): intake -> copies -> plan -> execute (per shard) -> merge -> expand.
// Each intermediate type pickles through a dict of plain values (numpy arrays, lists, numbers,
// strings); PreparationCache does not (it lives in one process).
namespace light_transfer::python {
namespace {

template <class T>
T get(const py::dict& d, const char* key) {
  if (!d.contains(key))
    throw std::invalid_argument(std::string("stages: the state has no '") + key + "'");
  try {
    return d[key].cast<T>();
  } catch (const py::cast_error&) {
    throw std::invalid_argument(
        std::string("stages: the state's '") + key + "' has the wrong type (" +
        std::string(py::str(py::type::handle_of(d[key]).attr("__name__"))) + ")");
  }
}

std::string none_or(const py::handle& v) { return v.is_none() ? "" : v.cast<std::string>(); }

py::dict lights_state(const Lights& l) {
  return py::dict(py::arg("positions") = l.positions, py::arg("colors") = l.colors,
                  py::arg("energies") = l.energies, py::arg("radii") = l.radii);
}

Lights lights_from(const py::dict& d) {
  return {get<MatrixX3d>(d, "positions"), get<MatrixX3d>(d, "colors"), get<VectorXd>(d, "energies"),
          get<VectorXd>(d, "radii")};
}

py::dict part_state(const TransferPart& p) {
  return py::dict(py::arg("mesh") = p.mesh, py::arg("label") = p.label,
                  py::arg("vertices") = p.geometry.V, py::arg("faces") = p.geometry.F,
                  py::arg("sdf") = p.sdf);
}

TransferPart part_from(const py::dict& d) {
  return {get<int>(d, "mesh"), get<int>(d, "label"),
          TriangleMesh{get<MatrixX3d>(d, "vertices"), get<MatrixX3i>(d, "faces")},
          get<VectorXd>(d, "sdf")};
}

py::dict descriptor_state(const PartDescriptor& p) {
  return py::dict(py::arg("d2") = p.d2, py::arg("pca") = p.pca, py::arg("sdf") = p.sdf,
                  py::arg("area") = p.area, py::arg("mean_pair") = p.mean_pair);
}

PartDescriptor descriptor_from(const py::dict& d) {
  return {get<VectorXd>(d, "d2"), get<Eigen::Vector2d>(d, "pca"), get<VectorXd>(d, "sdf"),
          get<double>(d, "area"), get<double>(d, "mean_pair")};
}

LayoutMethod method_named(const std::string& name) {
  if (name == "mst") return LayoutMethod::mst;
  if (name == "synthesis") return LayoutMethod::synthesis;
  throw std::invalid_argument("stages: unknown layout method '" + name + "'");
}

py::dict method_state(const ExampleMethod& m) {
  const LayoutClassification& c = m.classification;
  return py::dict(py::arg("method") = layout_method_name(m.method), py::arg("source") = m.source,
                  py::arg("classified") = layout_method_name(c.method),
                  py::arg("chain_share") = c.chain_share, py::arg("linearity") = c.linearity,
                  py::arg("planarity") = c.planarity, py::arg("median_spacing") = c.median_spacing);
}

ExampleMethod method_from(const py::dict& d) {
  ExampleMethod m;
  m.method = method_named(get<std::string>(d, "method"));
  m.source = get<std::string>(d, "source");
  m.classification = {method_named(get<std::string>(d, "classified")),
                      get<double>(d, "chain_share"), get<double>(d, "linearity"),
                      get<double>(d, "planarity"), get<double>(d, "median_spacing")};
  return m;
}

template <class T, class F>
py::list list_of(const std::vector<T>& items, F&& state) {
  py::list out;
  for (const T& item : items) out.append(state(item));
  return out;
}

template <class T, class F>
std::vector<T> vector_of(const py::dict& d, const char* key, F&& from) {
  std::vector<T> out;
  for (const py::handle& item : get<py::list>(d, key)) {
    if (!PyDict_Check(item.ptr()))
      throw std::invalid_argument(std::string("stages: the state's '") + key + "' must hold dicts");
    out.push_back(from(py::reinterpret_borrow<py::dict>(item)));
  }
  return out;
}

py::dict plan_state(const TransferPlan& plan) {
  const ExampleLights& el = plan.example_lights;
  const PartMatches& mt = plan.matches;
  py::dict d;
  d["example_parts"] = list_of(plan.example_parts, part_state);
  d["target_parts"] = list_of(plan.target_parts, part_state);
  d["example_lights"] = py::dict(py::arg("lights") = list_of(el.lights, lights_state),
                                 py::arg("offsets") = el.offsets, py::arg("rows") = el.rows);
  d["matches"] = py::dict(py::arg("example") = list_of(mt.example, descriptor_state),
                          py::arg("target") = list_of(mt.target, descriptor_state),
                          py::arg("match") = mt.match, py::arg("distance") = mt.distance,
                          py::arg("sdf_term") = mt.sdf_term);
  d["methods"] = list_of(plan.methods, method_state);
  d["timings"] = plan.timings;
  return d;
}

TransferPlan plan_from(const py::dict& d) {
  TransferPlan plan;
  plan.example_parts = vector_of<TransferPart>(d, "example_parts", part_from);
  plan.target_parts = vector_of<TransferPart>(d, "target_parts", part_from);
  const auto el = get<py::dict>(d, "example_lights");
  plan.example_lights.lights = vector_of<Lights>(el, "lights", lights_from);
  plan.example_lights.offsets = get<std::vector<VectorXd>>(el, "offsets");
  plan.example_lights.rows = get<std::vector<std::vector<int>>>(el, "rows");
  const auto mt = get<py::dict>(d, "matches");
  plan.matches.example = vector_of<PartDescriptor>(mt, "example", descriptor_from);
  plan.matches.target = vector_of<PartDescriptor>(mt, "target", descriptor_from);
  plan.matches.match = get<VectorXi>(mt, "match");
  plan.matches.distance = get<VectorXd>(mt, "distance");
  plan.matches.sdf_term = get<bool>(mt, "sdf_term");
  plan.methods = vector_of<ExampleMethod>(d, "methods", method_from);
  plan.timings = get<std::vector<std::pair<std::string, double>>>(d, "timings");
  return plan;
}

py::dict copies_state(const TargetCopies& c) {
  py::list rotation, scale, translation;
  for (const SimilarityTransform& m : c.move) {
    rotation.append(m.rotation);
    scale.append(m.scale);
    translation.append(m.translation);
  }
  std::vector<bool> solve(c.solve.begin(), c.solve.end());
  return py::dict(py::arg("solve") = solve, py::arg("source") = c.source,
                  py::arg("rotation") = rotation, py::arg("scale") = scale,
                  py::arg("translation") = translation);
}

TargetCopies copies_from(const py::dict& d) {
  TargetCopies c;
  for (bool s : get<std::vector<bool>>(d, "solve")) c.solve.push_back(s ? 1 : 0);
  c.source = get<std::vector<int>>(d, "source");
  const auto r = get<std::vector<Matrix3d>>(d, "rotation");
  const auto s = get<std::vector<double>>(d, "scale");
  const auto t = get<std::vector<Vector3d>>(d, "translation");
  if (c.source.size() != c.solve.size() || r.size() != c.solve.size() ||
      s.size() != c.solve.size() || t.size() != c.solve.size())
    throw std::invalid_argument("stages: copies arrays differ in length");
  for (std::size_t i = 0; i < r.size(); ++i) c.move.push_back({r[i], s[i], t[i]});
  return c;
}

PartFigures figures_from(const py::dict& d) {
  return {get<int>(d, "light_count"), get<double>(d, "area"), get<double>(d, "density"),
          get<double>(d, "median_mst_edge"), get<double>(d, "median_nn_distance")};
}

ExamplePartReport example_row_from(const py::dict& d) {
  ExamplePartReport e;
  e.mesh = get<int>(d, "mesh");
  e.label = get<int>(d, "label");
  e.face_count = get<int>(d, "face_count");
  e.method = none_or(d["method"]);
  e.method_source = get<std::string>(d, "method_source");
  e.chain_share = get<double>(d, "chain_share");
  e.linearity = get<double>(d, "linearity");
  e.planarity = get<double>(d, "planarity");
  e.figures = figures_from(get<py::dict>(d, "figures"));
  return e;
}

TargetPartReport target_row_from(const py::dict& d) {
  TargetPartReport t;
  t.target = get<int>(d, "target");
  t.label = get<int>(d, "label");
  t.face_count = get<int>(d, "face_count");
  t.example_part = get<int>(d, "example_part");
  t.match_distance = get<double>(d, "match_distance");
  t.method = none_or(d["method"]);
  t.voxel_size = get<double>(d, "voxel_size");
  t.merged_across_parts = get<int>(d, "merged_across_parts");
  t.figures = figures_from(get<py::dict>(d, "figures"));
  t.example_figures = figures_from(get<py::dict>(d, "example_figures"));
  const auto ratios = get<py::dict>(d, "ratios");
  t.density_ratio = get<double>(ratios, "density");
  t.mst_edge_ratio = get<double>(ratios, "median_mst_edge");
  t.nn_distance_ratio = get<double>(ratios, "median_nn_distance");
  t.skipped = none_or(d["skipped"]);
  if (d.contains("warning")) t.warning = none_or(d["warning"]);
  t.copy_of = d["copy_of"].is_none() ? -1 : d["copy_of"].cast<int>();
  return t;
}

TransferReport report_from(const py::dict& d) {
  TransferReport r;
  r.example_parts = vector_of<ExamplePartReport>(d, "example_parts", example_row_from);
  r.target_parts = vector_of<TargetPartReport>(d, "target_parts", target_row_from);
  for (const auto& [stage, s] : get<py::dict>(d, "timings"))
    r.timings.emplace_back(stage.cast<std::string>(), s.cast<double>());
  r.seconds = get<double>(d, "seconds");
  r.threads = get<int>(d, "threads");
  r.solved_targets = get<int>(d, "solved_targets");
  r.preparations = get<int>(d, "preparations");
  r.peak_voxels = get<std::int64_t>(d, "peak_voxels");
  return r;
}

TransferResult result_from(const py::dict& d) {
  TransferResult r;
  r.lights = {get<MatrixX3d>(d, "positions"), get<MatrixX3d>(d, "colors"),
              get<VectorXd>(d, "energies"), get<VectorXd>(d, "radii")};
  r.target = get<VectorXi>(d, "target");
  r.example_part = get<VectorXi>(d, "example_part");
  r.method = get<std::vector<std::string>>(d, "method");
  r.source_a = get<VectorXi>(d, "source_a");
  r.source_b = get<VectorXi>(d, "source_b");
  r.blend = get<VectorXd>(d, "blend");
  r.report = report_from(get<py::dict>(d, "report"));
  return r;
}

py::list mesh_list(const std::vector<TriangleMesh>& meshes) {
  py::list out;
  for (const TriangleMesh& m : meshes) out.append(py::make_tuple(m.V, m.F));
  return out;
}

void bind_stage_types(py::module_& m) {
  py::class_<TransferPlan>(m, "TransferPlan",
                           "Parts, example lights per part, matches and methods (plan_transfer): "
                           "the input of execute_plan.  Pickles through state().")
      .def("state", &plan_state, "The plan as a dict of plain values (arrays, lists, numbers).")
      .def_static("from_state", &plan_from, py::arg("state"))
      .def_property_readonly("example_part_count",
                             [](const TransferPlan& p) { return p.example_parts.size(); })
      .def_property_readonly("target_part_meshes",
                             [](const TransferPlan& p) {
                               std::vector<int> out;
                               for (const TransferPart& t : p.target_parts) out.push_back(t.mesh);
                               return out;
                             })
      .def_property_readonly("match", [](const TransferPlan& p) { return p.matches.match; })
      .def_readonly("timings", &TransferPlan::timings)
      .def(py::pickle(&plan_state, &plan_from));
  py::class_<TargetCopies>(m, "TargetCopies",
                           "Which targets are solved and how each copy follows from its source.")
      .def("state", &copies_state)
      .def_static("from_state", &copies_from, py::arg("state"))
      .def_property_readonly(
          "solve",
          [](const TargetCopies& c) { return std::vector<bool>(c.solve.begin(), c.solve.end()); })
      .def_readonly("source", &TargetCopies::source)
      .def_property_readonly("scale",
                             [](const TargetCopies& c) {
                               std::vector<double> s;
                               for (const auto& t : c.move) s.push_back(t.scale);
                               return s;
                             })
      .def(py::pickle(&copies_state, &copies_from));
  py::class_<PreparationCache>(m, "PreparationCache",
                               "Example preparations kept across execute_plan calls of one "
                               "process, keyed by (example part, voxel step).  Not picklable.")
      .def(py::init<>())
      .def("__len__", &PreparationCache::size);
}

/// Stages 0-4: copies, intake, plan, shards.
void bind_planning(py::module_& m) {
  m.def(
      "find_target_copies",
      [](const py::sequence& targets, const TransferParameters& params,
         const py::object& progress) {
        const std::vector<TriangleMesh> t = to_meshes(targets, "targets");
        const ProgressCallback callback = wrap_progress(progress);
        py::gil_scoped_release release;
        return find_target_copies(t, params, callback);
      },
      py::arg("targets"), py::arg("params"), py::arg("progress") = py::none(),
      "Copies among the targets as given (similarities, before intake): a TargetCopies.");
  m.def(
      "intake_transfer_meshes",
      [](const py::sequence& example_parts, const py::sequence& targets, const py::object& copies,
         const py::object& progress) {
        const std::vector<TriangleMesh> e = to_meshes(example_parts, "example_parts");
        const std::vector<TriangleMesh> t = to_meshes(targets, "targets");
        const std::vector<char> solve = copies.is_none() ? std::vector<char>()
                                        : py::isinstance<TargetCopies>(copies)
                                            ? copies.cast<const TargetCopies&>().solve
                                            : throw std::invalid_argument(
                                                  "intake_transfer_meshes: copies must be a "
                                                  "TargetCopies or None (got " +
                                                  argument_types::got_text(copies) + ")");
        const ProgressCallback callback = wrap_progress(progress);
        std::vector<TriangleMesh> examples, meshes;
        {
          py::gil_scoped_release release;
          intake_all(e, t, solve, &examples, &meshes, callback);
        }
        return py::make_tuple(mesh_list(examples), mesh_list(meshes));
      },
      py::arg("example_parts"), py::arg("targets"), py::arg("copies") = py::none(),
      py::arg("progress") = py::none(),
      "Intake of every example mesh and every solved target -> (examples, targets), lists of "
      "(V, F) (copies left empty).");
  m.def(
      "plan_transfer",
      [](const py::sequence& examples, const MatrixX3d& positions, const MatrixX3d& colors,
         const VectorXd& energies, const VectorXd& radii, const py::sequence& targets,
         const TargetCopies& copies, const TransferParameters& params, const py::object& progress) {
        const std::vector<TriangleMesh> e = to_meshes(examples, "examples");
        const std::vector<TriangleMesh> t = to_meshes(targets, "targets");
        if (!copies.solve.empty() && copies.solve.size() != t.size())
          throw std::invalid_argument("stages: copies are for " +
                                      std::to_string(copies.solve.size()) + " targets, not " +
                                      std::to_string(t.size()));
        const Lights lights{positions, colors, energies, radii};
        const ProgressCallback callback = wrap_progress(progress);
        py::gil_scoped_release release;
        return plan_transfer(e, lights, t, copies.solve, params, callback);
      },
      py::arg("examples"), py::arg("positions"), py::arg("colors"), py::arg("energies"),
      py::arg("radii"), py::arg("targets"), py::arg("copies"), py::arg("params"),
      py::arg("progress") = py::none(),
      "Stages 1-4 on meshes after intake (copies.solve says which targets get parts).");
  m.def(
      "select_targets",
      [](const TransferPlan& plan, const py::object& targets) {
        return select_targets(plan, int_list_arg(targets, "select_targets", "targets"));
      },
      py::arg("plan"), py::arg("targets"),
      "The plan restricted to the target parts of the given target meshes (a shard).");
}

/// Stages 5-7 and after: execute, merge, expand.
void bind_execution(py::module_& m) {
  m.def(
      "execute_plan",
      [](const TransferPlan& plan, const TransferParameters& params, PreparationCache* cache,
         const py::object& progress) {
        const ProgressCallback callback = wrap_progress(progress);
        TransferResult r;
        {
          py::gil_scoped_release release;
          r = execute_plan(plan, params, callback, cache);
        }
        return result_dict(r);
      },
      py::arg("plan"), py::arg("params"), py::arg("cache") = py::none(),
      py::arg("progress") = py::none(),
      "Stages 5-7: the lights of the plan's target parts, a dict as transfer_lights returns.");
  m.def(
      "merge_results",
      [](const py::list& results) {
        std::vector<TransferResult> parts;
        for (const py::handle& r : results) {
          if (!PyDict_Check(r.ptr()))
            throw std::invalid_argument("merge_results: results[" + std::to_string(parts.size()) +
                                        "] must be a dict from execute_plan");
          parts.push_back(result_from(py::reinterpret_borrow<py::dict>(r)));
        }
        TransferResult merged;
        {
          py::gil_scoped_release release;
          merged = merge_results(parts);
        }
        return result_dict(merged);
      },
      py::arg("results"), "Concatenates execute_plan results of disjoint shards, in order.");
  m.def(
      "expand_copies",
      [](const py::dict& solved, const TargetCopies& copies) {
        const TransferResult r = result_from(solved);
        TransferResult out;
        {
          py::gil_scoped_release release;
          out = expand_copies(r, copies);
        }
        return result_dict(out);
      },
      py::arg("solved"), py::arg("copies"),
      "Every target's lights from the solved ones' (copies mapped by their similarity).");
}

void bind_stages(py::module_& m) {
  bind_stage_types(m);
  bind_planning(m);
  bind_execution(m);
}

}  // namespace
}  // namespace light_transfer::python
