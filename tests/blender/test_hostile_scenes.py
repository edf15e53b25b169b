"""The Blender-side hostile sweep: every scene of hostile_scenes.SCENES through the operator (as
a script calls it), a subset through the modal path and the headless script.  For every scene:
no traceback on the console; a failure is one sentence and leaves the full scene listing as it
was; a success makes finite lights parented to their targets, and a re-run keeps every name.
Then each scene's own expectation (lit, skipped with a reason, or refused naming the object)
and, where the right answer is known, the lights' positions or power."""

import json
import math
import pathlib
import subprocess
import sys

import bpy
import hostile_scenes
import numpy as np
import pytest
from conftest import ROOT
from helpers import generated_lights, listing_difference, scene_listing
from hostile_scenes import SCENES, Base

# Per scene: ("lit", targets that get lights), ("skip", {target: words of its skip reason}) with
# the other targets lit, or ("error", words of the run's message).
EXPECTED = {
    "target_curve_bevelled": ("lit", {"Target"}),  # the pipe is too unlike a cube to match
    "target_curve_without_faces": ("skip", {"Wire": "no faces"}),
    "target_text": ("lit", {"Target", "Sign"}),
    "target_metaball": ("lit", {"Target", "Blob"}),
    "example_part_metaball": ("lit", {"Target"}),
    "empties_and_cameras_everywhere": ("skip", {"Empty 4": "not a mesh",
                                                "Camera 4": "not a mesh"}),
    "target_array_modifier": ("lit", {"Target"}),
    "target_mirror_modifier": ("lit", {"Target"}),
    "target_geometry_nodes_delete_all": ("error", "Target: its evaluated mesh has no faces"),
    "example_geometry_nodes_delete_all": ("error", "has no mesh with faces"),
    "target_shape_key": ("lit", {"Target"}),
    "target_zero_scale": ("error", "singular (zero scale)"),
    "target_negative_scale": ("lit", {"Target"}),
    "target_nan_scale": ("error", "Target: its transform is not finite"),
    "target_nan_location": ("error", "Target: its transform is not finite"),
    "target_inf_location": ("error", "Target: its transform is not finite"),  # 3.4e38 stored
    "target_huge_scale": ("lit", {"Target"}),
    # A copy of the example 1e12 away: its vertices, rounded there, are laid by the copy's map
    # (stretched_by_vertex_order: no voxels, which refuse it 1e9 voxels from the origin).
    "target_huge_location": ("lit", {"Target"}),
    "example_part_nan_scale": ("error", "example part 'Part'"),
    "lamp_nan_location": ("error", "example light 'Lamp': its position is not finite"),
    "second_target_nan_scale": ("skip", {"Broken": "not finite"}),
    "deep_parent_chain": ("lit", {"Target"}),
    "parent_cycle_by_constraints": ("lit", {"Target"}),
    "target_hidden_in_viewport": ("error", "Target: Blender does not evaluate it"),
    "target_hidden_by_eye": ("lit", {"Target"}),
    "target_disabled_in_renders": ("lit", {"Target"}),
    "targets_collection_excluded": ("error", "Target: Blender does not evaluate it"),
    "example_collection_excluded": ("error", "example object 'Part': Blender does not evaluate"),
    "example_collection_hidden": ("error", "example object 'Part': Blender does not evaluate"),
    "example_collection_moved_while_excluded": ("error", "Blender does not evaluate it"),
    "object_in_both_collections": ("lit", {"Target"}),
    "example_collection_empty": ("error", "has no point lights"),
    "example_lights_without_mesh": ("error", "has no mesh with faces"),
    "example_only_spot_area_sun": ("error", "area, spot, sun lights are not transferred"),
    "example_point_and_spot": ("lit", {"Target"}),
    "lamp_zero_energy": ("lit", {"Target"}),
    "lamp_negative_energy": ("error", "example light 'Lamp': its power is negative"),
    "lamp_nan_energy": ("error", "example light 'Lamp': its colour, power or radius is not"),
    "lamp_energy_driver": ("lit", {"Target"}),
    "lamp_animated": ("lit", {"Target"}),
    "collection_instance_in_example": ("lit", {"Target"}),
    "collection_instance_moved_in_example": ("lit", {"Target"}),
    "collection_instance_as_target": ("skip", {"Target Instance": "a collection instance"}),
    "target_named_63_bytes": ("lit", {hostile_scenes.LONG}),
    "two_targets_named_alike_past_the_limit": ("lit", {hostile_scenes.LONG[:-1] + "A",
                                                       hostile_scenes.LONG[:-1] + "B"}),
    "target_named_non_ascii": ("lit", {hostile_scenes.LONG_UTF8}),
    "user_objects_named_like_our_lights": ("lit", {"Target"}),
    "user_light_data_named_like_ours": ("lit", {"Target"}),
    "target_linked_from_a_library": ("lit", {"Target", "Libbed"}),
    "target_library_override": ("lit", {"Target", "Overridden"}),
    "example_linked_from_a_library": ("lit", {"Target"}),
}


