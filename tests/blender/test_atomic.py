"""Atomic scene changes: an exception injected at every stage of a run (reading the scene, every
stage the core reports, writing the lights in each output mode, the commit, Last Run) and a
cancel at every stage leave a full listing of the file's data (helpers.scene_listing) as it was;
the failure is reported in one sentence, never a traceback.  Undo after a run restores the
listing and Last Run."""

import bpy
import pytest
from helpers import generated_lights, listing_difference, scene_listing
from light_transfer.blender import operators, output_modes, properties, scene_io

# Stages the core reports on the bridge (MST) and the street (pattern synthesis: its box
# buildings take the facade lattice, not quilting), by prefix.
CORE_STAGES = {
    "bridge": ("segmentation", "assigning example lights to parts", "describing parts",
               "preparing example parts", "voxelize", "voxelize: distance field",
               "voxelize: closest points", "mst transfer", "transferring lights",
               "transferred target", "done"),
    "street": ("synthesis: parameterisation", "synthesis: light texture",
               "synthesis: facades"),
}


class Injected(RuntimeError):
    """The exception the tests inject (a RuntimeError: not one the add-on expects)."""


@pytest.fixture(scope="module")
def prepared(tmp_path_factory, addon):
    """Saved files per (sample, output mode): the sample after one run in that mode, plus things
    a run must not touch (a user light parented to a target, custom properties, a node group,
    a selection and an active object)."""
    folder = tmp_path_factory.mktemp("atomic")
    files = {}

    def _get(sample, mode="POINT_LIGHTS"):
        key = (sample, mode)
        if key not in files:
            bpy.ops.wm.open_mainfile(filepath=str(operators_root() / f"{sample}.blend"))
            scene = bpy.context.scene
            scene.light_transfer.output = mode
            assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
            target = min((o for o in scene.light_transfer.target_collection.all_objects
                          if o.type == "MESH"), key=lambda o: o.name)
            data = bpy.data.lights.new("User Lamp", type="POINT")
            data["note"] = "mine"
            user = bpy.data.objects.new("User Lamp", data)
            scene.collection.objects.link(user)
            user.parent = target
            user["weight"] = [1.0, 2.0]
            target["owner"] = {"name": "me", "level": 3}
            group = bpy.data.node_groups.new("User Group", "ShaderNodeTree")
            group.nodes.new("ShaderNodeMath")
            group.use_fake_user = True
            scene["studio"] = "night"
            for obj in bpy.context.view_layer.objects:
                obj.select_set(obj == user)
            bpy.context.view_layer.objects.active = target
            path = folder / f"{sample}-{mode}.blend"
            bpy.ops.wm.save_as_mainfile(filepath=str(path))
            files[key] = path
        bpy.ops.wm.open_mainfile(filepath=str(files[key]))
        return bpy.context.scene

    return _get


def operators_root():
    from conftest import SAMPLES

    return SAMPLES


def assert_one_sentence(message):
    assert "Traceback" not in message and "\n" not in message.strip(), message
    assert message.startswith("Light Transfer: "), message
    assert len(message) < 400, message


def run_failing(kind):
    """Runs Transfer Lights as a script does; returns the report it failed with."""
    if kind == "cancel":
        assert bpy.ops.light_transfer.transfer() == {"CANCELLED"}
        message = "Light Transfer: " + bpy.context.window_manager.light_transfer_last.message
        assert "cancelled" in message
    else:
        with pytest.raises(RuntimeError) as raised:
            bpy.ops.light_transfer.transfer()
        message = str(raised.value).removeprefix("Error: ").strip()
    assert_one_sentence(message)
    last = bpy.context.window_manager.light_transfer_last
    assert last.valid and not last.ok and not last.running
    return message


def assert_unchanged(before):
    after = scene_listing()
    assert after == before, listing_difference(before, after)


class Counter:
    """Counts calls and acts on the n-th (1-based)."""

    def __init__(self, n):
        self.n, self.calls, self.fired = n, 0, False

    def hit(self):
        self.calls += 1
        if self.calls == self.n:
            self.fired = True
            return True
        return False


def stage_cases():
    return [(sample, stage, kind) for sample, stages in CORE_STAGES.items() for stage in stages
            for kind in ("raise", "cancel")]


