"""Generated buildings, scored region by region (issue 10 item 2): examples lit by a rule
(windows per floor, doors on the ground floor only, roof-edge lights, corner lights, one facing
only, another lattice with a dark ground floor, a lit roof), transferred with the default options
onto buildings unlike them (tower, low wide block, L, U, T, courtyard, setback on a plinth,
gable, hipped and shed roofs, hexagon, octagon, chamfered corners, a box with a round tower,
balconies, tilted buildings); each target's expected lights are the same rule applied to it
(tests/python/buildings.py).  Per region (roof, underside, wall by world facing and floor band):
found and extra against the expected lights (one-to-one within 0.3 x the rule's spacing),
density (lights / expected) and spacing (median nearest-neighbour distance / expected's).

Printed: one line per case (totals and the worst regions), then per region kind (wall ground,
wall upper, roof, underside) the mean found and extra and the median density and spacing over
every case and region of that kind; before / after in one run with

    PYTHONPATH=addon python3 benchmarks/bench_buildings.py --baseline /work/main/addon
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))

import buildings as B  # noqa: E402
from shapes import box, rotation  # noqa: E402


def targets():
    """(name, (V, F), tilt axis or None, tilt angle) of the generated target buildings."""
    L = B.blocks([0, 6, 12, 18], [0, 6, 12], [[12, 12, 12], [12, 0, 0]])
    U = B.blocks([0, 6, 12, 18], [0, 6, 12], [[9, 9, 9], [9, 0, 9]])
    T = B.blocks([0, 6, 12, 18], [0, 6, 12], [[0, 12, 0], [12, 12, 12]])
    court = B.blocks([0, 6, 12, 18], [0, 6, 12, 18], [[9, 9, 9], [9, 0, 9], [9, 9, 9]])
    plinth = B.blocks([0, 3, 12, 15], [0, 3, 9, 12], [[6, 6, 6], [6, 24, 6], [6, 6, 6]])
    return [
        ("tower 10x10x30", box((0, 0, 0), (10, 10, 30))),
        ("low wide 30x14x6", box((0, 0, 0), (30, 14, 6))),
        ("L 18x12x12", L),
        ("U 18x12x9", U),
        ("T 18x12x12", T),
        ("courtyard 18x18x9", court),
        ("setback on plinth", plinth),
        ("gable 12x8", B.roofed(12, 8, 6, 10, "gable")),
        ("hipped 14x9", B.roofed(14, 9, 9, 12, "hipped")),
        ("shed 12x8", B.roofed(12, 8, 6, 9, "shed")),
        ("hexagon r6 x12", B.prism(B.polygon(6, 6), 0, 12)),
        ("octagon r7 x9", B.prism(B.polygon(8, 7), 0, 9)),
        ("chamfered 12x8x12", B.prism(B.chamfered(12, 8, 2), 0, 12)),
        ("box + round tower", B.box_and_round_tower(10, 8, 12, 3, 15)),
        ("balconies 10x6x15", B.balconies(10, 6, 15, 3)),
    ]


def examples():
    """(name, (V, F), rule) of the lit examples."""
    tower = box((0, 0, 0), (8, 6, 18))
    return [
        ("windows 1.5 m / 3 m floors", tower, B.Rule()),
        ("doors on the ground floor", tower, B.Rule(ground_mode="doors")),
        ("roof-edge lights only", box((0, 0, 0), (12, 8, 9)),
         B.Rule(upper=False, ground_mode="dark", roof_edge=1.5)),
        ("corner lights", tower, B.Rule(corners=True)),
        ("one facing (-y) lit", tower, B.Rule(facing=(0, -1))),
        ("2.5 m / 4 m floors, ground dark", box((0, 0, 0), (12, 10, 21)),
         B.Rule(spacing=2.5, floor=4.0, ground=5.0, ground_mode="dark")),
        ("windows + lit flat roof", box((0, 0, 0), (16, 12, 6)), B.Rule(roof=2.0)),
    ]  # fmt: skip


def tilted(mesh, lights, axis, degrees, about):
    R = rotation(axis, np.radians(degrees))
    V, F = mesh
    return ((V - about) @ R.T + about, F), (lights - about) @ R.T + about


def run(api, example, lights, target):
    k = len(lights)
    lit = api.Lights(lights, np.tile([1.0, 0.8, 0.5], (k, 1)), np.full(k, 20.0), np.full(k, 0.05))
    out = api.transfer([api.Mesh(*example)], lit, [api.Mesh(*target)])
    return out.lights.positions


def measure(quick):
    from light_transfer import api

    rows = []
    ts = targets()
    for ename, emesh, rule in examples():
        elights = B.light_building(*emesh, rule)
        picks = ts if not quick else ts[:: 3]
        if ename.startswith(("windows 1.5", "doors")):
            # Tilted buildings of other proportions than the example's (not rotated copies).
            block = box((0, 0, 0), (16, 8, 10))
            L = dict(ts)["L 18x12x12"]
            picks = picks + [
                ("block 16x8x10 tilted 20 deg", block, (1, 0, 0), 20),
                ("block 16x8x10 tilted 35 deg", block, (1, 1, 0), 35),
                ("L 18x12x12 tilted 20 deg", L, (0, 1, 0), 20),
                ("tower 10x10x30 lying (90 deg)", dict(ts)["tower 10x10x30"], (1, 0, 0), 90),
            ]
        for item in picks:
            tname, tmesh = item[0], item[1]
            expected = B.light_building(*tmesh, rule)
            score_mesh = tmesh
            got_mesh = tmesh
            t0 = time.perf_counter()
            if len(item) > 2:
                about = tmesh[0].mean(axis=0)
                got_mesh, _ = tilted(tmesh, expected, item[2], item[3], about)
                got = run(api, emesh, elights, got_mesh)
                # score in the building's own (upright) frame
                R = rotation(item[2], np.radians(item[3]))
                got = (got - about) @ R + about if len(got) else got
            else:
                got = run(api, emesh, elights, got_mesh)
            dt = time.perf_counter() - t0
            regions = B.score_regions(*score_mesh, got, expected, rule.ground, 0.3 * rule.spacing)
            rows.append(dict(example=ename, target=tname, expected=len(expected), got=len(got),
                             seconds=dt, regions=regions))  # fmt: skip
    return rows


def kind_of(region):
    if region.startswith("wall"):
        return "wall " + region.split()[-1]
    return region


def summary(rows):
    """Per region kind: mean found, mean extra, median density and spacing over every (case,
    region) of that kind with expected lights; extra lights on regions expecting none."""
    out = {}
    for r in rows:
        for key, s in r["regions"].items():
            d = out.setdefault(kind_of(key), dict(found=[], extra=[], density=[], spacing=[],
                                                  stray=0, cases=0))  # fmt: skip
            if s["expected"] == 0:
                d["stray"] += s["got"]
                continue
            d["cases"] += 1
            d["found"].append(s["found"])
            d["extra"].append(s["extra"])
            d["density"].append(s["density"])
            if np.isfinite(s["spacing"]):
                d["spacing"].append(s["spacing"])
    res = {}
    for k, d in out.items():
        def med(v):
            return float(np.median(v)) if v else float("nan")

        def mean(v):
            return float(np.mean(v)) if v else float("nan")

        res[k] = dict(found=mean(d["found"]), extra=mean(d["extra"]), density=med(d["density"]),
                      density_lo=float(np.quantile(d["density"], 0.1)) if d["density"] else
                      float("nan"), spacing=med(d["spacing"]), stray=d["stray"],
                      cases=d["cases"])  # fmt: skip
    return res


def case_totals(r):
    e = sum(s["expected"] for s in r["regions"].values())
    found = sum(s["found"] * s["expected"] for s in r["regions"].values() if s["expected"])
    matched_got = sum(s["got"] - (s["extra"] * s["expected"] if s["expected"] else s["extra"])
                      for s in r["regions"].values())  # fmt: skip
    extra = r["got"] - matched_got
    return (found / e if e else float("nan")), (extra / e if e else float(extra))


def print_tables(before, after, label):
    print("per case: got / expected lights, found, extra (before -> after)")
    print("| example | target | expected | got | found | extra |")
    print("| --- | --- | ---: | --- | --- | --- |")
    for q, r in enumerate(after):
        f, x = case_totals(r)
        if before:
            b = before[q]
            fb, xb = case_totals(b)
            print(f"| {r['example']} | {r['target']} | {r['expected']} | {b['got']} -> {r['got']}"
                  f" | {fb:.2f} -> {f:.2f} | {xb:.2f} -> {x:.2f} |")
        else:
            print(f"| {r['example']} | {r['target']} | {r['expected']} | {r['got']} | {f:.2f} "
                  f"| {x:.2f} |")
    print()
    print("per region kind: mean found, mean extra, median density (10 % quantile), median "
          "spacing; stray = lights on regions the rule leaves dark")
    sa = summary(after)
    sb = summary(before) if before else None
    print(f"| region kind | (case, region)s | {'before | ' if sb else ''}{label} |")
    print(f"| --- | ---: | {'--- | ' if sb else ''}--- |")

    def cell(s):
        return (f"found {s['found']:.2f}, extra {s['extra']:.2f}, density {s['density']:.2f} "
                f"({s['density_lo']:.2f}), spacing {s['spacing']:.2f}, stray {s['stray']}")

    for k in sorted(set(sa) | set(sb or {})):
        a = sa.get(k)
        b = sb.get(k) if sb else None
        print(f"| {k} | {(a or b)['cases']} | {cell(b) + ' | ' if sb else ''}"
              f"{cell(a) if a else '-'} |")
    for name, rows in (("before", before), (label, after)):
        if rows:
            print(f"{name}: total {sum(r['seconds'] for r in rows):.1f} s over {len(rows)} "
                  "transfers")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", help="addon directory of the module to compare against")
    ap.add_argument("--quick", action="store_true", help="every third target only")
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--label", default="this build")
    args = ap.parse_args()
    extra = ["--quick"] if args.quick else []
    if args.baseline:
        env = dict(os.environ, PYTHONPATH=args.baseline)
        before = json.loads(subprocess.run([sys.executable, __file__, "--json", *extra], env=env,
                                           check=True, capture_output=True, text=True).stdout)
        after = json.loads(subprocess.run([sys.executable, __file__, "--json", *extra],
                                          check=True, capture_output=True, text=True).stdout)
        print_tables(before, after, args.label)
        return
    rows = measure(args.quick)
    if args.json:
        print(json.dumps(rows))
    else:
        print_tables(None, rows, args.label)


if __name__ == "__main__":
    main()