def test_every_scene_has_an_expectation():
    assert sorted(EXPECTED) == sorted(SCENES)


def build(name):
    base = Base()
    SCENES[name](base)
    return base


def run():
    """Transfer Lights as a script calls it: (ok, message)."""
    try:
        ok = bpy.ops.light_transfer.transfer() == {"FINISHED"}
    except RuntimeError:
        ok = False
    return ok, bpy.context.window_manager.light_transfer_last.message


def lights_by_target():
    result = {}
    for obj in generated_lights():
        result.setdefault(obj.parent.name, []).append(obj)
    return result


def placed():
    """(name, parent, rounded world position, power) of every transferred light."""
    return sorted((o.name, o.parent.name, tuple(round(x, 4) for x in o.matrix_world.translation),
                   round(o.data.energy, 4)) for o in generated_lights())


def skipped():
    lines = bpy.context.window_manager.light_transfer_last.skipped.splitlines()
    return dict(line.split(": ", 1) for line in lines if ": " in line)


@pytest.mark.parametrize("name", sorted(SCENES))
def test_hostile_scene_through_the_operator(addon, capfd, name):
    base = build(name)
    before = scene_listing()
    ok, message = run()
    err = capfd.readouterr().err
    assert "Traceback" not in err, err[-3000:]
    kind, expected = EXPECTED[name]
    if kind == "error":
        assert not ok, message
        assert expected in message, message
        assert "\n" not in message.strip() and "Traceback" not in message
        after = scene_listing()
        assert after == before, listing_difference(before, after)
        return
    assert ok, message
    lights = lights_by_target()
    if kind == "lit":
        assert set(lights) == expected, (sorted(lights), skipped())
    else:
        reasons = skipped()
        for target, words in expected.items():
            assert words in reasons.get(target, ""), reasons
        assert lights and not set(lights) & set(expected), sorted(lights)
    targets = {o.name for o in base.targets.all_objects}
    for target, objects in lights.items():
        assert target in targets
        for obj in objects:
            assert all(map(math.isfinite, obj.matrix_world.translation)), obj.name
            assert len(obj.name.encode()) <= 63
    first = placed()
    ok, message = run()
    assert ok, message
    assert placed() == first  # a re-run: the same names, places and powers
    assert "Traceback" not in capfd.readouterr().err


def single_light():
    lights = generated_lights()
    assert len(lights) == 1, [o.name for o in lights]
    return lights[0]


def base_light():
    """The light of the base scene's run (target at x 5: the lamp moved by 5)."""
    return np.array([1.1 + 5.0, 0.3, 0.2])


@pytest.mark.parametrize("name", ["collection_instance_in_example",
                                  "collection_instance_moved_in_example", "target_hidden_by_eye",
                                  "deep_parent_chain", "object_in_both_collections",
                                  "example_point_and_spot"])
