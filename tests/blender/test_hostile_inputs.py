"""Hostile inputs through the panel's properties and the headless script: the panel's limits
are the core's table of ranges, the headless script refuses bad values with one line and exit
code 2, and never writes over a folder."""

import importlib.util
import json
import pathlib
import subprocess
import sys

import bpy
import pytest
from conftest import ROOT
from helpers import generated_lights
from light_transfer.api import PARAMETER_RANGES
from light_transfer.blender import properties


def _headless():
    spec = importlib.util.spec_from_file_location(
        "light_transfer_headless", ROOT / "addon" / "light_transfer" / "headless.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_panel_limits_are_the_core_table():
    rna = bpy.types.Scene.bl_rna.properties["light_transfer"].fixed_type.properties
    for name in properties.OPTION_NAMES:
        if name not in PARAMETER_RANGES:
            continue
        spec, prop = PARAMETER_RANGES[name], rna[name]
        low = 0 if spec["zero_allowed"] else spec["min"]
        assert prop.hard_min == pytest.approx(low), name
        if name == "seed":  # Blender's int is 32 bits; headless takes the table's 2^64 - 1
            assert prop.hard_max == 2**31 - 1
        elif spec["max"] == float("inf"):
            assert prop.hard_max >= 3.4e38, name
        else:
            assert prop.hard_max == pytest.approx(spec["max"], rel=1e-7), name
        assert prop.hard_min <= prop.soft_min <= prop.soft_max <= prop.hard_max, name


def test_headless_refuses_out_of_range_values_with_one_line(open_sample, capsys):
    open_sample("bridge")
    for args in (["--seed", "-1"], ["--threads", "100000"], ["--clusters", "0"],
                 ["--resolution", "3"], ["--seed", str(2**64)]):
        with pytest.raises(SystemExit) as exit_info:
            _headless().main(args)
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and args[0] in err, err
    assert not generated_lights()


def test_headless_never_saves_over_a_folder(open_sample, tmp_path, capsys):
    open_sample("bridge")
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "keep.txt").write_text("the user's file")
    for target in (str(folder), str(folder) + "/", str(tmp_path / "missing" / "x.blend"),
                   str(tmp_path / "out.txt")):
        with pytest.raises(SystemExit) as exit_info:
            _headless().main(["--example", "Example", "--targets", "Targets", "--save", target])
        assert exit_info.value.code == 2
        assert "--save" in capsys.readouterr().err
    assert (folder / "keep.txt").read_text() == "the user's file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]
    assert not generated_lights()


def test_headless_takes_seeds_up_to_2_64(open_sample, tmp_path):
    open_sample("bridge")
    report = tmp_path / "report.json"
    args = ["--example", "Example", "--targets", "Targets", "--method", "mst", "--resolution",
            "32", "--report", str(report)]
    assert _headless().main([*args, "--seed", str(2**64 - 1)]) == 0
    data = json.loads(report.read_text())
    assert data["ok"] and data["core"]["options"]["seed"] == 2**64 - 1


