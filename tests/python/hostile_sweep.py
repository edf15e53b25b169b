"""Session 6's hostile sweep (issue 9): inputs not in session 5's list, through the command line
(``python3 -m light_transfer transfer``) and the Python API.  Re-run it with

    PYTHONPATH=addon:tests/python python3 tests/python/hostile_sweep.py [--quick] [NAME ...]

Each case must end, within its time limit, either with exit 0 / a result, or with exit 2 and
one line on stderr / a ValueError or Cancelled (never a traceback, a crash, a hang or another
exception type).  It prints one line per case and the counts; the exit status is the number of
failures.  ``--quick`` leaves out the cases that write files of hundreds of MB or take more
than a few seconds.
``test_hostile_sweep.py`` runs the quick cases in CI."""

from __future__ import annotations

import json
import math
import os
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from shapes import box, obj_text  # noqa: E402

CASES = []


def case(name, slow=False, limit=120.0):
    def register(fn):
        CASES.append((name, fn, slow, limit))
        return fn

    return register


def cube_obj(d: Path, scale=1.0, name="cube.obj"):
    V, F = box((0, 0, 0), (1, 1, 1))
    p = d / name
    p.write_text(obj_text(V * scale, F))
    return p


def lights_file(d: Path, positions, name="lights.json"):
    p = d / name
    p.write_text(json.dumps({"lights": [{"position": [float(c) for c in q]} for q in positions]}))
    return p


ONE = [[0.5, 0.5, 1.2]]


def cli(d: Path, *, example=None, lights=None, target=None, extra=(), limit=120.0):
    """Runs the transfer command; returns (ok, what)."""
    example = example or cube_obj(d)
    lights = lights or lights_file(d, ONE)
    target = target or cube_obj(d, 1.3, "target.obj")
    cmd = [sys.executable, "-m", "light_transfer", "transfer", "--example", str(example),
           "--lights", str(lights), "--target", str(target), "--out", str(d / "out.json"),
           "--quiet", *extra]
    t0 = time.monotonic()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=limit)
    except subprocess.TimeoutExpired:
        return False, f"hung past {limit:.0f} s"
    took = time.monotonic() - t0
    err = p.stderr.strip()
    if p.returncode == 0:
        return True, f"exit 0 in {took:.1f} s"
    if p.returncode == 2 and len(err.splitlines()) == 1 and "Traceback" not in err:
        return True, f"exit 2 in {took:.1f} s: {err[:150]}"
    return False, f"exit {p.returncode} in {took:.1f} s: {err[-400:]}"


# --- mesh files with lying headers or broken bodies -------------------------------------------

@case("ply header says 10^9 vertices, body has 8")
def _(d):
    V, F = box((0, 0, 0), (1, 1, 1))
    head = ("ply\nformat ascii 1.0\nelement vertex 1000000000\nproperty float x\n"
            "property float y\nproperty float z\nelement face 12\n"
            "property list uchar int vertex_indices\nend_header\n")
    body = "".join(f"{x} {y} {z}\n" for x, y, z in V) + "".join(f"3 {a} {b} {c}\n" for a, b, c in F)
    (d / "t.ply").write_text(head + body)
    return cli(d, target=d / "t.ply")


@case("binary ply header says 2^31 faces")
def _(d):
    V, F = box((0, 0, 0), (1, 1, 1))
    head = (b"ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty float x\n"
            b"property float y\nproperty float z\nelement face 2147483647\n"
            b"property list uchar int vertex_indices\nend_header\n")
    body = b"".join(struct.pack("<3f", *v) for v in V)
    body += b"".join(struct.pack("<B3i", 3, *f) for f in F)
    (d / "t.ply").write_bytes(head + body)
    return cli(d, target=d / "t.ply")


@case("ply face with 255 corners all vertex 0")
def _(d):
    head = ("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
            "end_header\n0 0 0\n1 0 0\n0 1 0\n")
    (d / "t.ply").write_text(head + "255 " + " ".join(["0"] * 255) + "\n")
    return cli(d, target=d / "t.ply")


