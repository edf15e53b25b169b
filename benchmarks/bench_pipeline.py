"""City-scale pipeline benchmark (issue 8): N towers of about 2,000 triangles lit from one
example tower through light_transfer.api.transfer, before (a build of main) and after (this
checkout), in the same run, one subprocess per measurement.

- scaling: N = 25 / 50 / 100 distinct towers (each a little wider, deeper and taller than the
  last, so no two are congruent) and N identical copies (the example's mesh moved and turned
  about z, as linked duplicates arrive from Blender); wall seconds, thread-seconds per stage
  (the report's per-stage sums), lights, peak memory (ru_maxrss).
- MST: 2k and 10k lights on one part (a plate), method mst, onto itself: seconds and peak
  memory.  The baseline's dense K x K matrix and complete graph may not fit: each run is capped
  at --memory-cap GiB of address space and reported as failed past it.

    PYTHONPATH=addon python3 benchmarks/bench_pipeline.py --baseline /work/main/addon \
        [--sizes 25 50 100] [--mst 2000 10000] [--threads 0] [--smoothing 0.26]

The example tower: 8 x 6 x 27 m, faces split into 10 x 8 x 27 quads (2,264 triangles), with
window lights 5 cm off the four walls every 1.4 m on 9 floors (180 lights, synthesis).
"""

import argparse
import json
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
CELLS = (10, 8, 27)
SIZE = (8.0, 6.0, 27.0)


def tower(size=SIZE, cells=CELLS):
    """A closed box of the given size, each face split into a grid of quads (vertices shared)."""
    size = np.asarray(size, float)
    vertices, faces, index = [], [], {}

    def vertex(p):
        key = tuple(np.round(p, 9))
        if key not in index:
            index[key] = len(vertices)
            vertices.append(p)
        return index[key]

    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        for side in (0.0, 1.0):
            for i in range(cells[u]):
                for j in range(cells[v]):
                    corners = []
                    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
                        p = np.zeros(3)
                        p[axis] = side * size[axis]
                        p[u] = (i + di) / cells[u] * size[u]
                        p[v] = (j + dj) / cells[v] * size[v]
                        corners.append(vertex(p))
                    a, b, c, d = corners
                    flip = (side == 0.0) != (axis == 1)
                    faces += [[a, c, b], [a, d, c]] if flip else [[a, b, c], [a, c, d]]
    return np.array(vertices), np.array(faces, dtype=np.int32)


def window_lights(size=SIZE, spacing=1.4, floors=9, offset=0.05):
    w, d, h = size
    points = []
    for f in range(floors):
        z = (f + 0.5) * h / floors
        for length, along, fixed in ((w, 0, (1, -offset)), (w, 0, (1, d + offset)),
                                     (d, 1, (0, -offset)), (d, 1, (0, w + offset))):
            n = int(length / spacing)
            for i in range(n):
                p = [0.0, 0.0, z]
                p[along] = (i + 0.5) * length / n
                p[fixed[0]] = fixed[1]
                points.append(p)
    return np.array(points)


def city(n, copies):
    """n towers on a grid 40 m apart: copies of the example (turned about z) or distinct ones."""
    rng = np.random.default_rng(1)
    V0, F0 = tower()
    out = []
    for i in range(n):
        if copies:
            V, F = V0, F0
        else:
            V, F = tower((SIZE[0] * (1 + 0.003 * i), SIZE[1] * (1 + 0.002 * i),
                          SIZE[2] * (1 + 0.004 * i)))
        angle = rng.uniform(0, 2 * np.pi)
        c, s = np.cos(angle), np.sin(angle)
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        shift = np.array([40.0 * (i % 10), 40.0 * (i // 10), 0.0])
        out.append((V @ R.T + shift, F))
    return out


def plate_with_lights(k):
    """A 40 x 40 x 1 m plate with a square grid of about k lights 2 cm above its top."""
    V, F = tower((40.0, 40.0, 1.0), (20, 20, 1))
    side = int(round(np.sqrt(k)))
    xs = (np.arange(side) + 0.5) * 40.0 / side
    X, Y = np.meshgrid(xs, xs)
    P = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, 1.02)])
    return (V, F), P


