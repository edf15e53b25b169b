#include "sdf_segmentation.h"

#include <CGAL/mesh_segmentation.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/abandonable_call.h"
#include "detail/cancel_flag.h"
#include "detail/cgal_surface_mesh.h"
#include "detail/sdf_graph_cut.h"
#include "detail/sdf_rays.h"
#include "detail/segmentation_parts.h"
#include "parameter_ranges.h"

namespace light_transfer {

namespace {

using detail::CgalSurfaceMesh;
using Face = CgalSurfaceMesh::Face_index;
constexpr double kPi = 3.14159265358979323846;
constexpr const char* kStage = "segmentation";

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument(std::string(kStage) + ": " + what);
}

void validate_sdf_parameters(double cone_angle, int rays) {
  check_parameter(kStage, "cone_angle", cone_angle);  // the table in parameter_ranges.h
  check_parameter(kStage, "rays", rays);
}

void validate(const SegmentationParameters& params) {
  validate_sdf_parameters(params.cone_angle, params.rays);
  check_parameter(kStage, "clusters", params.clusters);  // the table in parameter_ranges.h
  check_parameter(kStage, "smoothing", params.smoothing);
  check_parameter(kStage, "min_part_area", params.min_part_area);
  check_parameter(kStage, "merge_contrast", params.merge_contrast);
  check_parameter(kStage, "concavity_weight", params.concavity_weight);
}

/// CGAL SDF with post-processing.  Returns CGAL's normalised [0, 1] values and the world-unit
/// values; both empty-range cases (no value at all, all equal) give a constant field.
struct SdfField {
  std::vector<double> normalized;
  VectorXd world;
  bool constant = false;
};

/// The surface mesh's points and its faces' corners in CGAL's order (target of halfedge(f),
/// next, prev), as SDF_calculation reads them.
void cgal_corners(const CgalSurfaceMesh& mesh, MatrixX3d& V, MatrixX3i& F) {
  V.resize(static_cast<Eigen::Index>(mesh.number_of_vertices()), 3);
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    V.row(static_cast<Eigen::Index>(v.idx())) << p.x(), p.y(), p.z();
  }
  F.resize(static_cast<Eigen::Index>(mesh.number_of_faces()), 3);
  for (Face f : mesh.faces()) {
    const auto h = mesh.halfedge(f);
    F.row(static_cast<Eigen::Index>(f.idx())) << static_cast<int>(mesh.target(h).idx()),
        static_cast<int>(mesh.target(mesh.next(h)).idx()),
        static_cast<int>(mesh.target(mesh.prev(h)).idx());
  }
}

VectorXd raw_sdf(const CgalSurfaceMesh& mesh, double cone_angle, int rays,
                 const ProgressCallback& progress, double from, double to) {
  MatrixX3d V;
  MatrixX3i F;
  cgal_corners(mesh, V, F);
  return detail::sdf_ray_values(V, F, cone_angle, rays, progress, from, to, kStage);
}

SdfField compute_sdf(CgalSurfaceMesh& mesh, const SegmentationParameters& params,
                     const ProgressCallback& progress) {
  const std::size_t m = mesh.number_of_faces();
  const VectorXd raw = raw_sdf(mesh, params.cone_angle, params.rays, progress, 0.0, 0.6);
  std::vector<double> values(raw.data(), raw.data() + raw.size());

  SdfField field;
  field.world = VectorXd::Zero(static_cast<Eigen::Index>(m));
  const bool any_value = std::any_of(values.begin(), values.end(), [](double v) { return v >= 0; });
  if (!any_value) {
    field.normalized.assign(m, 0.0);
    field.constant = true;
    return field;
  }
  detail::CancelFlag cancel(progress, kStage, 0.6, 0.7);
  const auto [lo, hi] = detail::postprocess_sdf(mesh, values, cancel);
  field.constant = !(hi > lo);
  for (std::size_t f = 0; f < m; ++f) {
    // CGAL leaves the values un-normalised when they are all equal.
    field.world(static_cast<Eigen::Index>(f)) =
        field.constant ? values[f] : lo + values[f] * (hi - lo);
  }
  field.normalized = std::move(values);
  return field;
}

