"""Cancel latency of Blender reading and writing, through the modal operator (the operator's own
modal() fed timer and Esc events, as in test_atomic.Modal): Esc at random moments while the
scene is read (hundreds of objects, many steps) and while thousands of lights are written
(chunked steps) stops the work at the next event: no object is read and no light is placed
after the Esc; the run ends CANCELLED, the full listing of the scene is as before, and the
events that carry out the cancel (the rollback over several events) take well under a second each
here; while the lights are undone nothing more is placed and each event removes some.

The core is replaced by a synthetic result (operators.TRANSFER), so that the written lights
are many and known; the core's own cancel latency is tests/python/test_cancellation.py's."""

import itertools
import random
import time

import bmesh
import bpy
import numpy as np
import pytest
from helpers import generated_lights, listing_difference, scene_listing
from light_transfer import api
from light_transfer.blender import operators, scene_io
from test_atomic import Modal

TARGETS = 24
LIGHTS = 1500  # rolling back 2880 took 0.30 s in Blender 3.4, 0.84 s in bpy 4.5 (load 13)
LATENCY_BOUND = 1.0  # seconds of the cancelling event (wall)


def _mesh(name, build):
    """A mesh datablock made with bmesh: a bpy.ops primitive re-evaluates every target already
    in the scene on each call (70 of this test's 72 s were that)."""
    bm = bmesh.new()
    build(bm)
    mesh = bpy.data.meshes.new(name)
    bm.to_mesh(mesh)
    bm.free()
    return mesh


def lit_cube_scene():
    """A factory-empty scene with an Example collection (a cube lit by one light) and an empty
    Targets collection; returns (scene, example, targets)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    example = bpy.data.collections.new("Example")
    targets = bpy.data.collections.new("Targets")
    scene.collection.children.link(example)
    scene.collection.children.link(targets)
    example.objects.link(bpy.data.objects.new(
        "Cube", _mesh("Cube", lambda bm: bmesh.ops.create_cube(bm, size=2.0))))
    lamp = bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", "POINT"))
    lamp.location = (1.1, 0.3, 0.2)
    example.objects.link(lamp)
    return scene, example, targets


def _scene():
    """An example cube lit by one light and TARGETS distinct meshes with a modifier to read."""
    scene, example, targets = lit_cube_scene()
    for t in range(TARGETS):
        name = f"Ball {t:02d}"
        obj = bpy.data.objects.new(name, _mesh(name, lambda bm: bmesh.ops.create_uvsphere(
            bm, u_segments=48, v_segments=24, radius=1.0)))
        obj.location = (4.0 * t, 5.0, 0.0)
        targets.objects.link(obj)
        # Evaluated on reading; a subdivision surface would cost 0.15 s per target per scene.
        obj.modifiers.new("Triangulate", "TRIANGULATE")
    settings = scene.light_transfer
    settings.example, settings.target_collection = example, targets
    settings.target_source = "COLLECTION"
    bpy.context.view_layer.update()
    return scene


def _synthetic_transfer(parts, lights, targets, options, progress):
    """What Job.run calls instead of the core: LIGHTS lights spread over the targets."""
    rng = np.random.default_rng(3)
    target = np.sort(rng.integers(0, len(targets), LIGHTS))
    centres = np.array([np.asarray(targets[t].vertices).mean(axis=0) for t in range(len(targets))])
    positions = centres[target] + rng.random((LIGHTS, 3))
    colors = np.tile([1.0, 0.8, 0.5], (LIGHTS, 1))
    progress(1.0, "done")
    return api.TransferResult(api.Lights(positions, colors, np.full(LIGHTS, 10.0),
                                         np.full(LIGHTS, 0.05)),
                              target, np.zeros(LIGHTS, np.int64), ["mst"] * LIGHTS, {})


@pytest.fixture
def chunked(monkeypatch):
    """Steps of a fixed size (reading: one object; writing: 64 lights), so that a run has many
    steps to cancel in whatever the machine's speed; the synthetic core."""
    monkeypatch.setattr(operators.ModalRun, "STEP_SECONDS", 0.0)
    monkeypatch.setattr(scene_io.LightWriter, "CHECK_EVERY", 64)
    # The undo in chunks over the events in every Blender (the default only in 3.x).
    monkeypatch.setattr(scene_io.LightWriter, "UNDO_IN_CHUNKS", True)
    monkeypatch.setattr(operators, "TRANSFER", _synthetic_transfer)


def _until(run, phase, share):
    """Ticks until `share` of the phase's work is done (objects read, lights placed)."""
    context = bpy.context
    while True:
        kind, done = _work(run)
        total = (run._run.reader.total if kind == "reading" and run._run.reader is not None
                 else LIGHTS)
        if kind == phase and run._run.phase == phase and done >= share * total and (
                phase == "reading" or run._run.writer is not None):
            return
        assert run.tick(context) == {"RUNNING_MODAL"}, (phase, share, _work(run))
        run.wait(0.01)


def _work(run):
    modal = run._run
    if modal.reader is not None:
        return ("reading", modal.reader.done)
    return ("writing", modal.writer.done if modal.writer is not None else 0)


