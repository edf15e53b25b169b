"""The sample files as a user opens them: every 3D view looks through the scene's camera and the
camera sees the examples and targets; night_town's four example / target pairs (Kenney kits)
light through the operator with the options of scripts/demo.sh."""

import bpy
import numpy as np
import pytest
from bpy_extras.object_utils import world_to_camera_view
from helpers import SAMPLE_NAMES, generated_lights, surface_distance
from mathutils import Vector

ALL_SAMPLES = (*SAMPLE_NAMES, "night_town")
NIGHT_TOWN = {  # target collection: (example collection, operator options as in scripts/demo.sh)
    "Buildings": ("Example Buildings", dict(method="synthesis", segment_targets=False,
                                            resolution=48, max_match_distance=2.0)),
    "Lamp Posts": ("Example Lamp Posts", dict(method="auto", segment_targets=False)),
    "Fences": ("Example Fences", dict(method="mst", segment_targets=False,
                                      max_match_distance=2.0)),
    "Towers": ("Example Towers", dict(method="mst", segment_targets=False, resolution=48,
                                      max_match_distance=2.0)),
}


def subjects(scene):
    """Mesh objects of the example and target collections (not the ground or the road)."""
    names = {"Example", "Targets", *NIGHT_TOWN, *(e for e, _ in NIGHT_TOWN.values())}
    return [o for c in bpy.data.collections if c.name in names for o in c.objects
            if o.type == "MESH"]


def seen(scene, camera, obj):
    """Whether a ray from the camera reaches obj first for some of its vertices in the frame."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    origin = camera.matrix_world.translation
    centre = sum((obj.matrix_world @ Vector(c) for c in obj.bound_box), Vector()) / 8
    verts = [obj.matrix_world @ v.co for v in obj.data.vertices]
    for p in verts[:: max(1, len(verts) // 40)]:
        target = p + 0.02 * (centre - p)
        ndc = world_to_camera_view(scene, camera, target)
        if not (0 <= ndc.x <= 1 and 0 <= ndc.y <= 1 and ndc.z > 0):
            continue
        hit, _, _, _, first, _ = scene.ray_cast(depsgraph, origin, (target - origin).normalized())
        if hit and first.name == obj.name:
            return True
    return False


@pytest.mark.parametrize("sample", ALL_SAMPLES)
def test_sample_opens_through_a_camera_that_sees_its_subject(open_sample, sample):
    scene = open_sample(sample)
    views = [s for screen in bpy.data.screens for a in screen.areas if a.type == "VIEW_3D"
             for s in a.spaces if s.type == "VIEW_3D"]
    assert views, "no 3D view in the file"
    assert all(v.region_3d.view_perspective == "CAMERA" for v in views)
    camera = scene.camera
    assert camera is not None
    objects = subjects(scene)
    assert len(objects) >= 4
    hidden = [o.name for o in objects if not seen(scene, camera, o)]
    examples = [o.name for o in objects if o.users_collection[0].name.startswith("Example")]
    assert not set(hidden) & set(examples), f"examples out of sight: {hidden}"
    assert len(hidden) <= len(objects) // 5, f"out of sight: {hidden}"


@pytest.mark.parametrize("targets", list(NIGHT_TOWN))
def test_night_town_lights_every_target_by_transfer(open_sample, targets):
    scene = open_sample("night_town")
    example, options = NIGHT_TOWN[targets]
    example_lights = [o for o in bpy.data.collections[example].objects if o.type == "LIGHT"]
    assert example_lights, "the sample's example is lit by hand"
    result = bpy.ops.light_transfer.transfer(example=example, targets=targets, **options)
    assert result == {"FINISHED"}
    bpy.context.view_layer.update()  # world matrices as a saved and reopened file has them
    made = generated_lights()
    target_objects = [o for o in bpy.data.collections[targets].objects if o.type == "MESH"]
    per_target = {o.name: [m for m in made if m.parent is o] for o in target_objects}
    assert all(per_target.values()), {k: len(v) for k, v in per_target.items()}
    # Every light sits at the example's distance from its target's surface, give or take.
    ex_meshes = [o for o in bpy.data.collections[example].objects if o.type == "MESH"]
    ex_off = surface_distance(ex_meshes, [o.matrix_world.translation for o in example_lights])
    assert ex_off.max() < 0.5, "the example's lights sit on the example"
    for obj, lights in per_target.items():
        off = surface_distance([bpy.data.objects[obj]], [m.matrix_world.translation
                                                         for m in lights])
        assert np.all(off <= ex_off.max() + 0.2), (obj, off.max(), ex_off.max())
    assert len(made) < 4 * len(example_lights) * len(target_objects)
    assert scene.camera is not None