def test_headless_script_exits_2_with_one_line():
    script = str(ROOT / "addon" / "light_transfer" / "headless.py")
    blender = bpy.app.binary_path
    if blender and pathlib.Path(blender).name.lower().startswith("blender"):
        command = [blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
                   script, "--"]
    else:  # the bpy module: its Python imports bpy like Blender's
        command = [sys.executable, script, "--"]
    r = subprocess.run([*command, "--threads", "100000"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    lines = [line for line in r.stderr.splitlines() if "--threads" in line]
    assert len(lines) == 1 and "must be in [0, 1024]" in lines[0], r.stderr[-2000:]


def _cube_scene(target_scale=1.0):
    """An example cube with one light beside it and a target cube in a Targets collection."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    example = bpy.data.collections.new("Example")
    targets = bpy.data.collections.new("Targets")
    scene.collection.children.link(example)
    scene.collection.children.link(targets)
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.object
    for coll in list(cube.users_collection):
        coll.objects.unlink(cube)
    example.objects.link(cube)
    light = bpy.data.objects.new("Light", bpy.data.lights.new("Light", "POINT"))
    light.location = (1.1, 0.3, 0.2)
    example.objects.link(light)
    target = bpy.data.objects.new("Target", cube.data)
    target.location = (5 * target_scale, 0, 0)
    target.scale = (target_scale,) * 3
    targets.objects.link(target)
    return target


def test_an_object_scaled_by_1e_4_is_a_target_like_any_other():
    # Its determinant (1e-12) made it "singular (zero scale)" and skipped.
    counts = []
    for scale in (1.0, 1e-4):
        _cube_scene(scale)
        assert bpy.ops.light_transfer.transfer(example="Example", targets="Targets",
                                               segment_targets=False) == {"FINISHED"}
        last = bpy.context.window_manager.light_transfer_last
        assert last.ok and not last.skipped, last.skipped
        counts.append(len(generated_lights()))
    assert counts[0] == counts[1] > 0


def test_a_linked_target_named_like_a_local_one_gets_a_skip_reason(tmp_path):
    library = tmp_path / "library.blend"
    _cube_scene()
    bpy.ops.wm.save_as_mainfile(filepath=str(library))
    _cube_scene()
    with bpy.data.libraries.load(str(library), link=True) as (src, dst):
        dst.objects = ["Target"]
    linked = dst.objects[0]
    assert linked.library is not None and linked.name == "Target"
    bpy.data.collections["Targets"].objects.link(linked)
    assert bpy.ops.light_transfer.transfer(example="Example", targets="Targets",
                                           segment_targets=False) == {"FINISHED"}
    skipped = bpy.context.window_manager.light_transfer_last.skipped
    assert linked.name_full in skipped and "same name" in skipped, skipped
    assert len(generated_lights()) > 0


@pytest.mark.parametrize("options, message", [
    ({"resolution": 3}, "resolution must be in [4, 1024]"),
    ({"resolution": 2000}, "resolution must be in [4, 1024]"),
    ({"seed": -1}, "seed must be in [0, 2^64 - 1]"),
    ({"threads": 100000}, "threads must be in [0, 1024]"),
    ({"clusters": 0}, "clusters must be in [1, 20]"),
    ({"insertion_factor": 0.0}, "insertion_factor must be in (0, 10]"),
])
def test_a_script_calling_the_operator_out_of_range_is_refused_not_clamped(options, message):
    # The operator's properties have no hard limits (Blender would clamp a bpy.ops value
    # silently): the core refuses, the scene is unchanged.
    _cube_scene()
    before = sorted(o.name for o in bpy.data.objects)
    with pytest.raises(RuntimeError, match=message.replace("[", r"\[").replace("(", r"\(")
                       .replace("^", r"\^")):
        bpy.ops.light_transfer.transfer(example="Example", targets="Targets", **options)
    assert sorted(o.name for o in bpy.data.objects) == before
    assert message in bpy.context.window_manager.light_transfer_last.message


def test_the_method_tag_survives_reading_the_method_enum(open_sample):
    """A transferred light's layout tag (scene_io.METHOD_KEY) and the registered per-object enum
    Object.light_transfer_method are separate: before Blender 5.0 the enum's storage is the
    custom property of its own name, so a tag stored there (as earlier builds did) was dropped
    by reading the enum."""
    from light_transfer.blender import scene_io

    open_sample("bridge")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    lights = generated_lights()
    assert lights
    for obj in lights:
        tag = obj[scene_io.METHOD_KEY]
        assert tag in ("mst", "synthesis"), tag
        assert obj.light_transfer_method == "default"  # the enum, read: the tag is untouched
        assert obj[scene_io.METHOD_KEY] == tag
        assert scene_io.transferred_method(obj) == tag
        assert scene_io.OLD_METHOD_KEY not in obj.keys()


def test_lights_tagged_by_earlier_builds_are_read_and_replaced(open_sample):
    """Lights of an earlier build carry the old key: their tag is still read, a re-run reuses
    and retags them (the old key gone), and Clear removes them."""
    from light_transfer.blender import scene_io

    open_sample("bridge")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    names = sorted(o.name for o in generated_lights())
    for obj in generated_lights():  # as an earlier build left them
        obj[scene_io.OLD_METHOD_KEY] = obj[scene_io.METHOD_KEY]
        del obj[scene_io.METHOD_KEY]
    tags = {o.name: scene_io.transferred_method(o) for o in generated_lights()}
    assert set(tags.values()) <= {"mst", "synthesis"} and None not in tags.values()
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    again = generated_lights()
    assert sorted(o.name for o in again) == names  # recognised and reused in place
    for obj in again:
        assert obj[scene_io.METHOD_KEY] == tags[obj.name]
        assert scene_io.OLD_METHOD_KEY not in obj.keys()
    for obj in again:
        obj[scene_io.OLD_METHOD_KEY] = obj.pop(scene_io.METHOD_KEY)
    assert bpy.ops.light_transfer.clear() == {"FINISHED"}
    assert not generated_lights()


# --- Session 8's sweep (issue 9): careless inputs of kinds not in the earlier lists.

def test_clear_and_a_second_run_wait_while_a_run_writes(addon, monkeypatch, capfd):
    """Clear Transferred Lights had no poll: run by a script while a modal run wrote, it removed
    the writer's objects, and the run's undo raised ReferenceError (a traceback, a half-written
    scene).  Now it, like a second Transfer Lights, waits for the run."""
    from hostile_scenes import Base
    from light_transfer.blender import operators, scene_io
    from test_atomic import Modal

    monkeypatch.setattr(operators.ModalRun, "STEP_SECONDS", 0.0)
    monkeypatch.setattr(scene_io.LightWriter, "CHECK_EVERY", 1)
    base = Base()
    for i in range(3):
        lamp = base.add(base.example, f"Lamp {i}", base.lamp.data)
        lamp.location = (1.1, -0.3 + 0.3 * i, -0.6)
    context = bpy.context
    run = Modal(context)
    run.run_until(context, lambda: run.writer is not None and run.writer.done > 0)
    for operator in (bpy.ops.light_transfer.clear, bpy.ops.light_transfer.transfer):
        with pytest.raises(RuntimeError, match="poll"):
            operator("EXEC_DEFAULT")
    for _ in range(2000):
        result = run.tick(context)
        if result != {"RUNNING_MODAL"}:
            break
        run.wait(0.01)
    assert result == {"FINISHED"}, run.reports[-1:]
    assert len(generated_lights()) == 4
    assert "Traceback" not in capfd.readouterr().err
    assert bpy.ops.light_transfer.clear("EXEC_DEFAULT") == {"FINISHED"}  # after the run: free


def test_targets_that_are_all_in_the_example_are_named_as_such(addon):
    """"no targets: select mesh objects or set a target collection" was the message when the
    target collection was set and held only the example's objects."""
    from hostile_scenes import Base

    for setup, words in (
            (lambda b: setattr(b.settings, "target_collection", b.example),
             "the target collection 'Example' holds only the example's objects"),
            (lambda b: (b.scene.collection.children.unlink(b.targets),
                        b.example.children.link(b.targets)),
             "the target collection 'Targets' holds only the example's objects")):
        base = Base()
        setup(base)
        with pytest.raises(RuntimeError, match=words):
            bpy.ops.light_transfer.transfer()
        assert not generated_lights()


def test_headless_refuses_empty_names_outputs_over_inputs_and_dask_values(tmp_path, capsys):
    """--example "" fell back to the scene's setting; --report onto --save or onto the opened
    scene was overwritten by the .blend or wrote JSON over the user's scene; --dask-shards 0
    without a scheduler was ignored; a missing Dask was exit code 1."""
    from hostile_scenes import Base

    Base()
    scene = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene))
    kept = scene.read_bytes()
    for args, words in ((["--example", ""], "--example: give a collection name"),
                        (["--targets", ""], "--targets: give a collection name"),
                        (["--report", str(scene)], "is also the open scene"),
                        (["--report", str(tmp_path / "o.blend"), "--save",
                          str(tmp_path / "o.blend")], "is also --save"),
                        (["--dask-shards", "0"], "--dask-shards must be >= 1"),
                        (["--dask-timeout", "nan"], "--dask-timeout must be > 0")):
        try:
            code = _headless().run([*args, "--quiet"])
        except SystemExit as exit_info:
            code = exit_info.code
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and words in err, (args, code, err)
    assert scene.read_bytes() == kept and not generated_lights()


