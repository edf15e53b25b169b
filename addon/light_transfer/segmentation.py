"""SDF segmentation of a triangle soup into parts: intake (weld, repair, orient), CGAL SDF
segmentation in the native core, and the labels mapped back to the input faces."""

from __future__ import annotations

import dataclasses

import numpy as np

from . import meshes
from ._native_loader import native

__all__ = ["Segmentation", "segment", "segment_mesh_file", "DEFAULTS"]


def _defaults():
    return dict(native().SEGMENTATION_DEFAULTS)


DEFAULTS = _defaults()  # cone_angle, rays, clusters, smoothing, min_part_area (C++ defaults)


@dataclasses.dataclass
class Segmentation:
    """labels (#F,) int32: part per input face, 0..part_count-1 in order of first face, -1 for a
    degenerate input face that intake dropped; sdf (#F,) float64: post-processed Shape Diameter
    per input face in world units (NaN for a dropped face); part_count: number of parts."""

    labels: np.ndarray
    sdf: np.ndarray
    part_count: int


def segment(
    V,
    F,
    clusters: int = DEFAULTS["clusters"],
    smoothing: float = DEFAULTS["smoothing"],
    min_part_area: float = DEFAULTS["min_part_area"],
    cone_angle: float = DEFAULTS["cone_angle"],
    rays: int = DEFAULTS["rays"],
    weld_tolerance: float = 1e-7,
    progress=None,
) -> Segmentation:
    """Segments the triangle soup (V (n, 3), F (m, 3)) into parts by the Shape Diameter
    Function (CGAL).  Raises ValueError for bad input or parameters out of range."""
    mesh = meshes.intake(V, F, weld_tolerance=weld_tolerance)
    labels, sdf, part_count = native().segment_sdf(
        mesh.V,
        mesh.F,
        cone_angle=float(cone_angle),
        rays=int(rays),
        clusters=int(clusters),
        smoothing=float(smoothing),
        min_part_area=float(min_part_area),
        progress=progress,
    )
    count = len(mesh.input_to_face)
    input_labels = np.full(count, -1, dtype=np.int32)
    input_sdf = np.full(count, np.nan)
    input_labels[mesh.face_to_input] = labels
    input_sdf[mesh.face_to_input] = sdf
    return Segmentation(input_labels, input_sdf, int(part_count))


def polygon_labels(triangle_labels, face_to_polygon, polygon_count, V=None, F=None):
    """One label per file polygon: the label of its largest triangle that has one (-1 if none).
    Without V, F the first labelled triangle of each polygon is used."""
    triangle_labels = np.asarray(triangle_labels)
    face_to_polygon = np.asarray(face_to_polygon)
    if V is not None and F is not None:
        a, b, c = (V[F[:, i]] for i in range(3))
        area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    else:
        area = -np.arange(len(triangle_labels), dtype=np.float64)
    area = np.where(triangle_labels >= 0, area, -np.inf)
    order = np.lexsort((-area, face_to_polygon))  # by polygon, largest triangle first
    out = np.full(polygon_count, -1, dtype=np.int32)
    first = np.ones(len(order), dtype=bool)
    first[1:] = face_to_polygon[order][1:] != face_to_polygon[order][:-1]
    chosen = order[first]
    out[face_to_polygon[chosen]] = triangle_labels[chosen]
    return out


def segment_mesh_file(path, **options) -> np.ndarray:
    """Reads a mesh file and returns one part label per polygon of the file (the Princeton .seg
    order).  options are those of segment().  Raises ValueError for an unreadable file."""
    mesh_file = meshes.read_mesh_file(path)
    result = segment(mesh_file.V, mesh_file.F, **options)
    return polygon_labels(
        result.labels, mesh_file.face_to_input, mesh_file.polygon_count, mesh_file.V, mesh_file.F
    )