def test_cancel_at_random_reading_and_writing_moments(chunked):
    _scene()
    # A whole run first: how many steps each phase takes (and that it writes every light).
    run = Modal(bpy.context)
    steps = {"reading": 0, "core": 0, "writing": 0}
    while True:
        phase = run._run.phase
        result = run.tick(bpy.context)
        steps[phase] += 1
        if result != {"RUNNING_MODAL"}:
            break
        run.wait(0.01)
    reading, writing = steps["reading"], steps["writing"]
    assert result == {"FINISHED"} and len(generated_lights()) == LIGHTS
    assert reading >= 5 and writing >= 5, (reading, writing)
    rng = random.Random(11)
    picks = [("reading", rng.uniform(0.0, 0.95)) for _ in range(4)]
    picks += [("writing", rng.uniform(0.01, 0.9)) for _ in range(4)]
    picks += [("writing", 0.95)]  # nearly every light placed, nothing committed
    latencies = []
    for phase, share in picks:
        _scene()
        before = scene_listing()
        run = Modal(bpy.context)
        _until(run, phase, share)
        work = _work(run)
        assert work[0] == phase and (phase == "reading" or work[1] > 0), work
        assert run.tick(bpy.context, "ESC") == {"RUNNING_MODAL"}  # Esc: no work in this event
        assert _work(run) == work
        # The next timer events carry the cancel out: the writing stops at once, and the lights
        # written so far are removed over as many events as it takes (chunks of about
        # LightWriter.UNDO_SECONDS), the bar emptying back, until the run ends CANCELLED.
        placed, alive, bar, events, undone = work[1], len(generated_lights()), \
            run._run.fraction, 0, 0
        removed = []  # lights removed per event
        while True:
            start = time.perf_counter()
            result = run.tick(bpy.context)
            latencies.append((phase, round(share, 2), work[1], time.perf_counter() - start))
            events += 1
            if result != {"RUNNING_MODAL"}:
                break
            assert run._run.phase == "undoing" and run._run.writer.done == placed
            now = len(generated_lights())
            assert now <= alive and run._run.writer.undone > undone, (now, alive, undone)
            removed.append(alive - now)
            assert run._run.fraction <= bar + 1e-9
            alive, bar, undone = now, run._run.fraction, run._run.writer.undone
            assert events < 200, "the undo never ends"
        assert result == {"CANCELLED"}, (phase, share, result)
        assert "cancelled" in run.reports[-1][1]
        if phase == "writing":  # the work of an event is bounded: a chunk at most 4x the last
            removed.append(alive)
            assert removed[0] <= scene_io.LightWriter.UNDO_FIRST_CHUNK, removed
            assert all(b <= 4 * max(a, 8) for a, b in itertools.pairwise(removed)), removed
            assert len(removed) >= 2 and sum(removed) == placed, (removed, placed)
        assert operators.RUNNING == []
        after = scene_listing()
        assert after == before, f"{phase} at {share}: " + listing_difference(before, after)
    print("\ncancel latency (phase, share done, objects read or lights placed, seconds):",
          [(p, s, w, round(t, 3)) for p, s, w, t in latencies])
    worst = max(latencies, key=lambda x: x[3])
    assert worst[3] < LATENCY_BOUND, f"cancel took {worst[3]:.2f} s at {worst[:3]}"


def test_undo_during_the_undo_of_a_cancelled_write_finishes_it_first(chunked):
    """An undo (or a file load) while a cancelled write is being undone over the events: the
    handler finishes that undo at once (one batch), then Blender's undo restores the scene."""
    _scene()
    bpy.ops.ed.undo_push(message="before the run")
    before = scene_listing()
    run = Modal(bpy.context)
    _until(run, "writing", 0.5)
    assert run.tick(bpy.context, "ESC") == {"RUNNING_MODAL"}
    assert run.tick(bpy.context) == {"RUNNING_MODAL"}  # one chunk undone, most lights left
    assert run._run.phase == "undoing" and len(generated_lights()) > LIGHTS // 4
    bpy.ops.ed.undo_push(message="a user's edit during the run")
    bpy.ops.ed.undo()
    assert operators.RUNNING == []
    assert run.tick(bpy.context) == {"CANCELLED"}
    after = scene_listing()
    assert after == before, listing_difference(before, after)


def _progressing_core(parts, lights, targets, options, progress):
    """A core that reports often and stops when progress says so, as the real one does."""
    for k in range(1000):
        if not progress(k / 1000, "synthesis"):
            raise api.Cancelled("cancelled")
    return _synthetic_transfer(parts, lights, targets, options, progress)


@pytest.mark.parametrize(("stage", "calls"), [("reading the scene", 5), ("synthesis", 3),
                                              ("writing lights", 4), ("done", 1)])
def test_cancel_requested_stops_the_synchronous_run_at_once(chunked, monkeypatch, stage, calls):
    """operators.CANCEL_REQUESTED (headless.py's Ctrl-C) stops the synchronous run (execute) at
    the first look after it turns true: after the object being read, at the core's progress
    call, after the writing step, or (the core finished as it came: "done") before writing;
    what was written is undone and the run is reported as a cancel."""
    monkeypatch.setattr(operators, "TRANSFER", _progressing_core)
    monkeypatch.setattr(operators, "SYNC_STEP_SECONDS", 0.0)  # CHECK_EVERY lights a step
    _scene()
    before = scene_listing()
    told = []
    monkeypatch.setattr(operators, "PROGRESS_LISTENERS", [lambda f, s: told.append(s)])
    monkeypatch.setattr(operators, "CANCEL_REQUESTED", lambda: told.count(stage) >= calls)
    assert bpy.ops.light_transfer.transfer() == {"CANCELLED"}
    assert told.count(stage) == calls, told[-5:]  # no more work of the stage after the cancel
    assert operators.LAST_REPORT["cancelled"] is True
    assert operators.LAST_REPORT["error"] == "cancelled" + operators.UNCHANGED
    assert not bpy.context.window_manager.light_transfer_last.ok
    after = scene_listing()
    assert after == before, f"{stage}: " + listing_difference(before, after)
    monkeypatch.setattr(operators, "CANCEL_REQUESTED", lambda: False)
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    assert len(generated_lights()) == LIGHTS
