// Nearest shell voxel of world points, by a hash of the voxel coordinates (synthesis internals).
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "types.h"
#include "voxel_shell.h"

namespace light_transfer::detail {

/// Hash of a shell's voxel coordinates for nearest-voxel queries.
class SynthVoxelLookup {
 public:
  explicit SynthVoxelLookup(const VoxelShell& shell);

  /// Index of the shell voxel whose centre is nearest to `p` (world units); ties to the smaller
  /// index.  The shell must not be empty.
  int nearest(const Vector3d& p) const;

  /// Indices (ascending) of the shell voxels whose centres lie within `radius` of `p`.
  std::vector<int> within(const Vector3d& p, double radius) const;

 private:
  static std::int64_t key(std::int64_t i, std::int64_t j, std::int64_t k);
  const VoxelShell& shell_;
  std::unordered_map<std::int64_t, int> index_;
};

}  // namespace light_transfer::detail
