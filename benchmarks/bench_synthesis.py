"""Seconds of the patch-synthesis transfer (METHOD.md 6b) against the paper's 3.752 s.

Run from the project root after the build:

    PYTHONPATH=addon python3 benchmarks/bench_synthesis.py [--repeat 3]

Case: the paper's size (248 lights on a 216-triangle model at resolution 32): a generated
15 x 9 x 48 m building whose walls, roof and floor are split into 216 triangles, lit by a 3 m grid
of 248 window lights, transferred onto itself and onto a 2x taller copy.  Each figure is the
median of --repeat runs in this process.  Shown: voxelization + frame, the synthesis transfer
alone, the paper's figure as a ratio (paper / ours: above 1 means faster than the paper), and the
synthesis against the voxelization of the same mesh measured in the same run (the baseline).
The box building goes the facade-lattice path; a round tower (radius 5 m -> 7.05 m, 64 facets,
a light every 1.5 m of arc on 4 rows) times the texture path (periodic quilting of the unwrap).
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import sys
import time

import numpy as np
from light_transfer import native

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "python"))
from shapes import cylinder  # noqa: E402

PAPER_SYNTHESIS_SECONDS = 3.752  # Hu & Wang 2018, 248 lights, 216 triangles


def grid_quad(p0, du, dv, nu, nv, V, F):
    base = len(V)
    for j in range(nv + 1):
        for i in range(nu + 1):
            V.append(p0 + du * i / nu + dv * j / nv)
    for j in range(nv):
        for i in range(nu):
            a = base + j * (nu + 1) + i
            F += [[a, a + 1, a + nu + 2], [a, a + nu + 2, a + nu + 1]]


def building(w, d, h):
    """A closed box split into 216 triangles: walls 3 x 8 quads each, roof and floor 2 x 3."""
    V, F = [], []
    o = np.zeros(3)
    ex, ey, ez = np.array([w, 0, 0.0]), np.array([0, d, 0.0]), np.array([0, 0, h])
    grid_quad(o, ex, ez, 3, 8, V, F)
    grid_quad(o + ex, ey, ez, 3, 8, V, F)
    grid_quad(o + ex + ey, -ex, ez, 3, 8, V, F)
    grid_quad(o + ey, -ey, ez, 3, 8, V, F)
    grid_quad(o + ez, ex, ey, 2, 3, V, F)
    grid_quad(o, ey, ex, 2, 3, V, F)
    return np.array(V, float), np.array(F)


def window_lights(w, d, h, spacing=3.0, offset=0.1):
    out = []
    floors = int(h // spacing)
    for length, at in (
        (w, lambda a, z: (a, -offset, z)),
        (d, lambda a, z: (w + offset, a, z)),
        (w, lambda a, z: (w - a, d + offset, z)),
        (d, lambda a, z: (-offset, d - a, z)),
    ):
        for f in range(floors):
            for c in range(int(length // spacing)):
                out.append(at((c + 0.5) * spacing, (f + 0.5) * spacing))
    return np.array(out)


def median_seconds(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    m = native()
    V, F = building(15.0, 9.0, 48.0)
    lights = window_lights(15.0, 9.0, 48.0)[:248]
    assert len(F) == 216 and len(lights) == 248
    Vt, Ft = building(15.0, 9.0, 96.0)

    def prepare(V, F, h):
        shell = m.voxelize_shell(V, F, h)
        return shell, m.pca_frame(shell.centers)

    h = m.voxel_size_for(V, 32)
    t_vox, (shell, frame) = median_seconds(lambda: prepare(V, F, h), args.repeat)
    t_syn, out = median_seconds(
        lambda: m.transfer_synthesis(shell, frame, lights, shell, frame), args.repeat
    )
    dist = np.linalg.norm(lights[:, None] - out["positions"][None], axis=2)
    found = int(np.sum(dist.min(axis=1) <= 1.5 * h))
    print(
        f"identity, resolution 32: {len(shell)} voxels, {len(lights)} -> {len(out['voxel'])} "
        f"lights, {found} within 1.5 voxels"
    )
    print(f"  voxelize + frame  {t_vox:8.3f} s")
    print(
        f"  synthesis         {t_syn:8.3f} s   paper {PAPER_SYNTHESIS_SECONDS:.3f} s   "
        f"paper / ours = {PAPER_SYNTHESIS_SECONDS / t_syn:.1f}   ours / voxelize = "
        f"{t_syn / t_vox:.2f}"
    )

    ht = m.voxel_size_for(np.vstack([V, Vt]), 32)
    es, ef = prepare(V, F, ht)
    ts, tf = prepare(Vt, Ft, ht)
    tf = m.align_frame(ef, es.centers, tf, ts.centers)
    t_tall, out = median_seconds(lambda: m.transfer_synthesis(es, ef, lights, ts, tf), args.repeat)
    ratio = (len(out["voxel"]) / (2 * 24 * 96)) / (len(lights) / (2 * 24 * 48))
    print(f"2x taller target, resolution 32: {len(out['voxel'])} lights, density ratio {ratio:.3f}")
    print(
        f"  synthesis         {t_tall:8.3f} s   paper / ours = "
        f"{PAPER_SYNTHESIS_SECONDS / t_tall:.1f}"
    )
    V, F = cylinder(5.0, 12.0)
    Vt, Ft = cylinder(7.05, 12.0)
    n = int(round(2 * np.pi * 5.0 / 1.5))
    a = 2 * np.pi * np.arange(n) / n
    ring = np.array([[5.05 * np.cos(t), 5.05 * np.sin(t), z] for z in (1.5, 4.5, 7.5, 10.5)
                     for t in a])  # fmt: skip
    ht = m.voxel_size_for(np.vstack([V, Vt]), 64)
    es, ef = prepare(V, F, ht)
    ts, tf = prepare(Vt, Ft, ht)
    tf = m.align_frame(ef, es.centers, tf, ts.centers)
    t_round, out = median_seconds(lambda: m.transfer_synthesis(es, ef, ring, ts, tf), args.repeat)
    ratio = (len(out["voxel"]) / 7.05) / (len(ring) / 5.0)
    print(f"round tower r 5 -> 7.05, resolution 64 ({out['kind']}): {len(out['voxel'])} lights, "
          f"density ratio {ratio:.3f}")
    print(f"  synthesis         {t_round:8.3f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
