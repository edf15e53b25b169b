// Geodesic distances and paths on a voxel shell: Dijkstra over the 26-neighbourhood.
#pragma once

#include <memory>
#include <vector>

#include "voxel_shell.h"

namespace light_transfer {

/// The 26-neighbour graph of a voxel shell with edge lengths h, h*sqrt(2), h*sqrt(3) (a Boost
/// compressed-sparse-row graph, about 5 bytes per edge; built in about a second for 10^6
/// voxels).  On a voxel layer this metric overestimates Euclidean distance by at most 8.24 %
/// (directions 22.5 degrees off an axis); hop-count BFS would underestimate diagonals by 42 %.
/// The graph copies what it needs: the shell may be destroyed afterwards.
class ShellGraph {
 public:
  /// @param[in] shell  voxels sorted by (i, j, k) (as voxelize_shell returns them), or any order
  ///                   with build_index() called.
  /// @throws std::invalid_argument when the shell is neither sorted nor indexed.
  explicit ShellGraph(const VoxelShell& shell);
  ~ShellGraph();
  ShellGraph(ShellGraph&&) noexcept;
  ShellGraph& operator=(ShellGraph&&) noexcept;

  int voxel_count() const;

  /// #N world-unit geodesic distances from `source` (infinity where unreachable), by Dijkstra.
  /// @throws std::invalid_argument for a source outside [0, voxel_count()).
  VectorXd distances(int source) const;

  /// Distances from several sources at once: #N distance to the nearest source, and in `nearest`
  /// (if not null) the index into `sources` of that source (-1 where unreachable).
  /// @throws std::invalid_argument for no sources or a source out of range.
  VectorXd distances(const std::vector<int>& sources, std::vector<int>* nearest) const;

  /// Shortest path from a to b as voxel indices, a and b included; empty when unreachable.
  /// A* with the straight-line heuristic (exact: every edge is as long as its straight line),
  /// so that short paths on large shells visit few voxels.  Consecutive voxels are 26-neighbours.
  /// @param[out] length  if not null, the path length in world units (infinity if unreachable):
  ///                     the sum of its steps, equal to distances(a)[b].
  /// @throws std::invalid_argument for a or b out of range.
  std::vector<int> path(int a, int b, double* length = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace light_transfer
