"""Transfer quality against the example (issue 10 item 6), with the default options and copies
solved for real (reuse_copies off).  Per case: lights out / example lights, found (share of the
expected lights with an output light within a quarter of the example's median spacing, one to
one), extra (unmatched output lights / expected), density ratio (lights per m^2 of target over the
example's) and spacing ratio (median nearest-neighbour distance over the example's).  Where the
target is a copy (identity, rigid, re-meshed, mirrored) the expected lights are the example's
moved with it; for the others (stretched, low-wide, L-shaped) only the ratios mean something
(found / extra are left blank); the lamp-post case expects one light in each glass of the double
lantern, the fence case the example string carried along a fence 1.5x as long.  Scaled copies
expect the example's lights scaled with them (issue 10 item 1's decision); the near copy, the
string stretched with it.

Run it against two builds of the module for a before / after table:

    PYTHONPATH=addon python3 benchmarks/bench_quality.py --label after --json after.json
    PYTHONPATH=/tmp/main/addon python3 benchmarks/bench_quality.py --label before --json before.json
    python3 benchmarks/bench_quality.py --compare before.json after.json

With --hidden beside --compare, a per-target-kind table (README Measured) and every pair that got
worse follow.
"""

import argparse
import json
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
sys.path.insert(0, str(ROOT / "tests" / "python"))

import shapes  # noqa: E402


def api():
    from light_transfer import api as a
    from light_transfer import meshes

    return a, meshes


def read(relative):
    a, meshes = api()
    V, F, _ = meshes.read_mesh(DATA / relative)
    return a.Mesh(np.asarray(V, float), np.asarray(F, np.int32), relative)


def lights_of(p):
    a, _ = api()
    p = np.asarray(p, float)
    k = len(p)
    return a.Lights(p, np.tile([1.0, 0.8, 0.5], (k, 1)), np.full(k, 20.0), np.full(k, 0.05))


def area(mesh):
    """Surface area, each face counted once however often the mesh repeats it."""
    V = mesh.vertices
    F = mesh.faces[np.unique(np.sort(mesh.faces, axis=1), axis=0, return_index=True)[1]]
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]),
                                axis=1).sum()  # fmt: skip


def nn_median(p):
    if len(p) < 2:
        return 0.0
    d = np.linalg.norm(p[:, None] - p[None], axis=2)
    np.fill_diagonal(d, np.inf)
    return float(np.median(d.min(axis=1)))


def box(lo, hi):
    a, _ = api()
    return a.Mesh(*shapes.box(lo, hi))


def l_shape():
    a, _ = api()
    return a.Mesh(*shapes.merge([shapes.box([0, 0, 0], [12, 4, 12]),
                                 shapes.box([0, 4, 0], [4, 12, 12])]))  # fmt: skip


def remeshed(mesh):
    V, F = mesh.vertices, mesh.faces
    c = V[F].mean(axis=1)
    k = len(V) + np.arange(len(F))
    faces = np.vstack([np.c_[F[:, 0], F[:, 1], k], np.c_[F[:, 1], F[:, 2], k],
                       np.c_[F[:, 2], F[:, 0], k]])  # fmt: skip
    a, _ = api()
    return a.Mesh(np.vstack([V, c]), faces.astype(np.int32))


R = shapes.rotation([0.2, 1.0, 0.4], 0.7)
T = np.array([30.0, -4.0, 2.0])


