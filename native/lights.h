// Point lights and the intermediate placements produced by the layout methods.
#pragma once

#include <cstddef>
#include <vector>

#include "types.h"

namespace light_transfer {

/// K point lights; every array has K rows.
struct Lights {
  MatrixX3d positions;  ///< world units
  MatrixX3d colors;     ///< linear RGB in [0, inf)
  VectorXd energies;    ///< watts (Blender's point-light power)
  VectorXd radii;       ///< soft-shadow radius, world units

  int size() const { return static_cast<int>(positions.rows()); }
};

/// Lights placed on a target shell by a layout method, before refinement.  Each placement
/// inherits from example lights source_a and source_b, blended by `blend` (0 = all a, 1 = all b;
/// a == b for a light copied from one example light).
struct Placements {
  VectorXi voxel;       ///< target shell voxel index per placement
  MatrixX3d positions;  ///< world position (a target voxel centre or a point on a geodesic path)
  VectorXi source_a;    ///< index into the example part's lights
  VectorXi source_b;    ///< index into the example part's lights
  VectorXd blend;       ///< in [0, 1]

  int size() const { return static_cast<int>(positions.rows()); }
};

/// Placements that each copy one example light (source_a == source_b, blend 0): placement q is
/// at points[q] on target voxel voxels[q], from example light sources[q].  The three vectors have
/// one length.
inline Placements copied_placements(const std::vector<int>& voxels,
                                    const std::vector<Vector3d>& points,
                                    const std::vector<int>& sources) {
  Placements pl;
  const auto n = static_cast<Eigen::Index>(voxels.size());
  pl.voxel.resize(n);
  pl.positions.resize(n, 3);
  pl.source_a.resize(n);
  pl.blend = VectorXd::Zero(n);
  for (Eigen::Index q = 0; q < n; ++q) {
    const auto i = static_cast<std::size_t>(q);
    pl.voxel[q] = voxels[i];
    pl.positions.row(q) = points[i].transpose();
    pl.source_a[q] = sources[i];
  }
  pl.source_b = pl.source_a;
  return pl;
}

}  // namespace light_transfer
