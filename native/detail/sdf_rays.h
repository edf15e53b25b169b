// CGAL's Shape Diameter Function rays cast in parallel with Embree (internal to the segmentation).
#pragma once

#include <string>

#include "progress.h"
#include "types.h"

namespace light_transfer::detail {

/// Raw SDF values as CGAL::sdf_values computes them before post-processing (CGAL 5.x
/// SDF_calculation with use_diagonal = true and Vogel_disk_sampling<uniform = false>): for each
/// face a cone of `rays` directions of aperture cone_angle around the inward normal at the
/// centroid, the disk basis of CGAL's Plane_3(centroid, normal).base1()/base2(); each ray is a
/// segment as long as the diagonal of the bounding box of the non-degenerate faces; the closest
/// hit of another non-degenerate face counts only if the ray leaves through that face's front
/// (acute angle with its outward normal); the kept distances are filtered by 1.5 median absolute
/// deviations around the median and averaged (uniform weights).  The rays are cast with Embree 3
/// (single precision traversal, the hit distance recomputed in double on the hit face's plane),
/// faces in parallel (TBB); the result does not depend on the thread count.
/// @param[in] V  #V x 3 positions, world units.
/// @param[in] F  #F x 3 corners in CGAL's order (target of halfedge(f), next, prev).
/// @param[in] progress  called with fractions from..to, from the calling thread between chunks
///            of faces and from any one worker thread at a time while the BVH is built and the
///            rays are cast (at most every detail::kPollInterval); a cancel stops the work
///            within that interval plus one face.
/// @return #F values in world units, -1 where no ray counted (as CGAL's -1).
/// @throws std::runtime_error if Embree cannot start; Cancelled when progress says stop.
VectorXd sdf_ray_values(const MatrixX3d& V, const MatrixX3i& F, double cone_angle, int rays,
                        const ProgressCallback& progress, double from, double to,
                        const std::string& stage);

}  // namespace light_transfer::detail
