"""The Blender-free Python API: one synchronous call shared by the command line, the add-on's
operator and headless scripts.  Plain data in and out (numpy arrays, dataclasses)."""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from ._native_loader import native

__all__ = [
    "Mesh",
    "Lights",
    "TransferOptions",
    "TransferResult",
    "transfer",
    "METHODS",
    "Cancelled",
    "DEFAULT_MAX_MATCH_DISTANCE",
    "PARAMETER_RANGES",
    "check_option",
]

#: Raised by transfer() when the progress callback returns False.
Cancelled = native().Cancelled

#: Default of TransferOptions.max_match_distance, measured on real parts (see
#: native/part_descriptor.h): moved copies lie within 0.02, 2x-stretched copies within 1.3.
DEFAULT_MAX_MATCH_DISTANCE = float(native().DEFAULT_MAX_MATCH_DISTANCE)

# The native parameter defaults (the stage structs, measured ones among them) are the single
# source of truth.
_D = native().TransferParameters()

METHODS = ("auto", "mst", "synthesis")

#: The range of every numeric option, from the core's table (native/parameter_ranges.h): name ->
#: {"type": "int" | "float", "min", "max", "min_exclusive", "max_exclusive", "zero_allowed"
#: (0 = automatic besides the range), "soft_min", "soft_max" (slider bounds), "text" ("[4, 1024]"),
#: "why"}.  The core validates against the same table; the CLI, headless script and panel read it.
PARAMETER_RANGES = native().PARAMETER_RANGES