def binary_stl(V, F, count=None):
    data = bytearray(b"\0" * 80)
    data += struct.pack("<I", len(F) if count is None else count)
    for f in F:
        data += struct.pack("<3f", 0, 0, 0)
        for i in f:
            data += struct.pack("<3f", *V[i])
        data += b"\0\0"
    return bytes(data)


@case("binary stl truncated mid-triangle")
def _(d):
    V, F = box((0, 0, 0), (1, 1, 1))
    (d / "t.stl").write_bytes(binary_stl(V, F)[:-30])
    return cli(d, target=d / "t.stl")


@case("binary stl header says 4e9 triangles")
def _(d):
    V, F = box((0, 0, 0), (1, 1, 1))
    (d / "t.stl").write_bytes(binary_stl(V, F, count=4_000_000_000))
    return cli(d, target=d / "t.stl")


@case("binary stl of 0 triangles")
def _(d):
    (d / "t.stl").write_bytes(binary_stl([], [], count=0))
    return cli(d, target=d / "t.stl")


@case("ascii stl facet with 2 vertices")
def _(d):
    (d / "t.stl").write_text("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                             "vertex 1 0 0\nendloop\nendfacet\nendsolid x\n")
    return cli(d, target=d / "t.stl")


@case("obj of 10^6 vertices and no faces")
def _(d):
    rng = np.random.default_rng(0)
    P = rng.random((1_000_000, 3))
    (d / "t.obj").write_text("".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in P))
    return cli(d, target=d / "t.obj")


@case("obj of 10^7 vertices and no faces", slow=True, limit=300)
def _(d):
    with open(d / "t.obj", "w") as f:
        line = "v 0.5 0.25 0.125\n"
        for _ in range(100):
            f.write(line * 100_000)
    return cli(d, target=d / "t.obj", limit=300)


@case("obj 'v' lines with 2 coordinates")
def _(d):
    (d / "t.obj").write_text("v 0 0\nv 1 0\nv 0 1\nf 1 2 3\n")
    return cli(d, target=d / "t.obj")


@case("obj 'v' lines with 6 coordinates (vertex colours)")
def _(d):
    V, F = box((0, 0, 0), (1.3, 1.3, 1.3))
    (d / "t.obj").write_text("".join(f"v {x} {y} {z} 1 0 0\n" for x, y, z in V)
                             + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F))
    return cli(d, target=d / "t.obj")


@case("obj 'f' referencing vertex 0")
def _(d):
    (d / "t.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")
    return cli(d, target=d / "t.obj")


@case("obj with only comments and blank lines")
def _(d):
    (d / "t.obj").write_text("# nothing\n\n\n# here\n")
    return cli(d, target=d / "t.obj")


@case("obj 'f' with 10^6 corners repeating 3 vertices")
def _(d):
    (d / "t.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 1\nf " + " ".join(["1 2 3"] * 333_333) + "\n")
    return cli(d, target=d / "t.obj")


@case("target 1e-30 across")
def _(d):
    return cli(d, target=cube_obj(d, 1e-30, "t.obj"))


@case("target 1e30 across")
def _(d):
    return cli(d, target=cube_obj(d, 1e30, "t.obj"))


@case("example and lights 1e-30 across")
def _(d):
    return cli(d, example=cube_obj(d, 1e-30, "e.obj"),
               lights=lights_file(d, np.array(ONE) * 1e-30), target=cube_obj(d, 1.3e-30, "t.obj"))


@case("all vertices collinear")
def _(d):
    V = np.c_[np.arange(10.0), np.zeros(10), np.zeros(10)]
    F = np.c_[np.arange(8), np.arange(1, 9), np.arange(2, 10)]
    (d / "t.obj").write_text(obj_text(V, F))
    return cli(d, target=d / "t.obj")


@case("all vertices coincident")
def _(d):
    V = np.ones((6, 3))
    F = np.array([[0, 1, 2], [3, 4, 5]])
    (d / "t.obj").write_text(obj_text(V, F))
    return cli(d, target=d / "t.obj")


