"""Voxel shells, PCA frames and shell geodesics: a thin layer over the native core.

``voxelize_shell(V, F, voxel_size)`` returns a :class:`VoxelShell` (attributes ``voxel_size``,
``ijk``, ``centers``, ``closest_face``, ``closest_point``, ``normal``; ``find(i, j, k)``), the
voxels whose centres lie within ``voxel_size * sqrt(3) / 2`` of the surface, voxel (i, j, k)
centred at (i, j, k) * voxel_size.  ``ShellGraph(shell)`` gives 26-neighbour geodesic
distances and paths; ``pca_frame`` / ``align_frame`` / ``to_unit_cube`` / ``from_unit_cube``
map parts onto each other (METHOD.md stages 3 to 5).
"""

from __future__ import annotations

from ._native_loader import native

__all__ = [
    "DEFAULT_VOXEL_BUDGET",
    "Cancelled",
    "PartFrame",
    "ShellGraph",
    "VoxelShell",
    "align_frame",
    "chamfer_distance",
    "from_unit_cube",
    "pca_frame",
    "to_unit_cube",
    "voxel_size_for",
    "voxel_size_for_pair",
    "voxelize",
    "voxelize_shell",
]

_native = native()

DEFAULT_VOXEL_BUDGET = _native.DEFAULT_VOXEL_BUDGET
Cancelled = _native.Cancelled
VoxelShell = _native.VoxelShell
ShellGraph = _native.ShellGraph
PartFrame = _native.PartFrame
voxelize_shell = _native.voxelize_shell
voxel_size_for = _native.voxel_size_for
voxel_size_for_pair = _native.voxel_size_for_pair
pca_frame = _native.pca_frame
to_unit_cube = _native.to_unit_cube
from_unit_cube = _native.from_unit_cube
align_frame = _native.align_frame
chamfer_distance = _native.chamfer_distance


def voxelize(V, F, resolution: int = 64, voxel_budget: int = DEFAULT_VOXEL_BUDGET, progress=None):
    """Voxelizes the shell of (V, F) at h = longest bounding-box side / resolution (METHOD.md
    stage 3).  Raises ValueError for bad input or a resolution past the voxel budget."""
    # The native binding checks each argument's type; int() here took True as 1 and 32.5 as 32.
    h = voxel_size_for(V, resolution)
    return voxelize_shell(V, F, h, voxel_budget=voxel_budget, progress=progress)
