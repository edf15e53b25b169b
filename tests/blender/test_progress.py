"""Progress everywhere, never freezing: the modal run (operators.ModalRun, what every timer event
of the interface's Transfer Lights calls) reads the scene and writes the lights in short steps,
its progress covers reading, the core and writing, and a cancel at any reading or writing step
stops at once and leaves the scene exactly as it was."""

import random
import time

import bpy
import numpy as np
from helpers import generated_lights, snapshot
from light_transfer import api
from light_transfer.blender import operators, properties, scene_io


class QuickRun(operators.ModalRun):
    STEP_SECONDS = 0.02  # a small budget, so that a few thousand objects take many steps


def _values(settings):
    return {name: properties.option_value(settings, name) for name in properties.OPTION_NAMES}


def _run(scene, targets=None, cls=QuickRun):
    settings = scene.light_transfer
    if targets is None:
        targets = scene_io.target_candidates(bpy.context, "COLLECTION",
                                             settings.target_collection, settings.example)
    return cls(bpy.context, settings.example, targets, _values(settings))


def _steps(run, until=None):
    """Steps run as the timer events would; yields (state, phase before, CPU seconds of the
    step on this thread)."""
    while True:
        phase = run.phase
        start = time.thread_time()
        state = run.step(bpy.context)
        yield state, phase, time.thread_time() - start
        if state != "running" or (until and until(run)):
            return
        if run.phase == "core":
            time.sleep(0.01)  # the worker thread runs between timer events