@pytest.mark.parametrize("sample, stage, kind", stage_cases())
def test_failure_in_a_core_stage_changes_nothing(prepared, monkeypatch, sample, stage, kind):
    """The core's progress callback raises, or returns False, at the first report of a stage."""
    prepared(sample)
    before = scene_listing()
    fired = []

    def progress(self, fraction, stage_now):
        if stage_now.startswith(stage) and not fired:
            fired.append(stage_now)
            if kind == "raise":
                raise Injected(f"injected at {stage_now}")
            self.cancel = True
        return original(self, fraction, stage_now)

    original = operators.Job._progress
    monkeypatch.setattr(operators.Job, "_progress", progress)
    message = run_failing(kind)
    assert fired, f"the core never reported '{stage}'"
    if kind == "raise":
        assert "injected at" in message
    assert_unchanged(before)


def test_cancel_after_every_target_is_placed_changes_nothing(prepared, monkeypatch):
    """A cancel at the core's report that the last target is placed (one report per target
    and example part, so its count is fixed): all the work done, nothing written."""
    prepared("bridge")
    calls = []
    monkeypatch.setattr(operators.Job, "_progress",
                        lambda self, f, s: calls.append(s) or True)
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}  # counts the placement reports
    placed = sum(1 for s in calls if s.startswith("transferred target"))
    assert placed == 3, calls  # three bridges of one part each
    prepared("bridge")
    before = scene_listing()
    counter = Counter(placed)

    def progress(self, fraction, stage):
        if stage.startswith("transferred target") and counter.hit():
            self.cancel = True
        return not self.cancel

    monkeypatch.setattr(operators.Job, "_progress", progress)
    run_failing("cancel")
    assert counter.fired
    assert_unchanged(before)


@pytest.mark.parametrize("where", ["listener", "target_candidates", "first_mesh", "last_mesh"])
def test_failure_reading_the_scene_changes_nothing(prepared, monkeypatch, where):
    prepared("bridge")
    before = scene_listing()
    if where == "listener":
        def listener(_fraction, stage):
            if stage == "reading the scene":
                raise Injected("injected while reading")

        monkeypatch.setattr(operators, "PROGRESS_LISTENERS", [listener])
    elif where == "target_candidates":
        def candidates(*_args):
            raise Injected("injected in target_candidates")

        monkeypatch.setattr(scene_io, "target_candidates", candidates)
    else:
        calls = []
        original = scene_io.world_mesh
        monkeypatch.setattr(scene_io, "world_mesh", lambda *a, **k: calls.append(1) or
                            original(*a, **k))
        prepared("bridge")
        assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
        counter = Counter(1 if where == "first_mesh" else len(calls))
        prepared("bridge")
        before = scene_listing()

        def mesh(*args, **kwargs):
            if counter.hit():
                raise Injected("injected reading a mesh")
            return original(*args, **kwargs)

        monkeypatch.setattr(scene_io, "world_mesh", mesh)
    assert "injected" in run_failing("raise")
    assert_unchanged(before)


# Per output mode, the method that writes one light (point lights) or one target's lights.
WRITE_STEP = {"POINT_LIGHTS": (scene_io.LightWriter, "_place"),
              "INSTANCED": (output_modes.MeshOutputWriter, "_instanced"),
              "EMISSIVE": (output_modes.MeshOutputWriter, "_emissive")}


def write_cases():
    cases = []
    for mode in output_modes.OUTPUT_IDS:
        cases += [(mode, "first"), (mode, "middle"), (mode, "last")]
        cases += [(mode, "commit"), (mode, "orphans"),
                  (mode, "last_run"), (mode, "run_count")]
    cases += [("INSTANCED", "move_aside"), ("EMISSIVE", "move_aside")]
    return cases


