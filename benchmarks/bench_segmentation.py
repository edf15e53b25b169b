"""Segmentation quality: mean Rand Index error against the human segmentations of the Princeton
segmentation benchmark subset, per category, for the default parameters and any others.

Run from the project root after the build (the subset is research data, not in the project):

    PYTHONPATH=addon python3 benchmarks/bench_segmentation.py \
        [--data ../shared/data] [--setting k=3,smoothing=0.03] [--setting ...] [--no-before] \
        [--held-out]

With PYTHONPATH pointing at another build (e.g. main's addon) the "defaults" column is that
build's.  --held-out also sweeps the merging's two constants (merge_contrast x
concavity_weight, HELD_OUT_GRID) and prints honest held-out figures: the constants chosen on
alternate meshes of each category and scored on the others (both ways), and chosen on all
categories but one and scored on that one (leave-one-category-out).

The SDF of every mesh is computed once (shape_diameter) and every setting segments from it
(segment_from_sdf), so settings differ only in clustering, graph cut and part merging.  The
error of a mesh is the mean over its human segmentations of the share of face pairs on which
ours and theirs disagree about "same part" (0 = the same partition); "one part" is the error of
leaving the mesh whole, the trivial baseline.  Humans agree with each other at about 0.10.
"""

from __future__ import annotations

import argparse
import collections
import os
import pathlib
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from light_transfer import meshes, segmentation
from light_transfer._native_loader import native

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))

from test_segmentation import rand_index_error  # noqa: E402  (the tests' measure, one copy)

# The previous release's defaults (session 3): k = 5, lambda = 0.08, no merging of similar parts.
BEFORE = "k=5,smoothing=0.08,min_part_area=0.005,merge_contrast=0"
# The constants --held-out chooses among: (merge_contrast, concavity_weight).
HELD_OUT_GRID = [(m, c) for c in (1, 1.5, 2, 3, 4, 5, 6, 8)
                 for m in (0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.6)]


def parse_setting(text):
    """"k=3,smoothing=0.03,min_part_area=0.01" -> segment_from_sdf keyword arguments."""
    names = {"k": "clusters", "clusters": "clusters", "smoothing": "smoothing",
             "lambda": "smoothing", "min_part_area": "min_part_area",
             "merge_contrast": "merge_contrast", "m": "merge_contrast",
             "concavity_weight": "concavity_weight", "c": "concavity_weight"}
    setting = {}
    for item in filter(None, text.split(",")):
        key, _, value = item.partition("=")
        if key not in names:
            raise argparse.ArgumentTypeError(f"unknown setting {key!r} (use {sorted(names)})")
        setting[names[key]] = int(value) if names[key] == "clusters" else float(value)
    return setting


