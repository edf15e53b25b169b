// Point lights and the intermediate placements produced by the layout methods.
#pragma once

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

}  // namespace light_transfer
