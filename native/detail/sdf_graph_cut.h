// CGAL's SDF post-processing and its soft clustering + graph cut, run in cancellable pieces
// (include from .cpp files only: it needs the CGAL surface mesh).
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "detail/cancel_flag.h"
#include "detail/cgal_surface_mesh.h"

namespace light_transfer::detail {

/// CGAL::sdf_values_postprocessing, value for value: faces without a value (-1) take their
/// neighbours' average (or the least value), CGAL's bilateral filter (edge neighbours within
/// CGAL's window of sqrt(#F / 2000) + 1 rings) smooths them, and they are normalised linearly
/// to [0, 1].  The filter runs over the faces in parallel, polling `cancel` between faces.
/// @param[in] mesh  a triangle mesh; its faces are indexed 0..#F-1 (no removed elements).
/// @param[in,out] values  #F raw values in world units (>= 0, or -1 for none); on return the
///                normalised values, or the smoothed ones unchanged when they are all equal.
/// @return the least and greatest smoothed value (world units), as CGAL returns them.
/// @throws Cancelled (or the callback's exception) when `cancel` says stop.
std::pair<double, double> postprocess_sdf(CgalSurfaceMesh& mesh, std::vector<double>& values,
                                          CancelFlag& cancel);

/// CGAL::segmentation_from_sdf_values(..., output_cluster_ids = true), label for label: the
/// values are log-normalised, a Gaussian mixture of `clusters` centres is fitted (CGAL's
/// k-means-initialised EM), and CGAL's alpha expansion (Boykov-Kolmogorov max-flow, one cut per
/// label and round) minimises the cluster costs plus smoothing x the dihedral-angle edge costs.
/// `cancel` is checked between the steps and polled between the cuts and while each cut's
/// graph is built, so a cancel waits for at most one max-flow.
/// @param[in] mesh  a triangle mesh with at least one edge shared by two faces.
/// @param[in] normalized  #F values in [0, 1] (as from postprocess_sdf).
/// @param[in] clusters  k >= 1; fewer are used when the log-normalised values fall into fewer
///            groups separated by gaps over 1e-6 (CGAL's k-means++ would never return).
/// @param[in] smoothing  CGAL's lambda, >= 0.
/// A face whose probability under every centre underflows to 0 (CGAL: id SIZE_MAX, NaN
/// costs) starts in cluster 0 with equal costs, and a cut whose flow is not finite is skipped.
/// @return #F cluster ids in 0..clusters-1, centres in increasing SDF order.
/// @throws Cancelled (or the callback's exception) when `cancel` says stop.
std::vector<std::size_t> sdf_cluster_ids(const CgalSurfaceMesh& mesh,
                                         const std::vector<double>& normalized,
                                         std::size_t clusters, double smoothing,
                                         CancelFlag& cancel);

}  // namespace light_transfer::detail
