"""The add-on in real Blender: registration, the operator on every sample, replacement, user
lights, failures that leave the scene unchanged, clearing and unregistering."""

import bpy
import numpy as np
import pytest
from helpers import (
    SAMPLE_NAMES,
    bbox_longest_side,
    example_lights,
    example_parts,
    generated_lights,
    listing_difference,
    mesh_area,
    scene_listing,
    snapshot,
    surface_distance,
)
from light_transfer import api
from light_transfer.blender import operators, properties


def targets_of(scene):
    return sorted((o for o in scene.light_transfer.target_collection.all_objects
                   if o.type == "MESH"), key=lambda o: o.name)


# Lights per target against the example's, from the method: pattern synthesis (street) and the
# MST (bridge) keep the example's light spacing, so a target's count follows its surface area
# (lights / (example lights x area ratio) measured 0.94-1.09 on both, the margin covers the
# quilting's block rounding and the strings' ends); the lamp posts' lights sit on the heads only,
# of nearly one size whatever the post, so their count is the example's (6-7 of 6 measured).
# Street: the facade lattice lays whole columns, so a narrow wall keeps 0.79-0.86 of the
# example's density (README Known limits).  Lamp posts: the ring of 6 keeps its spacing in world
# units on the larger shade head, which takes 8.
# street: lights per m^2 of the whole mesh, roofs included; Building 3 (9 x 10 x 30) has less roof
# than the example, and its 9 m walls take 4 columns (facade lattice: wall density 1.08): 1.21.
DENSITY_RANGE = {"street": (0.75, 1.25), "bridge": (0.85, 1.2)}
COUNT_SLACK = {"lampposts": 2}


def by_target(lights):
    groups = {}
    for obj in lights:
        groups.setdefault(obj.parent.name if obj.parent else "", []).append(obj)
    return groups


def test_register_defines_operators_and_settings_named_as_transfer_options(empty_scene):
    assert bpy.ops.light_transfer.transfer.poll()
    assert bpy.ops.light_transfer.clear.poll()
    rna = bpy.ops.light_transfer.transfer.get_rna_type()
    settings = bpy.context.scene.light_transfer
    defaults = api.TransferOptions()
    for name in properties.OPTION_NAMES:
        value = getattr(settings, name)
        expected = getattr(defaults, name)
        if isinstance(expected, float):
            assert value == pytest.approx(expected, rel=1e-6), name
        else:
            assert value == expected, name
        assert name in rna.properties, f"operator lacks option {name}"
    fields = {f.name for f in __import__("dataclasses").fields(api.TransferOptions)}
    assert fields - set(properties.OPTION_NAMES) == {"method_overrides"}


