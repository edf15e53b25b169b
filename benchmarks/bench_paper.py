"""The paper's three timed cases (Hu & Wang 2018, Table 2) against the paper's seconds, per stage
and for the whole process, as ratios (paper / ours: above 1 = faster than the paper).

Run from the project root after the build:

    PYTHONPATH=addon python3 benchmarks/bench_paper.py [--repeat 5] [--threads 1]

The paper's table: voxelization of 216 triangles into 32^3 = 32,768 voxels 1.121 s; MST-based
generation, 91 lights on 216 triangles, 1.306 s; texture-synthesis-based generation, 248 lights
on 216 triangles, 3.752 s.  Its meshes are not published; the closest real ones in
../shared/data (Kenney, CC0):
- voxelization: graveyard gravestoneBevel (216 triangles), voxelize_shell at h = longest side / 32;
- MST: gravestoneBevel with 91 lights (farthest-point sampling of its surface, 2 % of its size off
  it) onto the same model stretched 1.5x along its longest axis (so lights are inserted), method
  mst, resolution 32, through api.transfer (the whole pipeline: intake, parts, matching, the
  example preparation, voxelization, alignment, MST, refinement);
- synthesis: Kenney's castle wall.obj (148 triangles: the closest real facade; on the 216-triangle
  gravestone slab the synthesis keeps only 21 of 248 lights, an issue-10 quality case) with 248
  lights on a regular lattice (31 x 4 per side) over its two broad faces, 5 % of its thickness
  off them, onto the wall stretched 1.5x along its longest axis, method synthesis, resolution
  32, through api.transfer.
Per stage: the report's seconds of that stage (voxelization: both shells of the pair; mst or
synthesis: the example preparation and the target side), beside the paper's figure for the
whole case (the paper times each case as one process, so the stage ratio is a lower bound).
Whole: api.transfer's wall seconds against the paper's figure, and its CPU seconds (this
process's time.process_time: what the case costs on a core whatever else loads the machine;
with --threads 1 the stages' wall seconds exceed it by the load's waiting).  The synthesis case
adds the CPU seconds of its two costly stages alone, at the pair's voxel size (the report's
voxel_size): voxelize_shell of both meshes, and transfer_synthesis on those shells (the example's
preparation and the target side), each the mean of 3 x --repeat runs.  --threads 1
(default) measures one core, as a per-stage comparison should; every figure is the median of
--repeat runs.  --baseline ADDON_DIR runs the same cases on another build first (main's module,
in a subprocess) and prints both with their ratio, measured in one run.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import pathlib
import statistics
import subprocess
import sys
import time

import numpy as np
from bench_mst import farthest_points, median_seconds
from light_transfer import api, meshes
from light_transfer._native_loader import native

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
PAPER = {"voxelization": 1.121, "mst": 1.306, "synthesis": 3.752}  # seconds, Table 2
GRAVESTONE = DATA / "kenney_graveyard_kit" / "obj" / "gravestoneBevel.obj"
WALL = DATA / "kenney_castle_kit" / "obj" / "wall.obj"


def surface_samples(V, F, n, seed=0):
    """n area-weighted surface points and their face normals (a benchmark input, not a stage)."""
    tri = V[F]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.linalg.norm(cross, axis=1)
    rng = np.random.default_rng(seed)
    face = rng.choice(len(F), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tri[face]
    points = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    normals = cross[face] / np.maximum(np.linalg.norm(cross[face], axis=1), 1e-30)[:, None]
    return points, normals


def lights(positions):
    k = len(positions)
    return api.Lights(positions, np.ones((k, 3)), np.full(k, 10.0), np.full(k, 0.05))


def stretched(V, factor=1.5):
    axis = int(np.argmax(V.max(0) - V.min(0)))
    W = V.copy()
    W[:, axis] *= factor
    return W


def gravestone_case():
    V, F, _ = meshes.read_mesh(GRAVESTONE)
    points, normals = surface_samples(V, F, 20000)
    size = float((V.max(0) - V.min(0)).max())
    pick = farthest_points(points, 91)
    return V, F, lights(points[pick] + 0.02 * size * normals[pick])


def wall_case():
    V, F, _ = meshes.read_mesh(WALL)
    lo, hi = V.min(0), V.max(0)
    thin = int(np.argmin(hi - lo))
    a, b = [i for i in range(3) if i != thin]
    grid = []
    gap = 0.05 * (hi[thin] - lo[thin])
    for side, offset in ((hi[thin], gap), (lo[thin], -gap)):
        for s in np.linspace(0.05, 0.95, 31):
            for t in np.linspace(0.15, 0.85, 4):
                p = np.zeros(3)
                p[thin] = side + offset
                p[a] = lo[a] + s * (hi[a] - lo[a])
                p[b] = lo[b] + t * (hi[b] - lo[b])
                grid.append(p)
    return V, F, lights(np.array(grid))


def synthesis_cpu(V, F, example_lights, h, repeat):
    """CPU seconds (mean of `repeat`) of the synthesis case's voxelization (both shells) and of
    its synthesis (transfer_synthesis: the example's preparation and the target side) at the
    pair's voxel size h, on shells of the same two meshes: what the two stages cost on a core
    whatever else loads the machine (the report's stage seconds are wall seconds)."""
    m = native()
    W = stretched(V)

    def shells():
        return m.voxelize_shell(V, F, h), m.voxelize_shell(W, F, h)

    c0 = time.process_time()
    for _ in range(repeat):
        es, ts = shells()
    vox = (time.process_time() - c0) / repeat
    ef = m.pca_frame(es.centers)
    tf = m.align_frame(ef, es.centers, m.pca_frame(ts.centers), ts.centers)
    c0 = time.process_time()
    for _ in range(repeat):
        m.transfer_synthesis(es, ef, example_lights.positions, ts, tf)
    return vox, (time.process_time() - c0) / repeat


def transfer_case(V, F, example_lights, method, repeat, threads):
    options = api.TransferOptions(method=method, resolution=32, segment_targets=False,
                                  threads=threads, reuse_copies=False)
    target = api.Mesh(stretched(V), F, "stretched")
    runs, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        r = api.transfer([api.Mesh(V, F, "example")], example_lights, [target], options)
        runs.append((time.perf_counter() - t0, r))
        cpu.append(time.process_time() - c0)
    wall = statistics.median(w for w, _ in runs)
    stages = {k: statistics.median(r.report["timings"].get(k, 0.0) for _, r in runs)
              for k in runs[0][1].report["timings"]}
    voxel = runs[0][1].report["target_parts"][0].get("voxel_size")
    return wall, statistics.median(cpu), stages, len(runs[0][1].lights), voxel


def measure(repeat, threads):
    """Every figure of the table: [(case, stage, seconds, paper seconds)] and the light counts."""
    figures, counts = [], {}
    V, F, grave_lights = gravestone_case()
    h = float((V.max(0) - V.min(0)).max()) / 32
    mesh = meshes.intake(V, F)
    c0 = time.process_time()
    t, shell = median_seconds(lambda: native().voxelize_shell(mesh.V, mesh.F, h), repeat)
    cpu = (time.process_time() - c0) / repeat
    print(f"bench_paper: gravestoneBevel {len(F)} triangles, {len(shell.centers)} shell voxels "
          f"at h = {h:.4f}")
    case = "voxelization (216 tris, 32^3)"
    figures += [(case, "voxelize_shell", t, PAPER["voxelization"]),
                (case, "voxelize_shell, CPU (mean)", cpu, PAPER["voxelization"])]
    for case, (W, G, L), method in (("MST (91 lights)", (V, F, grave_lights), "mst"),
                                    ("synthesis (248 lights)", wall_case(), "synthesis")):
        wall, cpu, stages, got, voxel = transfer_case(W, G, L, method, repeat, threads)
        counts[case] = got
        print(f"bench_paper: {case}: {len(G)} triangles, {len(L)} example lights -> {got} lights; "
              f"stages {', '.join(f'{k} {v * 1000:.1f} ms' for k, v in stages.items())}")
        for stage in ("voxelization", "alignment", method, "refinement"):
            figures.append((case, stage, stages.get(stage, 0.0), PAPER[method]))
        if method == "synthesis" and voxel:
            vox_cpu, syn_cpu = synthesis_cpu(W, G, L, voxel, 3 * repeat)
            figures += [(case, "voxelization, CPU (both shells)", vox_cpu, PAPER[method]),
                        (case, "synthesis, CPU (transfer_synthesis)", syn_cpu, PAPER[method])]
        figures += [(case, "whole (api.transfer)", wall, PAPER[method]),
                    (case, "whole, CPU seconds", cpu, PAPER[method])]
    return figures, counts


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1, help="worker threads (0 = all)")
    parser.add_argument("--baseline", metavar="ADDON_DIR",
                        help="also run this script on the light_transfer package in ADDON_DIR "
                             "(e.g. main's /work/main/addon) in a subprocess first, and print "
                             "both side by side")
    parser.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    print(f"bench_paper: load average {os.getloadavg()[0]:.1f}, threads {args.threads}",
          file=sys.stderr if args.json else sys.stdout)
    base = None
    if args.baseline:
        env = dict(os.environ, PYTHONPATH=args.baseline)
        out = subprocess.run([sys.executable, __file__, "--repeat", str(args.repeat), "--threads",
                              str(args.threads), "--json"], env=env, check=True,
                             capture_output=True, text=True).stdout
        base = json.loads(out.strip().splitlines()[-1])
    if args.json:
        with contextlib.redirect_stdout(sys.stderr):
            figures, counts = measure(args.repeat, args.threads)
        print(json.dumps({"figures": figures, "counts": counts}))
        return 0
    figures, counts = measure(args.repeat, args.threads)
    print(f"bench_paper: load average {os.getloadavg()[0]:.1f} after the runs")
    if base is None:
        rows = ["| case | stage | ours | paper | paper / ours |",
                "| --- | --- | ---: | ---: | ---: |"]
        for case, what, t, paper in figures:
            rows.append(f"| {case} | {what} | {t * 1000:.1f} ms | {paper:.3f} s | "
                        f"{paper / t:,.0f}x |")
    else:
        print("bench_paper: lights baseline / now: " + ", ".join(
            f"{c} {base['counts'].get(c)} / {n}" for c, n in counts.items()))
        rows = ["| case | stage | baseline | now | now / baseline | paper | paper / baseline | "
                "paper / now |", "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for (case, what, t, paper), (_, _, b, _) in zip(figures, base["figures"], strict=True):
            rows.append(f"| {case} | {what} | {b * 1000:.1f} ms | {t * 1000:.1f} ms | "
                        f"{t / b:.2f} | {paper:.3f} s | {paper / b:,.0f}x | {paper / t:,.0f}x |")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
