"""Ctrl-C cancels a headless run (issue 9): headless.py as a subprocess (Debian's `blender -b`,
or the bpy module's Python) is sent SIGINT when its progress lines on stdout say it is reading
the scene, in the core, writing many lights or saving over its input scene.  Each time it ends
within LATENCY + LOAD_MARGIN seconds of the signal with code 130 and one line naming the stage,
the report says cancelled, and the files are as before: no OUT.blend (or the earlier one byte
for byte), the input scene unchanged, no temporary file left.  In this process: the handlers
are the run's only (Blender's own C handler is back afterwards), and a first signal leaves the
C default in place so that a second one kills."""

import filecmp
import io
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import threading
import time

import bmesh
import bpy
import pytest
from conftest import ROOT
from test_cancel_latency import _mesh, lit_cube_scene

LATENCY = 1.0  # issue 9
LOAD_MARGIN = 1.0  # the machine's 2 cores are shared by many jobs
SCRIPT = ROOT / "addon" / "light_transfer" / "headless.py"
READ_TARGETS = 3000  # objects with a modifier each: seconds of reading
WRITE_LIGHTS = 30000  # the synthetic core's lights: seconds of writing
COLLECTIONS = ["--example", "Example", "--targets", "Targets"]


def _headless_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("light_transfer_headless_cancel", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _base_scene():
    """An example cube lit by one light, an empty Targets collection."""
    scene, _example, targets = lit_cube_scene()
    return scene, targets


def _save(scene, path):
    bpy.context.view_layer.update()
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    """Scene files: "read" (many targets, each with a modifier: read one by one), "core" (one
    102k-triangle sphere: the core's segmentation takes many seconds), "write" (a few targets
    for the synthetic core's many lights)."""
    folder = tmp_path_factory.mktemp("cancel_scenes")
    files = {}
    scene, targets = _base_scene()
    ball = _mesh("Ball", lambda bm: bmesh.ops.create_uvsphere(
        bm, u_segments=12, v_segments=6, radius=1.0))
    for t in range(READ_TARGETS):
        obj = bpy.data.objects.new(f"Ball {t:04d}", ball)
        obj.location = (3.0 * (t % 60), 3.0 * (t // 60), 0.0)
        obj.modifiers.new("Triangulate", "TRIANGULATE")  # evaluated, so read one by one
        targets.objects.link(obj)
    files["read"] = _save(scene, folder / "read.blend")
    scene, targets = _base_scene()
    targets.objects.link(bpy.data.objects.new("Sphere", _mesh(
        "Sphere", lambda bm: bmesh.ops.create_uvsphere(bm, u_segments=320, v_segments=160,
                                                        radius=5.0))))
    files["core"] = _save(scene, folder / "core.blend")
    scene, targets = _base_scene()
    for t in range(6):
        obj = bpy.data.objects.new(f"Box {t}", _mesh(
            f"Box {t}", lambda bm: bmesh.ops.create_cube(bm, size=2.0)))
        obj.location = (4.0 * t, 0.0, 0.0)
        targets.objects.link(obj)
    files["write"] = _save(scene, folder / "write.blend")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return files


# Run by the subprocess in place of headless.py when the core is to be the synthetic one:
# WRITE_LIGHTS lights over the targets at once, so that the run writes many lights.
SYNTHETIC_WRAPPER = """
import runpy, sys
sys.path.insert(0, {addon!r})
import bpy
import numpy as np
import light_transfer
if not hasattr(bpy.types.Scene, "light_transfer"):
    light_transfer.register()
from light_transfer import api
from light_transfer.blender import operators

def synthetic(parts, lights, targets, options, progress):
    n = {count}
    rng = np.random.default_rng(3)
    target = np.sort(rng.integers(0, len(targets), n))
    centres = np.array([np.asarray(t.vertices).mean(axis=0) for t in targets])
    positions = centres[target] + rng.random((n, 3))
    progress(1.0, "done")
    return api.TransferResult(
        api.Lights(positions, np.tile([1.0, 0.8, 0.5], (n, 1)), np.full(n, 10.0),
                   np.full(n, 0.05)),
        target, np.zeros(n, np.int64), ["mst"] * n, {{}})

operators.TRANSFER = synthetic
sys.argv = [{script!r}, "--"] + sys.argv[sys.argv.index("--") + 1:]
runpy.run_path({script!r}, run_name="__main__")
"""


def _command(script):
    blender = bpy.app.binary_path
    if blender and pathlib.Path(blender).name.lower().startswith("blender"):
        return [blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
                str(script), "--"]
    return [sys.executable, str(script), "--"]  # the bpy module: its Python imports bpy


class Run:
    """headless.py in a subprocess; its stdout and stderr lines collected as they come."""

    def __init__(self, args, script=SCRIPT):
        self.lines, self.errors = [], []
        self.times = {}  # a line's text before any ";" -> when it came
        self.signalled = None
        self._changed = threading.Condition()
        self.child = subprocess.Popen([*_command(script), *args], stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True, bufsize=1)
        self._readers = [threading.Thread(target=self._read, args=(stream, into), daemon=True)
                         for stream, into in ((self.child.stdout, self.lines),
                                              (self.child.stderr, self.errors))]
        for reader in self._readers:
            reader.start()

    def _read(self, stream, into):
        for line in stream:
            with self._changed:
                into.append(line.rstrip("\n"))
                self.times[line.split(";")[0].strip()] = time.perf_counter()
                self._changed.notify_all()
        with self._changed:
            self._changed.notify_all()

    def wait_for(self, predicate, timeout=300):
        """The first stdout progress line for which predicate(stage) holds (the process is
        then still running), as (index, line)."""
        end = time.monotonic() + timeout
        with self._changed:
            seen = 0
            while True:
                for index in range(seen, len(self.lines)):
                    line = self.lines[index]
                    if line.startswith("light_transfer:") and "%" in line and predicate(line):
                        return index, line
                seen = len(self.lines)
                assert self.child.poll() is None, ("ended first", self.lines[-20:],
                                                   self.errors[-20:])
                assert time.monotonic() < end, ("timed out", self.lines[-20:])
                self._changed.wait(0.1)

    def interrupt(self, signum=signal.SIGINT):
        """Sends the signal; returns (exit code, seconds from the signal to the exit)."""
        start = self.signalled = time.perf_counter()
        self.child.send_signal(signum)
        code = self.child.wait(timeout=120)
        latency = time.perf_counter() - start
        for reader in self._readers:
            reader.join(10)
        return code, latency


def _stage(text):
    return lambda line: line.split("%")[0].rsplit(None, 1)[0].endswith(text)


def _check_cancelled(run, code, latency, stage, report, call=0.0):
    """call: the longest that a Blender call the signal came in may still run (saving)."""
    cancel = [line for line in run.errors if line.startswith("light_transfer: cancelled")]
    assert code == 130, (code, run.errors[-10:])
    assert cancel == [f"light_transfer: cancelled while {stage}; nothing was saved"], run.errors
    assert sum("cancelling" in line for line in run.errors) == 1, run.errors
    assert "Traceback" not in "\n".join(run.errors), run.errors
    data = json.loads(report.read_text())
    assert data["cancelled"] is True and data["ok"] is False and data["stage"] == stage, data
    cancelled = run.times[cancel[0].split(";")[0]] - run.signalled
    print(f"\nCtrl-C while {stage}: the cancel's line after {cancelled:.2f} s, exit {code} "
          f"after {latency:.2f} s")
    assert latency < LATENCY + LOAD_MARGIN + call, f"Ctrl-C while {stage} took {latency:.2f} s"


def _copy(path, folder):
    folder.mkdir()
    return pathlib.Path(shutil.copy2(path, folder / path.name))


def test_ctrl_c_while_reading_the_scene(scenes, tmp_path):
    scene = _copy(scenes["read"], tmp_path / "in")
    out, report = tmp_path / "out.blend", tmp_path / "report.json"
    run = Run([*COLLECTIONS, "--open", str(scene), "--save", str(out), "--report", str(report),
               "--method", "mst"])
    run.wait_for(_stage("reading the scene"))
    code, latency = run.interrupt()
    _check_cancelled(run, code, latency, "reading the scene", report)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "report.json"]
    assert filecmp.cmp(scene, scenes["read"], shallow=False)


def test_ctrl_c_in_the_core(scenes, tmp_path):
    scene = _copy(scenes["core"], tmp_path / "in")
    out, report = tmp_path / "out.blend", tmp_path / "report.json"
    out.write_bytes(b"an earlier OUT.blend")
    run = Run([*COLLECTIONS, "--open", str(scene), "--save", str(out), "--report", str(report)])
    blender_side = ("opening the file", "reading the scene", "writing lights", "saving the file")
    _, line = run.wait_for(lambda line: not any(stage in line for stage in blender_side))
    code, latency = run.interrupt()
    stopped = json.loads(report.read_text())["stage"] if report.exists() else None
    assert stopped not in blender_side, (stopped, line)  # one of the core's
    _check_cancelled(run, code, latency, stopped, report)
    assert out.read_bytes() == b"an earlier OUT.blend"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "out.blend", "report.json"]


def _wrapper(tmp_path):
    wrapper = tmp_path / "synthetic_headless.py"
    wrapper.write_text(SYNTHETIC_WRAPPER.format(addon=str(ROOT / "addon"), script=str(SCRIPT),
                                                count=WRITE_LIGHTS))
    return wrapper


def test_ctrl_c_while_writing_many_lights(scenes, tmp_path):
    wrapper = _wrapper(tmp_path)
    scene = _copy(scenes["write"], tmp_path / "in")
    out, report = tmp_path / "out.blend", tmp_path / "report.json"
    shutil.copy2(scene, out)  # an earlier OUT.blend, kept byte for byte
    run = Run([*COLLECTIONS, "--open", str(scene), "--save", str(out), "--report", str(report)],
              wrapper)
    run.wait_for(_stage("writing lights"))
    # A third of the lights placed (writing takes 3 s here): undoing them took 12.7 s in
    # Blender 3.4.1, which the script, quitting next, no longer does.
    time.sleep(1.0)
    code, latency = run.interrupt()
    _check_cancelled(run, code, latency, "writing lights", report)
    assert filecmp.cmp(out, scenes["write"], shallow=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "in", "out.blend", "report.json", wrapper.name]


def test_ctrl_c_while_saving_over_the_input_scene(scenes, tmp_path):
    # --save onto the scene it opened: Blender's save is one call; the file written beside is
    # dropped, the scene file is as it was and no backup (scene.blend1) is made.
    wrapper = _wrapper(tmp_path)
    scene = _copy(scenes["write"], tmp_path / "in")
    report = tmp_path / "report.json"
    run = Run([*COLLECTIONS, "--open", str(scene), "--save", str(scene), "--report",
               str(report)], wrapper)
    run.wait_for(_stage("saving the file"))
    code, latency = run.interrupt()
    # Saving 30k lights: 0.23 s in Blender 3.4.1, 0.95 s in bpy 5.0 (load 13), all of it
    # before the cancel can take effect.
    _check_cancelled(run, code, latency, "saving the file", report, call=1.0)
    assert filecmp.cmp(scene, scenes["write"], shallow=False)
    assert sorted(p.name for p in scene.parent.iterdir()) == [scene.name]


def test_a_finished_save_keeps_blenders_backup(scenes, tmp_path):
    # The save goes to a temporary file moved into place: the file it replaces becomes
    # OUT.blend1 as with Blender's own save (Save Versions 1, the factory setting).
    scene = _copy(scenes["write"], tmp_path / "in")
    out = tmp_path / "out.blend"
    out.write_bytes(b"an earlier OUT.blend")
    run = Run([*COLLECTIONS, "--open", str(scene), "--save", str(out), "--method", "mst",
               "--quiet"])
    assert run.child.wait(timeout=300) == 0, run.errors[-10:]
    for reader in run._readers:
        reader.join(10)
    assert (tmp_path / "out.blend1").read_bytes() == b"an earlier OUT.blend"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "out.blend", "out.blend1"]
    bpy.ops.wm.open_mainfile(filepath=str(out))
    assert any(o.get("light_transfer_run") for o in bpy.data.objects)