@pytest.mark.parametrize("sample", SAMPLE_NAMES)
def test_transfer_on_sample_lights_every_target_near_its_surface(open_sample, sample):
    scene = open_sample(sample)
    settings = scene.light_transfer
    example = settings.example
    ex_lights = example_lights(example)
    ex_parts = example_parts(example)
    ex_positions = [tuple(o.matrix_world.translation) for o in ex_lights]
    ex_offset = surface_distance(ex_parts, ex_positions).max()
    ex_area = mesh_area(ex_parts)
    ex_keys = {(tuple(round(c, 4) for c in o.data.color), round(o.data.energy, 4))
               for o in ex_lights}

    result = bpy.ops.light_transfer.transfer()
    assert result == {"FINISHED"}
    made = generated_lights()
    groups = by_target(made)
    targets = targets_of(scene)
    assert set(groups) == {t.name for t in targets}, "every target gets lights, nothing else"
    for target in targets:
        lights = groups[target.name]
        if sample in DENSITY_RANGE:
            low, high = DENSITY_RANGE[sample]
            density = len(lights) / (len(ex_lights) * mesh_area([target]) / ex_area)
            assert low <= density <= high, (target.name, len(lights), density)
        else:
            slack = COUNT_SLACK[sample]
            assert abs(len(lights) - len(ex_lights)) <= slack, (target.name, len(lights))
        voxel = bbox_longest_side(target) / settings.resolution
        positions = [tuple(o.matrix_world.translation) for o in lights]
        distance = surface_distance([target], positions)
        assert distance.max() <= ex_offset + 2.5 * voxel, (target.name, distance.max())
        for obj in lights:
            assert obj.parent == target
            assert obj.users_collection[0].get("light_transfer_role") == "target"
            assert obj["light_transfer_layout"] in api.METHODS[1:]
            assert obj["light_transfer_example_part"] in {p.name for p in ex_parts}
        # Moving the target moves its lights (parented, world position kept at creation).
        before = np.array(positions)
        target.location.z += 10.0
        bpy.context.view_layer.update()
        after = np.array([tuple(o.matrix_world.translation) for o in lights])
        assert np.allclose(after - before, [0, 0, 10.0], atol=1e-4)
        target.location.z -= 10.0
    # Datablocks shared: one per distinct colour/energy/radius, all colours from the example.
    datas = {o.data for o in made}
    keys = {(tuple(round(c, 4) for c in d.color), round(d.energy, 4), round(d.shadow_soft_size, 4)
             if hasattr(d, "shadow_soft_size") else 0.0) for d in datas}
    assert len(datas) == len(keys)
    assert {k[:2] for k in keys} <= ex_keys
    assert len(datas) < len(made) or len(made) == 1
    last = bpy.context.window_manager.light_transfer_last
    assert last.ok and last.lights_created == len(made)
    assert operators.LAST_REPORT["lights_created"] == len(made)


def test_lamp_posts_light_only_the_heads(open_sample):
    scene = open_sample("lampposts")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    for target, lights in by_target(generated_lights()).items():
        obj = bpy.data.objects[target]
        top = max((obj.matrix_world @ v.co).z for v in obj.data.vertices)
        heights = [o.matrix_world.translation.z for o in lights]
        assert min(heights) > 0.75 * top, (target, min(heights), top)
    assert scene.light_transfer.run_count == 1


def test_rerun_replaces_rather_than_duplicates(open_sample):
    open_sample("bridge")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    first = sorted((o.parent.name, tuple(round(x, 5) for x in o.matrix_world.translation))
                   for o in generated_lights())
    data_count = len(bpy.data.lights)
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    made = generated_lights()
    second = sorted((o.parent.name, tuple(round(x, 5) for x in o.matrix_world.translation))
                    for o in made)
    assert second == first
    assert {o["light_transfer_run"] for o in made} == {"run-2"}
    assert len(bpy.data.lights) == data_count, "old datablocks are removed with their lights"
    roots = [c for c in bpy.data.collections if c.get("light_transfer_role") == "root"]
    assert len(roots) == 1


def test_rerun_on_one_target_keeps_the_others(open_sample):
    scene = open_sample("street")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    before = by_target(generated_lights())
    one = targets_of(scene)[0]
    kept = {name: sorted(o.name for o in objs) for name, objs in before.items() if name != one.name}
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == one)
    assert bpy.ops.light_transfer.transfer(use_selected=True) == {"FINISHED"}
    after = by_target(generated_lights())
    assert {n: sorted(o.name for o in objs) for n, objs in after.items() if n != one.name} == kept
    assert {o["light_transfer_run"] for o in after[one.name]} == {"run-2"}


def test_user_lights_survive_transfer_and_clear(open_sample):
    scene = open_sample("lampposts")
    target = targets_of(scene)[0]
    data = bpy.data.lights.new("User Lamp", type="POINT")
    user = bpy.data.objects.new("User Lamp", data)
    scene.collection.objects.link(user)
    user.parent = target
    user.location = (0.0, 0.0, 1.0)
    example_before = [tuple(o.matrix_world.translation) for o in
                      example_lights(scene.light_transfer.example)]
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    assert bpy.data.objects.get("User Lamp") is user and user.data is data
    assert bpy.ops.light_transfer.clear() == {"FINISHED"}
    assert bpy.data.objects.get("User Lamp") is user and bpy.data.lights.get("User Lamp")
    assert [tuple(o.matrix_world.translation) for o in
            example_lights(scene.light_transfer.example)] == example_before