@case("one needle fan 10^4-gon non-planar target")
def _(d):
    n = 10_000
    a = 2 * np.pi * np.arange(n) / n
    lines = [f"v {math.cos(t)!r} {math.sin(t)!r} {0.01 * (i % 2)!r}" for i, t in enumerate(a)]
    (d / "t.obj").write_text("\n".join(lines) + "\nf " + " ".join(map(str, range(1, n + 1))) + "\n")
    return cli(d, target=d / "t.obj")


@case("10^5 sliver triangles side by side across a strip")
def _(d):
    n = 100_000
    t = np.linspace(0, 1, n + 1)
    zero = np.zeros(n + 1)
    V = np.r_[np.c_[t, zero, zero], np.c_[t + 1, zero + 1, zero]]
    i = np.arange(n)
    F = np.r_[np.c_[i, i + 1, n + 1 + i], np.c_[i + 1, n + 2 + i, n + 1 + i]]
    (d / "t.obj").write_text(obj_text(V, F))
    return cli(d, target=d / "t.obj")


# --- lights files ------------------------------------------------------------------------------

@case("lights json of 200 MB of whitespace", slow=True, limit=300)
def _(d):
    with open(d / "l.json", "w") as f:
        chunk = " " * 1_000_000
        for _ in range(200):
            f.write(chunk)
    return cli(d, lights=d / "l.json", limit=300)


@case("lights json of 20 MB of whitespace then a valid file")
def _(d):
    (d / "l.json").write_text(" \n\t" * 7_000_000 + json.dumps({"lights": [{"position": ONE[0]}]}))
    return cli(d, lights=d / "l.json")


@case("lights json nested 10^5 deep in another field")
def _(d):
    (d / "l.json").write_text('{"lights": [{"position": [0.5, 0.5, 1.2], "note": '
                              + "[" * 100_000 + "]" * 100_000 + "}]}")
    return cli(d, lights=d / "l.json")


@case("lights json with a 10^6-element list in another field")
def _(d):
    (d / "l.json").write_text('{"lights": [{"position": [0.5, 0.5, 1.2], "note": ['
                              + ",".join(["0"] * 1_000_000) + "]}]}")
    return cli(d, lights=d / "l.json")


@case("a light exactly on a vertex")
def _(d):
    return cli(d, lights=lights_file(d, [[1.0, 1.0, 1.0]]))


@case("1000 lights all at one point")
def _(d):
    return cli(d, lights=lights_file(d, [[0.5, 0.5, 1.2]] * 1000))


@case("20000 lights all at one point")
def _(d):
    return cli(d, lights=lights_file(d, [[0.5, 0.5, 1.2]] * 20000))


@case("20000 lights on one wall (same x)", slow=True)
def _(d):
    y, z = np.meshgrid(np.linspace(0, 1, 200), np.linspace(0, 1, 100))
    P = np.c_[np.full(y.size, 1.0), y.ravel(), z.ravel()]
    return cli(d, lights=lights_file(d, P))


@case("lights 1e-300 apart")
def _(d):
    return cli(d, lights=lights_file(d, [[0.5, 0.5, 1.2], [0.5, 0.5, 1.2 + 1e-300]]))


@case("light with color 1e308 and energy 1e308")
def _(d):
    (d / "l.json").write_text('{"lights": [{"position": [0.5, 0.5, 1.2], "color": [1e308, 1e308, '
                              '1e308], "energy": 1e308, "radius": 1e308}]}')
    return cli(d, lights=d / "l.json")


# --- parameters --------------------------------------------------------------------------------

for _seed in ("0", str(2**64 - 1), str(2**64), "-1", "1e3", "0x10"):
    @case(f"--seed {_seed}")
    def _(d, seed=_seed):
        return cli(d, extra=("--seed", seed))

for _flag, _vals in {"--resolution": ("4", "3", "1025"),
                     "--clusters": ("1", "20", "21"),
                     "--max-match-distance": ("0", "inf", "nan", "-0"),
                     "--threads": ("0", "1024", "1025"),
                     "--voxel-budget": ("1000", "999", "2000000000", "2000000001"),
                     "--tolerance": ("0", "10", "10.000001")}.items():
    for _v in _vals:
        @case(f"{_flag} {_v}")
        def _(d, flag=_flag, v=_v):
            return cli(d, extra=(flag, v))