def cases():
    """(name, example mesh, example light positions, target mesh, expected positions or None)."""
    a, _ = api()
    from test_transfer import tower_windows  # the tests' window lattice (imports the module)

    tower = box([0, 0, 0], [6, 4, 12])
    windows = tower_windows(6, 4, 12).positions
    cactus = read("cgal/cactus.off")
    scatter = shapes.surface_samples(cactus.vertices, cactus.faces, n=20, seed=3)

    def moved(m, M=R, t=T):
        return a.Mesh(m.vertices @ M.T + t, m.faces.copy())

    mirror = np.diag([-1.0, 1.0, 1.0])
    out = [
        ("identity cactus", cactus, scatter, cactus, scatter),
        ("rigid cactus", cactus, scatter, moved(cactus), scatter @ R.T + T),
        ("re-meshed cactus", cactus, scatter, moved(remeshed(cactus)), scatter @ R.T + T),
        ("mirrored cactus", cactus, scatter, moved(cactus, mirror, 0 * T), scatter @ mirror),
        ("identity tower", tower, windows, tower, windows),
        ("rigid tower", tower, windows, moved(tower), windows @ R.T + T),
        ("stretched tower 1.5x", tower, windows, box([0, 0, 0], [6, 4, 18]), None),
        ("low-wide block", tower, windows, box([0, 0, 0], [24, 12, 4]), None),
        ("L-shaped block", tower, windows, l_shape(), None),
    ]
    house = read("kenney_city_builder/obj/building-small-a.obj")
    lit = shapes.surface_samples(house.vertices, house.faces, n=20, seed=3)
    lamp = read("kenney_graveyard_kit/obj/lanternSingle.obj")
    lamp_lit = shapes.surface_samples(lamp.vertices, lamp.faces, n=20, seed=3)
    doubled = a.Mesh(house.vertices, np.vstack([house.faces, house.faces]))
    out += [
        ("rigid house (scattered)", house, lit, moved(house), lit @ R.T + T),
        ("re-meshed house", house, lit, moved(remeshed(house)), lit @ R.T + T),
        ("doubled-faces house", house, lit, moved(doubled), lit @ R.T + T),
        ("rigid lamp post (scattered)", lamp, lamp_lit, moved(lamp), lamp_lit @ R.T + T),
    ]
    single, double = read_lantern("lanternSingle.obj"), read_lantern("lanternDouble.obj")
    out.append(("lamp post: single -> double", single[0], single[1].mean(0, keepdims=True),
                double[0], np.array([g.mean(0) for g in double[2]])))
    fence = read("kenney_graveyard_kit/obj/fenceIron.obj")
    V = fence.vertices
    top = V[:, 1].max()
    xs = np.linspace(V[:, 0].min(), V[:, 0].max(), 8)
    string = np.array([[x, top + 0.05, np.median(V[:, 2])] for x in xs])
    long = a.Mesh(V * [1.5, 1.0, 1.0], fence.faces.copy())
    out.append(("rigid fence (string above the spikes)", fence, string, moved(fence),
                string @ R.T + T))
    out.append(("fence 1.5x long", fence, string, long, None))
    # Issue 10 session 4: copies lit through the synthesis, mirrored with either winding, scaled
    # copies of the example, and a near copy (4 % longer: no similarity) of the sparse string.
    flip = np.diag([-1.0, 1.0, 1.0])
    windows = shapes_wall_lattice(house)
    out += [
        ("rigid house (lattice, synthesis)", house, windows, moved(house), windows @ R.T + T),
        ("mirrored house (lattice), outward winding", house, windows,
         a.Mesh(house.vertices @ (R @ flip).T + T, house.faces[:, ::-1].copy()),
         windows @ (R @ flip).T + T),
        ("mirrored cactus, outward winding", cactus, scatter,
         a.Mesh(cactus.vertices @ flip.T, cactus.faces[:, ::-1].copy()), scatter @ flip),
        ("scaled 1.7x cactus", cactus, scatter, moved(cactus, 1.7 * R), 1.7 * scatter @ R.T + T),
        ("scaled 0.5x house (lattice)", house, windows, moved(house, 0.5 * R),
         0.5 * windows @ R.T + T),
        ("fence 4 % long (near copy)", fence, string,
         a.Mesh(V * [1.04, 1.0, 1.0], fence.faces.copy()), string * [1.04, 1.0, 1.0]),
    ]  # fmt: skip
    out += session5_cases()
    return out


def joined(meshes):
    a, _ = api()
    V, F, n = [], [], 0
    for m in meshes:
        V.append(m.vertices)
        F.append(m.faces + n)
        n += len(m.vertices)
    return a.Mesh(np.vstack(V), np.vstack(F).astype(np.int32))


