// Automatic choice of the layout method of an example part's lights (METHOD.md 8).
#pragma once

#include <string>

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
  double median_spacing = 0.0;  ///< median nearest-neighbour distance, world units.
};

/// Classifies an example part's lights: mostly chains of the Euclidean MST with locally linear
/// neighbourhoods -> mst; a 2-D lattice over a surface -> synthesis.
/// @param[in] lights  K x 3 world positions, K >= 1, finite.
/// @throws std::invalid_argument "layout classifier: ..." for no lights, non-finite positions or
///         parameters out of range.
LayoutClassification classify_layout(const MatrixX3d& lights,
                                     const LayoutClassifierParameters& params = {});

}  // namespace light_transfer