def test_a_target_deleted_while_the_core_runs_fails_the_run_in_one_sentence(addon, capfd):
    """The interface is free while the core runs: deleting the target then made the writer fail
    with "StructRNA of type Object has been removed" and a traceback on the console."""
    from hostile_scenes import Base
    from test_atomic import Modal

    base = Base()
    context = bpy.context
    run = Modal(context)
    run.run_until(context, lambda: run._run.phase == "core")
    bpy.data.objects.remove(base.target)
    for _ in range(2000):
        result = run.tick(context)
        if result != {"RUNNING_MODAL"}:
            break
        run.wait(0.01)
    assert result == {"CANCELLED"}
    message = run.reports[-1][1]
    assert "a target was deleted while the lights were computed" in message, message
    assert "Traceback" not in capfd.readouterr().err
    assert not generated_lights() and not bpy.context.window_manager.light_transfer_last.running


# --- Session 9 (issue 9): a script that removes what a modal run writes into.

def _remove_collections(base):
    for coll in list(bpy.data.collections):
        bpy.data.collections.remove(coll)


def _remove_lights_collection(base):
    bpy.data.collections.remove(bpy.data.collections["Lights: Target"])


def _remove_light_data(base):
    for data in [d for d in bpy.data.lights if d.name != "Lamp"]:
        bpy.data.lights.remove(data)


