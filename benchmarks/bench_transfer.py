"""End-to-end transfer timings for the paper's two cases (Hu & Wang 2018, section 4):

- MST transfer: 91 lights on a 216-triangle model (paper: 1.306 s),
- texture-synthesis transfer: 248 lights on a 216-triangle model (paper: 3.752 s).

The model is a 8 x 6 x 12 m tower whose faces are split into a 4 x 3 x 6 grid of quads
(216 triangles).  The MST example strings 91 lights along the roof outline and two corners; the
synthesis example lights 248 windows on the four walls.  Each case transfers the example onto
itself and onto a copy 1.5x taller, through light_transfer.api.transfer() (the same call as the
command line), at the paper's resolution 32 and the default 64.  Prints seconds (median of
--repeat runs), the paper's seconds over ours (above 1 = faster than the paper) and the stage
timings of the median run.

    PYTHONPATH=addon python3 benchmarks/bench_transfer.py [--repeat 5] [--threads 0]
"""

import argparse
import statistics
import sys
import time

import numpy as np
from bench_pipeline import tower as gridded_box  # one gridded box for both benchmarks
from light_transfer.api import Lights, Mesh, TransferOptions, transfer

PAPER_SECONDS = {"mst": 1.306, "synthesis": 3.752}
SIZE = np.array([8.0, 6.0, 12.0])
CELLS = (4, 3, 6)


def tower(scale=(1.0, 1.0, 1.0)):
    """A closed box of SIZE * scale with each face split into a grid of CELLS quads."""
    V, F = gridded_box(SIZE * np.asarray(scale, float), CELLS)
    return Mesh(V, F, "tower")


def lights(positions):
    p = np.asarray(positions, float)
    k = len(p)
    return Lights(p, np.tile([1.0, 0.85, 0.6], (k, 1)), np.full(k, 20.0), np.full(k, 0.05))


def mst_lights():
    """56 lights around the roof outline, 17 and 18 down two front corners: 91."""
    x, y, z = SIZE
    off = 0.05
    pts = []
    perimeter = [(0, 0), (x, 0), (x, y), (0, y)]
    for (ax, ay), (bx, by) in zip(perimeter, perimeter[1:] + perimeter[:1], strict=True):
        n = round(np.hypot(bx - ax, by - ay) / 0.5)
        for i in range(n):
            t = i / n
            pts.append([ax + t * (bx - ax), ay + t * (by - ay), z + off])
    for cx, count in ((0.0, 17), (x, 18)):
        for i in range(count):
            pts.append([cx + (off if cx else -off), -off, z - 0.6 * (i + 1)])
    assert len(pts) == 91, len(pts)
    return lights(pts)


def synthesis_lights():
    """Windows: 12 x 8 on the front and back, 7 x 4 on the left and right: 248."""
    x, y, z = SIZE
    off = 0.05
    pts = []
    for cols, rows, wall in ((12, 8, "front"), (12, 8, "back"), (7, 4, "left"), (7, 4, "right")):
        width = x if wall in ("front", "back") else y
        for r in range(rows):
            for c in range(cols):
                s = (c + 0.5) / cols * width
                h = (r + 0.5) / rows * z
                pts.append({"front": [s, -off, h], "back": [s, y + off, h],
                            "left": [-off, s, h], "right": [x + off, s, h]}[wall])  # fmt: skip
    assert len(pts) == 248, len(pts)
    return lights(pts)


def run_case(method, example_lights, target, resolution, repeat, threads):
    options = TransferOptions(method=method, segment_targets=False, resolution=resolution,
                              threads=threads)  # fmt: skip
    example = tower()
    seconds, results = [], []
    for _ in range(repeat):
        start = time.perf_counter()
        result = transfer([example], example_lights, [target], options)
        seconds.append(time.perf_counter() - start)
        results.append(result)
    median = statistics.median(seconds)
    chosen = results[seconds.index(min(seconds, key=lambda s: abs(s - median)))]
    return median, chosen


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--threads", type=int, default=0)
    args = parser.parse_args(argv)
    example = tower()
    assert len(example.faces) == 216, len(example.faces)
    cases = {"mst": mst_lights(), "synthesis": synthesis_lights()}
    targets = {"itself": example, "1.5x taller": tower((1.0, 1.0, 1.5))}
    print(f"{'case':10} {'target':12} {'res':>4} {'lights':>7} {'seconds':>8} {'paper/ours':>10}")
    for method, example_lights in cases.items():
        for target_name, target in targets.items():
            for resolution in (32, 64):
                s, result = run_case(method, example_lights, target, resolution, args.repeat,
                                     args.threads)  # fmt: skip
                ratio = PAPER_SECONDS[method] / s
                print(f"{method:10} {target_name:12} {resolution:4d} {len(result.lights):7d} "
                      f"{s:8.3f} {ratio:10.2f}")  # fmt: skip
                stages = ", ".join(
                    f"{k} {v:.3f}" for k, v in result.report["timings"].items() if v >= 0.0005
                )
                print(f"    stages (s): {stages}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
