"""Output modes (output_modes.py): instanced lights and glowing points stand for the same lights
as point lights (count, position, colour), follow Clear and re-runs, roll back exactly, and
light a Cycles render."""

import bpy
import numpy as np
import pytest
from helpers import snapshot
from light_transfer import api
from light_transfer.blender import operators, output_modes, scene_io

MODES = output_modes.OUTPUT_IDS
RUN_KEY = "light_transfer_run"


def _made():
    """(objects, meshes, materials, lights, collections) carrying the add-on's run key."""
    return tuple(sorted(d.name for d in coll if RUN_KEY in d) for coll in (
        bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.lights)) + (
        sorted(c.name for c in bpy.data.collections if "light_transfer_role" in c),)


def _full_snapshot():
    state = snapshot()
    state["materials"] = sorted(m.name for m in bpy.data.materials)
    state["made"] = _made()
    return state


def _emitted():
    """(target, x, y, z, r, g, b, power) per light as the scene renders it, read without the
    add-on's bookkeeping: light instances from the evaluated depsgraph (point lights and vertex
    instances alike), and octahedra (6 vertices each) of the glowing meshes."""
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    rows = []
    for inst in depsgraph.object_instances:
        obj = inst.object
        original = obj.original
        if obj.type == "LIGHT" and RUN_KEY in original:
            parent = original.parent
            if not inst.is_instance and parent is not None and parent.instance_type == "VERTS":
                continue  # renders hide an instancer's child (checked by the renders below)
            target = original.get("light_transfer_target")
            rows.append((target, *np.array(inst.matrix_world.translation), *obj.data.color,
                         obj.data.energy))
        elif obj.type == "MESH" and original.get("light_transfer_output") == "EMISSIVE":
            mesh = original.data
            co = np.empty(len(mesh.vertices) * 3)
            mesh.vertices.foreach_get("co", co)
            matrix = np.array(original.matrix_world)
            world = co.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3]
            centres = world.reshape(-1, 6, 3).mean(axis=1)
            color = np.empty(len(mesh.vertices) * 4)
            mesh.attributes[output_modes.COLOR_ATTR].data.foreach_get("color", color)
            strength = np.empty(len(mesh.vertices))
            mesh.attributes[output_modes.STRENGTH_ATTR].data.foreach_get("value", strength)
            size = np.linalg.norm(world[0::6] - centres, axis=1)
            power = strength[0::6] * np.pi * 4 * np.sqrt(3) * size**2
            for c, rgb, p in zip(centres, color.reshape(-1, 6, 4)[:, 0, :3], power, strict=True):
                rows.append((original["light_transfer_target"], *c, *rgb, p))
    return sorted((t, *np.round(np.array(v, np.float64), 3).tolist()) for t, *v in rows)


def _run(mode, **kwargs):
    bpy.context.scene.light_transfer.output = mode
    assert bpy.ops.light_transfer.transfer(**kwargs) == {"FINISHED"}
    return bpy.context.window_manager.light_transfer_last.lights_created


@pytest.mark.parametrize("sample", ["street", "lampposts"])
def test_every_mode_stands_for_the_point_lights(open_sample, sample):
    open_sample(sample)
    created = _run("POINT_LIGHTS")
    reference = _emitted()
    assert created == len(reference) > 0
    for mode in MODES[1:]:
        scene_io.clear_all()
        assert _made() == ([], [], [], [], [])
        assert _run(mode) == created
        objects = scene_io.generated_objects()
        assert scene_io.light_count(objects) == created
        assert len(objects) < created / 2, "far fewer objects than lights"
        got = _emitted()
        assert [r[0] for r in got] == [r[0] for r in reference]
        assert np.allclose(np.array([r[1:] for r in got]), np.array([r[1:] for r in reference]),
                           atol=2e-3, rtol=1e-3), mode
        for obj in objects:  # the same metadata as a point light
            for key in ("light_transfer_run", "light_transfer_target",
                        "light_transfer_example_part", "light_transfer_layout"):
                assert obj.get(key), (obj.name, key)
            assert obj["light_transfer_run"] == f"run-{bpy.context.scene.light_transfer.run_count}"


@pytest.mark.parametrize("mode", MODES)
def test_rerun_replaces_and_clear_removes(open_sample, mode):
    open_sample("bridge")
    created = _run(mode)
    first = _made()
    assert _run(mode) == created
    assert _made() == first, "a re-run replaces, with the same names"
    assert not [n for names in first for n in names if "." in n]
    other = MODES[(MODES.index(mode) + 1) % len(MODES)]
    _run(other)  # switching modes replaces the earlier mode's output
    assert {o.get("light_transfer_output", "POINT_LIGHTS")
            for o in scene_io.generated_objects()
            if o.type != "LIGHT" or "light_transfer_output" not in o} == {other}
    assert scene_io.light_count(scene_io.generated_objects()) == created
    assert not [d for d in (*bpy.data.meshes, *bpy.data.materials, *bpy.data.lights)
                if RUN_KEY in d and d.users == 0], "nothing left unused"
    assert scene_io.clear_all() == created
    assert _made() == ([], [], [], [], [])


