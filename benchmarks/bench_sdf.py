"""SDF: our Embree rays (CGAL's sdf_values definition, cast in parallel) against CGAL's sdf_values.

Run from the project root after the build:

    PYTHONPATH=addon python3 benchmarks/bench_sdf.py [--repeat 3] [--cgal-repeat 1]

Cases: ../shared/data/cgal/man.off (35k triangles) and the same mesh with every triangle split
into four at its edge midpoints (140k triangles, the same shape).  Both run in this process on
the same intake mesh: CGAL::sdf_values without post-processing (the baseline) and our
sdf_ray_values (the raw values of the segmentation stage); the ratio is CGAL / ours, above 1
means faster.  The table also gives how closely the values agree (correlation, share of faces
within 1e-6 of CGAL's value relative to the median) and the whole segmentation stage
(segment_sdf: rays, CGAL post-processing, CGAL graph cut, parts).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import statistics
import time

import numpy as np
from light_transfer import meshes
from light_transfer._native_loader import native

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"


def split_in_four(V, F):
    """Every triangle into four at its edge midpoints (shared edges share their midpoint)."""
    edges = np.sort(np.r_[F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    mid = len(V) + inverse.reshape(3, -1).T  # midpoint index of edges 01, 12, 20 per face
    V2 = np.r_[V, 0.5 * (V[unique[:, 0]] + V[unique[:, 1]])]
    a, b, c = F.T
    ab, bc, ca = mid.T
    F2 = np.r_[np.c_[a, ab, ca], np.c_[ab, b, bc], np.c_[ca, bc, c], np.c_[ab, bc, ca]]
    return V2, F2.astype(np.int32)


def timed(fn, repeat, *args):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn(*args)
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of ours per case (median)")
    parser.add_argument("--cgal-repeat", type=int, default=1, help="runs of CGAL per case")
    args = parser.parse_args()

    man = meshes.read_mesh_file(DATA / "cgal" / "man.off")
    cases = {"man.off": (man.V, man.F), "man.off split in four": split_in_four(man.V, man.F)}
    print(f"{os.cpu_count()} cores; times are medians in seconds")
    header = ("case", "faces", "CGAL sdf_values", "ours", "CGAL/ours", "corr", "within 1e-6",
              "segment_sdf")  # fmt: skip
    print(" | ".join(header))
    for name, (V, F) in cases.items():
        mesh = meshes.intake(V, F)
        V, F = mesh.V, mesh.F
        ours_s, ours = timed(native().sdf_ray_values, args.repeat, V, F)
        cgal_s, cgal = timed(native().cgal_sdf_values, args.cgal_repeat, V, F)
        stage_s, _ = timed(native().segment_sdf, args.repeat, V, F)
        both = (ours >= 0) & (cgal >= 0)
        corr = float(np.corrcoef(ours[both], cgal[both])[0, 1])
        scale = float(np.median(cgal[cgal >= 0]))
        close = float(np.mean(np.abs(ours - cgal) <= 1e-6 * scale))
        row = (name, f"{len(F)}", f"{cgal_s:.2f}", f"{ours_s:.3f}", f"{cgal_s / ours_s:.1f}x",
               f"{corr:.6f}", f"{100 * close:.2f} %", f"{stage_s:.2f}")  # fmt: skip
        print(" | ".join(row), flush=True)


if __name__ == "__main__":
    main()