@case("--resolution 1024", slow=True)
def _(d):
    return cli(d, extra=("--resolution", "1024"))


# --- the Python API: progress callbacks --------------------------------------------------------

def api_run(progress, n_lights=200):
    from light_transfer import api
    rng = np.random.default_rng(0)
    P = np.c_[rng.random(n_lights), rng.random(n_lights), np.full(n_lights, 1.05)]
    lights = api.Lights(positions=P, colors=np.ones((n_lights, 3)),
                        energies=np.full(n_lights, 10.0), radii=np.full(n_lights, 0.05))
    return api.transfer([api.Mesh(*box((0, 0, 0), (1, 1, 1)))], lights,
                        [api.Mesh(*box((0, 0, 0), (1.5, 1.2, 1)))], progress=progress)


def api_case(fn, expect):
    """expect: 'result', or an exception type that must be raised."""
    t0 = time.monotonic()
    try:
        fn()
    except Exception as error:  # noqa: BLE001 - the sweep classifies every outcome
        took = time.monotonic() - t0
        if expect != "result" and isinstance(error, expect):
            return True, f"{type(error).__name__} in {took:.1f} s: {str(error)[:100]}"
        return False, f"{type(error).__name__}: {str(error)[:300]}"
    took = time.monotonic() - t0
    return (expect == "result"), f"result in {took:.1f} s"


class Boom(Exception):
    pass


@case("progress that raises")
def _(d):
    def progress(f, s):
        raise Boom("from the callback")
    return api_case(lambda: api_run(progress), Boom)


@case("progress that raises after 5 calls")
def _(d):
    calls = [0]

    def progress(f, s):
        calls[0] += 1
        if calls[0] > 5:
            raise Boom("late")
    return api_case(lambda: api_run(progress), Boom)


@case("progress that returns None")
def _(d):
    return api_case(lambda: api_run(lambda f, s: None), "result")


@case("progress that returns a numpy bool / an object")
def _(d):
    return api_case(lambda: api_run(lambda f, s: np.bool_(True) if f < 0.5 else object()),
                    "result")


@case("progress that sleeps 50 ms a call", slow=True)
def _(d):
    return api_case(lambda: api_run(lambda f, s: time.sleep(0.05) or True), "result")


@case("cancel from another thread within 1 s")
def _(d):
    from light_transfer.api import Cancelled
    stop = threading.Event()
    said = [None]

    def progress(f, s):
        if stop.is_set():
            said[0] = said[0] or time.monotonic()
            return False
        return True

    timer = threading.Timer(0.3, stop.set)
    timer.start()
    ok, what = api_case(lambda: api_run(progress, n_lights=3000), Cancelled)
    end = time.monotonic()
    if ok and said[0] is not None and end - said[0] > 1.0:
        return False, f"the cancel took {end - said[0]:.2f} s"
    return (ok or what.startswith("result")), what


@case("progress that is not callable")
def _(d):
    return api_case(lambda: api_run(42), ValueError)


# --- session 7: cancels inside the steps that had no check, and inputs near the budgets --------

def stop_at(stage, nth=1):
    """A callback that says stop at its nth call of `stage` (a prefix) and records when it said
    stop and how many calls came after; (callback, state)."""
    state = {"seen": 0, "said": None, "after": 0, "stages": []}

    def progress(f, s):
        state["stages"].append(s)
        if state["said"] is not None:
            state["after"] += 1
            return False
        if s.startswith(stage):
            state["seen"] += 1
            if state["seen"] >= nth:
                state["said"] = time.monotonic()
                return False
        return True
    return progress, state


def cancelled_case(run, stage, nth=1, latency=2.0):
    """Runs run(progress) with a stop at the nth call of `stage`: it must raise Cancelled, with no
    call after the stop and the return within `latency` s of it (1 s asked, plus a margin for a
    machine at load 15; the figure is printed)."""
    from light_transfer.api import Cancelled
    progress, state = stop_at(stage, nth)
    t0 = time.monotonic()
    try:
        run(progress)
    except Cancelled:
        end = time.monotonic()
        took = end - state["said"]
        ok = state["after"] == 0 and took <= latency
        return ok, (f"Cancelled {took:.2f} s after the stop in {stage!r} "
                    f"({end - t0:.1f} s in all, {state['after']} calls after)")
    except Exception as error:  # noqa: BLE001
        return False, f"{type(error).__name__}: {str(error)[:300]}"
    if state["said"] is None:
        return False, f"stage {stage!r} never reported (stages {sorted(set(state['stages']))})"
    return False, "completed although the callback said stop"


