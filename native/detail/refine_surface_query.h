// Closest-point queries on a triangle mesh with a robust inside/outside sign (CGAL AABB tree and
// angle-weighted pseudo-normals, Baerentzen & Aanaes 2005), used by the refinement stage.
#pragma once

#include <memory>

#include "detail/cancel_flag.h"
#include "types.h"

namespace light_transfer::detail {

/// The closest surface point of a query and the pseudo-normal there.
struct SurfaceHit {
  Vector3d point = Vector3d::Zero();    ///< closest point on the mesh, world units
  Vector3d normal = Vector3d::UnitZ();  ///< unit pseudo-normal at that point (face, edge or vertex)
  int face = -1;                        ///< closest triangle (index into the mesh's F)
  double signed_distance = 0.0;         ///< |p - point|, negative behind the pseudo-normal
};

/// An AABB tree over a mesh's non-degenerate triangles; const queries are thread-safe.
class SurfaceQuery {
 public:
  /// @param[in] cancel  if not null, ticked (fractions 0..0.1) while the triangles are read, and
  ///            checked (fraction 0.1) after each tree of a mesh of more than 2^18 triangles: such
  ///            a mesh gets one CGAL tree per 2^18 triangles along its longest side (one tree's
  ///            build is about 0.25 s idle; one tree took 4.6 s for 2M triangles at load 13).
  /// @throws std::invalid_argument "refine: ..." for an empty mesh, indices out of range,
  ///         non-finite vertices or a mesh without a non-degenerate triangle; Cancelled.
  explicit SurfaceQuery(const TriangleMesh& mesh, CancelFlag* cancel = nullptr);
  ~SurfaceQuery();
  SurfaceQuery(SurfaceQuery&&) noexcept;
  SurfaceQuery& operator=(SurfaceQuery&&) noexcept;

  /// Closest point of p.  The sign uses the pseudo-normal of the feature (face interior, edge or
  /// vertex) the closest point lies on, so points off an edge or corner of a closed mesh get the
  /// right sign.
  SurfaceHit closest(const Vector3d& p) const;
  /// closest(p).point alone, without the feature and normal (for the many queries of a fit).
  Vector3d closest_point(const Vector3d& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace light_transfer::detail