@pytest.mark.parametrize("mode, where", write_cases())
def test_failure_writing_the_lights_changes_nothing(prepared, monkeypatch, mode, where):
    """The scene already holds a run in this mode (so the writer replaces, reuses and renames);
    an exception at the first, a middle or the last write step, after the mesh modes moved the
    earlier objects aside, in the commit (its removal, or its search for what the removal leaves
    unused), in Last Run or after the run count was raised leaves the listing as it was."""
    cls, name = WRITE_STEP[mode]
    original = getattr(cls, name)
    calls = []
    prepared("bridge", mode)
    monkeypatch.setattr(cls, name, lambda self, *a: calls.append(1) or original(self, *a))
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    steps = len(calls)
    assert steps >= 3, (mode, steps)
    monkeypatch.setattr(cls, name, original)
    prepared("bridge", mode)
    before = scene_listing()
    counter = Counter({"first": 1, "middle": steps // 2, "last": steps}.get(where, 0))
    if where in ("first", "middle", "last"):
        def step(self, *args):
            if counter.hit():
                raise Injected(f"injected at write step {counter.calls}")
            return original(self, *args)

        monkeypatch.setattr(cls, name, step)
    elif where == "move_aside":
        moved = output_modes.MeshOutputWriter._move_aside

        def move_aside(self):
            moved(self)
            assert self._renamed, "nothing was moved aside"
            raise Injected("injected after moving aside")

        monkeypatch.setattr(output_modes.MeshOutputWriter, "_move_aside", move_aside)
    elif where in ("commit", "orphans"):
        # The commit's first removal call, or its search for what the run leaves unused (once:
        # the rollback after it removes with the same functions).
        name = "remove_ids" if where == "commit" else "left_unused"
        real = getattr(scene_io, name)
        once = Counter(1)

        def fail_once(*args, **kwargs):
            if once.hit():
                raise Injected(f"injected in the commit's {name}")
            return real(*args, **kwargs)

        monkeypatch.setattr(scene_io, name, fail_once)
    elif where == "last_run":
        def record(*_args):
            raise Injected("injected storing Last Run")

        monkeypatch.setattr(properties, "record_run", record)
    elif where == "run_count":  # raised before the preset is named for Last Run
        from light_transfer.blender import presets

        def matching(*_args):
            raise Injected("injected naming the preset")

        monkeypatch.setattr(presets, "matching_preset", matching)
    assert "injected" in run_failing("raise")
    if where in ("first", "middle", "last"):
        assert counter.fired
    monkeypatch.undo()  # the listing reads the preset through presets.matching_preset
    assert_unchanged(before)


# ---------------------------------------------------------------------------------------------
# The modal path.  Background Blender has no event loop, so these drive the operator's own
# modal(), cancel() and _end() by hand on an object holding what invoke() sets up (the job on
# its worker thread, no timer); file loads and undos are real.

T = operators.LIGHTTRANSFER_OT_transfer


class Modal:
    """The state invoke() leaves, with the operator's methods."""

    modal, _modal, cancel, _end, _show, _status = (T.modal, T._modal, T.cancel, T._end, T._show,
                                                   T._status)

    class _Properties:
        @staticmethod
        def is_property_set(_name):
            return False

    properties = _Properties()
    example = targets = ""
    use_selected = False

    def __init__(self, context):
        self.reports = []
        self._timer = None
        self._run = operators.ModalRun(context, *operators._prepare(self, context))
        context.window_manager.light_transfer_last.running = True
        self._run.start()

    def report(self, kinds, message):
        self.reports.append((set(kinds), message))

    def tick(self, context, kind="TIMER"):
        event = type("Event", (), {"type": kind, "value": "PRESS"})()
        return self.modal(context, event)

    def run_until(self, context, condition, limit=2000):
        for _ in range(limit):
            if condition():
                return
            result = self.tick(context)
            assert result == {"RUNNING_MODAL"}, result
            self.wait(0.01)
        raise AssertionError("the condition was never met")

    def wait(self, seconds):
        """Gives the worker thread time while the core runs (between timer events)."""
        if self._run.phase == "core" and self._run.thread is not None:
            self._run.thread.join(seconds)

    @property
    def writer(self):
        return self._run.writer

    def core_stage(self):
        return self._run.job.stage if self._run.job is not None else "starting"


@pytest.fixture
def slow_writing(monkeypatch):
    """The writers take one light (point lights) or one target per step, so that a run is
    caught halfway through writing."""
    monkeypatch.setattr(operators.ModalRun, "STEP_SECONDS", 0.0)
    monkeypatch.setattr(scene_io.LightWriter, "CHECK_EVERY", 1)


def finished_running():
    assert operators.RUNNING == []
    assert not bpy.context.window_manager.light_transfer_last.running


@pytest.mark.parametrize("mode", output_modes.OUTPUT_IDS)
@pytest.mark.parametrize("when", ["reading", "core", "writing"])
def test_modal_cancel_changes_nothing(prepared, slow_writing, mode, when):
    """Esc after the first object read, while the core runs (at its first stage past
    segmentation) or halfway through the modal loop's writing: the listing is as before.
    Meanwhile other events go through to the interface only while the scene is read and the core
    runs."""
    prepared("bridge", mode)
    before = scene_listing()
    context = bpy.context
    run = Modal(context)
    if when == "reading":
        run.run_until(context, lambda: run._run.reader.done > 0)
        assert run._run.phase == "reading" and run._run.thread is None
    elif when == "core":
        run.run_until(context, lambda: run.core_stage() not in ("starting", "segmentation"))
        assert run.writer is None
    else:
        run.run_until(context, lambda: run.writer is not None and run.writer.done > 0)
        assert run.writer.done < run.writer.total
    # Other events (a key press: Ctrl+S, Ctrl+Z...) reach the interface while the scene is read
    # and the core runs; while the scene is half written they are held back.
    expected = {"RUNNING_MODAL"} if when == "writing" else {"PASS_THROUGH"}
    assert run.tick(context, "S") == expected
    assert run.tick(context, "ESC") == {"RUNNING_MODAL"}
    for _ in range(100):
        result = run.tick(context)
        if result != {"RUNNING_MODAL"}:
            break
        run.wait(0.05)
    assert result == {"CANCELLED"}
    assert run.reports and "cancelled" in run.reports[-1][1]
    finished_running()
    assert_unchanged(before)


def test_modal_run_finishes_like_execute(prepared, slow_writing):
    """The same path to the end: the lights of a script's run, in several write steps."""
    prepared("bridge")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    expected = scene_listing()["lights"], sorted(o.name for o in generated_lights())
    prepared("bridge")
    run = Modal(bpy.context)
    steps = 0
    while (result := run.tick(bpy.context)) == {"RUNNING_MODAL"}:
        steps += run.writer is not None
        run.wait(0.01)
    assert result == {"FINISHED"} and steps > 3
    assert (scene_listing()["lights"], sorted(o.name for o in generated_lights())) == expected
    finished_running()


@pytest.mark.parametrize("when", ["reading", "core", "writing"])
def test_file_load_mid_run_stops_it_cleanly(prepared, slow_writing, capfd, when):
    """Opening a file while a run goes on: the load_pre handler stops the worker and undoes the
    writing, cancel() (which Blender calls as it removes the operator's handlers) and the next
    timer event end it quietly; nothing keeps running, no error reaches the console."""
    prepared("bridge")
    context = bpy.context
    run = Modal(context)
    if when == "reading":
        run.run_until(context, lambda: run._run.reader.done > 0)
        assert run._run.phase == "reading"
    elif when == "core":
        run.run_until(context, lambda: run.core_stage() != "starting")
    else:
        run.run_until(context, lambda: run.writer is not None and run.writer.done > 0)
    thread = run._run.thread
    assert (thread is None) == (when == "reading")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert thread is None or not thread.is_alive()
    finished_running()
    assert run._run.aborted.startswith("cancelled: another file was opened")
    run.cancel(bpy.context)  # what Blender does next in a window; a no-op after the handler
    assert run.tick(bpy.context) == {"CANCELLED"}
    assert not generated_lights()
    assert "Traceback" not in capfd.readouterr().err


def test_undo_mid_write_undoes_the_run_first(prepared, slow_writing):
    """Undo while the lights are being written: the run is stopped and its writing undone
    before the undo step is restored, which then gives the scene as it was before the run."""
    prepared("bridge")
    bpy.ops.ed.undo_push(message="before the run")
    before = scene_listing()
    context = bpy.context
    run = Modal(context)
    run.run_until(context, lambda: run.writer is not None and run.writer.done > 0)
    bpy.ops.ed.undo_push(message="a user's edit during the run")
    bpy.ops.ed.undo()
    finished_running()
    assert run.tick(bpy.context) == {"CANCELLED"}
    assert "undo" in run.reports[-1][1]
    assert_unchanged(before)


# ---------------------------------------------------------------------------------------------
# Undo after a run.


@pytest.mark.parametrize("mode", output_modes.OUTPUT_IDS)
def test_undo_after_a_run_restores_the_listing_and_last_run(prepared, mode):
    """Background Blender keeps an undo stack once a step is pushed (bpy.ops.ed.undo_push); the
    operator, called as the interface calls it (undo=True), pushes its own.  In every output
    mode (the mesh modes replace objects and meshes instead of reusing lights)."""
    scene = prepared("bridge", mode)
    saved = scene.light_transfer.last_run.lights_created  # the saved file's run
    assert saved > 0 and scene_io.light_count(scene_io.generated_objects()) == saved
    scene.light_transfer.insertion_factor = 2.0  # a run unlike the saved file's
    bpy.ops.ed.undo_push(message="before")
    before = scene_listing()
    assert bpy.ops.light_transfer.transfer("EXEC_DEFAULT", True) == {"FINISHED"}
    after = scene_listing()
    run = bpy.context.scene.light_transfer.last_run
    assert (run.run_id, run.lights_created) == (
        "run-2", scene_io.light_count(scene_io.generated_objects()))
    assert after != before
    bpy.ops.ed.undo()
    assert_unchanged(before)
    run = bpy.context.scene.light_transfer.last_run
    assert (run.run_id, run.lights_created) == ("run-1", saved)
    bpy.ops.ed.redo()
    assert scene_listing() == after, listing_difference(after, scene_listing())


def test_a_failed_attempt_is_not_shown_after_undo(prepared):
    """The panel's line under the button shows the last attempt's failure until an undo (or a
    file load) puts another scene state in place; then it shows that state's Last Run."""
    prepared("bridge")
    bpy.ops.ed.undo_push(message="before")
    assert bpy.ops.light_transfer.transfer("EXEC_DEFAULT", True) == {"FINISHED"}
    with pytest.raises(RuntimeError, match="Light Transfer"):
        bpy.ops.light_transfer.transfer(example="no such collection")
    last = bpy.context.window_manager.light_transfer_last
    assert last.valid and not last.ok
    bpy.ops.ed.undo()
    assert not bpy.context.window_manager.light_transfer_last.valid
    run = bpy.context.scene.light_transfer.last_run
    assert run.valid and run.run_id == "run-1"


@pytest.mark.parametrize("when", ["reading", "core", "writing"])
def test_modal_exception_changes_nothing(prepared, slow_writing, monkeypatch, capfd, when):
    """An exception in the modal path (a mesh read in a timer step, the core on its worker
    thread, a light written in a timer step) ends the run with one sentence, nothing left
    running and the listing as before."""
    prepared("bridge")
    before = scene_listing()
    counter = Counter(2)
    if when == "reading":
        original = scene_io.world_mesh

        def mesh(*args, **kwargs):
            if counter.hit():
                raise Injected("injected reading a mesh")
            return original(*args, **kwargs)

        monkeypatch.setattr(scene_io, "world_mesh", mesh)
    elif when == "core":
        original = operators.Job._progress

        def progress(self, fraction, stage):
            if stage.startswith("mst transfer") and counter.hit():
                raise Injected("injected in the core")
            return original(self, fraction, stage)

        monkeypatch.setattr(operators.Job, "_progress", progress)
    else:
        original = scene_io.LightWriter._place

        def place(self, *args):
            if counter.hit():
                raise Injected("injected writing a light")
            return original(self, *args)

        monkeypatch.setattr(scene_io.LightWriter, "_place", place)
    context = bpy.context
    run = Modal(context)
    for _ in range(2000):
        result = run.tick(context)
        if result != {"RUNNING_MODAL"}:
            break
        run.wait(0.01)
    assert result == {"CANCELLED"} and counter.fired, (result, counter.calls)
    kinds, message = run.reports[-1]
    assert kinds == {"ERROR"} and "injected" in message, message
    assert_one_sentence(message)
    finished_running()
    monkeypatch.undo()
    assert_unchanged(before)
    capfd.readouterr()  # the console has the traceback of the unexpected error, by design