def _c_handler(libc_signal, signum):
    """The C-level handler of signum (read by swapping it with "ignore" and back)."""
    old = libc_signal(signum, int(signal.SIG_IGN))
    libc_signal(signum, old)
    return old


def test_signal_handlers_are_the_runs_only():
    headless = _headless_module()
    libc_signal = headless._libc_signal()
    assert libc_signal is not None
    signals = headless.CancelOnSignal.SIGNALS

    def handlers():
        return {s: (signal.getsignal(s), _c_handler(libc_signal, s)) for s in signals}

    before = handlers()
    stream = io.StringIO()
    with headless.CancelOnSignal(stream=stream) as cancel:
        assert signal.getsignal(signal.SIGINT) != before[signal.SIGINT][0]
        assert not cancel.requested()
        os.kill(os.getpid(), signal.SIGINT)
        end = time.monotonic() + 5
        while not cancel.requested() and time.monotonic() < end:
            time.sleep(0.01)
        assert cancel.requested() and cancel.exit_code == 130
        # A second signal would now kill the process: the C default for both.
        assert all(_c_handler(libc_signal, s) is None for s in signals)
        with pytest.raises(headless.Cancelled, match="writing lights"):
            cancel.check("writing lights")
    assert stream.getvalue() == "light_transfer: SIGINT: cancelling...; Ctrl-C again to kill " \
                                "Blender\n"
    after = handlers()
    # Blender's own C handler (or Python's KeyboardInterrupt) is back; Python's entry for a C
    # handler it did not install reads SIG_DFL once set (no public call makes it None again).
    assert {s: c for s, (_, c) in after.items()} == {s: c for s, (_, c) in before.items()}
    for s, (python_handler, _) in before.items():
        assert after[s][0] == (signal.SIG_DFL if python_handler is None else python_handler)


