"""Seconds per geometry stage (intake, SDF, voxelization, PCA, geodesics), against the paper.

Run from the project root after the build:

    PYTHONPATH=addon python3 benchmarks/bench_geometry.py [--repeat 3]

Cases: the paper's (a generated 216-triangle lamp post voxelized at 32, the paper reports
1.121 s for voxelization) and ../shared/data/cgal/man.off (35k triangles).  Each figure is the
median of --repeat runs in this process.  The paper's figure is shown beside ours as a ratio
(paper / ours: above 1 means faster than the paper), and our SDF stage beside a plain call of
CGAL's sdf_values on the same mesh in the same run (ours / plain CGAL).
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import time

import numpy as np
from light_transfer import meshes, native, voxels

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
PAPER_VOXELIZATION_SECONDS = 1.121  # Hu & Wang 2018, 216 triangles, 32^3 voxels


def cylinder(radius, z0, z1, sides):
    a = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = np.c_[radius * np.cos(a), radius * np.sin(a)]
    V = np.r_[np.c_[ring, np.full(sides, z0)], np.c_[ring, np.full(sides, z1)]]
    F = []
    for i in range(sides):
        j = (i + 1) % sides
        F += [[i, j, sides + j], [i, sides + j, sides + i]]
    for i in range(1, sides - 1):  # fan caps
        F += [[0, i + 1, i], [sides, sides + i, sides + i + 1]]
    return V, np.array(F)


def box(lo, hi):
    V = np.array(
        [[x, y, z] for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0])]
    )
    F = [[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
         [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]]  # fmt: skip
    return V, np.array(F)


def uv_sphere(centre, radius, segments, rings):
    V = [[0, 0, radius], [0, 0, -radius]]
    for r in range(1, rings):
        t = np.pi * r / rings
        for s in range(segments):
            p = 2 * np.pi * s / segments
            V.append(
                [radius * np.sin(t) * np.cos(p), radius * np.sin(t) * np.sin(p), radius * np.cos(t)]
            )
    ring = lambda r, s: 2 + (r - 1) * segments + s % segments  # noqa: E731
    F = []
    for s in range(segments):
        F.append([0, ring(1, s), ring(1, s + 1)])
        F.append([1, ring(rings - 1, s + 1), ring(rings - 1, s)])
        for r in range(1, rings - 1):
            F += [
                [ring(r, s), ring(r + 1, s), ring(r + 1, s + 1)],
                [ring(r, s), ring(r + 1, s + 1), ring(r, s + 1)],
            ]
    return np.array(V) + centre, np.array(F)


def lamp_post():
    """A street lamp of exactly 216 triangles: pole (60), arm (12), spherical head (144)."""
    parts = [cylinder(0.06, 0.0, 3.0, 16), box((0.0, -0.04, 2.9), (0.8, 0.04, 2.98)),
             uv_sphere(np.array([0.8, 0.0, 2.75]), 0.2, 12, 7)]  # fmt: skip
    V, F, offset = [], [], 0
    for v, f in parts:
        V.append(v)
        F.append(f + offset)
        offset += len(v)
    V, F = np.vstack(V).astype(float), np.vstack(F).astype(np.int32)
    assert len(F) == 216
    return V, F


def timed(repeat, fn):
    seconds, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds), result


def bench(name, V, F, resolution, repeat, paper_voxelization=None):
    n = native()
    rows = []
    t, mesh = timed(repeat, lambda: meshes.intake(V, F))
    rows.append(("intake", t, None))
    if hasattr(n, "shape_diameter") and hasattr(n, "cgal_sdf_values"):
        t_sdf, _ = timed(repeat, lambda: n.shape_diameter(mesh.V, mesh.F))
        t_cgal, _ = timed(repeat, lambda: n.cgal_sdf_values(mesh.V, mesh.F))
        rows.append(
            (
                "SDF (sdf_values + postprocessing)",
                t_sdf,
                f"plain CGAL sdf_values {t_cgal:.3f} s, ours/CGAL {t_sdf / t_cgal:.2f}",
            )
        )
    else:
        rows.append(
            ("SDF", float("nan"), "n/a (shape_diameter / cgal_sdf_values not in this build)")
        )
    h = voxels.voxel_size_for(mesh.V, resolution)
    t, shell = timed(repeat, lambda: voxels.voxelize_shell(mesh.V, mesh.F, h))
    note = f"{len(shell)} shell voxels at {resolution}^3"
    if paper_voxelization is not None:
        note += f"; paper {paper_voxelization:.3f} s, paper/ours {paper_voxelization / t:.0f}x"
    rows.append(("voxelization", t, note))
    rng = np.random.default_rng(1)
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    R *= np.sign(np.linalg.det(R))
    moved = voxels.voxelize_shell(mesh.V @ R.T, mesh.F, h)

    def pca():
        fe = voxels.pca_frame(shell.centers)
        ft = voxels.align_frame(fe, shell.centers, voxels.pca_frame(moved.centers), moved.centers)
        return fe, ft

    t, (fe, ft) = timed(repeat, pca)
    chamfer = voxels.chamfer_distance(
        voxels.from_unit_cube(fe, voxels.to_unit_cube(ft, moved.centers)), shell.centers
    )
    rows.append(
        ("PCA frames + alignment (2 parts)", t, f"aligned Chamfer {chamfer / h:.2f} voxels")
    )

    def geodesics():
        graph = voxels.ShellGraph(shell)
        graph.distances(0)
        return graph.path(0, len(shell) - 1)

    t, (path, length) = timed(repeat, geodesics)
    rows.append(
        (
            "geodesics (graph + 1 Dijkstra + 1 path)",
            t,
            f"path of {len(path)} voxels, {length:.3f} units",
        )
    )
    print(f"\n{name}: {len(V)} vertices, {len(F)} triangles, voxel size {h:.4g}")
    for stage, seconds, note in rows:
        print(f"  {stage:<42} {seconds:8.3f} s   {note or ''}")
    return shell


def bench_alignment(repeat):
    """align_frame and align_frames on two Kenney square towers (the example's two horizontal
    variances tie, so align_frames turns it): wall and thread (process CPU) seconds."""
    kit = DATA / "kenney_castle_kit" / "obj"
    shells = []
    for name in ("towerSquare.obj", "towerSquareArch.obj"):
        V, F, _ = meshes.read_mesh(kit / name)
        mesh = meshes.intake(V, F)
        shells.append(voxels.voxelize_shell(mesh.V, mesh.F, voxels.voxel_size_for(mesh.V, 64)))
    e, t = shells[0].centers, shells[1].centers
    fe, ft = voxels.pca_frame(e), voxels.pca_frame(t)
    print(f"\nalignment, Kenney towerSquare -> towerSquareArch ({len(e)} / {len(t)} voxels)")
    for label, fn in (
        ("align_frame", lambda: voxels.align_frame(fe, e, ft, t)),
        ("align_frames", lambda: native().align_frames(fe, e, ft, t)),
    ):
        wall, cpu = [], []
        for _ in range(repeat):
            w, c = time.perf_counter(), time.process_time()
            out = fn()
            wall.append(time.perf_counter() - w)
            cpu.append(time.process_time() - c)
        axes = out.axes if hasattr(out, "axes") else out[1].axes
        print(
            f"  {label:<14} {statistics.median(wall):7.3f} s wall, "
            f"{statistics.median(cpu):7.3f} thread-s, target axes {np.round(axes, 3).tolist()}"
        )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--only-alignment", action="store_true")
    args = parser.parse_args()
    bench_alignment(args.repeat)
    if args.only_alignment:
        return
    V, F = lamp_post()
    bench("paper's case (generated lamp post)", V, F, 32, args.repeat, PAPER_VOXELIZATION_SECONDS)
    V, F, _ = meshes.read_mesh(DATA / "cgal" / "man.off")
    bench("cgal/man.off", V, F, 64, args.repeat)
    # Scale: a shell of about a million voxels.
    h = voxels.voxel_size_for(V, 1000)
    t_vox, shell = timed(1, lambda: voxels.voxelize_shell(V, F, h))
    t_graph, graph = timed(1, lambda: voxels.ShellGraph(shell))
    t_dij, _ = timed(1, lambda: graph.distances(0))
    t_path, _ = timed(1, lambda: graph.path(0, len(shell) // 2))
    print(f"\nscale, man.off at resolution 1000: {len(shell)} shell voxels")
    print(
        f"  voxelization {t_vox:.3f} s, graph {t_graph:.3f} s, "
        f"Dijkstra {t_dij:.3f} s, path {t_path:.3f} s"
    )


if __name__ == "__main__":
    main()
