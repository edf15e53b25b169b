"""``python3 -m light_transfer transfer``: light target meshes the way an example is lit.

    python3 -m light_transfer transfer --example PART.obj [--example PART2.obj ...]
        --lights LIGHTS.json --target TARGET.obj [--target T2.obj ...]
        [--method auto|mst|synthesis] [--segment-example] [--no-segment-targets]
        [--no-reuse-copies]
        [--resolution 64] [--insertion-factor 1.0] [--seed 0] [--up y]
        --out OUT.json [--report REPORT.json]

Every TransferOptions field is an option (``--max-match-distance``, ``--block-size``, ...;
``--method-override PART=METHOD`` per example part).  ``--up`` names the files' up axis (Kenney's
kits and most OBJ exports are y-up; the core's up is +Z, Blender's): the meshes and lights are
turned so that it points along +Z for the run and OUT.json is turned back into the files' axes.
The same inputs and seed give a byte-identical OUT.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import threading
import time

import numpy as np

from .. import distributed, lights_json
from ..api import METHODS, PARAMETER_RANGES, Lights, Mesh, TransferOptions, transfer
from ..cli import check_output, ranged

_HELP = {
    "clusters": "SDF soft clusters k",
    "smoothing": "SDF graph-cut smoothing lambda",
    "min_part_area": "parts below this share of the area merge into a neighbour",
    "resolution": "voxels along the longest side of the larger part of a pair",
    "insertion_factor": "MST: segments per example spacing, alpha",
    "merge_ratio": "MST: edges shorter than this share of the example's collapse",
    "max_match_distance": "target parts farther than this from every example part get no lights",
    "block_size": "synthesis: quilting block in texels, 0 = from the light spacing",
    "overlap": "synthesis: overlap as a share of the block",
    "tolerance": "synthesis: candidates within (1 + tolerance) x the best error",
    "threshold": "synthesis: light-texture threshold",
    "voxel_budget": "most shell voxels per part before a clear error",
    "seed": "seeds every random choice",
    "threads": "worker threads, 0 = all cores",
}


def add_arguments(parser):
    defaults = TransferOptions()
    parser.add_argument(
        "--example",
        action="append",
        required=True,
        metavar="PART.obj",
        help="an example part mesh (repeat for several parts)",
    )
    parser.add_argument(
        "--lights", required=True, metavar="LIGHTS.json", help="the example's lights"
    )
    parser.add_argument(
        "--target",
        action="append",
        required=True,
        metavar="TARGET.obj",
        help="a target mesh (repeat for several targets)",
    )
    parser.add_argument("--out", required=True, metavar="OUT.json", help="the transferred lights")
    parser.add_argument(
        "--report", metavar="REPORT.json", help="per-part figures and stage timings"
    )
    parser.add_argument(
        "--method",
        choices=METHODS,
        default=defaults.method,
        help="layout method of every example part (default: %(default)s)",
    )
    parser.add_argument(
        "--method-override",
        action="append",
        default=[],
        metavar="PART=METHOD",
        help="layout method of one example part, e.g. 1=synthesis",
    )
    parser.add_argument(
        "--segment-example",
        action=argparse.BooleanOptionalAction,
        default=defaults.segment_example,
        help="split the example meshes into parts by SDF segmentation (default: %(default)s)",
    )
    parser.add_argument(
        "--segment-targets",
        action=argparse.BooleanOptionalAction,
        default=defaults.segment_targets,
        help="split each target into parts, else use it whole (default: %(default)s)",
    )
    parser.add_argument(
        "--reuse-copies",
        action=argparse.BooleanOptionalAction,
        default=defaults.reuse_copies,
        help="solve targets that are moved, mirrored or uniformly scaled copies of another once "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--up",
        choices=sorted(UP_TURNS),
        default="z",
        help="the up axis of the mesh and lights files: buildings stand on it (Kenney's kits and "
        "most OBJ exports: y; default: %(default)s)",
    )
    parser.add_argument("--quiet", action="store_true", help="print nothing on success")
    distributed.add_arguments(parser)  # --dask-scheduler ADDRESS (issue 12)
    for field in dataclasses.fields(TransferOptions):
        if field.name not in _HELP:
            continue
        parser.add_argument(
            "--" + field.name.replace("_", "-"),
            type=ranged(field.name),
            default=getattr(defaults, field.name),
            help=f"{_HELP[field.name]} {PARAMETER_RANGES[field.name]['text']}"
            " (default: %(default)s)",
        )


def run(args) -> int:
    start = time.perf_counter()
    client = distributed.client_from_args(args)  # an unreachable scheduler fails before any work
    try:
        return _run(args, start, client)
    finally:
        if client is not None:
            client.close()


def _run(args, start, client) -> int:
    overrides = {}
    for text in args.method_override:
        part, sep, method = text.partition("=")
        if not sep or not part.strip().isdigit() or method not in METHODS:
            raise ValueError(
                f"--method-override {text!r}: expected PART=METHOD, "
                f"METHOD one of {', '.join(METHODS)}"
            )
        overrides[int(part)] = method
    fields = {
        f.name: getattr(args, f.name)
        for f in dataclasses.fields(TransferOptions)
        if hasattr(args, f.name)
    }
    options = TransferOptions(**{**fields, "method_overrides": overrides})
    _check_outputs(args)
    turn = UP_TURNS[args.up]
    examples = [_turned(_read_mesh(path, "--example"), turn) for path in args.example]
    targets = [_turned(_read_mesh(path, "--target"), turn) for path in args.target]
    _must_exist(args.lights, "--lights")
    lights = _turned(lights_json.read_lights(args.lights), turn)
    try:
        if client is None:
            result = _until_interrupted(
                lambda progress: transfer(examples, lights, targets, options, progress))
        else:
            result = distributed.transfer(
                examples, lights, targets, options, client=client, shards=args.dask_shards
            )
    except ValueError as error:
        raise ValueError(" ".join(str(error).split())) from None
    result = dataclasses.replace(result, lights=_turned(result.lights, turn.T))
    lights_json.write_result(args.out, result)
    if args.report:
        report = dict(result.report)
        report["inputs"] = {
            "examples": list(args.example),
            "lights": args.lights,
            "targets": list(args.target),
        }
        lights_json.write_report(args.report, report)
    if not args.quiet:
        skipped = [p for p in result.report["target_parts"] if p["skipped"]]
        print(
            f"{len(result.lights)} lights on {len(targets)} target(s) "
            f"({len(result.report['target_parts'])} parts, {len(skipped)} without lights) "
            f"in {time.perf_counter() - start:.2f} s -> {args.out}",
            file=sys.stderr,
        )
    return 0


# Proper rotations taking each named axis onto +Z: y as Blender's OBJ import turns a y-up file
# (x, y, z) -> (x, -z, y); the others the least turn (about the axis across both).
UP_TURNS = {
    "x": np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], float),
    "-x": np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float),
    "y": np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float),
    "-y": np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], float),
    "z": np.eye(3),
    "-z": np.array([[1, 0, 0], [0, -1, 0], [0, 0, -1]], float),
}


def _turned(item, turn):
    """A Mesh or Lights with its points turned by `turn` (the same object when it is I)."""
    if np.array_equal(turn, np.eye(3)):
        return item
    if isinstance(item, Lights):
        return dataclasses.replace(item, positions=np.asarray(item.positions, float) @ turn.T)
    return Mesh(np.asarray(item.vertices, float) @ turn.T, item.faces, name=item.name)


def _check_outputs(args):
    """--out and --report are checked before any work (an empty or folder --out failed after the
    whole run; --out onto the target wrote JSON over the user's mesh): never an input nor each
    other."""
    inputs = [("--example", p) for p in args.example] + [("--target", p) for p in args.target]
    inputs.append(("--lights", args.lights))
    check_output("--out", args.out, inputs + [("--report", args.report)])
    if args.report:
        check_output("--report", args.report, inputs)


def _must_exist(path, option):
    if not os.path.isfile(path):  # a folder or a FIFO said "no such file"
        raise OSError(f"{option} {path}: "
                      + ("not a regular file" if os.path.exists(path) else "no such file"))


def _until_interrupted(work):
    """work(progress) on a worker thread while this main thread waits: Python raises Ctrl-C's
    KeyboardInterrupt only on the main thread, which the core's callback calls seldom or never,
    so the wait sees it and the callback then says stop (the core obeys within its latency)."""
    interrupted, done = threading.Event(), threading.Event()
    box = {}

    def run():
        try:
            box["result"] = work(lambda fraction, stage: not interrupted.is_set())
        except BaseException as error:  # noqa: BLE001 - raised again on the main thread
            box["error"] = error
        finally:
            done.set()

    # Not a daemon, and waited for on an Event: Python 3.11's Thread.join, interrupted by Ctrl-C,
    # marks the thread stopped while it runs, and the interpreter must not finalize while the
    # core may still call back (its worker threads would be stopped inside the callback).
    worker = threading.Thread(target=run, name="light_transfer")
    worker.start()
    try:
        while not done.wait(0.05):
            pass
    except KeyboardInterrupt:
        interrupted.set()
        done.wait()
        raise
    if "error" in box:
        raise box["error"]
    return box["result"]


def _interruptible(fraction, stage):
    """Goes on.  CGAL reads the file on a thread of its own while this main thread runs the
    callback at every poll (0.05 s), so that Ctrl-C's KeyboardInterrupt is raised at once."""
    return True


def _read_mesh(path, option):
    from ..meshes import read_mesh

    _must_exist(path, option)
    try:
        vertices, faces, _ = read_mesh(path, progress=_interruptible)
    except ValueError as error:
        raise ValueError(f"{option} {path}: " + " ".join(str(error).split())) from None
    return Mesh(vertices, faces, name=os.path.basename(path))
