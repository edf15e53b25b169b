#include "refine_lights.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include "detail/cancel_flag.h"
#include "detail/refine_surface_query.h"

namespace light_transfer {

namespace {

/// Halvings of an offset that would put a light on the wrong side of the target surface.
constexpr int kMaxOffsetHalvings = 30;
/// Re-snap steps that bring an offset light to the wanted distance from the surface.
constexpr int kOffsetSteps = 8;

Vector3d row(const MatrixX3d& m, Eigen::Index i) { return Vector3d(m(i, 0), m(i, 1), m(i, 2)); }

void validate(const Placements& pl, const Lights& ex, const VectorXd& offsets,
              const RefineParameters& params) {
  const auto k = ex.positions.rows();
  if (ex.colors.rows() != k || ex.energies.size() != k || ex.radii.size() != k)
    throw std::invalid_argument("refine: example light arrays have different lengths");
  if (offsets.size() != k)
    throw std::invalid_argument("refine: example_offsets must have one value per example light");
  if (!offsets.allFinite() || !ex.colors.allFinite() || !ex.energies.allFinite() ||
      !ex.radii.allFinite())
    throw std::invalid_argument("refine: example light attributes must be finite");
  const auto n = pl.positions.rows();
  if (pl.source_a.size() != n || pl.source_b.size() != n || pl.blend.size() != n)
    throw std::invalid_argument("refine: placement arrays have different lengths");
  if (!pl.positions.allFinite()) throw std::invalid_argument("refine: placements must be finite");
  if (n > 0) {
    if (k == 0) throw std::invalid_argument("refine: placements but no example lights");
    if (pl.source_a.minCoeff() < 0 || pl.source_a.maxCoeff() >= k || pl.source_b.minCoeff() < 0 ||
        pl.source_b.maxCoeff() >= k)
      throw std::invalid_argument("refine: placement source index out of range");
    if (!(pl.blend.minCoeff() >= 0.0 && pl.blend.maxCoeff() <= 1.0))
      throw std::invalid_argument("refine: placement blend must be in [0, 1]");
  }
  if (!(params.merge_distance >= 0.0 && std::isfinite(params.merge_distance)))
    throw std::invalid_argument("refine: merge_distance must be finite and >= 0");
}

/// Indices (ascending) of the lights kept when every light closer than `distance` to an earlier
/// kept light is dropped: deterministic, keeps the lower index, averages nothing.
/// Ticks `cancel` (fractions 0.9..1) every 4096 lights.
std::vector<int> merge_near(const MatrixX3d& p, double distance, detail::CancelFlag& cancel) {
  std::vector<int> kept;
  if (!(distance > 0.0)) {
    for (Eigen::Index i = 0; i < p.rows(); ++i) kept.push_back(static_cast<int>(i));
    return kept;
  }
  // Cells past +-2^30 (far lights, a tiny distance) are clamped: converting them to int would be
  // undefined; lights in a clamped cell are still compared by their distance.
  auto cell = [&](const Vector3d& x) {
    return Eigen::Vector3i(
        (x / distance).array().floor().max(-1073741824.0).min(1073741824.0).cast<int>());
  };
  auto key = [](const Eigen::Vector3i& c) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.x()) & 0x1fffff) << 42) |
           (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.y()) & 0x1fffff) << 21) |
           (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.z()) & 0x1fffff));
  };
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    if ((i & 4095) == 0) cancel.tick(0.9 + 0.1 * static_cast<double>(i) / p.rows());
    const Vector3d x = row(p, i);
    const Eigen::Vector3i c = cell(x);
    bool near = false;
    for (int dx = -1; dx <= 1 && !near; ++dx)
      for (int dy = -1; dy <= 1 && !near; ++dy)
        for (int dz = -1; dz <= 1 && !near; ++dz) {
          const auto it = grid.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == grid.end()) continue;
          for (int j : it->second)
            if ((row(p, j) - x).norm() < distance) {
              near = true;
              break;
            }
        }
    if (near) continue;
    kept.push_back(static_cast<int>(i));
    grid[key(c)].push_back(static_cast<int>(i));
  }
  return kept;
}

/// A point at signed distance `offset` from the surface near the snapped point: offset along the
/// pseudo-normal, then re-snap and re-offset (p <- closest(p) + offset * normal(p)) until the
/// distance is right.  The iteration settles where one offset along the normal is not enough:
/// near concave edges (the bisector is only o / sqrt(2) from the walls) and, for lights inside a
/// solid, near convex edges.  If a step lands on the wrong side of the surface (a thin wall), the
/// last good point is kept; if the first one already does, the offset is halved until it does not.
/// refine_lights_along keeps a light offset along its carried direction while the surface stays
/// at least (1 - this) x the offset away from it (else another part of the surface is nearer).
constexpr double kAlongSlack = 0.05;

Vector3d offset_point(const detail::SurfaceQuery& query, const detail::SurfaceHit& hit,
                      double offset) {
  if (offset == 0.0) return hit.point;
  const double want = std::abs(offset);
  const auto signed_ok = [&](double d) { return d != 0.0 && (d > 0.0) == (offset > 0.0); };
  Vector3d p = hit.point + offset * hit.normal;
  bool have_good = false;
  Vector3d good = p;
  for (int s = 0; s < kOffsetSteps; ++s) {
    const detail::SurfaceHit at = query.closest(p);
    if (!signed_ok(at.signed_distance)) break;
    have_good = true;
    good = p;
    if (std::abs(std::abs(at.signed_distance) - want) <= 1e-6 * want) break;
    p = at.point + offset * at.normal;
  }
  if (have_good) return good;
  double t = 0.5 * offset;
  for (int h = 0; h < kMaxOffsetHalvings; ++h, t *= 0.5) {
    const Vector3d q = hit.point + t * hit.normal;
    if (signed_ok(query.closest(q).signed_distance)) return q;
  }
  return hit.point;
}

}  // namespace

