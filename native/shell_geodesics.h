// Geodesic distances and paths on a voxel shell: Dijkstra over the 26-neighbourhood.
#pragma once

#include <memory>
#include <vector>

#include "voxel_shell.h"

namespace light_transfer {

/// The 26-neighbour graph of a voxel shell with edge lengths h, h*sqrt(2), h*sqrt(3).
class ShellGraph {
 public:
  explicit ShellGraph(const VoxelShell& shell);
  ~ShellGraph();
  ShellGraph(ShellGraph&&) noexcept;
  ShellGraph& operator=(ShellGraph&&) noexcept;

  int voxel_count() const;

  /// #N world-unit geodesic distances from `source` (infinity where unreachable).
  VectorXd distances(int source) const;

  /// Distances from several sources at once: #N distance to the nearest source, and in `nearest`
  /// (if not null) the index into `sources` of that source (-1 where unreachable).
  VectorXd distances(const std::vector<int>& sources, std::vector<int>* nearest) const;

  /// Shortest path from a to b as voxel indices, a and b included; empty when unreachable.
  /// @param[out] length  if not null, the path length in world units (infinity if unreachable).
  std::vector<int> path(int a, int b, double* length = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace light_transfer