def test_scenes_that_are_the_base_in_disguise_get_its_light(addon, name):
    build("target_disabled_in_renders")  # the base itself (renders do not matter)
    assert run()[0]
    expected = np.array(single_light().matrix_world.translation)
    assert np.allclose(expected, base_light(), atol=0.05)
    build(name)
    if name == "deep_parent_chain":
        expected = expected + [120 * 0.05, 0, 0]
    ok, message = run()
    assert ok, message
    got = np.array(single_light().matrix_world.translation)
    assert np.allclose(got, expected, atol=1e-3), (got, expected)
    if name.startswith("collection_instance"):
        assert single_light()["light_transfer_example_part"] == "Instance/Part"


def test_the_evaluated_scene_is_read(addon):
    """Shape keys, drivers and animation: the lights follow what Blender shows."""
    build("target_shape_key")
    assert run()[0]
    assert np.allclose(single_light().matrix_world.translation, base_light() + [0, 0, 3],
                       atol=0.05)
    build("lamp_energy_driver")
    assert run()[0]
    assert single_light().data.energy == pytest.approx(21.0, rel=1e-3)
    build("lamp_animated")
    assert run()[0]
    assert np.allclose(single_light().matrix_world.translation, base_light() + [0.3, 0, 0],
                       atol=0.05)


def test_a_target_scaled_by_1e30_gets_the_light_of_its_copy(addon):
    # The parent inverse was inverted in float32, whose determinant overflows: a NaN light.
    build("target_huge_scale")
    assert run()[0]
    got = np.array(single_light().matrix_world.translation, np.float64)
    expected = np.array([5.0, 0, 0]) + 1e30 * np.array([1.1, 0.3, 0.2])
    assert np.allclose(got, expected, rtol=1e-3), got


def test_names_past_the_limit_are_fitted_and_kept(addon):
    """A target named with 63 bytes (ASCII or not): the light's name is cut to 63 bytes with a
    digest of the whole (two names alike in their first 62 bytes stay apart); a re-run reuses
    the light in place (the same object, no '.001')."""
    for name in ("target_named_63_bytes", "two_targets_named_alike_past_the_limit",
                 "target_named_non_ascii"):
        build(name)
        assert run()[0]
        first = {o.name: o.as_pointer() for o in generated_lights()}
        assert len(first) == len(lights_by_target())
        for light in generated_lights():
            assert len(light.name.encode()) <= 63 and "." not in light.name[-4:]
            assert light["light_transfer_target"] == light.parent.name
        assert run()[0]
        assert {o.name: o.as_pointer() for o in generated_lights()} == first


def test_a_name_a_user_took_gives_001_once_and_is_kept(addon):
    build("user_objects_named_like_our_lights")
    assert run()[0]
    light = single_light()
    assert light.name == "Target light 1.001"
    assert bpy.data.objects["Target light 1"].type == "EMPTY"  # the user's, untouched
    pointer = light.as_pointer()
    assert run()[0]
    assert single_light().name == "Target light 1.001"
    assert single_light().as_pointer() == pointer  # reused, not removed and made again
    assert bpy.ops.light_transfer.clear() == {"FINISHED"}
    assert not generated_lights()
    assert {"Target light 1", "Target light 2"} <= set(bpy.data.objects.keys())


@pytest.mark.parametrize("mode", ["INSTANCED", "EMISSIVE"])
def test_mesh_output_modes_keep_long_names(addon, mode):
    build("target_named_63_bytes")
    bpy.context.scene.light_transfer.output = mode
    assert run()[0]
    first = sorted(o.name for o in bpy.data.objects if "light_transfer_run" in o)
    assert first and all(len(n.encode()) <= 63 for n in first)
    assert run()[0]
    assert sorted(o.name for o in bpy.data.objects if "light_transfer_run" in o) == first
    assert not any(n.endswith(".001") for n in bpy.data.objects.keys())


# The modal path: the same scenes through the operator's modal loop (test_atomic.Modal).
MODAL_SCENES = ["target_named_63_bytes", "user_objects_named_like_our_lights",
                "collection_instance_moved_in_example", "target_nan_scale",
                "example_collection_excluded", "lamp_negative_energy", "second_target_nan_scale"]


