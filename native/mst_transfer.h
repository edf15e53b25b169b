// Minimum-spanning-tree pattern transfer (METHOD.md 6a).
#pragma once

#include <memory>

#include "lights.h"
#include "pca_frame.h"
#include "progress.h"
#include "voxel_shell.h"

namespace light_transfer {

struct MstParameters {
  double insertion_factor = 1.0;  ///< alpha: segments per example spacing. (0, 10]
  /// A chain (or join edge) whose target length is below this share of the example's (in example
  /// spacings) collapses into one light. [0, 1)
  double merge_ratio = 0.5;
};

/// How an edge of the example tree was measured.
enum class MstEdgeKind : int {
  kGeodesic = 0,   ///< geodesic on the example shell; lights are inserted along it on the target.
  kJoin = 1,       ///< Euclidean join between disconnected shell components; nothing inserted.
  kCoincident = 2  ///< both lights attach to one voxel; both kept, nothing inserted.
};

/// The example's light tree and its re-measurement on the target (for reports and tests).
struct MstTree {
  Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor> edges;  ///< (K-1) x 2 light indices.
  VectorXd example_length;  ///< (K-1) g_s, world units (smoothed path; Euclidean for joins).
  VectorXd target_length;   ///< (K-1) g_t between the mapped endpoints, world units.
  VectorXi kind;            ///< (K-1) MstEdgeKind values.
  VectorXi attach;          ///< K example shell voxel each light attaches to.
  VectorXi mapped;          ///< K target shell voxel each attach voxel maps to.
};

/// The example side of the MST transfer, computed once per (example part, voxel size) and shared
/// by every target it is transferred to: attach voxels, feet and the measured example tree.
struct MstExample {
  double voxel_size = 0.0;  ///< h of the example shell, world units.
  int light_count = 0;      ///< K.
  MatrixX3d feet;           ///< K x 3 foot of each light on the example surface, world units.
  /// The tree with attach and example_length (smoothed paths) filled; target_length and mapped
  /// are filled per target by transfer_mst.
  MstTree tree;
};

/// The example tree without the K x K matrix: one multi-source Dijkstra over the example shell
/// (sources = the distinct attach voxels) gives the geodesic Voronoi regions of the lights; each
/// shell edge between two regions proposes the pair (a, b) with length d(a, u) + |uv| + d(v, b)
/// (the shortest over the boundary), and Kruskal (BGL) over these candidates gives a geodesic
/// minimum spanning tree of the lights (Mehlhorn 1988: every MST of this Voronoi graph is an MST
/// of the complete geodesic graph).  Lights on one voxel are joined by coincident edges; shell
/// components are joined by the shortest Euclidean edges between them, taken from the lights'
/// Euclidean MST (which holds a shortest edge across every cut).  Memory O(shell + K), time one
/// Dijkstra plus O(E log E) for the candidates.
/// @param[in] example_lights  K x 3 world positions (K >= 1, finite).
/// @throws std::invalid_argument "mst transfer: ..." for an empty shell or no / non-finite
///         lights; Cancelled on request.
MstExample prepare_mst_example(const VoxelShell& example_shell, const MatrixX3d& example_lights,
                               const ProgressCallback& progress = {});

/// transfer_mst on a prepared example (the example shell is not needed any more).
/// @param[in] example_frame  the example part's frame (the one the MstExample was built in).
Placements transfer_mst(const MstExample& example, const PartFrame& example_frame,
                        const VoxelShell& target_shell, const PartFrame& target_frame,
                        const MstParameters& params = {}, const ProgressCallback& progress = {},
                        MstTree* tree = nullptr);

/// Transfers the example part's lights onto the target part by the geodesic MST pattern, carrying
/// the fractional insertion remainder along each chain of the tree.
///
/// Steps: each light attaches to its nearest example shell voxel (its foot: the light projected
/// onto that voxel's tangent plane); the MST over the lights uses shell geodesics (see
/// prepare_mst_example: one multi-source Dijkstra, BGL Kruskal on the Voronoi candidates).  Lights
/// on disconnected shell components are joined by the shortest Euclidean edges (kind kJoin), so one
/// tree spans all lights.  Feet map through the aligned unit cubes into the target, to the nearest
/// target shell voxel in world units (not in the unit cube, whose per-axis scaling distorts
/// nearness).  Each tree edge is then measured on both shells as the length of its voxel path from
/// foot to foot after light smoothing (which removes the up-to-8 % direction bias of 26-neighbour
/// paths, so a rotated target measures like its example). The tree is cut into chains (paths
/// between nodes of degree != 2; join and coincident edges are chains of their own).  A chain of
/// edges with example lengths g_s,i and target geodesic lengths g_t,i spans U = alpha * sum(g_t,i /
/// g_s,i) example spacings; it gets M = max(1, round(U)) segments: its two end nodes stay where the
/// mapping puts them and M - 1 lights are placed at equal steps of U / M along the chain's target
/// path (the remainder is carried along the chain, so a chain 1.4x longer gets 1.4x the lights, and
/// the example's local spacing is kept).  Where U is within 8 % of alpha * K (K = the chain's
/// example segments; a rigid or near-rigid copy, whose lattice paths differ by a few per cent with
/// their direction), M = max(1, round(alpha * K)) (the example's count); and when that is K, the
/// interior lights are the chain's own example lights at their mapped points (source_a = source_b,
/// blend 0). A chain with sum(g_t,i / g_s,i) < merge_ratio collapses: all its nodes become one
/// light (the member whose mapped voxel is nearest their centroid).  For K = 1 the result is the
/// mapped light.
/// @param[in] example_lights  K x 3 world positions of the example part's lights (K >= 1).
/// @param[in] example_frame, target_frame  frames already aligned by align_frame.
/// @param[out] tree  if not null, the example tree and its target lengths.
/// @return placements on the target shell (source indices into example_lights; blend is the
///         arc-length fraction between the two example lights of the edge a light was put on).
///         Deterministic: end nodes first (by example index), then inserted lights chain by chain.
/// @throws std::invalid_argument "mst transfer: ..." for empty shells, no lights, non-finite
///         lights or parameters out of range; Cancelled on request.
Placements transfer_mst(const VoxelShell& example_shell, const PartFrame& example_frame,
                        const MatrixX3d& example_lights, const VoxelShell& target_shell,
                        const PartFrame& target_frame, const MstParameters& params = {},
                        const ProgressCallback& progress = {}, MstTree* tree = nullptr);

/// How many lights a chain of the MST gets (METHOD 6a), before rounding.
struct MstChainCount {
  double count = 0.0;  ///< to be rounded, at least 1.
  bool keeps = false;  ///< the example's own count: the target measures within 8 % of it.
};

/// The light count of a chain of `segments` example spacings whose target measures `spans` of
/// them along its geodesics and `chord_spans` along its straight chords: insertion_factor x
/// segments where either measure lies within 8 % of that (the lengths of a rigid copy differ by a
/// few per cent with the chain's direction on the lattice), else insertion_factor x spans.  The
/// MST's own rule, and what a stretched copy's prediction asks of it (pair_placement.cpp).
MstChainCount mst_chain_count(double insertion_factor, int segments, double spans,
                              double chord_spans);

}  // namespace light_transfer