def evaluate(off, seg_dir, settings):
    V, F, _ = meshes.read_mesh(off)
    mesh = meshes.intake(V, F)
    sdf = native().shape_diameter(mesh.V, mesh.F)
    humans = [np.loadtxt(p, dtype=np.int64) for p in sorted(seg_dir.glob("*.seg"))]
    mapped = np.maximum(mesh.input_to_face, 0)
    errors, parts = [], []
    for setting in settings:
        labels, _, count = native().segment_from_sdf(mesh.V, mesh.F, sdf, **setting)
        ours = np.where(mesh.input_to_face >= 0, np.asarray(labels)[mapped], -1)
        errors.append(float(np.mean([rand_index_error(ours, h) for h in humans])))
        parts.append(int(count))
    whole = float(np.mean([rand_index_error(np.zeros(len(F), int), h) for h in humans]))
    return off.stem, errors, parts, whole


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    default_data = os.environ.get("LIGHT_TRANSFER_DATA", str(ROOT.parent / "shared" / "data"))
    parser.add_argument("--data", type=pathlib.Path, default=pathlib.Path(default_data))
    parser.add_argument("--setting", type=parse_setting, action="append", default=[],
                        help="extra setting beside the defaults, e.g. k=3,smoothing=0.03")
    parser.add_argument("--no-before", action="store_true",
                        help=f"leave out the previous release's defaults ({BEFORE})")
    parser.add_argument("--held-out", action="store_true",
                        help="also choose the merging constants on part of the meshes and score "
                        "the rest (alternate meshes per category; leave one category out)")
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    root = args.data / "princeton_segbench"
    offs = sorted((root / "off").glob("*.off"), key=lambda p: int(p.stem))
    if not offs:
        parser.error(f"no meshes in {root / 'off'} (point --data at the folder holding it)")
    categories = dict(line.split("\t") for line in (root / "manifest.tsv").read_text().splitlines()
                      if line.strip())
    defaults = {k: segmentation.DEFAULTS[k] for k in ("clusters", "smoothing", "min_part_area")}
    extra = args.setting if args.no_before else [parse_setting(BEFORE), *args.setting]
    settings = [defaults, *extra]
    grid = [dict(defaults, merge_contrast=m, concavity_weight=c) for m, c in HELD_OUT_GRID]
    evaluated = settings + (grid if args.held_out else [])
    with ThreadPoolExecutor(args.threads) as pool:  # the native calls release the GIL
        rows = list(pool.map(lambda off: evaluate(off, root / "seg" / off.stem, evaluated), offs))
    if args.held_out:
        held_out(rows, categories, len(settings))
        rows = [(stem, e[:len(settings)], p[:len(settings)], w) for stem, e, p, w in rows]

    short = {"clusters": "k", "smoothing": "l", "min_part_area": "a", "merge_contrast": "m",
             "concavity_weight": "c"}
    names = ["defaults"] + [" ".join(f"{short[k]}={v}" for k, v in s.items()) for s in extra]
    if not args.no_before:
        names[1] = "before (session 3)"
    by_category = collections.defaultdict(list)
    for stem, errors, parts, whole in rows:
        by_category[categories.get(stem, "?")].append((errors, parts, whole))
    print(f"Princeton subset, {len(rows)} meshes; defaults: {defaults}; k = clusters, "
          "l = smoothing, a = min_part_area, m = merge_contrast, c = concavity_weight; "
          "pt = median parts")
    print(f"{'category':<10} {'n':>2} {'one part':>8} " + " ".join(f"{n[:22]:>22}" for n in names))
    for category, items in sorted(by_category.items()):
        cells = []
        for i in range(len(settings)):
            error = np.mean([e[i] for e, _, _ in items])
            parts = np.median([p[i] for _, p, _ in items])
            cells.append(f"{error:>14.3f} ({parts:>3.0f} pt)")
        cells = " ".join(cells)
        print(f"{category:<10} {len(items):>2} {np.mean([w for _, _, w in items]):>8.3f} {cells}")
    cells = " ".join(f"{np.mean([r[1][i] for r in rows]):>22.4f}" for i in range(len(settings)))
    print(f"{'mean':<10} {len(rows):>2} {np.mean([r[3] for r in rows]):>8.3f} {cells}")


def held_out(rows, categories, first):
    """Prints the held-out errors of the grid settings rows[..][1][first:] (HELD_OUT_GRID)."""
    errors = {stem: np.array(e[first:]) for stem, e, _, _ in rows}
    by_category = collections.defaultdict(list)
    for stem, *_ in rows:
        by_category[categories.get(stem, "?")].append(stem)
    halves = ([], [])
    for stems in by_category.values():
        for i, stem in enumerate(stems):
            halves[i % 2].append(stem)

    def choose(stems):
        return int(np.argmin(np.mean([errors[s] for s in stems], axis=0)))

    def name(i):
        m, c = HELD_OUT_GRID[i]
        return f"merge_contrast {m:g}, concavity_weight {c:g}"

    everything = choose(list(errors))
    print(f"held out, {len(HELD_OUT_GRID)} merging constants; chosen on all "
          f"{len(errors)} meshes: {name(everything)}: "
          f"{np.mean([errors[s][everything] for s in errors]):.4f}")
    for train, test in (halves, halves[::-1]):
        i = choose(train)
        print(f"  chosen on {len(train)} alternate meshes: {name(i)}: "
              f"{np.mean([errors[s][i] for s in train]):.4f} there, "
              f"{np.mean([errors[s][i] for s in test]):.4f} on the other {len(test)}")
    scored = []
    for _, test in sorted(by_category.items()):
        i = choose([s for s in errors if s not in test])
        scored += [errors[s][i] for s in test]
    print(f"  leave one category out (chosen on the other {len(by_category) - 1}): "
          f"{np.mean(scored):.4f}")


if __name__ == "__main__":
    main()
