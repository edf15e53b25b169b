#include "orient_parts.h"

#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <utility>

#include "detail/cancel_flag.h"
#include "detail/refine_surface_query.h"
#include "example_preparation.h"
#include "pca_frame.h"

namespace light_transfer {

bool has_boundary(const TriangleMesh& mesh) {
  std::map<std::pair<int, int>, int> uses;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = mesh.F(f, c), b = mesh.F(f, (c + 1) % 3);
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  for (const auto& [edge, count] : uses)
    if (count == 1) return true;
  return false;
}

namespace {

/// The linear part of the map from the target's world into the example's world through the two
/// frames' unit cubes: A = Ae diag(span_e / span_t) At^T.
Matrix3d target_to_example(const PartFrame& example, const PartFrame& target) {
  const Vector3d scale = (example.hi - example.lo).cwiseQuotient(target.hi - target.lo);
  return example.axes * scale.asDiagonal() * target.axes.transpose();
}

/// Area-weighted agreement of the target's face normals with the example's carried over:
/// positive when they agree.
double normal_vote(const TriangleMesh& example, const detail::SurfaceQuery& example_query,
                   const PartFrame& example_frame, const TriangleMesh& target,
                   const PartFrame& target_frame, int max_faces) {
  const Matrix3d a = target_to_example(example_frame, target_frame);
  const Matrix3d normal_map = a.transpose();  // example normals -> target (inverse transpose)
  const Eigen::Index m = target.F.rows();
  const Eigen::Index count = std::min<Eigen::Index>(m, max_faces);
  double vote = 0.0;
  for (Eigen::Index k = 0; k < count; ++k) {
    const Eigen::Index f = k * m / count;
    const Vector3d p0 = target.V.row(target.F(f, 0)).transpose();
    const Vector3d p1 = target.V.row(target.F(f, 1)).transpose();
    const Vector3d p2 = target.V.row(target.F(f, 2)).transpose();
    const Vector3d n = (p1 - p0).cross(p2 - p0);  // |n| = twice the area
    if (!(n.norm() > 0.0)) continue;
    const Vector3d c = (p0 + p1 + p2) / 3.0;
    MatrixX3d point(1, 3);
    point.row(0) = c.transpose();
    const Vector3d in_example =
        from_unit_cube(example_frame, to_unit_cube(target_frame, point)).row(0).transpose();
    const detail::SurfaceHit hit = example_query.closest(in_example);
    if (hit.face < 0) continue;
    const Vector3d e0 = example.V.row(example.F(hit.face, 0)).transpose();
    const Vector3d e1 = example.V.row(example.F(hit.face, 1)).transpose();
    const Vector3d e2 = example.V.row(example.F(hit.face, 2)).transpose();
    const Vector3d carried = normal_map * (e1 - e0).cross(e2 - e0).normalized();
    if (!(carried.norm() > 0.0)) continue;
    vote += n.dot(carried.normalized());
  }
  return vote;
}

/// How much worse than the alignment its mirror through the part's sheet may fit and still
/// count as fitting as well (unit-cube Chamfer distances of random surface samples differ by
/// their sampling alone).
constexpr double kSidesAlikeTolerance = 0.1;

/// Whether the geometry cannot tell the target's two sides apart: the alignment turned half a
/// turn about either in-plane axis (the least-variance axis, the sheet's normal, reversed with
/// it; det stays +1) fits the example's samples as well as the alignment does.  A flat pane or
/// sign board is such a part, and align_frame's choice between the two turns is then a tie that
/// says nothing of which way the target faces: its own winding stands.
bool sides_alike(const MatrixX3d& example_unit, const PartFrame& aligned,
                 const MatrixX3d& target_samples) {
  const double fit = chamfer_distance(example_unit, to_unit_cube(aligned, target_samples));
  for (const int a : {0, 1}) {
    PartFrame turned = aligned;
    for (const int axis : {a, 2}) {
      turned.axes.col(axis) *= -1.0;
      turned.lo[axis] = -aligned.hi[axis];
      turned.hi[axis] = -aligned.lo[axis];
    }
    const double other = chamfer_distance(example_unit, to_unit_cube(turned, target_samples));
    if (other <= fit * (1.0 + kSidesAlikeTolerance) + 1e-12) return true;
  }
  return false;
}

}  // namespace

int orient_open_parts(const std::vector<TransferPart>& example_parts,
                      std::vector<TransferPart>& target_parts, const PartMatches& matches,
                      std::uint64_t seed, int max_faces, const ProgressCallback& progress) {
  detail::CancelFlag cancel(progress, "orienting open parts");
  const int nt = static_cast<int>(target_parts.size());
  std::vector<char> open(nt, 0), used(example_parts.size(), 0);
  tbb::parallel_for(0, nt, [&](int t) {
    // The mesh the part came from: a segment of a closed mesh is open but already outward.
    const TransferPart& part = target_parts[t];
    open[t] = matches.match[t] >= 0 && has_boundary(part.whole ? *part.whole : part.geometry);
  });
  for (int t = 0; t < nt; ++t)
    if (open[t]) used[matches.match[t]] = 1;
  const int ne = static_cast<int>(example_parts.size());
  std::vector<std::optional<SurfaceFrame>> frames(ne);
  std::vector<MatrixX3d> units(ne);
  std::vector<std::unique_ptr<detail::SurfaceQuery>> queries(ne);
  tbb::parallel_for(0, ne, [&](int e) {
    if (!used[e]) return;
    frames[e] = surface_frame(example_parts[e].geometry, seed);
    units[e] = to_unit_cube(frames[e]->frame, frames[e]->samples);
    queries[e] = std::make_unique<detail::SurfaceQuery>(example_parts[e].geometry);
  });
  std::vector<char> flip(nt, 0);
  tbb::parallel_for(0, nt, [&](int t) {
    if (!open[t] || !cancel.poll(static_cast<double>(t) / nt)) return;
    const int e = matches.match[t];
    const TriangleMesh& target = target_parts[t].geometry;
    const SurfaceFrame own = surface_frame(target, seed);
    const PartFrame frame = aligned_target_frame(*frames[e], own, target);
    flip[t] = normal_vote(example_parts[e].geometry, *queries[e], frames[e]->frame, target, frame,
                          max_faces) < 0.0 &&
              !sides_alike(units[e], frame, own.samples);
  });
  cancel.check(1.0);
  int flipped = 0;
  for (int t = 0; t < nt; ++t) {
    if (!flip[t]) continue;
    target_parts[t].geometry.F.col(1).swap(target_parts[t].geometry.F.col(2));
    ++flipped;
  }
  return flipped;
}

}  // namespace light_transfer