VectorXd signed_surface_offsets(const TriangleMesh& mesh, const MatrixX3d& points,
                                VectorXi* closest_face) {
  if (!points.allFinite()) throw std::invalid_argument("refine: points must be finite");
  const detail::SurfaceQuery query(mesh);
  VectorXd out(points.rows());
  VectorXi faces(points.rows());
  tbb::parallel_for(Eigen::Index(0), points.rows(), [&](Eigen::Index i) {
    const detail::SurfaceHit hit = query.closest(row(points, i));
    out[i] = hit.signed_distance;
    faces[i] = hit.face;
  });
  if (closest_face) *closest_face = std::move(faces);
  return out;
}

Lights refine_lights(const TriangleMesh& target, const Placements& placements,
                     const Lights& example_lights, const VectorXd& example_offsets,
                     const RefineParameters& params, VectorXi* kept_out,
                     const ProgressCallback& progress) {
  return refine_lights_along(target, placements, example_lights, example_offsets,
                             OffsetDirections{}, params, kept_out, progress);
}

MatrixX3d surface_offset_directions(const TriangleMesh& mesh, const MatrixX3d& points,
                                    MatrixX3d* closest) {
  if (!points.allFinite()) throw std::invalid_argument("refine: points must be finite");
  const detail::SurfaceQuery query(mesh);
  MatrixX3d out = MatrixX3d::Zero(points.rows(), 3);
  if (closest) closest->resize(points.rows(), 3);
  tbb::parallel_for(Eigen::Index(0), points.rows(), [&](Eigen::Index i) {
    const Vector3d p = points.row(i).transpose();
    const Vector3d c = query.closest(p).point;
    if (closest) closest->row(i) = c.transpose();
    const Vector3d d = p - c;
    if (d.norm() > 0.0) out.row(i) = d.normalized().transpose();
  });
  return out;
}

Lights refine_lights_along(const TriangleMesh& target, const Placements& placements,
                           const Lights& example_lights, const VectorXd& example_offsets,
                           const OffsetDirections& directions, const RefineParameters& params,
                           VectorXi* kept_out, const ProgressCallback& progress) {
  validate(placements, example_lights, example_offsets, params);
  detail::CancelFlag cancel(progress, "refine");
  const bool along = directions.example.rows() > 0;
  if (along && (directions.example.rows() != example_lights.positions.rows() ||
                !directions.example.allFinite() || !directions.to_target.allFinite()))
    throw std::invalid_argument("refine: offset directions must be finite, one per example light");
  cancel.check(0.0);
  const detail::SurfaceQuery query(target, &cancel);
  cancel.check(0.1);
  const auto n = placements.positions.rows();
  Lights all;
  all.positions.resize(n, 3);
  all.colors.resize(n, 3);
  all.energies.resize(n);
  all.radii.resize(n);
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, n, 256), [&](const auto& range) {
    for (Eigen::Index i = range.begin(); i < range.end(); ++i) {
      if (!cancel.poll(0.1 + 0.8 * static_cast<double>(i) / n)) return;
      const int a = placements.source_a[i];
      const int b = placements.source_b[i];
      const double t = placements.blend[i];
      const double offset = (1.0 - t) * example_offsets[a] + t * example_offsets[b];
      const detail::SurfaceHit hit = query.closest(row(placements.positions, i));
      bool placed = false;
      if (along && offset != 0.0) {
        const Vector3d d =
            directions.to_target * ((1.0 - t) * directions.example.row(a).transpose() +
                                    t * directions.example.row(b).transpose());
        if (d.norm() > 0.0 && d.dot(hit.normal) * offset > 0.0) {
          const Vector3d q = hit.point + std::abs(offset) * d.normalized();
          const double s = query.closest(q).signed_distance;
          if ((s > 0.0) == (offset > 0.0) &&
              std::abs(s) >= (1.0 - kAlongSlack) * std::abs(offset)) {
            all.positions.row(i) = q.transpose();
            placed = true;
          }
        }
      }
      if (!placed) all.positions.row(i) = offset_point(query, hit, offset).transpose();
      all.colors.row(i) =
          (1.0 - t) * example_lights.colors.row(a) + t * example_lights.colors.row(b);
      all.energies[i] = (1.0 - t) * example_lights.energies[a] + t * example_lights.energies[b];
      all.radii[i] = (1.0 - t) * example_lights.radii[a] + t * example_lights.radii[b];
    }
  });
  cancel.throw_if_cancelled();

  const std::vector<int> kept = merge_near(all.positions, params.merge_distance, cancel);
  const auto m = static_cast<Eigen::Index>(kept.size());
  Lights out;
  out.positions.resize(m, 3);
  out.colors.resize(m, 3);
  out.energies.resize(m);
  out.radii.resize(m);
  VectorXi kept_index(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const int j = kept[static_cast<std::size_t>(i)];
    out.positions.row(i) = all.positions.row(j);
    out.colors.row(i) = all.colors.row(j);
    out.energies[i] = all.energies[j];
    out.radii[i] = all.radii[j];
    kept_index[i] = j;
  }
  if (kept_out) *kept_out = std::move(kept_index);
  return out;
}

}  // namespace light_transfer