class _FakeBpy:
    """bpy for headless._save: its save writes the file, then calls during() (a signal that
    comes during Blender's call)."""

    def __init__(self, during=None):
        filepaths = type("Filepaths", (), {"save_version": 1})
        self.context = type("Context", (), {"preferences": type("Preferences", (), {
            "filepaths": filepaths})})

        def save_as_mainfile(filepath, copy):
            pathlib.Path(filepath).write_bytes(b"the new scene")
            if during is not None:
                during()

        self.ops = type("Ops", (), {"wm": type("Wm", (), {
            "save_as_mainfile": staticmethod(save_as_mainfile)})})


def test_a_cancel_during_the_save_call_keeps_the_earlier_file(tmp_path):
    headless = _headless_module()
    out = tmp_path / "out.blend"
    out.write_bytes(b"the earlier scene")
    cancel = headless.CancelOnSignal(stream=io.StringIO())
    with pytest.raises(headless.Cancelled, match="saving the file"):
        headless._save(_FakeBpy(lambda: cancel.request(signal.SIGINT)), str(out), None, cancel)
    assert out.read_bytes() == b"the earlier scene"
    assert [p.name for p in tmp_path.iterdir()] == ["out.blend"]
    # Without a cancel the file goes into place and the earlier one becomes the backup.
    headless._save(_FakeBpy(), str(out), None, headless.CancelOnSignal())
    assert out.read_bytes() == b"the new scene"
    assert (tmp_path / "out.blend1").read_bytes() == b"the earlier scene"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.blend", "out.blend1"]
