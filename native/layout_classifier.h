// Automatic choice of the layout method of an example part's lights (METHOD.md 8).
#pragma once

#include <string>

#include "progress.h"
#include "types.h"

namespace light_transfer {

/// The two layout methods of METHOD.md 6a / 6b.
enum class LayoutMethod { mst, synthesis };

/// "mst" or "synthesis".
const char* layout_method_name(LayoutMethod method);

/// Parses "mst" or "synthesis".
/// @throws std::invalid_argument "<what>: ..." for any other text.
LayoutMethod parse_layout_method(const std::string& text, const std::string& what = "method");

struct LayoutClassifierParameters {
  /// Neighbourhood radius for the local PCA, in median nearest-neighbour distances: large enough
  /// to reach the next row of a lattice whose rows are up to this many spacings apart. [1, 10]
  double neighbourhood = 2.5;
  /// Mean local linearity at or above which the lights are taken for lines (mst). (0, 1)
  double min_linearity = 0.5;
  /// Share of MST nodes of degree <= 2 at or above which the tree counts as mostly chains.
  /// Random points in a plane give about 0.77, so this only rejects strongly branching trees. [0,
  /// 1]
  double min_chain_share = 0.6;
  /// Fewer lights than this are always mst (a 2-D lattice needs at least 3 x 3). [1, 100]
  int min_lattice_lights = 9;
  /// Mean local planarity at or above which the neighbourhoods count as 2-D patches of a surface.
  /// Measured: a 2 x 12 grid with rows 1 spacing apart 0.42, rows 2 apart 0.77, a square lattice
  /// about 1; uniform 3-D scatters 0.25 to 0.30 (5 sets of 60 lights). (0, 1)
  double min_planarity = 0.4;
  /// Share of lights whose nearest-neighbour distance lies within regular_tolerance of the
  /// median at or above which the spacing counts as regular (a lattice).  Uniform random points
  /// in a square give 0.30 on average (at most 0.48 over 50 sets of 40), a window grid with 10 %
  /// jitter 0.9 or more. (0, 1]
  double min_regularity = 0.6;
  /// Relative band around the median spacing for min_regularity. (0, 1)
  double regular_tolerance = 0.2;
  /// Mean count of other lights within the neighbourhood radius at or above which the lights
  /// fill a 2-D lattice rather than lie along curves: a string or a planar outline gives about
  /// 4, two rows 2.5 spacings apart 4.4 to 4.9, two rows 2 apart 6.2, a square lattice 15.
  /// [1, 50]
  double min_neighbours = 5.5;
};

/// The figures the choice was made from.
struct LayoutClassification {
  LayoutMethod method = LayoutMethod::mst;
  double chain_share = 1.0;  ///< share of Euclidean-MST nodes with degree <= 2, in [0, 1].
  /// Mean over lights with >= 2 neighbours of (sigma1 - sigma2) / sigma1 of the neighbourhood's
  /// PCA (sigma = standard deviations): 1 on a line, 0 on an isotropic lattice.
  double linearity = 1.0;
  /// Mean of (sigma2 - sigma3) / sigma1: high where the neighbourhood is a 2-D patch.
  double planarity = 0.0;
  /// Share of lights whose nearest-neighbour distance is within regular_tolerance of the median.
  double regularity = 0.0;
  /// Mean count of other lights within the neighbourhood radius of each light.
  double mean_neighbours = 0.0;
  double median_spacing = 0.0;  ///< median nearest-neighbour distance, world units.
};

/// Classifies an example part's lights (METHOD.md 8):
/// - fewer than min_lattice_lights, or mostly chains of the Euclidean MST with locally linear
///   neighbourhoods and neighbours along one direction only (mean_neighbours < min_neighbours:
///   strings, outlines, cables; two rows one spacing apart are a ladder, not two strings) -> mst;
/// - a 2-D lattice over a surface: planar neighbourhoods (planarity >= min_planarity), a regular
///   spacing (regularity >= min_regularity) and neighbours in two directions (mean_neighbours >=
///   min_neighbours, which a planar outline or a set of rows far apart does not reach)
///   -> synthesis;
/// - anything else -> mst: a 3-D scatter (a chandelier, fairy lights in a tree) or an irregular
///   scatter on a surface has no lattice for the synthesis to repeat; the MST transfer keeps each
///   light's geodesic spacing to its tree neighbours (chains carry their remainder, so the
///   example's spacing is kept in world units on a larger target) and reproduces a copy's lights
///   where they are.
/// Rows of lights belong to one lattice when they are about 2 spacings apart or closer (a 2 x N
/// grid with rows 2 apart has 6.2 neighbours); from 2.5 spacings apart on, each row is a string
/// of its own (mst), as parallel light strings are.
/// @param[in] lights  K x 3 world positions, K >= 1, finite, within +-1e100.
/// @param[in] progress  called as progress(fraction, "classifying light layouts") at least every
///            0.05 s of work past kExactPairsLimit lights (100k lights: about 2 s at load 13),
///            the Delaunay MST included (detail/abandonable_call.h); may be empty.
/// @throws std::invalid_argument "layout classifier: ..." for no lights, non-finite positions or
///         positions beyond +-1e100 or parameters out of range; Cancelled when progress returns
///         false.
LayoutClassification classify_layout(const MatrixX3d& lights,
                                     const LayoutClassifierParameters& params = {},
                                     const ProgressCallback& progress = {});

}  // namespace light_transfer
