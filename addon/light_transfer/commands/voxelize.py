"""``voxelize MESH --resolution N [--budget B]``: voxelize a mesh file's surface shell and print
the voxel counts and the seconds each step took."""

from __future__ import annotations

import time

from ..cli import UsageError


def add_arguments(parser):
    parser.add_argument("mesh", metavar="MESH", help="mesh file (OBJ, OFF, PLY, STL, ...)")
    parser.add_argument(
        "--resolution",
        type=int,
        default=64,
        help="voxels along the longest bounding-box side (default 64; the paper used 32)",
    )
    parser.add_argument(
        "--budget",
        type=int,
        default=None,
        help="maximum number of shell voxels (default: the library's budget)",
    )


def run(args) -> int:
    from ..meshes import read_mesh
    from ..voxels import DEFAULT_VOXEL_BUDGET, voxel_size_for, voxelize_shell

    if args.resolution < 1:
        raise UsageError(f"--resolution must be at least 1, got {args.resolution}")
    budget = DEFAULT_VOXEL_BUDGET if args.budget is None else args.budget
    if budget < 1:
        raise UsageError(f"--budget must be at least 1, got {budget}")

    start = time.perf_counter()
    V, F, _ = read_mesh(args.mesh)
    read_seconds = time.perf_counter() - start

    start = time.perf_counter()
    h = voxel_size_for(V, args.resolution)
    shell = voxelize_shell(V, F, h, voxel_budget=budget)
    voxel_seconds = time.perf_counter() - start

    # Never empty: every surface point has a lattice point within half a voxel diagonal.
    dims = (shell.ijk.max(axis=0) - shell.ijk.min(axis=0) + 1).tolist()
    print(f"mesh: {args.mesh}: {len(V)} vertices, {len(F)} triangles")
    print(f"voxel size: {h:.6g} (resolution {args.resolution})")
    print(f"grid: {dims[0]} x {dims[1]} x {dims[2]} = {dims[0] * dims[1] * dims[2]} voxels")
    print(f"shell voxels: {len(shell)}")
    print(f"seconds: read {read_seconds:.3f}, voxelize {voxel_seconds:.3f}")
    return 0