def _remove_written_light(base):
    from light_transfer.blender import scene_io

    run_ids = sorted({o[scene_io.RUN_KEY] for o in generated_lights()})
    newest = [o for o in generated_lights() if o[scene_io.RUN_KEY] == run_ids[-1]]
    bpy.data.objects.remove(newest[0])


REMOVALS = {  # name: (output mode, a run before, what the script does mid-write)
    "every collection": ("POINT_LIGHTS", False, _remove_collections),
    "every collection, a re-run": ("POINT_LIGHTS", True, _remove_collections),
    "the lights' collection, a re-run": ("POINT_LIGHTS", True, _remove_lights_collection),
    "the light datablocks": ("POINT_LIGHTS", False, _remove_light_data),
    "a light the run wrote": ("POINT_LIGHTS", False, _remove_written_light),
    "the target": ("POINT_LIGHTS", True, lambda b: bpy.data.objects.remove(b.target)),
    "the target renamed": ("POINT_LIGHTS", False, lambda b: setattr(b.target, "name", "New")),
    "every collection, instanced": ("INSTANCED", False, _remove_collections),
    "every collection, emissive re-run": ("EMISSIVE", True, _remove_collections),
}


@pytest.mark.parametrize("name", list(REMOVALS))
def test_a_script_removing_what_a_modal_write_holds_stops_the_run_cleanly(addon, capfd,
                                                                           monkeypatch, name):
    """A script that removed the collections a modal write goes into crashed Blender 3.4.1 (the
    undo's bpy.data.batch_remove was given removed datablocks); removing a target, a light
    datablock or a light, or renaming the target, between two writing steps was a traceback and
    a raw message.  Now the run stops with one sentence and takes its own lights out again."""
    from hostile_scenes import Base
    from light_transfer.blender import operators, scene_io
    from test_atomic import Modal

    mode, rerun, remove = REMOVALS[name]
    monkeypatch.setattr(operators.ModalRun, "STEP_SECONDS", 0.0)
    monkeypatch.setattr(scene_io.LightWriter, "CHECK_EVERY", 1)
    base = Base()
    base.settings.output = mode
    for i in range(3):
        base.add(base.example, f"Lamp {i}", base.lamp.data).location = (1.1, -0.3 + 0.3 * i, -0.6)
    context = bpy.context
    if rerun:
        assert bpy.ops.light_transfer.transfer("EXEC_DEFAULT") == {"FINISHED"}
    before = {o.name for o in bpy.data.objects}
    runs = base.settings.run_count
    run = Modal(context)
    run.run_until(context, lambda: run.writer is not None and run.writer.done > 0)
    made = {o.name for o in bpy.data.objects} - before
    remove(base)
    after_script = {o.name for o in bpy.data.objects}
    for _ in range(2000):
        result = run.tick(context)
        if result != {"RUNNING_MODAL"}:
            break
        run.wait(0.01)
    assert result == {"CANCELLED"}, run.reports[-1:]
    assert operators.REMOVED_WHILE_WRITING in run.reports[-1][1], run.reports[-1]
    assert "Traceback" not in capfd.readouterr().err
    # What the script left, without what the run made: the run's own changes are undone.
    assert {o.name for o in bpy.data.objects} == after_script - made
    assert base.settings.run_count == runs and operators.RUNNING == []
    assert not bpy.context.window_manager.light_transfer_last.running


