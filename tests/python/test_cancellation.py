"""Cancellation through the bindings (issue 9): a Python progress callback that returns False at a
random moment stops the native run with light_transfer.Cancelled within a second (plus a margin
for the shared 2-core machine), and the GIL is released while the core works.  Budgets: a clear
ValueError before memory runs out, with the peak memory of a subprocess bounded."""

import os
import subprocess
import sys
import textwrap
import threading
import time

import light_transfer.api as api
import numpy as np
import pytest
from conftest import ROOT
from shapes import box, light_set, obj_text

LATENCY = 1.0  # issue 9
LOAD_MARGIN = 1.0  # the machine's 2 cores are shared by many jobs (load average ~15)


def lights_around_box(side, n, offset):
    """n x n lights on each face of the box [0, side]^3, `offset` outside."""
    out = []
    for axis in range(3):
        for s in (0, 1):
            for i in range(n):
                for j in range(n):
                    q = [0.0, 0.0, 0.0]
                    q[axis] = side + offset if s else -offset
                    q[(axis + 1) % 3] = side * (i + 0.5) / n
                    q[(axis + 2) % 3] = side * (j + 0.5) / n
                    out.append(q)
    return np.array(out)


def uv_sphere(n):
    th = np.linspace(0, np.pi, n + 1)[1:-1]
    ph = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    t, p = np.meshgrid(th, ph, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    V = np.vstack([[0, 0, 1], ring, [0, 0, -1]])
    m, F = 2 * n, []
    for j in range(m):
        F.append([0, 1 + j, 1 + (j + 1) % m])
    for i in range(n - 2):
        for j in range(m):
            a, b = 1 + i * m + j, 1 + i * m + (j + 1) % m
            F += [[a, a + m, b], [b, a + m, b + m]]
    last = 1 + (n - 2) * m
    for j in range(m):
        F.append([last + j, len(V) - 1, last + (j + 1) % m])
    return V, np.array(F, dtype=np.int32)


def cancel_at(delay, work):
    """Runs work(progress) with a callback that returns False once `delay` s have passed;
    returns the latency from that moment to the Cancelled, or None if the work finished first."""
    start = time.perf_counter()
    deadline = start + delay

    def progress(fraction, stage):
        return time.perf_counter() < deadline

    try:
        work(progress)
    except api.Cancelled:
        return time.perf_counter() - deadline
    return None


def tori(count, k, spoil_every=0):
    """count tori of 2 k^2 faces side by side; every spoil_every-th has a face reversed."""
    i, j = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
    u, v = 2 * np.pi * i / k, 2 * np.pi * j / k
    ring = np.stack([(2 + np.cos(v)) * np.cos(u), (2 + np.cos(v)) * np.sin(u), np.sin(v)], -1)
    a, b = (i * k + j).ravel(), (((i + 1) % k) * k + j).ravel()
    c, d = (((i + 1) % k) * k + (j + 1) % k).ravel(), (i * k + (j + 1) % k).ravel()
    one = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    Vs, Fs = [], []
    for t in range(count):
        f = one.copy()
        if spoil_every and t % spoil_every == 0:
            f[0] = f[0, ::-1]
        Vs.append(ring.reshape(-1, 3) + [7.0 * t, 0, 0])
        Fs.append(f + t * k * k)
    return np.concatenate(Vs), np.concatenate(Fs).astype(np.int32)


@pytest.mark.parametrize("stage", ["sdf", "mst pipeline", "refine", "intake", "intake pipeline"])
def test_python_callback_cancels_at_random_moments(native, stage):
    rng = np.random.default_rng(9)
    if stage == "intake":
        # 400k faces in 100 tori, every 4th not consistently oriented (CGAL's repair, per torus).
        V, F = tori(100, 45, spoil_every=4)

        def work(progress):
            native.intake_mesh(V, F, progress=progress)
    elif stage == "intake pipeline":
        # The stage API's intake of three such targets (one flag for every mesh).
        meshes = [tori(30, 45, spoil_every=3) for _ in range(3)]

        def work(progress):
            native.intake_transfer_meshes(meshes[:1], meshes, None, progress)
    elif stage == "sdf":
        V, F = uv_sphere(120)

        def work(progress):
            native.segment_sdf(V, F, progress=progress)
    elif stage == "refine":
        # 100k placements around a 45k-face sphere, snapped, offset and merged.
        V, F = uv_sphere(150)
        P = rng.normal(size=(100_000, 3))
        P *= 1.1 / np.linalg.norm(P, axis=1)[:, None]
        n = len(P)
        placed = {"positions": P, "source_a": np.zeros(n, np.int32),
                  "source_b": np.ones(n, np.int32), "blend": np.full(n, 0.5)}
        example = light_set(np.array([[0, 0, 1.1], [0, 0, -1.1]]))

        def work(progress):
            native.refine_lights(V, F, placed, example, np.full(2, 0.1), merge_distance=0.01,
                                 progress=progress)
    else:
        lights = api.Lights(**light_set(lights_around_box(10.0, 16, 0.1)))
        example = [api.Mesh(*box((0, 0, 0), (10, 10, 10)))]
        target = [api.Mesh(*box((0, 0, 0), (15, 10, 10)))]

        def work(progress):
            api.transfer(example, lights, target, api.TransferOptions(method="mst"), progress)

    # The moments fall within the first 80 % of an uncancelled run, however fast this machine is.
    start = time.perf_counter()
    work(lambda fraction, stage: True)
    duration = time.perf_counter() - start
    latencies = [cancel_at(d, work) for d in rng.uniform(0.1, 0.8, 3) * duration]
    measured = [x for x in latencies if x is not None]
    print(f"{stage}: cancel latencies {np.round(measured, 3)} s")
    assert measured, f"{stage}: the run always finished before the cancel"
    assert max(measured) <= LATENCY + LOAD_MARGIN


def test_gil_is_released_while_the_core_works(native):
    """The main thread keeps running Python while a transfer runs in another thread."""
    lights = api.Lights(**light_set(lights_around_box(10.0, 12, 0.1)))
    example = [api.Mesh(*box((0, 0, 0), (10, 10, 10)))]
    target = [api.Mesh(*box((0, 0, 0), (15, 10, 10)))]
    done = threading.Event()
    box_ = {}

    def run():
        box_["result"] = api.transfer(example, lights, target, api.TransferOptions(method="mst"))
        done.set()

    worker = threading.Thread(target=run)
    worker.start()
    ticks, start = 0, time.perf_counter()
    while not done.is_set():
        time.sleep(0.01)  # each tick needs the GIL back
        ticks += 1
    worker.join()
    seconds = time.perf_counter() - start
    assert len(box_["result"].lights) > 0
    # A held GIL would give a handful of ticks over the whole run.
    assert ticks >= 0.3 * seconds / 0.01, (ticks, seconds)


def test_non_bool_progress_return_and_raising_callback(native):
    """A callback that raises stops the run with its own exception, not a crash."""
    lights = api.Lights(**light_set(lights_around_box(10.0, 4, 0.1)))
    example = [api.Mesh(*box((0, 0, 0), (10, 10, 10)))]

    def boom(fraction, stage):
        raise KeyError("from the callback")

    with pytest.raises(KeyError):
        api.transfer(example, lights, example, api.TransferOptions(method="mst"), boom)


def peak_rss_mb(code):
    """Runs code in a fresh interpreter with the package importable: (stdout lines, VmHWM MB)."""
    script = textwrap.dedent(code) + textwrap.dedent("""
        for line in open("/proc/self/status"):
            if line.startswith("VmHWM:"):
                print("VMHWM", int(line.split()[1]) // 1024)
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         cwd=ROOT, env={"PYTHONPATH": f"{ROOT / 'addon'}:{ROOT / 'tests/python'}"},
                         timeout=600)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    return lines[:-1], int(lines[-1].split()[1])


def test_quilt_canvas_budget_is_a_clear_error_in_bounded_memory():
    """A 20000^2 canvas once took 4 GB; now a ValueError naming the budget, before allocating."""
    out, peak = peak_rss_mb("""
        import numpy as np
        from light_transfer._native_loader import native
        n = native()
        src = np.random.default_rng(0).random((32, 32), dtype=np.float32)
        try:
            n.quilt_image(src, np.ones((32, 32), np.uint8), np.full((32, 32), -1, np.int32),
                          np.zeros((20000, 20000), np.uint8))
            print("accepted")
        except ValueError as e:
            print(e)
    """)
    assert "quilt: the canvas has 20000 x 20000 texels" in out[0], out
    assert "kMaxQuiltTexels" in out[0]
    assert peak < 1200, f"peak {peak} MB"  # the canvas mask and its copy: 800 MB


def test_mst_of_10k_lights_on_one_part_needs_no_k_by_k_matrix():
    """10k example lights on one part: a 10k x 10k matrix of doubles would be 800 MB."""
    out, peak = peak_rss_mb("""
        import numpy as np
        from light_transfer._native_loader import native
        from shapes import box
        n = native()
        V, F = box((0, 0, 0), (10, 1, 0.6))
        h = 10 / 64
        s = n.voxelize_shell(V, F, h)
        f = n.pca_frame(s.centers)
        x = np.linspace(0.05, 9.95, 10000)
        lights = np.c_[x, np.full_like(x, 0.5), np.full_like(x, 0.85)]
        placed = n.transfer_mst(s, f, lights, s, f)
        print(len(placed["positions"]))
    """)
    assert int(out[0]) >= 5000, out  # the bar's voxels hold the lights, merged where they share one
    assert peak < 500, f"peak {peak} MB"


def test_lights_per_part_budget_is_a_clear_value_error(native):
    V, F = box((0, 0, 0), (10, 1, 0.6))
    s = native.voxelize_shell(V, F, 10 / 64)
    f = native.pca_frame(s.centers)
    lights = np.full((100_001, 3), 0.5)
    with pytest.raises(ValueError, match="mst transfer: 100001 example lights on one part"):
        native.transfer_mst(s, f, lights, s, f)


def test_voxel_budget_bounds_concurrent_pairs_and_refuses_one_too_big_pair():
    """Six targets whose pairs need 18k-31k shell voxels each (estimated), under a run budget of
    40k on two threads: two jobs would hold 36k-62k, so they wait for each other (peak_voxels,
    the most held at once, stays within the budget) and every target is still lit.  A single
    pair larger than the whole budget is a clear ValueError from the voxelizer's estimate,
    before its grid is allocated."""
    example = [api.Mesh(*box((0, 0, 0), (10, 10, 10)))]
    lights = api.Lights(**light_set(lights_around_box(10.0, 2, 0.1)))
    targets = [api.Mesh(*box((0, 0, 20 * i), (10 + i, 10, 10 + 20 * i))) for i in range(6)]
    options = api.TransferOptions(method="mst", resolution=48, voxel_budget=40_000, threads=2)
    result = api.transfer(example, lights, targets, options)
    report = result.report
    assert set(result.target.tolist()) == set(range(6))
    assert 15_000 < report["peak_voxels"] <= 40_000, report["peak_voxels"]
    with pytest.raises(ValueError, match="voxels exceed the budget of 40000"):
        api.transfer(example, lights, targets[:1],
                     api.TransferOptions(method="mst", resolution=1024, voxel_budget=40_000))


def test_placed_per_part_budget_is_a_clear_value_error(native):
    """kMaxPlacedPerPart (run_budgets.h): an example chain of 0.9 units mapped onto a target
    10^5 times longer asks for insertion_factor x 10^5 lights on one part.  At 10^4 times
    longer the same chain gets its 10^5 lights; at 10^5 it is a ValueError naming the budget,
    at once and before any of the million placements is made."""
    from shapes import box
    Ve, Fe = box((0, 0, 0), (1, 0.004, 0.004))
    example = native.voxelize_shell(Ve, Fe, 0.001)
    frame = native.pca_frame(example.centers)
    lights = np.array([[0.05, 0.002, 0.0045], [0.95, 0.002, 0.0045]])

    def placed_on(length):
        Vt, Ft = box((0, 0, 0), (length, 0.004 * length, 0.004 * length))
        target = native.voxelize_shell(Vt, Ft, 0.001 * length)
        return native.transfer_mst(example, frame, lights, target,
                                   native.pca_frame(target.centers), insertion_factor=10.0)

    assert len(placed_on(1e4)["positions"]) == 100_001
    start = time.perf_counter()
    with pytest.raises(ValueError, match="more than kMaxPlacedPerPart = 1000000 lights"):
        placed_on(1e5)
    assert time.perf_counter() - start < 5.0


def _stop_at_call(k, seen):
    """A callback that records (fraction, stage) and says stop at its k-th call."""

    def progress(fraction, stage):
        seen.append((fraction, stage))
        return len(seen) < k

    return progress


def test_classify_layout_binding_takes_a_progress_callback(native):
    """classify_layout reports "classifying light layouts" past 8,192 lights and stops on False
    (the native binding had no callback); the figures do not depend on the callback."""
    lights = np.random.default_rng(4).random((20_000, 3)) * [1.0, 1.0, 0.0]
    quiet = native.classify_layout(lights)
    seen = []
    heard = native.classify_layout(lights, progress=lambda f, s: seen.append((f, s)))
    assert heard == quiet
    assert seen and {s for _, s in seen} == {"classifying light layouts"}
    for k in (1, 2):  # at the start, and at the first poll inside the Delaunay MST or later
        stopped = []
        with pytest.raises(api.Cancelled):
            native.classify_layout(lights, progress=_stop_at_call(k, stopped))
        assert len(stopped) == k
    with pytest.raises(ValueError, match="progress"):
        native.classify_layout(lights, progress=3)


def test_read_mesh_file_takes_a_progress_callback(native, tmp_path):
    """Reading a mesh file reports "reading mesh file" and stops on False (CGAL's readers have no
    hook: tests/cpp/test_cancellation_calls.cpp cancels one while it reads)."""
    from light_transfer import meshes

    path = tmp_path / "box.obj"
    V, F = box((0, 0, 0), (1, 2, 3))
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in V)
                    + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F))
    seen = []
    read = meshes.read_mesh_file(path, progress=lambda f, s: seen.append((f, s)))
    assert np.array_equal(read.F, meshes.read_mesh_file(path).F)
    assert seen[0] == (0.0, "reading mesh file") and seen[-1] == (1.0, "reading mesh file")
    stopped = []
    with pytest.raises(api.Cancelled):
        meshes.read_mesh(path, progress=_stop_at_call(1, stopped))
    assert stopped == [(0.0, "reading mesh file")]


def test_process_exits_cleanly_after_abandoning_calls():
    """A cancel leaves the library call (here CGAL's Delaunay MST of 400k lights) running on its
    own thread; the interpreter may exit meanwhile (a CLI's Ctrl-C): exit code 0, no abort, no
    wait for the call."""
    script = textwrap.dedent("""
        import sys, time
        import numpy as np
        from light_transfer import api
        from light_transfer._native_loader import native
        n = native()
        lights = np.random.default_rng(1).random((400_000, 3))
        calls = []
        try:
            n.classify_layout(lights, progress=lambda f, s: calls.append(f) or len(calls) < 2)
        except api.Cancelled:
            print("cancelled", time.perf_counter(), flush=True)
            sys.exit(0)
        sys.exit(5)
    """)
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         cwd=ROOT, env={"PYTHONPATH": f"{ROOT / 'addon'}"}, timeout=120)
    ended = time.perf_counter()
    assert out.returncode == 0, (out.returncode, out.stderr)
    assert out.stdout.startswith("cancelled"), out.stdout
    assert "terminate" not in out.stderr and "Abort" not in out.stderr, out.stderr
    # perf_counter is CLOCK_MONOTONIC, shared by both processes: from the cancel to the exit.
    tail = ended - float(out.stdout.split()[1])
    assert tail < LATENCY + LOAD_MARGIN, f"the exit waited {tail:.2f} s for the abandoned call"
    assert ended - start < 60


def _wait_for_cpu(child, seconds):
    """Waits until the child process has used `seconds` of CPU (a point in its work whatever
    the machine's load) or has ended."""
    tick = os.sysconf("SC_CLK_TCK")
    while child.poll() is None:
        with open(f"/proc/{child.pid}/stat") as stat:
            fields = stat.read().rsplit(")", 1)[1].split()
        if (int(fields[11]) + int(fields[12])) / tick >= seconds:
            return
        time.sleep(0.02)


def test_ctrl_c_stops_the_command_line_while_cgal_reads_a_large_file(tmp_path):
    """The command line's cancel is Ctrl-C: while CGAL reads a 100 MB OBJ (several seconds) the
    reading now polls a callback on the main thread, so SIGINT ends the process within a second
    with one line and code 130 (before, the reading went on to its end)."""
    import signal

    big = tmp_path / "big.obj"
    big.write_bytes(b"v 0.123456 0.654321 0.111111\n" * 3_400_000 + b"f 1 2 3\n")
    other = tmp_path / "t.obj"
    other.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    child = subprocess.Popen(
        [sys.executable, "-m", "light_transfer", "transfer", "--example", str(big),
         "--lights", str(tmp_path / "none.json"), "--target", str(other),
         "--out", str(tmp_path / "out.json")],
        cwd=ROOT, env={"PYTHONPATH": f"{ROOT / 'addon'}"}, stderr=subprocess.PIPE, text=True)
    _wait_for_cpu(child, 1.5)  # imports done (0.5 CPU-s), CGAL well into the file (5 s)
    assert child.poll() is None, child.stderr.read()
    child.send_signal(signal.SIGINT)
    start = time.perf_counter()
    _, err = child.communicate(timeout=120)
    latency = time.perf_counter() - start
    assert child.returncode == 130, (child.returncode, err)
    assert err.strip().splitlines()[-1] == "light_transfer transfer: cancelled", err
    assert latency < LATENCY + LOAD_MARGIN, f"Ctrl-C took {latency:.2f} s"


def test_ctrl_c_stops_the_command_line_in_the_core(tmp_path):
    """Ctrl-C during the core's run (the SDF of a 102k-face target, many seconds): the command
    line runs the core on a worker thread and waits on the main thread, where Python raises the
    KeyboardInterrupt; the callback then says stop (before, nothing was passed and the run went
    on to its end)."""
    import signal

    V, F = uv_sphere(160)
    target = tmp_path / "ball.obj"
    target.write_text(obj_text(V, F))
    example = tmp_path / "cube.obj"
    BV, BF = box((0, 0, 0), (1, 1, 1))
    example.write_text(obj_text(BV, BF))
    lights = tmp_path / "lights.json"
    lights.write_text('{"lights": [{"position": [0.5, 0.5, 1.1]}]}')
    child = subprocess.Popen(
        [sys.executable, "-m", "light_transfer", "transfer", "--example", str(example),
         "--lights", str(lights), "--target", str(target), "--out", str(tmp_path / "o.json")],
        cwd=ROOT, env={"PYTHONPATH": f"{ROOT / 'addon'}"}, stderr=subprocess.PIPE, text=True)
    _wait_for_cpu(child, 2.0)  # imports and reading done, into the SDF (tens of CPU-s)
    assert child.poll() is None, child.stderr.read()
    child.send_signal(signal.SIGINT)
    start = time.perf_counter()
    _, err = child.communicate(timeout=300)
    latency = time.perf_counter() - start
    assert child.returncode == 130, (child.returncode, err)
    assert err.strip().splitlines()[-1] == "light_transfer transfer: cancelled", err
    assert latency < LATENCY + LOAD_MARGIN, f"Ctrl-C took {latency:.2f} s"


def test_interpreter_exits_cleanly_while_a_daemon_thread_runs_the_core():
    """A script that ends while a native call with a callback runs on a daemon thread (Blender
    quitting mid-run): the module's atexit hook makes the callback say stop and waits for the
    call, so the process exits with code 0 (before, the core's TBB worker was stopped inside the
    callback's GIL acquisition, or the thread when it took the GIL back: glibc's "exception not
    rethrown" or std::terminate, code 134)."""
    script = textwrap.dedent("""
        import os, sys, threading, time
        from shapes import box
        from light_transfer._native_loader import native
        from test_cancellation import uv_sphere
        V, F = uv_sphere(150)
        started = threading.Event()
        def run():
            try:
                native().segment_sdf(V, F, progress=lambda f, s: started.set() or True)
            except Exception as error:
                # os.write: the daemon thread may end while the interpreter finalizes stdout,
                # and print()'s buffered writer then aborts the process (Python's own check).
                os.write(1, (type(error).__name__ + "\\n").encode())
        threading.Thread(target=run, daemon=True).start()
        started.wait()
        time.sleep(0.3)
        print("exiting", time.perf_counter(), flush=True)
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT,
                         env={"PYTHONPATH": f"{ROOT / 'addon'}:{ROOT / 'tests/python'}"},
                         timeout=120)
    ended = time.perf_counter()
    assert out.returncode == 0, (out.returncode, out.stderr[-500:])
    lines = out.stdout.split()
    assert lines[0] == "exiting" and lines[-1] == "Cancelled", out.stdout
    assert ended - float(lines[1]) < LATENCY + LOAD_MARGIN + 1.0  # the import of numpy etc.