def _many_buildings(scene, count):
    source = bpy.data.objects["Building 1"]
    made = []
    for k in range(count):
        copy = source.copy()
        copy.data = source.data.copy()  # distinct meshes: each is read on its own
        copy.location.x += 30.0 * (1 + k % 50)
        copy.location.y += 30.0 * (1 + k // 50)
        scene.collection.objects.link(copy)
        made.append(copy)
    bpy.context.view_layer.update()
    return made


def test_reading_thousands_of_objects_is_split_into_short_steps(open_sample):
    scene = open_sample("street")
    targets = _many_buildings(scene, 2000)
    run = _run(scene, targets)
    reading = []
    for state, phase, seconds in _steps(run, until=lambda r: r.phase != "reading"):
        assert state == "running"
        if phase == "reading":
            reading.append(seconds)
            assert 0.0 <= run.fraction <= operators.STAGE_SHARES["reading"]
    run.cancel()
    run.thread.join()
    assert len(run.job.inputs.targets) == 2000
    total = sum(reading)
    print(f"\nreading 2000 objects: {len(reading)} steps, {total:.2f} s CPU, "
          f"longest {max(reading):.3f} s")
    # Each step stops once past its budget; one object more is the most it can overrun.
    assert max(reading) < 0.25, f"a reading step took {max(reading):.2f} s"
    assert len(reading) >= max(3, int(total / 0.1)), (len(reading), total)


def _synthetic(objects, count, seed=0):
    rng = np.random.default_rng(seed)
    target = np.sort(rng.integers(0, len(objects), count))
    positions = np.array([objects[t].location[:] for t in target]) + rng.random((count, 3))
    colors = np.tile([1.0, 0.8, 0.5], (count, 1))
    lights = api.Lights(positions, colors, np.full(count, 10.0), np.full(count, 0.05))
    result = api.TransferResult(lights, target, np.zeros(count, np.int64), ["mst"] * count, {})
    inputs = scene_io.Inputs([], [], lights, [], list(objects), {}, {}, ["Example"])
    return inputs, result


def test_writing_thousands_of_lights_is_split_into_short_steps(empty_scene):
    objects = []
    for t in range(30):
        obj = bpy.data.objects.new(f"Tower {t:02d}", None)
        obj.location = (3.0 * t, 0.0, 0.0)
        empty_scene.collection.objects.link(obj)
        objects.append(obj)
    inputs, result = _synthetic(objects, 6000)
    writer = scene_io.LightWriter(empty_scene, inputs, result, "run-1")
    steps = []
    while True:
        start = time.thread_time()
        done = writer.step(QuickRun.STEP_SECONDS)
        steps.append(time.thread_time() - start)
        if done:
            break
        assert 0 < writer.fraction < 1
    writer.commit()
    assert len(generated_lights()) == 6000
    total = sum(steps)
    print(f"\nwriting 6000 lights: {len(steps)} steps, {total:.2f} s CPU, "
          f"longest {max(steps):.3f} s")
    assert max(steps) < 0.25, f"a writing step took {max(steps):.2f} s"
    assert len(steps) >= max(3, int(total / 0.1)), (len(steps), total)


def test_modal_run_gives_the_operators_lights_with_progress_over_every_stage(open_sample):
    scene = open_sample("street")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    expected = sorted((o.name, tuple(round(x, 4) for x in o.matrix_world.translation))
                      for o in generated_lights())
    scene_io.clear_all()
    run = _run(scene)
    fractions, phases = [], []
    for state, phase, _ in _steps(run):  # noqa: B007 - the last state is checked
        fractions.append(run.fraction)
        phases.append(phase)
    assert state == "finished" and run.job.error is None
    run.writer.commit()
    bpy.context.view_layer.update()
    got = sorted((o.name, tuple(round(x, 4) for x in o.matrix_world.translation))
                 for o in generated_lights())
    assert got == expected
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    assert {"reading", "core", "writing"} <= set(phases)


def test_cancel_at_random_reading_and_writing_steps_restores_the_scene(open_sample, monkeypatch):
    monkeypatch.setattr(scene_io.LightWriter, "CHECK_EVERY", 16)  # many writing steps
    scene = open_sample("street")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    scene.light_transfer.insertion_factor = 1.5  # a re-run that changes and adds lights
    before = snapshot()

    class TinySteps(QuickRun):
        STEP_SECONDS = 0.0  # one object or CHECK_EVERY lights per step

    counts = {"reading": 0, "writing": 0}
    run = _run(scene, cls=TinySteps)
    for state, phase, _ in _steps(run):
        if phase in counts and state == "running":
            counts[phase] += 1
    run.writer.rollback()  # placed, never committed
    assert snapshot() == before
    assert counts["reading"] >= 3 and counts["writing"] >= 2, counts
    rng = random.Random(7)
    picks = [("reading", rng.randrange(counts["reading"])) for _ in range(3)]
    picks += [("writing", rng.randrange(counts["writing"])) for _ in range(4)]
    for phase, index in picks:
        run = _run(scene, cls=TinySteps)
        seen = 0
        for state, stepped, _ in _steps(run):
            assert state == "running", (phase, index, state)
            if stepped == phase:
                if seen == index:
                    break
                seen += 1
        run.cancel()
        latency = 0.0
        for _ in range(1000):  # a write is undone over steps, nothing placed after the cancel
            start = time.perf_counter()
            state = run.step(bpy.context)
            latency = max(latency, time.perf_counter() - start)
            if state != "running":
                break
            assert run.phase == "undoing", (phase, index, run.phase)
        assert state == "cancelled", (phase, index, state)
        if run.thread is not None:
            run.thread.join()
        assert latency <= 1.0, f"cancel at {phase} step {index} took {latency:.2f} s"
        assert snapshot() == before, f"cancel at {phase} step {index} changed the scene"
        assert not [o for o in bpy.data.objects if o.name.endswith(".001")]


def test_headless_heartbeat_prints_inside_blenders_own_long_calls(empty_scene, tmp_path):
    # Issue 8 item 5: the view-layer update of many new lights and saving the file are single
    # Blender calls that report nothing; Blender releases the GIL inside them, so the headless
    # script's heartbeat thread still prints.  Counts lines printed during each call.
    import importlib.util
    import io

    from conftest import ROOT

    spec = importlib.util.spec_from_file_location(
        "light_transfer_headless_beat", ROOT / "addon" / "light_transfer" / "headless.py")
    headless = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(headless)
    data = bpy.data.lights.new("Beat", "POINT")
    for k in range(6000):
        obj = bpy.data.objects.new(f"Beat {k:04d}", data)
        obj.location = (k % 80, k // 80, 0.0)
        empty_scene.collection.objects.link(obj)
    stream = io.StringIO()
    printer = headless.ProgressPrinter(every=0.002, stream=stream)
    counts = {}
    with printer.running():
        for stage, call in (
                ("updating the view layer", lambda: bpy.context.view_layer.update()),
                ("saving the file", lambda: bpy.ops.wm.save_as_mainfile(
                    filepath=str(tmp_path / "beat.blend"), copy=True))):
            printer(0.0, stage)
            before = printer.heartbeats
            call()
            counts[stage] = printer.heartbeats - before
    print(f"\nheartbeats inside Blender's calls: {counts}")
    # 6,000 new objects take well over 10 ms to update and to save, each a stretch of at least
    # 5 heartbeat intervals even on an idle machine.
    assert all(count >= 2 for count in counts.values()), counts
    assert all(line.startswith("light_transfer:") for line in stream.getvalue().splitlines())