def run_case(case):
    """In a subprocess: one transfer, printed as JSON."""
    import resource

    from light_transfer.api import Lights, Mesh, TransferOptions, transfer

    if case.get("memory_cap"):
        cap = int(case["memory_cap"] * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    if case["kind"] == "city":
        V, F = tower()
        example = [Mesh(V, F, "example")]
        P = window_lights()
        targets = [Mesh(v, f, f"t{i}") for i, (v, f) in enumerate(city(case["n"], case["copies"]))]
        options = TransferOptions(threads=case["threads"])
        if case.get("smoothing") is not None:  # compare both builds at one setting
            options.smoothing = case["smoothing"]
    else:
        (V, F), P = plate_with_lights(case["k"])
        example = [Mesh(V, F, "plate")]
        targets = [Mesh(V, F, "plate")]
        options = TransferOptions(threads=case["threads"], method="mst", segment_targets=False,
                                  resolution=case.get("resolution", 256))
    k = len(P)
    lights = Lights(P, np.ones((k, 3)), np.full(k, 10.0), np.full(k, 0.1))
    try:
        result = transfer(example, lights, targets, options)
    except (MemoryError, RuntimeError, ValueError) as error:
        print(json.dumps({"error": f"{type(error).__name__}: {error}"[:200]}))
        return
    report = result.report
    print(json.dumps({
        "seconds": report["seconds"],
        "timings": report["timings"],
        "lights": len(result.lights),
        "threads": report["threads"],
        "solved_targets": report.get("solved_targets"),
        "preparations": report.get("preparations"),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }))


def measure(addon, case, timeout):
    env = dict(os.environ, PYTHONPATH=addon)
    try:
        done = subprocess.run([sys.executable, __file__, "--case", json.dumps(case)], env=env,
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"error": f"longer than {timeout:.0f} s"}
    lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
    if done.returncode != 0 or not lines:
        tail = (done.stderr.strip().splitlines() or ["killed"])[-1]
        return {"error": f"exit {done.returncode}: {tail}"[:200]}
    return json.loads(lines[-1])


def stage_line(timings):
    return ", ".join(f"{k} {v:.1f}" for k, v in timings.items() if v >= 0.05)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", help="addon directory of the main build (required)")
    parser.add_argument("--after", default=os.path.join(HERE, "..", "addon"))
    parser.add_argument("--sizes", type=int, nargs="*", default=[25, 50, 100])
    parser.add_argument("--mst", type=int, nargs="*", default=[2000, 10000])
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--smoothing", type=float,
                        help="segmentation smoothing of both builds (default: each build's own)")
    parser.add_argument("--memory-cap", type=float, default=5.0, help="GiB per MST run")
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds per measurement")
    parser.add_argument("--case", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.case:
        run_case(json.loads(args.case))
        return
    if not args.baseline:
        parser.error("--baseline is required")
    builds = {"before": os.path.abspath(args.baseline), "after": os.path.abspath(args.after)}
    rows = []
    for copies in (False, True):
        for n in args.sizes:
            case = {"kind": "city", "n": n, "copies": copies, "threads": args.threads,
                    "smoothing": args.smoothing}
            r = {name: measure(addon, case, args.timeout) for name, addon in builds.items()}
            rows.append((("copies" if copies else "distinct"), n, r))
            b, a = r["before"], r["after"]
            ratio = (f"{b['seconds'] / a['seconds']:.2f}x" if "seconds" in a and "seconds" in b
                     else "-")
            print(f"{'copies' if copies else 'distinct':8} N={n:4}: before "
                  f"{b.get('seconds', float('nan')):7.2f} s ({b.get('lights', '-')} lights), "
                  f"after {a.get('seconds', float('nan')):7.2f} s ({a.get('lights', '-')} "
                  f"lights, {a.get('solved_targets', '-')} solved), speed-up {ratio}",
                  flush=True)
            for name in ("before", "after"):
                x = r[name]
                print(f"    {name:6} thread-s: " + (stage_line(x["timings"]) if "timings" in x
                                                  else x.get("error", "")), flush=True)
    for k in args.mst:
        case = {"kind": "mst", "k": k, "threads": args.threads, "memory_cap": args.memory_cap}
        r = {name: measure(addon, case, args.timeout) for name, addon in builds.items()}
        for name in ("before", "after"):
            x = r[name]
            if "seconds" in x:
                print(f"mst K={k:6} {name:6}: {x['seconds']:7.2f} s, peak "
                      f"{x['peak_rss_mb']:7.0f} MB, {x['lights']} lights, mst "
                      f"{x['timings'].get('mst', 0):.2f} s", flush=True)
            else:
                print(f"mst K={k:6} {name:6}: failed ({x['error']})", flush=True)
        if "seconds" in r["before"] and "seconds" in r["after"]:
            print(f"    ratio: time {r['before']['seconds'] / r['after']['seconds']:.2f}x, "
                  f"memory {r['before']['peak_rss_mb'] / r['after']['peak_rss_mb']:.2f}x")
    distinct = {n: r for kind, n, r in rows if kind == "distinct"}
    if len(distinct) >= 2:
        lo, hi = min(distinct), max(distinct)
        for name in ("before", "after"):
            if "seconds" in distinct[lo][name] and "seconds" in distinct[hi][name]:
                print(f"scaling {name}: {hi / lo:.0f}x the targets in "
                      f"{distinct[hi][name]['seconds'] / distinct[lo][name]['seconds']:.2f}x "
                      f"the time")
    copies = {n: r for kind, n, r in rows if kind == "copies"}
    for n in copies:
        if n in distinct and "seconds" in copies[n]["after"] and "seconds" in distinct[n]["after"]:
            print(f"copies / distinct at N={n} (after): "
                  f"{copies[n]['after']['seconds'] / distinct[n]['after']['seconds']:.2f}")


if __name__ == "__main__":
    main()