Segmentation segment_normalized(const TriangleMesh& mesh, CgalSurfaceMesh& surface,
                                std::vector<double> normalized, bool constant, VectorXd world,
                                const SegmentationParameters& params,
                                const ProgressCallback& progress) {
  const std::size_t m = surface.number_of_faces();
  std::vector<int> segment(m, 0);
  // CGAL's graph cut takes &edge_weights[0] of an empty vector when no two faces share an edge
  // (undefined behaviour, found by tests/fuzz/fuzz_segmentation): such a mesh has nothing to
  // smooth, its connected parts are its faces.
  const bool shared_edge = std::any_of(surface.edges().begin(), surface.edges().end(),
                                       [&](auto e) { return !CGAL::is_border(e, surface); });
  if (!constant && shared_edge) {
    // At most one cluster per face (sdf_cluster_ids also bounds them by the distinct values).
    const auto clusters = std::min(static_cast<std::size_t>(params.clusters), m);
    detail::CancelFlag cancel(progress, kStage, 0.7, 0.9);
    const std::vector<std::size_t> ids =
        detail::sdf_cluster_ids(surface, normalized, clusters, params.smoothing, cancel);
    // Cluster ids, not CGAL's segment ids: their connected parts are the same.
    for (std::size_t f = 0; f < m; ++f) segment[f] = static_cast<int>(ids[f]);
  }
  report_progress(progress, 0.9, kStage);

  // Forming the parts (connected parts, then the merges: 0.6 s on 102k faces at load 14) has no
  // natural pieces: an abandonable call on copies of the mesh, so that a cancel need not wait.
  detail::CancelFlag cancel(progress, kStage, 0.9, 1.0);
  Segmentation result = detail::abandonable_call(
      cancel, 0.5,
      [V = MatrixX3d(mesh.V), F = MatrixX3i(mesh.F), segment = std::move(segment),
       sdf = std::move(world), params] {
        Segmentation out;
        out.sdf = sdf;
        out.labels = detail::connected_parts(F, segment, out.part_count);
        detail::merge_small_parts(V, F, params.min_part_area, out.labels, out.part_count);
        if (params.merge_contrast > 0.0) {
          detail::merge_similar_parts(V, F, out.sdf, params.merge_contrast, params.concavity_weight,
                                      out.labels, out.part_count);
        }
        return out;
      });
  report_progress(progress, 1.0, kStage);
  return result;
}

}  // namespace

VectorXd shape_diameter(const TriangleMesh& mesh, const SegmentationParameters& params,
                        const ProgressCallback& progress) {
  validate(params);
  CgalSurfaceMesh surface = detail::to_surface_mesh(mesh.V, mesh.F, kStage);
  return compute_sdf(surface, params, progress).world;
}

Segmentation segment_from_sdf(const TriangleMesh& mesh, const VectorXd& sdf,
                              const SegmentationParameters& params,
                              const ProgressCallback& progress) {
  validate(params);
  CgalSurfaceMesh surface = detail::to_surface_mesh(mesh.V, mesh.F, kStage);
  if (sdf.size() != mesh.F.rows()) {
    invalid("sdf has " + std::to_string(sdf.size()) + " values for " +
            std::to_string(mesh.F.rows()) + " faces");
  }
  if (!sdf.allFinite() || (sdf.array() < 0.0).any()) invalid("sdf values must be finite and >= 0");
  const double lo = sdf.minCoeff(), hi = sdf.maxCoeff();
  const bool constant = !(hi > lo);
  std::vector<double> normalized(static_cast<std::size_t>(sdf.size()), 0.0);
  if (!constant) {
    for (Eigen::Index f = 0; f < sdf.size(); ++f) {
      normalized[static_cast<std::size_t>(f)] = (sdf(f) - lo) / (hi - lo);
    }
  }
  return segment_normalized(mesh, surface, std::move(normalized), constant, sdf, params, progress);
}

Segmentation segment_sdf(const TriangleMesh& mesh, const SegmentationParameters& params,
                         const ProgressCallback& progress) {
  validate(params);
  CgalSurfaceMesh surface = detail::to_surface_mesh(mesh.V, mesh.F, kStage);
  SdfField field = compute_sdf(surface, params, progress);
  return segment_normalized(mesh, surface, std::move(field.normalized), field.constant,
                            std::move(field.world), params, progress);
}

VectorXd sdf_ray_values(const MatrixX3d& V, const MatrixX3i& F, double cone_angle, int rays,
                        const ProgressCallback& progress) {
  validate_sdf_parameters(cone_angle, rays);
  CgalSurfaceMesh surface = detail::to_surface_mesh(V, F, kStage);
  return raw_sdf(surface, cone_angle, rays, progress, 0.0, 1.0);
}

VectorXd cgal_sdf_values(const MatrixX3d& V, const MatrixX3i& F, double cone_angle, int rays) {
  validate_sdf_parameters(cone_angle, rays);
  CgalSurfaceMesh surface = detail::to_surface_mesh(V, F, "cgal sdf values");
  auto map = surface.add_property_map<Face, double>("f:sdf", 0.0).first;
  CGAL::sdf_values(surface, map, cone_angle, static_cast<std::size_t>(rays), false);
  VectorXd out(F.rows());
  for (Face f : surface.faces()) out(static_cast<Eigen::Index>(f.idx())) = map[f];
  return out;
}

}  // namespace light_transfer