def check_option(name, value, stage="transfer"):
    """Returns the option's value as the core takes it (int or float) when its type and range
    are right; raises ValueError "<stage>: <name> must be ... (got <value>)" otherwise.  Booleans
    are refused for numbers, floats for integers, integers too large for any range are refused
    by range, not by type."""
    spec = PARAMETER_RANGES[name]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
        raise ValueError(f"{stage}: {name} must be a number, got {value!r}")
    if spec["type"] == "int":
        if not isinstance(value, (int, np.integer)):
            raise ValueError(f"{stage}: {name} must be an integer, got {value!r}")
        value = int(value)
        ok = spec["min"] <= value <= spec["max"] or (spec["zero_allowed"] and value == 0)
    else:
        try:
            value = float(value)
        except OverflowError:
            value = float("inf") if value > 0 else float("-inf")
        above = value > spec["min"] if spec["min_exclusive"] else value >= spec["min"]
        below = value < spec["max"] if spec["max_exclusive"] else value <= spec["max"]
        ok = (above and below) or (spec["zero_allowed"] and value == 0.0)
    if not ok:
        raise ValueError(f"{stage}: {name} must be in {spec['text']} (got {value!r})")
    return value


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
    Blender property group.  Every default is read from the native stage structs
    (native/transfer_parameters.h), never repeated here."""

    method: str = _D.method  # auto | mst | synthesis, for every example part
    method_overrides: dict[int, str] = dataclasses.field(default_factory=dict)  # part -> method
    segment_example: bool = _D.segment_example  # split example meshes by SDF segmentation too
    segment_targets: bool = _D.segment_targets  # split targets into parts (else one part each)
    clusters: int = _D.clusters  # SDF soft clusters k
    smoothing: float = _D.smoothing  # SDF graph-cut smoothing lambda
    min_part_area: float = _D.min_part_area  # smaller area share: merged
    resolution: int = _D.resolution  # voxels along the longest side of the larger part
    insertion_factor: float = _D.insertion_factor  # MST: segments per example spacing (alpha)
    merge_ratio: float = _D.merge_ratio  # MST: edges shorter than this share collapse
    max_match_distance: float = _D.max_match_distance  # farther from every example: unlit
    block_size: int = _D.block_size  # synthesis: quilting block in texels (0 = from spacing)
    overlap: float = _D.overlap  # synthesis: overlap as a share of the block
    tolerance: float = _D.tolerance  # synthesis: candidates within (1 + tolerance) x best
    threshold: float = _D.threshold  # synthesis: light-texture threshold
    voxel_budget: int = _D.voxel_budget  # most shell voxels alive at once in the run
    seed: int = _D.seed  # every random choice is seeded from this
    threads: int = _D.threads  # 0 = all cores
    reuse_copies: bool = _D.reuse_copies  # solve copies (rigid, mirrored, scaled) once


@dataclasses.dataclass
class TransferResult:
    lights: Lights
    target: np.ndarray  # (K,) index of the target each light belongs to
    example_part: np.ndarray  # (K,) example part it came from
    method: list[str]  # (K,) layout method that placed it
    report: dict  # per-part figures and stage timings (METHOD.md "What a run reports")
    # (K,) index into the example lights each light inherits from: source_a and source_b blended
    # by blend (0 = all a; a == b for a light copied from one example light)
    source_a: np.ndarray | None = None
    source_b: np.ndarray | None = None
    blend: np.ndarray | None = None


def transfer(
    example_parts: Sequence[Mesh],
    lights: Lights,
    targets: Sequence[Mesh],
    options: TransferOptions | None = None,
    progress: Callable[[float, str], bool | None] | None = None,
) -> TransferResult:
    """Transfers the example's lights onto every target.

    progress(fraction, stage) is called between chunks of work (from a worker thread when the
    caller runs this off the main thread); its return value is taken by its truth: None or a true
    value goes on, False (or any false value: 0, "") cancels with light_transfer.Cancelled.
    Raises ValueError for bad input (empty or broken meshes, NaN, no lights, absurd parameters).

    Each example light belongs to the nearest example part.  Example parts are numbered in
    order of example_parts (and, with segment_example, of their segments); that number is
    TransferResult.example_part and the key of TransferOptions.method_overrides (with
    segment_example, whose segments are not known before the run, a key of method_overrides
    is an index into example_parts, and every segment of that mesh takes the method).  The result's
    lights are ordered by target, target part, then placement; report holds the figures of
    METHOD.md "What a run reports" (report["example_parts"], report["target_parts"],
    report["timings"] in seconds per stage, report["seconds"] in total).
    """
    options = TransferOptions() if options is None else options
    if not isinstance(options, TransferOptions):
        raise ValueError("transfer: options must be a TransferOptions")
    _check_progress(progress)
    params = _parameters(options)
    example_parts = _mesh_list(example_parts, "example_parts")
    targets = _mesh_list(targets, "targets")
    examples = [_mesh_arrays(m, f"example part {i}") for i, m in enumerate(example_parts)]
    target_arrays = [_mesh_arrays(m, f"target {i}") for i, m in enumerate(targets)]
    positions, colors, energies, radii = _light_arrays(lights)
    out = native().transfer_lights(
        examples, positions, colors, energies, radii, target_arrays, params, progress
    )
    return _result(out, example_parts, targets, options)


def _check_progress(progress):
    """progress must be None or callable with (fraction, stage): a lambda of no argument was a
    TypeError from inside the run."""
    if progress is None:
        return
    if not callable(progress):
        raise ValueError("transfer: progress must be a callable(fraction, stage) or None")
    try:
        signature = inspect.signature(progress)
    except (TypeError, ValueError):  # a builtin without a signature: called as it is
        return
    try:
        signature.bind(0.0, "")
    except TypeError:
        raise ValueError(
            f"transfer: progress must take two arguments (fraction, stage); {progress!r} takes "
            f"{signature}") from None


def _mesh_list(meshes, what):
    """A list of the meshes: any iterable of them (a generator was consumed before the report
    named them), never one Mesh, a string, a dict or None."""
    if isinstance(meshes, (Mesh, str, bytes, dict)) or not isinstance(meshes, Iterable):
        raise ValueError(
            f"transfer: {what} must be a list of Mesh (got {type(meshes).__name__})")
    return list(meshes)


def _result(out: dict, example_parts, targets, options: TransferOptions) -> TransferResult:
    """The native result dict as a TransferResult, the report naming the meshes and options."""
    report = out["report"]
    for part in report["example_parts"]:
        part["mesh_name"] = getattr(example_parts[part["mesh"]], "name", "")
    for part in report["target_parts"]:
        part["target_name"] = getattr(targets[part["target"]], "name", "")
    report["options"] = dataclasses.asdict(options)
    return TransferResult(
        lights=Lights(out["positions"], out["colors"], out["energies"], out["radii"]),
        target=out["target"],
        example_part=out["example_part"],
        method=list(out["method"]),
        report=report,
        source_a=out["source_a"],
        source_b=out["source_b"],
        blend=out["blend"],
    )


def _parameters(options: TransferOptions):
    params = native().TransferParameters()
    for field in dataclasses.fields(TransferOptions):
        value = getattr(options, field.name)
        if field.name == "method_overrides":
            try:
                value = {_part_number(k): str(v) for k, v in dict(value).items()}
            except (TypeError, ValueError) as error:
                why = f" ({error})" if str(error).startswith("key ") else ""
                raise ValueError(
                    "transfer: method_overrides must map example part numbers to methods" + why
                ) from error
            for part in value:
                if not 0 <= part < 2**31:
                    raise ValueError(f"transfer: method_overrides: no example part {part}")
        elif field.name in PARAMETER_RANGES:
            value = check_option(field.name, value)
        elif field.type == "bool" and not isinstance(value, (bool, np.bool_)):
            raise ValueError(f"transfer: {field.name} must be a bool, got {value!r}")
        elif field.type == "bool":
            value = bool(value)
        elif field.name == "method" and value not in METHODS:
            raise ValueError(f"transfer: method must be one of {', '.join(METHODS)}, got {value!r}")
        try:
            setattr(params, field.name, value)
        except TypeError as error:
            raise ValueError(
                f"transfer: {field.name} has the wrong type ({type(value).__name__})"
            ) from error
    params.validate()
    return params


def _part_number(key):
    """A method_overrides key as an int: an integer or its decimal text, never a bool or a
    fraction (0.5 was part 0, True part 1)."""
    if isinstance(key, (bool, np.bool_)):
        raise ValueError(f"key {key!r} is a bool, not a part number")
    if isinstance(key, (int, np.integer)):
        return int(key)
    if isinstance(key, str) and key.strip().isdigit():
        return int(key)
    raise ValueError(f"key {key!r} is not an integer part number")


def _real_array(values, what):
    """float64 C array of real numbers: no strings, complex numbers, objects or booleans."""
    array = np.asarray(values)
    if array.dtype.kind not in "fiu":
        raise ValueError(f"{what} must hold real numbers (got dtype {array.dtype})")
    return np.ascontiguousarray(array, dtype=np.float64)


def _mesh_arrays(mesh, what):
    try:
        vertices = _real_array(mesh.vertices, f"transfer: {what}: vertices")
        faces = np.asarray(mesh.faces)
    except (AttributeError, TypeError) as error:
        raise ValueError(f"transfer: {what} is not a Mesh with vertices and faces") from error
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError(f"transfer: {what}: vertices must have shape (n, 3), got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"transfer: {what}: faces must have shape (m, 3), got {faces.shape}")
    if faces.size and (not np.issubdtype(faces.dtype, np.integer) or faces.dtype == bool):
        raise ValueError(f"transfer: {what}: face indices must be integers")
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ValueError(f"transfer: {what}: a face index is out of range [0, {len(vertices)})")
    return vertices, np.ascontiguousarray(faces, dtype=np.int32)


def _light_arrays(lights: Lights):
    try:
        positions = _real_array(lights.positions, "transfer: light positions")
        colors = _real_array(lights.colors, "transfer: light colors")
        energies = _real_array(lights.energies, "transfer: light energies").reshape(-1)
        radii = _real_array(lights.radii, "transfer: light radii").reshape(-1)
    except (AttributeError, TypeError) as error:
        raise ValueError("transfer: lights must be a Lights of numeric arrays") from error
    if positions.size == 0:
        raise ValueError("transfer: the example has no lights")
    for name, array in (("positions", positions), ("colors", colors)):
        if array.ndim != 2 or array.shape[1] != 3:
            raise ValueError(f"transfer: light {name} must have shape (K, 3), got {array.shape}")
    k = len(positions)
    for name, array in (("colors", colors), ("energies", energies), ("radii", radii)):
        if len(array) != k:
            raise ValueError(f"transfer: light {name} has {len(array)} rows for {k} lights")
    return positions, colors, energies, radii