def test_clear_removes_everything_it_made(open_sample):
    open_sample("street")
    before = snapshot()
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    assert generated_lights()
    assert bpy.ops.light_transfer.clear() == {"FINISHED"}
    after = snapshot()
    after["run_count"] = before["run_count"]
    assert after == before


@pytest.mark.parametrize("failure", ["absurd_resolution", "example_without_lights", "cancel"])
def test_failure_leaves_the_scene_unchanged(open_sample, failure):
    scene = open_sample("lampposts")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}  # earlier lights must stay too
    unlit = bpy.data.collections.new("Unlit")  # an example without lights
    scene.collection.children.link(unlit)
    unlit.objects.link(bpy.data.objects["Example Head"])
    before = scene_listing()
    if failure == "absurd_resolution":
        with pytest.raises(RuntimeError, match="Light Transfer"):
            bpy.ops.light_transfer.transfer(resolution=200_000, voxel_budget=1000)
    elif failure == "example_without_lights":
        with pytest.raises(RuntimeError, match="no point lights"):
            bpy.ops.light_transfer.transfer(example="Unlit")
    else:
        settings = scene.light_transfer
        from light_transfer.blender import scene_io

        targets = scene_io.target_candidates(bpy.context, "COLLECTION",
                                             settings.target_collection, settings.example)
        inputs = scene_io.read_inputs(bpy.context, settings.example, targets)
        job = operators.Job(inputs, properties.options_from(settings))
        job.cancel = True
        job.run()
        assert isinstance(job.error, light_transfer_native().Cancelled)
        assert operators._finish(Reporter(), bpy.context, job) == {"CANCELLED"}
        assert Reporter.messages and "cancelled" in Reporter.messages[-1]
    after = scene_listing()
    assert after == before, listing_difference(before, after)


class Reporter:
    messages = []

    def report(self, _kind, message):
        self.messages.append(message)


def light_transfer_native():
    from light_transfer import native

    return native()


def test_unregister_leaves_nothing_behind(addon):
    addon.unregister()
    try:
        assert not hasattr(bpy.types.Scene, "light_transfer")
        assert not hasattr(bpy.types.WindowManager, "light_transfer_last")
        assert not hasattr(bpy.types.Object, "light_transfer_method")
        leftovers = [n for n in dir(bpy.types) if n.upper().startswith(("LIGHTTRANSFER",
                                                                         "LIGHT_TRANSFER"))]
        assert leftovers == []
        assert [n for n in dir(bpy.ops.light_transfer) if not n.startswith("_")] == []
    finally:
        addon.register()
    assert hasattr(bpy.types.Scene, "light_transfer")


def test_worker_thread_reports_progress_and_cancels_midway(open_sample):
    """What invoke() does: the core on a worker thread while the main thread polls; a cancel
    once the first target has its lights (segmentation, shape descriptors, example preparation
    and one placement done) stops it with Cancelled and writes nothing."""
    import threading

    from light_transfer.blender import scene_io

    scene = open_sample("street")
    settings = scene.light_transfer
    targets = scene_io.target_candidates(bpy.context, "COLLECTION", settings.target_collection,
                                         settings.example)
    inputs = scene_io.read_inputs(bpy.context, settings.example, targets)
    before = scene_listing()
    stages = []

    class CancellingJob(operators.Job):
        def _progress(self, fraction, stage):
            stages.append((threading.current_thread().name, stage))
            if stage.startswith("transferred target"):
                self.cancel = True
            return super()._progress(fraction, stage)

    job = CancellingJob(inputs, properties.options_from(settings))
    worker = threading.Thread(target=job.run, name="light_transfer")
    worker.start()
    worker.join(timeout=120)
    assert not worker.is_alive()
    assert isinstance(job.error, light_transfer_native().Cancelled)
    assert stages and all(name != "MainThread" for name, _ in stages)
    seen = [stage for _, stage in stages]
    for stage in ("segmentation", "describing parts", "preparing example parts",
                  "transferring lights"):
        assert stage in seen, seen  # the work before the first placement was done
    placed = [s for s in seen if s.startswith("transferred target")]
    assert len(placed) == 1 and seen[-1] == placed[0], seen  # and nothing after the cancel
    assert operators._finish(Reporter(), bpy.context, job) == {"CANCELLED"}
    after = scene_listing()
    assert after == before, listing_difference(before, after)