def session5_cases():
    """Issue 10 session 5: a double lantern and several copies of the example in one target mesh
    (the default options: the example unsegmented, the target segmented); the Kenney square
    castle tower turned 90 / 180 degrees, mirrored and re-meshed (vertex order kept); a setback
    tower lit from a plain one at the default max_match_distance."""
    a, _ = api()
    out = []
    single, double = read_lantern("lanternSingle.obj"), read_lantern("lanternDouble.obj")
    lamp = single[0]
    centre = single[1].mean(0, keepdims=True)
    out.append(("double lantern (defaults)", lamp, centre, double[0],
                np.array([g.mean(0) for g in double[2]])))
    lit = shapes.surface_samples(lamp.vertices, lamp.faces, n=8, seed=3)
    w = np.ptp(lamp.vertices, axis=0)[0]
    for count, scales in ((2, (1.0, 1.0)), (3, (1.0, 1.0, 1.0)), (2, (1.0, 1.5))):
        offsets = [np.array([2.0 * i * w * max(scales), 0.0, 0.0]) for i in range(count)]
        pairs = list(zip(scales, offsets, strict=True))
        parts = [a.Mesh(lamp.vertices * s + o, lamp.faces.copy()) for s, o in pairs]
        want = np.vstack([lit * s + o for s, o in pairs])
        name = f"{count} lamp posts in one mesh" + (" (one 1.5x)" if len(set(scales)) > 1 else "")
        out.append((name, lamp, lit, joined(parts), want))
    tower = read("kenney_castle_kit/obj/towerSquare.obj")
    lit = shapes.surface_samples(tower.vertices, tower.faces, n=20, seed=3)
    shift = np.array([5.0, 0.0, 2.0])
    for name, M, make in (
        ("castle tower turned 90", _rot_y(90), lambda m: m),
        ("castle tower turned 180", _rot_y(180), lambda m: m),
        ("castle tower mirrored", np.diag([-1.0, 1.0, 1.0]), lambda m: m),
        ("castle tower re-meshed, turned 90", _rot_y(90), remeshed),
    ):
        m = make(tower)
        faces = m.faces[:, ::-1].copy() if np.linalg.det(M) < 0 else m.faces.copy()
        out.append((name, tower, lit, a.Mesh(m.vertices @ M.T + shift, faces), lit @ M.T + shift))
    from test_facades import TOWER, WINDOWS, stepped_block

    setback = stepped_block([[1, 1, 1], [1, 3, 1], [1, 1, 1]], 4.0, 4.0)
    out.append(("setback tower (tower example, defaults)", a.Mesh(*TOWER), WINDOWS,
                a.Mesh(*setback), None))
    return out


def _rot_y(degrees):
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def shapes_wall_lattice(mesh):
    from test_copies import wall_lattice  # the copy tests' window lattice on a facade

    return wall_lattice(mesh)


def read_lantern(name):
    from test_transfer import _kenney_lantern  # the tests' reading of the glass faces

    mesh, G = _kenney_lantern(DATA, name)
    boxes = [G[G[:, 2] < 0], G[G[:, 2] > 0]] if name == "lanternDouble.obj" else [G]
    return mesh, G, boxes


def measure(case_list=None, json_path=None):
    """One row per case; written to json_path after every case when given."""
    import time

    a, _ = api()
    options = a.TransferOptions()
    if "reuse_copies" in {f.name for f in __import__("dataclasses").fields(a.TransferOptions)}:
        options.reuse_copies = False
    rows = []
    for name, example, lights, target, expected in case_list if case_list is not None else cases():
        t0 = time.perf_counter()
        try:
            r = a.transfer([example], lights_of(lights), [target], options)
        except ValueError as error:
            rows.append({"case": name, "error": str(error)[:80]})
            print(name, rows[-1], flush=True)
            continue
        got = r.lights.positions
        row = {"case": name, "lights": len(got), "example": len(lights)}
        s = nn_median(lights)
        if expected is not None:
            f, e = shapes.found_extra(got, expected, 0.25 * s if s > 0 else 0.05)
            row.update(found=f, extra=e)
        row["density"] = (len(got) / area(target)) / (len(lights) / area(example))
        row["spacing"] = nn_median(got) / s if s > 0 and len(got) > 1 else None
        row["methods"] = sorted(set(r.method))
        row["seconds"] = time.perf_counter() - t0
        rows.append(row)
        print(name, row, flush=True)
        if json_path:
            pathlib.Path(json_path).write_text(json.dumps(rows, indent=1))
    return rows


def fmt(v):
    return "" if v is None else f"{v:.2f}" if isinstance(v, float) else str(v)


def table(before, after):
    b = {r["case"]: r for r in before}
    print("| case | lights before | after | found before | after | extra before | after "
          "| density before | after | spacing before | after |")
    print("|" + " --- |" * 11)
    for r in after:
        p = b.get(r["case"], {})
        cells = [r["case"], p.get("error", f"{p.get('lights', '')}/{p.get('example', '')}"),
                 r.get("error", f"{r.get('lights', '')}/{r.get('example', '')}")]
        for key in ("found", "extra", "density", "spacing"):
            cells += [fmt(p.get(key)), fmt(r.get(key))]
        print("| " + " | ".join(cells) + " |")
    for label, rows in (("before", before), ("after", after)):
        scored = [r for r in rows if r.get("found") is not None]
        if not scored:
            continue
        exact = sum(r["found"] >= 0.999 and r["extra"] <= 0.001 for r in scored)
        print(f"{label}: {len(scored)} cases scored, mean found "
              f"{np.mean([r['found'] for r in scored]):.3f}, mean extra "
              f"{np.mean([r['extra'] for r in scored]):.3f}, exact {exact}, errors "
              f"{sum('error' in r for r in rows)}")


