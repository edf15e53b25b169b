"""Writing at scale: re-runs that keep names, stepwise writing (the modal path) that gives the
same lights, rollback after a partial write, removal in chunks, linked duplicates read once,
and the headless script's progress lines.  Speed is measured by benchmarks/bench_blender.py."""

import importlib.util
import io

import bpy
import numpy as np
from conftest import ROOT
from helpers import generated_lights, snapshot
from light_transfer.blender import operators, properties, scene_io


def _state():
    return sorted((o.name, o.data.name, o.parent.name,
                   tuple(round(x, 5) for x in o.matrix_world.translation)) for o in
                  generated_lights())


def _job(scene):
    settings = scene.light_transfer
    targets = scene_io.target_candidates(bpy.context, "COLLECTION", settings.target_collection,
                                         settings.example)
    inputs = scene_io.read_inputs(bpy.context, settings.example, targets)
    job = operators.Job(inputs, properties.options_from(settings))
    job.run()
    assert job.error is None
    return job


def test_rerun_keeps_every_name_and_datablock(open_sample):
    open_sample("street")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    first = _state()
    objects = {o.name: o.as_pointer() for o in generated_lights()}
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    assert _state() == first
    assert not [name for name, *_ in first if "." in name], "no .001 suffixes"
    # The same objects were reused in place, not removed and made again.
    assert {o.name: o.as_pointer() for o in generated_lights()} == objects
    assert {o["light_transfer_run"] for o in generated_lights()} == {"run-2"}
    assert not [d.name for d in bpy.data.lights if "light_transfer_run" in d and "." in d.name]


def test_rerun_with_fewer_lights_numbers_them_from_one(open_sample):
    open_sample("bridge")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    before = len(generated_lights())
    assert bpy.ops.light_transfer.transfer(insertion_factor=0.5) == {"FINISHED"}
    made = generated_lights()
    assert 0 < len(made) < before
    for target in {o.parent for o in made}:
        names = sorted(o.name for o in made if o.parent == target)
        assert names == sorted(f"{target.name} light {i}" for i in range(1, len(names) + 1))
    assert len(bpy.data.objects) == len({o.name for o in bpy.data.objects})


def test_stepwise_writing_gives_the_same_lights(open_sample):
    scene = open_sample("street")
    job = _job(scene)
    writer = scene_io.LightWriter(scene, job.inputs, job.result, "run-1")
    steps = 1
    while not writer.step(0.0):  # one clock check per CHECK_EVERY lights
        steps += 1
        assert 0 < writer.fraction < 1
    writer.commit()
    stepped = _state()
    assert steps >= len(job.result.lights) // scene_io.LightWriter.CHECK_EVERY > 0
    scene_io.clear_all()
    scene_io.write_lights(scene, job.inputs, job.result, "run-1")
    assert _state() == stepped


def test_rollback_after_a_partial_rewrite_restores_the_scene(open_sample):
    """Cancelling while lights are written (Esc in the modal loop) on a re-run that has already
    reused and changed some earlier lights and made new ones."""
    scene = open_sample("bridge")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    before = snapshot()
    settings = scene.light_transfer
    settings.insertion_factor = 2.0  # more lights: reused ones change, new ones are made
    job = _job(scene)
    settings.insertion_factor = 1.0
    writer = scene_io.LightWriter(scene, job.inputs, job.result, "run-2")
    writer.CHECK_EVERY = 5
    assert not writer.step(0.0)
    for _ in range(40):
        if writer.step(0.0):
            break
    assert writer._reused and writer._created
    writer.rollback()
    assert snapshot() == before


def test_chunked_removal_removes_everything_in_growing_chunks(empty_scene):
    data = bpy.data.lights.new("shared", "POINT")
    objects = [bpy.data.objects.new(f"L {k:05d}", data) for k in range(3000)]
    counts = list(scene_io.remove_ids(objects, chunk_seconds=0.05))
    assert counts[-1] == 3000 and counts == sorted(counts)
    assert not [o for o in bpy.data.objects if o.name.startswith("L ")]
    assert bpy.data.lights["shared"].users == 0


def test_linked_duplicates_are_read_once_and_placed_in_world_space(open_sample):
    open_sample("street")
    source = bpy.data.objects["Building 1"]
    copies = []
    for k in range(3):
        copy = source.copy()  # a linked duplicate: same mesh datablock
        copy.location.x += 40.0 * (k + 1)
        copy.rotation_euler.z = 0.3 * k
        bpy.context.scene.collection.objects.link(copy)
        copies.append(copy)
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    cache = {}
    for obj in [source, *copies]:
        shared = scene_io.world_mesh(obj, depsgraph, cache)
        alone = scene_io.world_mesh(obj, depsgraph)
        assert np.allclose(shared.vertices, alone.vertices, atol=1e-9)
        assert np.array_equal(shared.faces, alone.faces)
    assert list(cache) == [source.data.name_full]
    source.modifiers.new("Bevel", "BEVEL")  # a modified object is read on its own
    cache.clear()
    bpy.context.view_layer.update()
    scene_io.world_mesh(source, bpy.context.evaluated_depsgraph_get(), cache)
    assert cache == {}


def test_headless_prints_stage_and_percent_lines(open_sample, tmp_path):
    open_sample("lampposts")
    spec = importlib.util.spec_from_file_location(
        "light_transfer_headless", ROOT / "addon" / "light_transfer" / "headless.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    stream = io.StringIO()
    printer = module.ProgressPrinter(every=0.0, stream=stream)
    operators.PROGRESS_LISTENERS.append(printer)
    try:
        assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    finally:
        operators.PROGRESS_LISTENERS.remove(printer)
    lines = stream.getvalue().splitlines()
    assert lines[0].split()[-2:] == ["scene", "0%"]
    assert any("writing lights 100%" in line for line in lines)
    # The stretches that used to print nothing (issue 8 item 5): intake, orienting, the commit
    # and the view layer's update after the lights are written.
    stages = " | ".join(lines)
    for stage in ("mesh intake", "orienting open parts", "committing the lights",
                  "updating the view layer"):
        assert stage in stages, stage
    assert len(lines) >= 4 and all(line.startswith("light_transfer:") for line in lines)