@pytest.mark.parametrize("phase", ["reading", "core"])
def test_a_script_removing_every_collection_before_the_writing_is_one_sentence(addon, capfd,
                                                                               phase):
    """The same script while the scene is read or the core runs."""
    from hostile_scenes import Base
    from light_transfer.blender import operators
    from test_atomic import Modal

    Base()
    context = bpy.context
    run = Modal(context)
    run.run_until(context, lambda: run._run.phase == phase)
    _remove_collections(None)
    for _ in range(2000):
        result = run.tick(context)
        if result != {"RUNNING_MODAL"}:
            break
        run.wait(0.01)
    assert "Traceback" not in capfd.readouterr().err
    assert operators.RUNNING == [] and not context.window_manager.light_transfer_last.running
    if result == {"FINISHED"}:  # the lights went in with their collection: a whole run
        assert len(generated_lights()) == 1
        assert all(o.users_collection for o in generated_lights())
    else:
        assert result == {"CANCELLED"} and not generated_lights(), run.reports[-1:]


def test_a_transferred_light_copied_into_the_example_is_refused_not_removed(addon):
    """Session 9's sweep: a transferred light duplicated (Shift+D, which copies its custom
    properties) into the example collection was skipped as an example light, and the re-run took
    it for one of its own and removed it: the user's lamp was lost."""
    from helpers import scene_listing
    from hostile_scenes import Base

    base = Base()
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    copy = generated_lights()[0].copy()
    copy.name, copy.parent, copy.location = "Lamp copy", None, (1.0, -0.4, 0.3)
    base.example.objects.link(copy)
    before = scene_listing()
    with pytest.raises(RuntimeError, match="example object 'Lamp copy' carries Light Transfer"):
        bpy.ops.light_transfer.transfer()
    assert scene_listing() == before
    for key in [k for k in copy.keys() if k.startswith("light_transfer")]:
        del copy[key]  # as the message says: then it is an example light like any other
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    assert "Lamp copy" in bpy.data.objects and len(generated_lights()) == 2


def test_a_rerun_after_the_lights_collection_was_removed_puts_every_light_in_the_scene(addon):
    """Session 9's sweep: with their collection removed, the earlier lights were in no
    collection, and the re-run reused them there: "1 lights on 1 targets", none in the scene."""
    from hostile_scenes import Base

    Base()
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    bpy.data.collections.remove(bpy.data.collections["Lights: Target"])
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    lights = generated_lights()
    assert len(lights) == 1 and lights[0].users_collection, [o.name for o in lights]
    assert lights[0].name == "Target light 1"


def test_a_headless_failure_of_the_run_is_one_line_without_the_operators_prefix(addon, capsys):
    """Session 9's sweep: "light_transfer: error: Error: Light Transfer: voxelize: ..."."""
    from hostile_scenes import Base

    Base()
    code = _headless().run(["--voxel-budget", "1000", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith("light_transfer: error: voxelize: about"), err
    assert not generated_lights()
