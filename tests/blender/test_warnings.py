"""A lit target whose pair the core warns about (a voxel the run's budget keeps coarser than the
example's light spacing) says so in Last Run, in the operator's report and in LAST_REPORT."""

import bpy
from light_transfer.blender import operators


def _box(name, size, collection):
    sx, sy, sz = size
    vertices = [(x, y, z) for x in (0, sx) for y in (0, sy) for z in (0, sz)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(vertices, [], faces)
    obj = bpy.data.objects.new(name, mesh)
    collection.objects.link(obj)
    return obj


def _plate_scene(voxel_budget):
    """An 8 × 5 plate lit on a 0.4 lattice, a copy stretched 1.5× as the target, synthesis at
    resolution 16 (METHOD voxel 0.75 on the target, above the spacing)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    example = bpy.data.collections.new("Example")
    scene.collection.children.link(example)
    _box("Plate", (8, 5, 0.2), example)
    x = 0.2
    while x < 8:
        y = 0.2
        while y < 5:
            light = bpy.data.objects.new(f"L{x:.1f}_{y:.1f}", bpy.data.lights.new("L", "POINT"))
            light.location = (x, y, 0.25)
            example.objects.link(light)
            y += 0.4
        x += 0.4
    targets = bpy.data.collections.new("Targets")
    scene.collection.children.link(targets)
    target = _box("Wide", (12, 5, 0.2), targets)
    target.location.x = 20
    settings = scene.light_transfer
    settings.example = example
    settings.method = "synthesis"
    settings.resolution = 16
    settings.segment_targets = False
    settings.reuse_copies = False
    settings.voxel_budget = voxel_budget
    settings.target_collection = targets
    settings.target_source = "COLLECTION"
    return scene


def test_a_budget_too_small_for_the_spacing_warns_in_last_run():
    scene = _plate_scene(voxel_budget=1000)
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    run = scene.light_transfer.last_run
    assert run.lights_created > 0 and run.targets_lit == 1
    assert run.warnings.startswith("Wide: ") and "voxel_budget" in run.warnings, run.warnings
    assert not run.skipped
    assert "voxel_budget" in operators.LAST_REPORT["warnings"]["Wide"]
    assert bpy.context.window_manager.light_transfer_last.warnings == run.warnings


def test_no_warning_where_the_budget_allows_the_spacing():
    scene = _plate_scene(voxel_budget=10_000_000)
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    run = scene.light_transfer.last_run
    assert run.lights_created > 0 and run.warnings == ""
    assert operators.LAST_REPORT["warnings"] == {}
