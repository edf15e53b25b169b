// Minimum-spanning-tree pattern transfer (METHOD.md 6a).
#pragma once

#include "lights.h"
#include "pca_frame.h"
#include "progress.h"
#include "voxel_shell.h"

namespace light_transfer {

struct MstParameters {
  double insertion_factor = 1.0;  ///< alpha: segments per example spacing. (0, 10]
  double merge_ratio = 0.5;       ///< edges shorter than this share of the example's collapse. [0, 1)
};

/// Transfers the example part's lights onto the target part by the geodesic MST pattern, carrying
/// the fractional insertion remainder along each chain of the tree.
/// @param[in] example_lights  K x 3 world positions of the example part's lights (K >= 1).
/// @param[in] example_frame, target_frame  frames already aligned by align_frame.
/// @return placements on the target shell (source indices into example_lights).
/// @throws std::invalid_argument for empty shells or lights; Cancelled on request.
Placements transfer_mst(const VoxelShell& example_shell, const PartFrame& example_frame,
                        const MatrixX3d& example_lights, const VoxelShell& target_shell,
                        const PartFrame& target_frame, const MstParameters& params = {},
                        const ProgressCallback& progress = {});

}  // namespace light_transfer
