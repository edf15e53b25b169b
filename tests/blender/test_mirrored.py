"""Mirrored objects (a world matrix of negative determinant): their world mesh has its winding
reversed so that normals point outwards, and a mirrored copy of a lit example gets the example's
lights mirrored, on the outside (issue 10 item 3, Blender half)."""

import bpy
import numpy as np
import pytest
from helpers import bbox_longest_side, example_lights, example_parts, generated_lights
from light_transfer.blender import scene_io
from mathutils import Matrix


def _signed_volume(mesh):
    """Volume enclosed by a closed mesh: positive when its normals point outwards."""
    v = np.asarray(mesh.vertices, np.float64)
    f = np.asarray(mesh.faces, np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def _mirrored_copy(obj, name, axis, offset):
    copy = bpy.data.objects.new(name, obj.data)  # a linked copy: the same mesh datablock
    bpy.context.scene.collection.objects.link(copy)
    scale = [1.0, 1.0, 1.0]
    scale[axis] = -1.0
    mirror = Matrix.Diagonal((*scale, 1.0))
    motion = Matrix.Translation(offset) @ mirror
    copy.matrix_world = motion @ obj.matrix_world
    bpy.context.view_layer.update()
    return copy, motion


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_mirrored_world_mesh_keeps_normals_outwards(open_sample, axis):
    open_sample("street")
    source = bpy.data.objects["Building 1"]
    copy, _ = _mirrored_copy(source, "Mirrored", axis, (0.0, 60.0, 0.0))
    assert copy.matrix_world.determinant() < 0
    depsgraph = bpy.context.evaluated_depsgraph_get()
    for cache in (None, {}):  # read alone and through the linked-duplicate cache
        original = scene_io.world_mesh(source, depsgraph, cache)
        mirrored = scene_io.world_mesh(copy, depsgraph, cache)
        assert _signed_volume(original) > 0
        assert _signed_volume(mirrored) == pytest.approx(_signed_volume(original), rel=1e-6)
    # Each mirrored triangle's normal is the mirror image of the original's.
    def normals(mesh):
        v, f = mesh.vertices, mesh.faces
        n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    flip = np.ones(3)
    flip[axis] = -1.0
    assert np.allclose(normals(mirrored), normals(original) * flip, atol=1e-6)


def test_mirrored_copy_of_the_example_gets_mirrored_lights_outside(open_sample):
    scene = open_sample("bridge")
    settings = scene.light_transfer
    (part,) = example_parts(settings.example)
    copy, motion = _mirrored_copy(part, "Mirrored Bridge", 0, (30.0, -45.0, 0.0))
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == copy)
    assert bpy.ops.light_transfer.transfer(use_selected=True) == {"FINISHED"}
    made = [o for o in generated_lights() if o.parent == copy]
    expected = np.array([tuple(motion @ o.matrix_world.translation)
                         for o in example_lights(settings.example)])
    got = np.array([tuple(o.matrix_world.translation) for o in made])
    voxel = bbox_longest_side(copy) / settings.resolution
    nearest = np.linalg.norm(expected[:, None, :] - got[None, :, :], axis=2).min(axis=1)
    found = (nearest <= 1.5 * voxel).mean()
    print(f"\nmirrored bridge: {found:.1%} found, {len(got)} lights for {len(expected)}")
    assert found >= 0.95, f"{found:.0%} of the mirrored example lights were reproduced"
    assert 0.95 * len(expected) <= len(got) <= 1.05 * len(expected)
    # Outside: each light lies on the side its nearest face's (outward) normal points to, as the
    # example's lights do on the example.
    depsgraph = bpy.context.evaluated_depsgraph_get()

    def sides(obj, points):
        mesh = scene_io.world_mesh(obj, depsgraph)
        v, f = mesh.vertices, mesh.faces
        centres = v[f].mean(axis=1)
        n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        k = np.linalg.norm(points[:, None, :] - centres[None], axis=2).argmin(axis=1)
        return np.einsum("ij,ij->i", points - centres[k], n[k]) > 0

    example_side = sides(part, np.array([tuple(o.matrix_world.translation)
                                         for o in example_lights(settings.example)]))
    assert example_side.mean() > 0.8  # most example lights are outside (nearest-centre test)
    assert sides(copy, got).mean() >= example_side.mean() - 0.05
