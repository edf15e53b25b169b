"""Seconds for the MST transfer (METHOD.md 6a + refinement 7) against the paper's 1.306 s.

Run from the project root after the build:

    PYTHONPATH=addon python3 benchmarks/bench_mst.py [--repeat 5] [--resolution 32]

The paper's case: 91 lights on a 216-triangle model.  Here: Kenney's graveyard gravestoneBevel
(216 triangles, CC0, ../shared/data) with 91 lights spread over it by farthest-point sampling of
its shell (deterministic), floated 2 % of its size off the surface; the target is the same model
stretched 1.5x along its longest axis (so lights are inserted).  Voxel size h = longest side of
the larger part / resolution (32, as the paper).  Each figure is the median of --repeat runs in
this process; the ratio is paper / ours (above 1 = faster than the paper).
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import time

import numpy as np
from light_transfer import native

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
PAPER_MST_SECONDS = 1.306  # Hu & Wang 2018: 91 lights, 216 triangles
MODEL = DATA / "kenney_graveyard_kit" / "obj" / "gravestoneBevel.obj"


def farthest_points(points, count):
    chosen = [0]
    d = np.linalg.norm(points - points[0], axis=1)
    for _ in range(count - 1):
        i = int(np.argmax(d))
        chosen.append(i)
        d = np.minimum(d, np.linalg.norm(points - points[i], axis=1))
    return np.array(chosen)


def median_seconds(fn, repeat):
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--resolution", type=int, default=32)
    parser.add_argument("--lights", type=int, default=91)
    args = parser.parse_args()
    n = native()

    V, F, _, _ = n.read_mesh_file(str(MODEL))
    V = np.asarray(V, dtype=float)
    F = np.asarray(F, dtype=np.int64)
    axis = int(np.argmax(np.ptp(V, axis=0)))
    stretch = np.ones(3)
    stretch[axis] = 1.5
    Vt = V * stretch
    h = max(np.ptp(V, axis=0).max(), np.ptp(Vt, axis=0).max()) / args.resolution

    def voxelize():
        return n.voxelize_shell(V, F, h), n.voxelize_shell(Vt, F, h)

    t_vox, (es, ts) = median_seconds(voxelize, args.repeat)
    size = np.ptp(V, axis=0).max()
    idx = farthest_points(es.closest_point, args.lights)
    lights = {
        "positions": es.closest_point[idx] + 0.02 * size * es.normal[idx],
        "colors": np.tile([1.0, 0.8, 0.5], (args.lights, 1)),
        "energies": np.full(args.lights, 20.0),
        "radii": np.full(args.lights, 0.01 * size),
    }

    def frames():
        ef = n.pca_frame(es.centers)
        tf = n.align_frame(ef, es.centers, n.pca_frame(ts.centers), ts.centers)
        return ef, tf

    t_frames, (ef, tf) = median_seconds(frames, args.repeat)

    def mst():
        return n.transfer_mst(es, ef, lights["positions"], ts, tf)

    t_mst, placed = median_seconds(mst, args.repeat)

    def refine():
        offsets = n.signed_surface_offsets(V, F, lights["positions"])
        return n.refine_lights(Vt, F, placed, lights, offsets, merge_distance=0.25 * h)

    t_refine, refined = median_seconds(refine, args.repeat)
    total = t_mst + t_refine + t_frames
    print(
        f"model {MODEL.name}: {len(F)} triangles, {args.lights} lights, resolution "
        f"{args.resolution} (h = {h:.4g}), shells {len(es)} / {len(ts)} voxels"
    )
    print(f"voxelization (both)    {t_vox:8.4f} s")
    print(f"frames + alignment     {t_frames:8.4f} s")
    print(f"transfer_mst           {t_mst:8.4f} s  -> {len(placed['positions'])} placements")
    print(f"refinement             {t_refine:8.4f} s  -> {len(refined['positions'])} lights")
    print(
        f"MST transfer total     {total:8.4f} s  (paper {PAPER_MST_SECONDS} s, "
        f"ratio paper/ours {PAPER_MST_SECONDS / total:.1f})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