def kinds(before, after):
    """Per target kind (the hidden pairs' names after ': ', family members together): pairs,
    found and extra means before / after, and the kinds whose found fell or extra rose."""
    def kind(name):
        k = name.split(": ", 1)[-1]
        return "family member" if k.startswith("family") else k

    b = {r["case"]: r for r in before}
    groups = {}
    for r in after:
        if r.get("found") is None or b.get(r["case"], {}).get("found") is None:
            continue
        groups.setdefault(kind(r["case"]), []).append((b[r["case"]], r))
    if not groups:
        ratio_kinds(before, after, kind)
        return
    print("| target kind | pairs | found before | found after | extra before | extra after |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    rows = list(groups.items()) + [("**all**", [p for g in groups.values() for p in g])]
    for name, pairs in rows:
        m = [np.mean([p[i][key] for p in pairs]) for key in ("found", "extra") for i in (0, 1)]
        print(f"| {name} | {len(pairs)} | {m[0]:.2f} | {m[1]:.2f} | {m[2]:.2f} | {m[3]:.2f} |")
    worse = [(a["case"], a["found"], z["found"], a["extra"], z["extra"])
             for pairs in groups.values() for a, z in pairs
             if z["found"] < a["found"] - 1e-9 or z["extra"] > a["extra"] + 1e-9]  # fmt: skip
    for case, f0, f1, e0, e1 in worse:
        print(f"worse: {case} found {f0:.2f} -> {f1:.2f}, extra {e0:.2f} -> {e1:.2f}")
    ratio_kinds(before, after, kind)


SPACING_KEPT = (0.8, 1.25)


def ratio_kinds(before, after, kind):
    """The kinds scored by their ratios only (stretched, family members): per kind the median
    density and spacing ratios before / after and the share of pairs whose spacing ratio lies in
    SPACING_KEPT (the tests' 1 / 1.25 .. 1.25 band), with the pairs outside it after."""
    b = {r["case"]: r for r in before}
    groups = {}
    for r in after:
        p = b.get(r["case"], {})
        if r.get("found") is None and "error" not in r and "error" not in p and p:
            groups.setdefault(kind(r["case"]), []).append((p, r))
    if not groups:
        return
    lo, hi = SPACING_KEPT
    kept = lambda r: r["spacing"] is not None and lo <= r["spacing"] <= hi  # noqa: E731
    print(f"| ratio-scored kind | pairs | density before | after | spacing before | after "
          f"| spacing in [{lo}, {hi}] before | after |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name, pairs in groups.items():
        med = [float(np.median([q[i][key] if q[i][key] is not None else np.nan for q in pairs]))
               for key in ("density", "spacing") for i in (0, 1)]
        share = [np.mean([kept(q[i]) for q in pairs]) for i in (0, 1)]
        print(f"| {name} | {len(pairs)} | {med[0]:.2f} | {med[1]:.2f} | {med[2]:.2f} | "
              f"{med[3]:.2f} | {share[0]:.2f} | {share[1]:.2f} |")
        for _, r in pairs:
            if not kept(r):
                print(f"  spacing off: {r['case']} {fmt(r['spacing'])}, density "
                      f"{fmt(r['density'])}, {r['lights']}/{r['example']} lights")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--label", default="run")
    ap.add_argument("--json", help="write the rows here")
    ap.add_argument("--compare", nargs=2, metavar=("BEFORE", "AFTER"))
    ap.add_argument("--hidden", action="store_true",
                    help="the pairs of hidden_pairs.py (research data) instead of the usual cases")
    ap.add_argument("--only", nargs="*", help="cases whose name holds one of these")
    args = ap.parse_args()
    if args.compare:
        before, after = (json.loads(pathlib.Path(p).read_text()) for p in args.compare)
        table(before, after)
        if args.hidden:
            kinds(before, after)
        return
    if args.hidden:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        import hidden_pairs

        measure(hidden_pairs.cases(args.only), args.json)
    else:
        measure([c for c in cases() if not args.only or any(o in c[0] for o in args.only)],
                args.json)


if __name__ == "__main__":
    main()
