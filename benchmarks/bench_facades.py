"""Synthesis on buildings (issue 10 item 2): per case, the lights on each region kind (walls,
roofs, undersides, by the surface each light stands off from) and the wall density (wall lights
per m^2 of wall over the example's); found / extra against the expected lights where the target
is a copy.  Cases: the street sample (its preset options, plain boxes for Blender's cut cubes),
a 6 x 4 x 12 tower's windows onto a low wide block, L, U, setback and gable shapes (default
options), and a hand-lit Kenney house onto the other city-builder houses.

Run it against two builds for a before / after table (same machine, same run):

    PYTHONPATH=/path/to/main/addon python3 benchmarks/bench_facades.py --label before
    PYTHONPATH=addon python3 benchmarks/bench_facades.py --label after
"""

import argparse
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))

from shapes import box, found_extra  # noqa: E402
from test_facades import hand_windows, kenney, kinds, stepped_block, tower_windows  # noqa: E402


def gable_house(w, d, eaves, ridge):
    """Closed gable house: walls [0, w] x [0, d] x [0, eaves], ridge along x at y = d / 2."""
    V = np.array([[0, 0, 0], [w, 0, 0], [w, d, 0], [0, d, 0], [0, 0, eaves], [w, 0, eaves],
                  [w, d, eaves], [0, d, eaves], [0, d / 2, ridge], [w, d / 2, ridge]],
                 float)  # fmt: skip
    polys = [[0, 1, 2, 3], [0, 1, 5, 4], [3, 2, 6, 7], [1, 2, 6, 9, 5], [0, 3, 7, 8, 4],
             [4, 5, 9, 8], [7, 6, 9, 8]]  # fmt: skip
    centre = np.array([w / 2, d / 2, eaves / 2])
    F = []
    for p in polys:
        for q in range(1, len(p) - 1):
            t = [p[0], p[q], p[q + 1]]
            a, b, c = V[t]
            if np.cross(b - a, c - a) @ ((a + b + c) / 3 - centre) < 0:
                t = [t[0], t[2], t[1]]
            F.append(t)
    return V, np.array(F, np.int32)


def wall_area(V, F):
    c = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    a = 0.5 * np.linalg.norm(c, axis=1)
    nz = c[:, 2] / np.maximum(2 * a, 1e-12)
    return a[np.abs(nz) < 0.1].sum()


def run(api, example, lights, target, options=None, expected=None):
    k = len(lights)
    lit = api.Lights(lights, np.tile([1.0, 0.8, 0.5], (k, 1)), np.full(k, 20.0), np.full(k, 0.05))
    out = api.transfer([api.Mesh(*example)], lit, [api.Mesh(*target)], options)
    return out.lights.positions


def street():
    """The street sample: example box 10 x 8 x 15 at x = -18, windows every 2.5 m / 3 m."""
    w, d, h, x0 = 10.0, 8.0, 15.0, -18.0
    pts = []
    for normal, extent in (((0, -1), w), ((0, 1), w), ((-1, 0), d), ((1, 0), d)):
        cols = int(extent // 2.5)
        for f in range(int(h // 3.0)):
            for c in range(cols):
                u = (c - (cols - 1) / 2) * 2.5
                if normal[1]:
                    pts.append((x0 + u, normal[1] * (d / 2 + 0.2), 3.0 * (f + 0.5)))
                else:
                    pts.append((x0 + normal[0] * (w / 2 + 0.2), u, 3.0 * (f + 0.5)))
    example = box((x0 - w / 2, -d / 2, 0), (x0 + w / 2, d / 2, h))
    targets, x = [], 0.0
    for i, (bw, bd, bh) in enumerate(((7, 8, 9), (12, 8, 21), (9, 10, 30), (14, 8, 12))):
        x += bw / 2
        targets.append((f"street: Building {i + 1}", box((x - bw / 2, -bd / 2, 0),
                                                          (x + bw / 2, bd / 2, bh))))  # fmt: skip
        x += bw / 2 + 3.0
    return example, np.array(pts), targets


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--label", default="this build")
    args = ap.parse_args()
    from light_transfer import _native as native
    from light_transfer import api

    rows = []

    def case(name, example, lights, target, options=None, expected=None):
        got = run(api, example, lights, target, options)
        k = kinds(native, *target, got) if len(got) else np.array([], str)
        wall = int(np.sum(k == "wall"))
        ratio = (wall / wall_area(*target)) / (len(lights) / wall_area(*example))
        fe = ""
        if expected is not None:
            radius = 0.25 * float(np.median(np.sort(np.linalg.norm(
                expected[:, None] - expected[None], axis=2), axis=1)[:, 1]))  # fmt: skip
            found, extra = found_extra(got, expected, radius)
            fe = f"{found:.2f} / {extra:.2f}"
        rows.append((name, len(lights), len(got), wall, int(np.sum(k == "roof")),
                     int(np.sum(k == "underside")), ratio, fe))  # fmt: skip

    ex, lights, targets = street()
    preset = api.TransferOptions(method="synthesis", segment_targets=False, resolution=48,
                                 max_match_distance=2.0)  # fmt: skip
    for name, t in targets:
        case(name, ex, lights, t, preset)

    tower = box((0, 0, 0), (6, 4, 12))
    windows = tower_windows(6, 4, 12).positions
    case("tower identity", tower, windows, tower, expected=windows)
    shapes = [
        ("tower -> low wide 24x12x4", box((0, 0, 0), (24, 12, 4))),
        ("tower -> L 12x12x12", stepped_block([[1, 1, 1], [1, 0, 0], [1, 0, 0]], 4.0, 12.0)),
        ("tower -> U 12x8x8", stepped_block([[1, 1, 1], [1, 0, 1]], 4.0, 8.0)),
        ("tower -> gable 16x8", gable_house(16, 8, 6, 10)),
    ]
    for name, t in shapes:
        case(name, tower, windows, t)
    # With the defaults the whole setback is skipped by part matching (descriptor distance 1.48
    # over max_match_distance 1.2), before any synthesis: measured with the street's 2.0.
    setback = stepped_block([[1, 1, 1], [1, 3, 1], [1, 1, 1]], 4.0, 4.0)
    case("tower -> setback (max_match_distance 2)", tower, windows, setback,
         api.TransferOptions(max_match_distance=2.0))  # fmt: skip

    house = kenney("building-small-a")
    lit = hand_windows(native, *house, 1.5)
    case("kenney a (hand-lit) identity", house, lit, house, expected=lit)
    for other in ("building-small-b", "building-small-c", "building-small-d"):
        case(f"kenney a -> {other[-7:]}", house, lit, kenney(other))

    print(f"## {args.label}")
    print("| case | example lights | lights | on walls | on roofs | on undersides | "
          "wall density ratio | found / extra |")  # fmt: skip
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]} | {r[5]} | {r[6]:.2f} | {r[7]} |")


if __name__ == "__main__":
    main()