def test_modifiers_are_applied_before_the_transfer(open_sample):
    """An Array modifier doubling a building's height: the lights cover the evaluated mesh."""
    scene = open_sample("street")
    building = bpy.data.objects["Building 1"]
    height = max(v.co.z for v in building.data.vertices)
    array = building.modifiers.new("Stack", "ARRAY")
    array.relative_offset_displace = (0.0, 0.0, 1.0)
    array.count = 2
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == building)
    assert bpy.ops.light_transfer.transfer(use_selected=True) == {"FINISHED"}
    lights = [o for o in generated_lights() if o.parent == building]
    heights = [o.matrix_world.translation.z for o in lights]
    assert max(heights) > 1.5 * height, (max(heights), height)
    voxel = bbox_longest_side(building) / scene.light_transfer.resolution
    example_offset = 0.2  # make_samples puts the window lights 0.2 off the walls
    distance = surface_distance([building], [tuple(o.matrix_world.translation) for o in lights])
    assert distance.max() <= example_offset + 2.5 * voxel


def _mesh_object(name, vertices, faces, collection):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(vertices, [], faces)
    obj = bpy.data.objects.new(name, mesh)
    collection.objects.link(obj)
    return obj


NAN = float("nan")


@pytest.mark.parametrize("case, expected", [
    ("example without lights", "the example collection 'Unlit' has no point lights"),
    ("NaN target", "target 'Bad': mesh intake: vertex 3 has a non-finite coordinate"),
    ("NaN example part", "example part 'Bad': mesh intake: vertex 3 has a non-finite"),
    ("zero-face target", "no target to light (Bad: its evaluated mesh has no faces)"),
    ("degenerate target", "target 'Bad': mesh intake: no non-degenerate triangle"),
])
def test_bad_input_is_one_sentence_naming_the_object(open_sample, case, expected):
    """Bad scenes fail with the reason in one line naming the object by its name (the core
    numbers the meshes; the operator names them), in the report and in the panel's line; no
    traceback, and the scene is unchanged."""
    scene = open_sample("lampposts")
    settings = scene.light_transfer
    bad = bpy.data.collections.new("Unlit" if case == "example without lights" else "Bad Set")
    scene.collection.children.link(bad)
    kwargs = {}
    if case == "example without lights":
        bad.objects.link(bpy.data.objects["Example Head"])
        kwargs["example"] = "Unlit"
    elif case == "NaN example part":  # a non-manifold fan with a NaN vertex, in the example
        _mesh_object("Bad", [(0, 0, 0), (1, 0, 0), (0, 1, 0), (NAN, 0, 0), (0, 0, 1)],
                     [(0, 1, 2), (0, 1, 3), (0, 1, 4), (1, 2, 3)], settings.example)
    else:
        kwargs["targets"] = "Bad Set"
        if case == "NaN target":
            _mesh_object("Bad", [(0, 0, 0), (1, 0, 0), (0, 1, 0), (NAN, NAN, NAN), (0, 0, 1)],
                         [(0, 1, 2), (0, 1, 3), (0, 1, 4), (1, 2, 3)], bad)
        elif case == "zero-face target":
            _mesh_object("Bad", [(0, 0, 0), (1, 0, 0)], [], bad)
        else:
            _mesh_object("Bad", [(0, 0, 0), (1, 0, 0), (2, 0, 0)], [(0, 1, 2)], bad)
    before = scene_listing()
    with pytest.raises(RuntimeError) as raised:
        bpy.ops.light_transfer.transfer(**kwargs)
    text = str(raised.value).strip()
    assert text.startswith("Error: Light Transfer: ") and "\n" not in text, text
    assert expected in text and "Traceback" not in text, text
    message = bpy.context.window_manager.light_transfer_last.message
    assert expected in message and "\n" not in message
    after = scene_listing()
    assert after == before, listing_difference(before, after)
