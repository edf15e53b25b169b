"""Mesh files and mesh intake: thin wrappers over the native core (CGAL reading and repair)."""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from ._native_loader import native

__all__ = ["MeshFile", "Intake", "read_mesh", "read_mesh_file", "intake"]


@dataclasses.dataclass
class MeshFile:
    """A mesh file's polygons fan-triangulated: V (n, 3) float64, F (m, 3) int32,
    face_to_input (m,) int32 = the file polygon of each triangle, polygon_count = polygons in
    the file (one label per polygon in the Princeton .seg format)."""

    V: np.ndarray
    F: np.ndarray
    face_to_input: np.ndarray
    polygon_count: int


@dataclasses.dataclass
class Intake:
    """A repaired mesh (V, F) with face_to_input (m,) and input_to_face (#input faces,; -1 for a
    dropped degenerate face), plus the repair counts."""

    V: np.ndarray
    F: np.ndarray
    face_to_input: np.ndarray
    input_to_face: np.ndarray
    dropped_degenerate: int
    welded_vertices: int
    split_vertices: int
    flipped_components: int


def read_mesh_file(path, progress=None) -> MeshFile:
    """Reads OBJ, OFF, PLY, STL (any format CGAL::IO::read_polygon_soup reads).
    Raises ValueError naming the path when the file is missing or unreadable.  progress
    (fraction, stage) is called at least every 0.05 s while the file is read; returning False
    raises Cancelled (within a poll, whatever the file's size)."""
    try:
        path = os.fspath(path)
    except TypeError:
        raise ValueError(f"mesh file: the path must be a str or a path, got {path!r}") from None
    if isinstance(path, bytes):
        path = os.fsdecode(path)
    try:
        path.encode("utf-8")
    except UnicodeEncodeError:  # a file name of non-UTF-8 bytes (os.fsdecode's surrogates)
        raise ValueError(f"mesh file: the file name is not UTF-8, which the reader needs; rename "
                         f"the file: {path!r}") from None
    V, F, face_to_input, polygon_count = native().read_mesh_file(path, progress)
    # CGAL's OBJ reader drops a face it cannot read ("f 1 2 2147483648", "f 1 2 x", "f 1 2"):
    # a model with a hole, or "the mesh has no faces" for a file that has some.
    read = len(np.unique(face_to_input)) if len(face_to_input) else 0
    if read < int(polygon_count):
        raise ValueError(f"mesh file: {int(polygon_count) - read} of its {int(polygon_count)} "
                         "faces could not be read (a face needs 3 or more vertex indices, each a "
                         f"whole number naming a vertex of the file): {path!r}")
    return MeshFile(V, F, face_to_input, int(polygon_count))


def read_mesh(path, progress=None):
    """Returns (V float64 (n, 3), F int32 (m, 3), face_to_input int32 (m,)): the file's
    polygons fan-triangulated, face_to_input[i] = the file polygon of triangle i."""
    mesh = read_mesh_file(path, progress)
    return mesh.V, mesh.F, mesh.face_to_input


def as_arrays(V, F):
    """Converts to (float64 (n, 3), int32 (m, 3)) C arrays; ValueError on a bad shape or on
    indices that do not fit (the native intake checks ranges and finiteness)."""
    V = np.asarray(V)
    F = np.asarray(F)
    if V.dtype.kind not in "fiu":  # complex was cast to real, strings failed unnamed
        raise ValueError(f"mesh intake: vertices must hold real numbers (got dtype {V.dtype})")
    if F.dtype.kind not in "fiu":
        raise ValueError(f"mesh intake: faces must hold integer indices (got dtype {F.dtype})")
    if V.ndim != 2 or V.shape[1] != 3:
        raise ValueError(f"mesh intake: vertices must have shape (n, 3), got {V.shape}")
    if F.ndim != 2 or F.shape[1] != 3:
        raise ValueError(f"mesh intake: faces must have shape (m, 3), got {F.shape}")
    if F.size and not np.issubdtype(F.dtype, np.integer):
        if not np.all(np.isfinite(F)) or np.any(F != np.round(F)):
            raise ValueError("mesh intake: face indices must be integers")
    if F.size and (F.min() < 0 or F.max() >= max(len(V), 1)):
        bad = int(F.min()) if F.min() < 0 else int(F.max())
        raise ValueError(f"mesh intake: a face refers to vertex {bad}, out of range [0, {len(V)})")
    return (
        np.ascontiguousarray(V, dtype=np.float64),
        np.ascontiguousarray(F, dtype=np.int32),
    )


def intake(V, F, weld_tolerance: float = 1e-7) -> Intake:
    """Validates, welds, drops degenerate faces, repairs and orients a triangle soup.
    Every non-degenerate input face appears exactly once in the result.  Raises ValueError for
    empty arrays, NaN or infinite coordinates, out-of-range indices, or no valid triangle."""
    V, F = as_arrays(V, F)
    if isinstance(weld_tolerance, (bool, np.bool_)) or not isinstance(
            weld_tolerance, (int, float, np.number)):
        raise ValueError(f"mesh intake: weld_tolerance must be a number, got {weld_tolerance!r}")
    out = native().intake_mesh(V, F, weld_tolerance=float(weld_tolerance))
    return Intake(**out)
