"""Atomic scene changes: an exception injected at every stage of a run (reading the scene, every
stage the core reports, writing the lights in each output mode, the commit, Last Run) and a
cancel at every stage leave a full listing of the file's data (helpers.scene_listing) as it was;
the failure is reported in one sentence, never a traceback.  Undo after a run restores the
listing and Last Run."""

import bpy
import pytest
from helpers import generated_lights, listing_difference, scene_listing
from light_transfer.blender import operators, output_modes, properties, scene_io

# Stages the core reports on the bridge (MST) and the street (pattern synthesis), by prefix.
CORE_STAGES = {
    "bridge": ("segmentation", "assigning example lights to parts", "describing parts",
               "preparing example parts", "voxelize", "voxelize: distance field",
               "voxelize: closest points", "mst transfer", "transferring lights",
               "transferred target", "done"),
    "street": ("synthesis: parameterisation", "synthesis: light texture",
               "synthesis: quilting", "synthesis: peaks"),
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
    calls = []
    monkeypatch.setattr(operators.Job, "_progress",
                        lambda self, f, s: calls.append(s) or True)
    prepared("bridge")  # counts the placement reports of one full run
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    placed = sum(1 for s in calls if s.startswith("transferred target"))
    assert placed == 3, calls  # three bridges, one part each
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
    an exception at the first, a middle or the last write step, an exception in the commit (before its removals, or in them), in Last Run or in the run count
    leaves the listing as it was."""
    cls, name = WRITE_STEP[mode]
    original = getattr(cls, name)
    calls = []
    monkeypatch.setattr(cls, name, lambda self, *a: calls.append(1) or original(self, *a))
    prepared("bridge", mode)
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
    elif where == "run_count":
        from light_transfer.blender import presets

        def matching(*_args):
            raise Injected("injected naming the preset")

        monkeypatch.setattr(presets, "matching_preset", matching)
    assert "injected" in run_failing("raise")
    if where in ("first", "middle", "last"):
        assert counter.fired
    monkeypatch.undo()  # the listing reads the preset through presets.matching_preset
    assert_unchanged(before)
