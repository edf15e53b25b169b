"""Synthesis on buildings (issue 10 item 2): per case, the lights on each region kind (walls,
roofs, undersides, by the surface each light stands off from) and the wall density (wall lights
per m^2 of wall over the example's); found / extra against the expected lights where the target
is a copy.  Cases: the street sample (its preset options, plain boxes for Blender's cut cubes),
a 6 x 4 x 12 tower's windows onto a low wide block, L, U, setback and gable shapes (default
options), and a hand-lit Kenney house onto the other city-builder houses.

Per region kind it prints the wall density ratio, the walls' spacing ratio (median nearest-
neighbour distance of the wall lights over the example's), and the spread of the density over
the target's wall planes (min / max over planes of at least 6 m^2, by facing and offset).  A
round tower (radius 5 m -> 7.05 m, texture path) adds the gap across its unwrap's seam over the
median gap, per row.

Before / after in one run (the baseline module in a child process, same machine, same period):

    PYTHONPATH=addon python3 benchmarks/bench_facades.py --baseline /work/main/addon
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))

from shapes import box, cylinder, found_extra  # noqa: E402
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


def wall_planes(native, V, F, points):
    """Per point: the (facing, offset) key of the wall plane it stands off (None off walls), and
    the area of each such plane of the mesh (triangles within 0.1 of vertical)."""
    c = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    a = 0.5 * np.linalg.norm(c, axis=1)
    n = c / np.maximum(2 * a, 1e-12)[:, None]
    walls = np.abs(n[:, 2]) < 0.1
    area = {}
    for t in np.flatnonzero(walls):
        key = (round(np.degrees(np.arctan2(n[t, 1], n[t, 0])) / 5) % 72,
               round(float(n[t] @ V[F[t, 0]]) / 0.25))
        area[key] = area.get(key, 0.0) + a[t]
    h = native.voxel_size_for(V, 96)
    shell = native.voxelize_shell(V, F, h)
    keys = []
    for p in points:
        off = p - shell.closest_point
        d = np.linalg.norm(off, axis=1)
        near = np.flatnonzero(d <= 1.5 * d.min() + 0.02)
        k = near[np.argmax(np.einsum("ij,ij->i", off[near], shell.normal[near]))]
        nk = shell.normal[k]
        if abs(nk[2]) >= 0.5:
            keys.append(None)
            continue
        keys.append((round(np.degrees(np.arctan2(nk[1], nk[0])) / 5) % 72,
                     round(float(nk @ shell.closest_point[k]) / 0.25)))  # fmt: skip
    return keys, area


def nn_spacing(points):
    if len(points) < 2:
        return float("nan")
    d = np.linalg.norm(points[:, None] - points[None], axis=2)
    np.fill_diagonal(d, np.inf)
    return float(np.median(d.min(axis=1)))


def seam_gaps(native):
    """Round tower r 5 -> r 4.2..8 (9 radii), direct synthesis: per row, the gap across the
    unwrap's seam and the other gaps, in example spacings; share of each off [0.6, 1.4]."""
    Ve, Fe = cylinder(5.0, 12.0)
    n = int(round(2 * np.pi * 5.0 / 1.5))
    a = 2 * np.pi * np.arange(n) / n
    lights = np.array([[5.05 * np.cos(t), 5.05 * np.sin(t), z] for z in (1.5, 4.5, 7.5, 10.5)
                       for t in a])  # fmt: skip
    spacing = 2 * np.pi * 5.0 / n
    seam, other, count = [], [], 0.0
    for rt in np.linspace(4.2, 8.0, 9):
        Vt, Ft = cylinder(rt, 12.0)
        h = native.voxel_size_for(np.vstack([Ve, Vt]), 64)
        es, ts = native.voxelize_shell(Ve, Fe, h), native.voxelize_shell(Vt, Ft, h)
        ef, tf = native.pca_frame(es.centers), native.pca_frame(ts.centers)
        tf = native.align_frame(ef, es.centers, tf, ts.centers)
        P = native.transfer_synthesis(es, ef, lights, ts, tf)["positions"]
        count += len(P) / (2 * np.pi * rt) / (len(lights) / (2 * np.pi * 5.0)) / 9
        up = int(np.argmax(np.abs(tf.axes[2])))
        sd = -tf.axes[:, (up + 1) % 3]
        sa = np.arctan2(sd[1], sd[0])
        for z in (1.5, 4.5, 7.5, 10.5):
            q = P[np.abs(P[:, 2] - z) < 0.75]
            if len(q) < 3:
                continue
            ang = np.sort((np.arctan2(q[:, 1], q[:, 0]) - sa) % (2 * np.pi))
            g = np.diff(np.r_[ang, ang[0] + 2 * np.pi]) * rt / spacing
            seam.append(g[-1])
            other += list(g[:-1])
    seam, other = np.array(seam), np.array(other)
    off = lambda g: float(np.mean((g < 0.6) | (g > 1.4)))  # noqa: E731
    return {"density": count, "seam_off": off(seam), "seam_mean": float(seam.mean()),
            "other_off": off(other), "other_mean": float(other.mean())}  # fmt: skip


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
    ap.add_argument("--baseline", help="addon directory of the module to compare against")
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.baseline:
        env = dict(os.environ, PYTHONPATH=args.baseline)
        before = json.loads(subprocess.run([sys.executable, __file__, "--json"], env=env,
                                           check=True, capture_output=True, text=True).stdout)
        after = json.loads(subprocess.run([sys.executable, __file__, "--json"], check=True,
                                          capture_output=True, text=True).stdout)
        print_table(before, after)
        return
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
        keys, area = wall_planes(native, *target, got)
        _, area_e = wall_planes(native, *example, lights)
        dens_e = len(lights) / sum(area_e.values())
        per = [sum(1 for q in keys if q == key) / a / dens_e for key, a in area.items() if a >= 6]
        on_wall = got[np.array([q is not None for q in keys], bool)] if len(got) else got
        spacing = nn_spacing(on_wall) / nn_spacing(lights)
        rows.append(dict(case=name, example=len(lights), lights=len(got), wall=wall,
                         roof=int(np.sum(k == "roof")), under=int(np.sum(k == "underside")),
                         density=ratio, spacing=spacing,
                         plane_min=min(per) if per else float("nan"),
                         plane_max=max(per) if per else float("nan"), fe=fe))  # fmt: skip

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
        ("tower -> narrow 4.6x3.4x12", box((0, 0, 0), (4.6, 3.4, 12))),
        ("tower -> narrow 3.6x2.5x9", box((0, 0, 0), (3.6, 2.5, 9))),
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

    out = {"rows": rows, "seam": seam_gaps(native)}
    if args.json:
        print(json.dumps(out))
    else:
        print_table(None, out, args.label)


