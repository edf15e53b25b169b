// Bindings for the patch-synthesis transfer (METHOD.md 6b) and its image quilting.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "bind.h"
#include "convert.h"
#include "image_quilting.h"
#include "patch_synthesis.h"
#include "surface_parameterization.h"

namespace py = pybind11;

namespace light_transfer::python {
namespace {

MatrixX3d points3(const py::object& obj, const char* what) {
  return points_arg(obj, "synthesis", what);  // real numbers only: complex is not cast
}

/// overlap as a share of B in (0, 0.5], the binding's overlap=1/6.
SynthesisParameters synthesis_params(int block_size, double overlap, double tolerance,
                                     double threshold, std::uint64_t seed) {
  SynthesisParameters p;
  p.block_size = block_size;
  p.overlap = overlap;
  p.tolerance = tolerance;
  p.threshold = threshold;
  p.seed = seed;
  return p;
}

}  // namespace

void bind_synthesis(py::module_& m) {
  m.def(
      "transfer_synthesis",
      [](const VoxelShell& example_shell, const PartFrame& example_frame,
         const py::object& example_lights, const VoxelShell& target_shell,
         const PartFrame& target_frame, const py::object& block_size_arg,
         const py::object& overlap_arg, const py::object& tolerance_arg,
         const py::object& threshold_arg, const py::object& seed_arg, const py::object& progress) {
        const int block_size = scalar_arg<int>(block_size_arg, "transfer_synthesis", "block_size");
        const double overlap = scalar_arg<double>(overlap_arg, "transfer_synthesis", "overlap");
        const double tolerance =
            scalar_arg<double>(tolerance_arg, "transfer_synthesis", "tolerance");
        const double threshold =
            scalar_arg<double>(threshold_arg, "transfer_synthesis", "threshold");
        const std::uint64_t seed =
            scalar_arg<std::uint64_t>(seed_arg, "transfer_synthesis", "seed");
        const MatrixX3d lights = points3(example_lights, "example_lights");
        const SynthesisParameters p =
            synthesis_params(block_size, overlap, tolerance, threshold, seed);
        ProgressCallback callback = wrap_progress(progress);
        SynthesisReport rep;
        {
          py::gil_scoped_release release;
          rep = transfer_synthesis_report(example_shell, example_frame, lights, target_shell,
                                          target_frame, p, callback);
        }
        const Placements& out = rep.placements;
        py::dict d = placements_dict(out);
        d["block_size"] = rep.block_size;
        d["overlap"] = rep.overlap;
        d["align_offset"] = std::make_pair(rep.align_offset.x(), rep.align_offset.y());
        d["median_spacing"] = rep.median_spacing;
        d["lights_painted"] = rep.lights_painted;
        d["kind"] = rep.facade                                             ? "facade"
                    : rep.example_grid.kind == ParameterizationKind::Plane ? "plane"
                                                                           : "cylinder";
        d["facade_regions"] = rep.facade_regions;
        d["example_grid"] = std::make_pair(rep.example_grid.rows, rep.example_grid.cols);
        d["target_grid"] = std::make_pair(rep.target_grid.rows, rep.target_grid.cols);
        return d;
      },
      py::arg("example_shell"), py::arg("example_frame"), py::arg("example_lights"),
      py::arg("target_shell"), py::arg("target_frame"), py::arg("block_size") = 0,
      py::arg("overlap") = 1.0 / 6.0, py::arg("tolerance") = 0.1, py::arg("threshold") = 0.5,
      py::arg("seed") = 0, py::arg("progress") = py::none(),
      "Patch-synthesis transfer (METHOD.md 6b): parameterises both shells (plane or tower "
      "unwrap, texels of the voxel size), paints the example lights ((K, 3) world positions) as a "
      "light texture, quilts the target's texture (block_size texels, 0 = 4 x median spacing in "
      "[8, 64]; overlap share of the block; tolerance; seed) and turns peaks >= threshold into "
      "placements. Returns a dict of numpy arrays: voxel (M,), positions (M, 3) target voxel "
      "centres, source_a = source_b (M,) example light indices, blend (M,) zeros; and the figures "
      "kind ('facade' when the facade lattices placed them, else the texture's 'plane' or "
      "'cylinder'), facade_regions (the target's major planar regions), example_grid and "
      "target_grid (rows, cols), block_size, overlap, align_offset, "
      "median_spacing (texels), lights_painted. Frames must be aligned (align_frame). Raises "
      "ValueError for bad input, Cancelled on request.");

  m.def(
      "shell_texel_grid",
      [](const VoxelShell& shell, const PartFrame& frame, const py::object& points) {
        const MatrixX3d pts = points.is_none() ? MatrixX3d() : points3(points, "points");
        TexelGrid g;
        {
          py::gil_scoped_release release;
          g = parameterize_shell(shell, frame, choose_parameterization(shell, frame, pts));
        }
        py::dict d;
        d["kind"] = g.kind == ParameterizationKind::Plane ? "plane" : "cylinder";
        d["axis"] = g.axis;
        d["rows"] = g.rows;
        d["cols"] = g.cols;
        d["texel_size"] = g.texel_size;
        d["uv"] = g.uv;
        d["voxel_texel"] = g.voxel_texel;
        d["row_perimeter"] = g.row_perimeter;
        int valid = 0;
        for (int t = 0; t < g.rows * g.cols; ++t) valid += g.texel_start[t + 1] > g.texel_start[t];
        d["valid_texels"] = valid;
        return d;
      },
      py::arg("shell"), py::arg("frame"), py::arg("points") = py::none(),
      "The 2-D texel grid synthesis uses for a shell (kind chosen from the frame and the optional "
      "(K, 3) points that matter, e.g. lights): dict with kind ('plane' | 'cylinder'), axis, "
      "rows, cols, texel_size, uv (N, 2) texel coordinates per voxel, voxel_texel (N,) texel "
      "index or -1, row_perimeter (rows,) texels per row of a tower unwrap (empty for a plane), "
      "valid_texels.");

  m.def(
      "quilt_image",
      [](const Eigen::Ref<const ImageF>& value, const Eigen::Ref<const MaskU8>& valid,
         const Eigen::Ref<const LabelI>& label, const Eigen::Ref<const MaskU8>& canvas_valid,
         const py::object& block_size_arg, const py::object& overlap_arg,
         const py::object& tolerance_arg, const py::object& seed_arg,
         const py::object& align_weight_arg, const py::object& progress) {
        const int block_size = scalar_arg<int>(block_size_arg, "quilt_image", "block_size");
        const int overlap = scalar_arg<int>(overlap_arg, "quilt_image", "overlap");
        const double tolerance = scalar_arg<double>(tolerance_arg, "quilt_image", "tolerance");
        const std::uint64_t seed = scalar_arg<std::uint64_t>(seed_arg, "quilt_image", "seed");
        const double align_weight =
            scalar_arg<double>(align_weight_arg, "quilt_image", "align_weight");
        MaskedImage src;
        src.value = value;
        src.valid = valid;
        src.label = label;
        const MaskU8 canvas = canvas_valid;
        QuiltParameters p;
        p.block_size = block_size;
        p.overlap = overlap;
        p.tolerance = tolerance;
        p.seed = seed;
        p.align_weight = align_weight;
        ProgressCallback callback = wrap_progress(progress);
        QuiltResult r;
        {
          py::gil_scoped_release release;
          r = quilt_image(src, canvas, p, callback);
        }
        Eigen::MatrixXi blocks(static_cast<Eigen::Index>(r.blocks.size()), 4);
        for (std::size_t k = 0; k < r.blocks.size(); ++k)
          blocks.row(static_cast<Eigen::Index>(k)) << r.blocks[k].row, r.blocks[k].col,
              r.blocks[k].source_row, r.blocks[k].source_col;
        return py::make_tuple(r.image.value, r.image.label, blocks);
      },
      py::arg("value"), py::arg("valid"), py::arg("label"), py::arg("canvas_valid"),
      py::arg("block_size") = 16, py::arg("overlap") = 3, py::arg("tolerance") = 0.1,
      py::arg("seed") = 0, py::arg("align_weight") = 0.0, py::arg("progress") = py::none(),
      "Efros-Freeman quilting of a float32 image (value, uint8 valid, int32 label; all H x W) onto "
      "a canvas with the uint8 mask canvas_valid: returns (value, label, blocks) with blocks rows "
      "(row, col, source_row, source_col). Raises ValueError for bad input.");
}

}  // namespace light_transfer::python
