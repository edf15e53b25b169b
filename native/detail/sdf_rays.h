// CGAL's Shape Diameter Function rays cast in parallel with Embree (internal to the segmentation).
#pragma once

#include <string>
#include <vector>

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
/// @throws std::invalid_argument "<stage>: the mesh's triangles are too long and thin ..." when
///         check_ray_overlap refuses the mesh (before the scene is built);
///         std::runtime_error if Embree cannot start; Cancelled when progress says stop.
VectorXd sdf_ray_values(const MatrixX3d& V, const MatrixX3i& F, double cone_angle, int rays,
                        const ProgressCallback& progress, double from, double to,
                        const std::string& stage);

/// The ray-triangle tests per ray that the faces' bounding boxes cost beyond an ordinary mesh's,
/// summed over the faces (an estimate, O(#faces)): for every vertex of d faces, d^2 - 64 where
/// positive (its faces' ray origins lie in each other's boxes), plus #faces times the boxes a
/// ray meets beyond 32 (the faces' total box surface over the scene box's, about 4 on an
/// ordinary mesh).  0 for any mesh of well-shaped triangles; about n^2 for n needle triangles
/// fanned around one vertex (one polygon of n + 2 vertices) or laid side by side across the
/// scene.  @param faces  the rows of F that are cast against (non-degenerate).
double ray_box_overlap(const MatrixX3d& V, const MatrixX3i& F, const std::vector<unsigned>& faces);

/// @throws std::invalid_argument "<stage>: the mesh's triangles are too long and thin ..." when
///         ray_box_overlap * rays exceeds kMaxRayBoxTests (run_budgets.h): Embree's boxes
///         cannot separate such triangles, so each ray tests thousands of them (a 10^5-gon
///         fanned into 99,998 needles would take about 15 minutes of rays).
void check_ray_overlap(const MatrixX3d& V, const MatrixX3i& F, const std::vector<unsigned>& faces,
                       int rays, const std::string& stage);

}  // namespace light_transfer::detail