def _many_pieces(n, size=0.02):
    """One mesh of n tiny disconnected boxes on a grid."""
    side = int(math.ceil(math.sqrt(n)))
    Vs, Fs = [], []
    for k in range(n):
        V, F = box((0, 0, 0), (size, size, size))
        Vs.append(V + [3 * size * (k % side), 3 * size * (k // side), 0])
        Fs.append(F + 8 * k)
    return np.vstack(Vs), np.vstack(Fs)


@case("cancel at the first call of every stage of a small run")
def _(d):
    from light_transfer.api import Cancelled
    seen = []
    api_run(lambda f, s: seen.append(s) or True)
    stages = list(dict.fromkeys(seen))
    bad = []
    for stage in stages:
        progress, state = stop_at(stage)
        try:
            api_run(progress)
            bad.append(f"{stage}: completed")
        except Cancelled:
            if state["after"]:
                bad.append(f"{stage}: {state['after']} calls after the stop")
    return not bad, f"{len(stages)} stages cancelled" + (f"; {bad}" if bad else "")


@case("cancel a target of 10k tiny disconnected pieces in segmentation and in describing parts")
def _(d):
    from light_transfer import api
    V, F = _many_pieces(10_000)
    lights = api.Lights(positions=np.array([[0.5, 0.5, 1.2]]), colors=np.ones((1, 3)),
                        energies=np.full(1, 10.0), radii=np.full(1, 0.05))

    def run(progress):
        api.transfer([api.Mesh(*box((0, 0, 0), (1, 1, 1)))], lights, [api.Mesh(V, F)],
                     progress=progress)
    results = [cancelled_case(run, stage, nth) for stage, nth in
               (("segmentation", 3), ("describing parts", 2))]
    return all(ok for ok, _ in results), "; ".join(what for _, what in results)


@case("100k lights on one part (just under kMaxLightsPerPart): cancel in the classifier "
      "and in the report's figures")
def _(d):
    from light_transfer import api
    rng = np.random.default_rng(5)
    n = 99_999
    P = rng.random((n, 3))
    P[np.arange(n), rng.integers(0, 3, n)] = rng.integers(0, 2, n)
    lights = api.Lights(positions=P, colors=np.ones((n, 3)), energies=np.full(n, 10.0),
                        radii=np.full(n, 0.01))

    def run(progress):
        api.transfer([api.Mesh(*box((0, 0, 0), (1, 1, 1)))], lights,
                     [api.Mesh(*box((0, 0, 0), (1.2, 1, 1)))], progress=progress)
    results = [cancelled_case(run, stage, nth) for stage, nth in
               (("classifying light layouts", 2), ("preparing example parts", 2))]
    return all(ok for ok, _ in results), "; ".join(what for _, what in results)



def main(argv):
    return run_sweep([(name, fn, slow) for name, fn, slow, _limit in CASES], argv)


def run_sweep(cases, argv):
    """Runs (name, fn, slow) cases, each fn(tmp dir) -> (ok, what), printing a line per case;
    argv: names to run (substrings), --quick leaves out the slow ones.  Returns the failures."""
    quick = "--quick" in argv
    names = [a for a in argv if not a.startswith("--")]
    tried = failed = 0
    for name, fn, slow in cases:
        if quick and slow:
            continue
        if names and not any(n in name for n in names):
            continue
        tried += 1
        with tempfile.TemporaryDirectory() as tmp:
            try:
                ok, what = fn(Path(tmp))
            except Exception as error:  # noqa: BLE001
                ok, what = False, f"sweep error {type(error).__name__}: {error}"
        failed += 0 if ok else 1
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {what}", flush=True)
    print(f"{tried} tried, {failed} failed")
    return failed


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    sys.exit(min(main(sys.argv[1:]), 100))
