"""The Blender-free Python API: one synchronous call shared by the command line, the add-on's
operator and headless scripts.  Plain data in and out (numpy arrays, dataclasses)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["Mesh", "Lights", "TransferOptions", "TransferResult", "transfer", "METHODS"]

METHODS = ("auto", "mst", "synthesis")


@dataclasses.dataclass
class Mesh:
    """A triangle mesh in world units: vertices (n, 3) float64, faces (m, 3) int32."""

    vertices: np.ndarray
    faces: np.ndarray
    name: str = ""


@dataclasses.dataclass
class Lights:
    """K point lights: positions (K, 3), colors (K, 3) linear RGB, energies (K,) W, radii (K,)."""

    positions: np.ndarray
    colors: np.ndarray
    energies: np.ndarray
    radii: np.ndarray

    def __len__(self):
        return len(self.positions)


@dataclasses.dataclass
class TransferOptions:
    """Every parameter of a run; the same names appear in the C++ parameter structs and in the
    Blender property group."""

    method: str = "auto"  # auto | mst | synthesis, for every example part
    method_overrides: dict[int, str] = dataclasses.field(default_factory=dict)  # part -> method
    segment_example: bool = False  # split example meshes by SDF segmentation too
    segment_targets: bool = True  # split targets into parts (else each target is one part)
    clusters: int = 5  # SDF soft clusters k
    smoothing: float = 0.26  # SDF graph-cut smoothing lambda
    min_part_area: float = 0.005  # parts below this share of the area merge into a neighbour
    resolution: int = 64  # voxels along the longest side of the larger part of a pair
    insertion_factor: float = 1.0  # MST: segments per example spacing (alpha)
    merge_ratio: float = 0.5  # MST: edges shorter than this share of the example's collapse
    max_match_distance: float = 1.0  # target parts farther than this from every example: unlit
    block_size: int = 0  # synthesis: quilting block in texels (0 = from the light spacing)
    overlap: float = 1.0 / 6.0  # synthesis: overlap as a share of the block
    tolerance: float = 0.1  # synthesis: candidates within (1 + tolerance) x best error
    threshold: float = 0.5  # synthesis: light-texture threshold
    voxel_budget: int = 20_000_000  # most shell voxels per part before a clear error
    seed: int = 0  # every random choice is seeded from this
    threads: int = 0  # 0 = all cores


@dataclasses.dataclass
class TransferResult:
    lights: Lights
    target: np.ndarray  # (K,) index of the target each light belongs to
    example_part: np.ndarray  # (K,) example part it came from
    method: list[str]  # (K,) layout method that placed it
    report: dict  # per-part figures and stage timings (METHOD.md "What a run reports")


def transfer(
    example_parts: Sequence[Mesh],
    lights: Lights,
    targets: Sequence[Mesh],
    options: TransferOptions | None = None,
    progress: Callable[[float, str], bool | None] | None = None,
) -> TransferResult:
    """Transfers the example's lights onto every target.

    progress(fraction, stage) is called between chunks of work (from a worker thread when the
    caller runs this off the main thread); returning False cancels with light_transfer.Cancelled.
    Raises ValueError for bad input (empty or broken meshes, NaN, no lights, absurd parameters).
    """
    raise NotImplementedError("transfer: the native pipeline is not built yet (issue 3)")