@pytest.mark.parametrize("name", MODAL_SCENES)
def test_hostile_scene_through_the_modal_path(addon, capfd, name):
    from test_atomic import Modal

    build(name)
    before = scene_listing()
    context = bpy.context
    kind, expected = EXPECTED[name]
    try:
        run_ = Modal(context)
    except ValueError as error:  # refused before the run starts (invoke reports it)
        assert kind == "error" and expected in str(error), error
        assert scene_listing() == before
        return
    for _ in range(2000):
        result = run_.tick(context)
        if result != {"RUNNING_MODAL"}:
            break
        run_.wait(0.01)
    message = run_.reports[-1][1]
    assert "Traceback" not in capfd.readouterr().err
    if kind == "error":
        assert result == {"CANCELLED"} and expected in message, message
        assert scene_listing() == before, listing_difference(before, scene_listing())
    else:
        assert result == {"FINISHED"}, message
        assert lights_by_target()


# The headless script, in its own Blender process, on saved hostile scenes.
HEADLESS_SCENES = ["target_named_non_ascii", "collection_instance_in_example",
                   "target_nan_scale", "example_collection_excluded", "lamp_nan_energy",
                   "user_objects_named_like_our_lights"]


@pytest.mark.parametrize("name", HEADLESS_SCENES)
def test_hostile_scene_through_the_headless_script(addon, tmp_path, name):
    build(name)
    scene_file = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_file))
    script = str(ROOT / "addon" / "light_transfer" / "headless.py")
    blender = bpy.app.binary_path
    if not (blender and pathlib.Path(blender).name.lower().startswith("blender")):
        # The bpy module: open the file in this process's way, through a small wrapper.
        wrapper = tmp_path / "open_then_headless.py"
        wrapper.write_text(
            "import runpy, sys, bpy\n"
            f"bpy.ops.wm.open_mainfile(filepath={str(scene_file)!r})\n"
            f"sys.argv = [{script!r}, '--'] + sys.argv[sys.argv.index('--') + 1:]\n"
            f"runpy.run_path({script!r}, run_name='__main__')\n")
        command = [sys.executable, str(wrapper), "--"]
    else:
        command = [blender, "-b", str(scene_file), "--python-exit-code", "1", "--python",
                   script, "--"]
    out, report = tmp_path / "out.blend", tmp_path / "report.json"
    r = subprocess.run([*command, "--save", str(out), "--report", str(report), "--quiet"],
                       capture_output=True, text=True, timeout=600)
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    kind, expected = EXPECTED[name]
    data = json.loads(report.read_text())
    if kind == "error":
        assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
        lines = [line for line in r.stderr.splitlines() if "light_transfer: error" in line]
        assert len(lines) == 1 and expected in lines[0], r.stderr[-2000:]
        assert not data["ok"] and not out.exists()
    else:
        assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
        assert data["ok"] and set(data["lights_per_target"]) >= expected, data
        bpy.ops.wm.open_mainfile(filepath=str(out))
        assert {o.parent.name for o in generated_lights()} == expected


def test_segment_example_keeps_the_per_object_methods(open_sample):
    """With segment_example the example's objects are cut into segments the core numbers; each
    object's method override now reaches every one of its segments (it was dropped)."""
    from light_transfer.blender import operators, scene_io

    scene = open_sample("bridge")
    settings = scene.light_transfer
    settings.segment_example = True
    parts, _ = scene_io.example_objects(settings.example)
    methods = {}
    for index, obj in enumerate(parts):
        obj.light_transfer_method = ("synthesis", "mst")[index % 2]
        methods[obj.name] = obj.light_transfer_method
    for flip in (False, True):
        if flip:  # the other way round: the methods follow the objects, not an order
            for obj in parts:
                obj.light_transfer_method = "mst" if methods[obj.name] == "synthesis" else \
                    "synthesis"
                methods[obj.name] = obj.light_transfer_method
        assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
        report = operators.LAST_REPORT["core"]
        segments = [p for p in report["example_parts"] if p.get("method_source")]
        assert len(segments) >= 1, report["example_parts"]
        for part in segments:
            assert part["method_source"] == "override", part
            assert part["method"] == methods[part["mesh_name"]], part
        used = {scene_io.transferred_method(o) for o in generated_lights()}
        assert used and used <= set(methods.values())