@pytest.mark.parametrize("mode", MODES)
def test_cancel_while_writing_restores_the_scene(open_sample, mode):
    scene = open_sample("street")
    _run(MODES[(MODES.index(mode) + 2) % len(MODES)])  # something earlier to replace
    before = _full_snapshot()
    settings = scene.light_transfer
    targets = scene_io.target_candidates(bpy.context, "COLLECTION", settings.target_collection,
                                         settings.example)
    inputs = scene_io.read_inputs(bpy.context, settings.example, targets)
    job = operators.Job(inputs, operators.properties.options_from(settings))
    job.run()
    writer = output_modes.make_writer(mode, scene, inputs, job.result, "run-9")
    writer.CHECK_EVERY = 1
    assert not writer.step(0.0)  # part written, as the modal loop leaves it on Esc
    writer.rollback()
    assert _full_snapshot() == before


@pytest.mark.parametrize("mode", MODES[1:])
def test_a_failed_write_leaves_the_scene_as_it_was(open_sample, mode, monkeypatch):
    open_sample("street")
    _run(mode)
    before = _full_snapshot()
    build = "_instanced" if mode == "INSTANCED" else "_emissive"
    original = getattr(output_modes.MeshOutputWriter, build)
    calls = []

    def failing(self, target, ks):
        calls.append(target)
        if len(calls) == 2:
            raise RuntimeError("disk full")
        return original(self, target, ks)

    monkeypatch.setattr(output_modes.MeshOutputWriter, build, failing)
    with pytest.raises(RuntimeError, match="writing the lights failed: disk full"):
        bpy.ops.light_transfer.transfer(insertion_factor=1.5)  # background: errors raise
    assert "disk full" in bpy.context.window_manager.light_transfer_last.message
    assert _full_snapshot() == before


def test_unknown_mode_is_a_clear_error(open_sample):
    scene = open_sample("bridge")
    with pytest.raises(ValueError, match="output: unknown mode 'SPARKS'"):
        output_modes.make_writer("SPARKS", scene, None, None, "run-1")


# ---------------------------------------------------------------------------------------------
# Renders: a ground plane lit only by two transferred lights, 32 x 32 pixels, Cycles on the CPU.


def _lit_plane_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    mesh = bpy.data.meshes.new("Ground")
    mesh.from_pydata([(-4, -4, 0), (4, -4, 0), (4, 4, 0), (-4, 4, 0)], [], [(0, 1, 2, 3)])
    ground = bpy.data.objects.new("Ground", mesh)
    scene.collection.objects.link(ground)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location = (0, 0, 8)
    scene.collection.objects.link(camera)
    scene.camera = camera
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 16
    scene.cycles.use_denoising = False  # Debian's Cycles has no denoiser
    scene.cycles.device = "CPU"
    scene.render.resolution_x = scene.render.resolution_y = 32
    scene.render.resolution_percentage = 100
    if scene.world is not None:
        scene.world = None  # black
    lights = api.Lights(np.array([(-2.0, 0.0, 0.5), (2.0, 0.0, 0.5)]),
                        np.array([(1.0, 0.5, 0.2), (1.0, 0.5, 0.2)]), np.array([60.0, 60.0]),
                        np.array([0.1, 0.1]))
    result = api.TransferResult(lights, np.zeros(2, np.int64), np.zeros(2, np.int64),
                                ["mst", "mst"], {})
    inputs = scene_io.Inputs([], [], lights, [], [ground], {}, {}, ["Lamp"])
    return scene, inputs, result


def _render(scene, path):
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(str(path))
    pixels = np.array(image.pixels[:]).reshape(32, 32, 4)[..., :3]
    bpy.data.images.remove(image)
    return pixels


@pytest.mark.parametrize("mode", MODES)
def test_each_mode_lights_a_cycles_render(mode, tmp_path):
    scene, inputs, result = _lit_plane_scene()
    dark = _render(scene, tmp_path / "dark.png")
    assert dark.max() < 0.02, "nothing lights the plane before the run"
    writer = output_modes.make_writer(mode, scene, inputs, result, "run-1")
    writer.step()
    writer.commit()
    lit = _render(scene, tmp_path / f"{mode}.png")
    # Camera at 8 m with a 50 mm lens sees about 5.8 m: x = -2 and 2 fall near columns 5 and 26.
    left, right = lit[10:22, 2:9].mean(), lit[10:22, 23:30].mean()
    assert left > 0.1 and right > 0.1, (mode, left, right)
    assert lit[..., 0].mean() > lit[..., 2].mean(), "orange light"
    if mode == "INSTANCED":  # the same light as point lights, within the noise of 16 samples
        scene_io.clear_all()
        writer = output_modes.make_writer("POINT_LIGHTS", scene, inputs, result, "run-2")
        writer.step()
        writer.commit()
        point = _render(scene, tmp_path / "point.png")
        assert abs(point.mean() - lit.mean()) < 0.1 * point.mean(), (point.mean(), lit.mean())
