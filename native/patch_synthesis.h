// Patch-synthesis (image quilting) transfer of a 2-D light pattern (METHOD.md 6b).
#pragma once

#include <cstdint>

#include "lights.h"
#include "pca_frame.h"
#include "progress.h"
#include "voxel_shell.h"

namespace light_transfer {

struct SynthesisParameters {
  int block_size = 0;          ///< B in texels; 0 = 4 x median light spacing clamped to [8, 64].
  double overlap = 1.0 / 6.0;  ///< overlap as a share of B. (0, 0.5]
  double tolerance = 0.1;      ///< candidates within (1 + tolerance) x best error. [0, 10]
  double threshold = 0.5;      ///< light-texture threshold for peaks. (0, 1)
  std::uint64_t seed = 0;      ///< seeds the random candidate choice.
};

/// Synthesises the target part's light texture from the example part's by image quilting and
/// turns it back into placements on target shell voxels.  Texels keep the voxels' world size, so
/// the density in lights per square metre is kept.
/// @throws std::invalid_argument for empty shells or lights; Cancelled on request.
Placements transfer_synthesis(const VoxelShell& example_shell, const PartFrame& example_frame,
                              const MatrixX3d& example_lights, const VoxelShell& target_shell,
                              const PartFrame& target_frame, const SynthesisParameters& params = {},
                              const ProgressCallback& progress = {});

}  // namespace light_transfer