def print_table(before, after, label="after"):
    def cell(r):
        return (f"{r['lights']} ({r['wall']}/{r['roof']}/{r['under']}), {r['density']:.2f}, "
                f"{r['spacing']:.2f}, {r['plane_min']:.2f}-{r['plane_max']:.2f}"
                + (f", {r['fe']}" if r["fe"] else ""))  # fmt: skip

    print("lights (walls/roofs/undersides), wall density ratio, wall spacing ratio, "
          "per-plane density min-max[, found / extra]")
    print(f"| case | example lights | {'before | ' if before else ''}{label} |")
    print(f"| --- | --- | {'--- | ' if before else ''}--- |")
    for q, r in enumerate(after["rows"]):
        b = f"{cell(before['rows'][q])} | " if before else ""
        print(f"| {r['case']} | {r['example']} | {b}{cell(r)} |")
    for name, d in (("before", before and before["seam"]), (label, after["seam"])):
        if d:
            print(f"round tower seam ({name}): density {d['density']:.2f}; gap across the seam "
                  f"mean {d['seam_mean']:.2f} spacings, off [0.6, 1.4] in {d['seam_off']:.2f} of "
                  f"rows; elsewhere mean {d['other_mean']:.2f}, off {d['other_off']:.2f}")


if __name__ == "__main__":
    main()
