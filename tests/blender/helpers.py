"""Measurements shared by the Blender tests (independent of the add-on's own reading code)."""

import bpy
import numpy as np
from mathutils import Vector
from mathutils.bvhtree import BVHTree

RUN_KEY = "light_transfer_run"
SAMPLE_NAMES = ("street", "bridge", "lampposts")


def world_mesh(obj):
    """World-space vertices and triangles of obj's evaluated mesh, read without the add-on."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    if hasattr(mesh, "calc_loop_triangles"):
        mesh.calc_loop_triangles()
    matrix = np.array(evaluated.matrix_world, np.float64)  # float64 math (mathutils is float32)
    co = np.array([v.co[:] for v in mesh.vertices], np.float64).reshape(-1, 3)
    triangles = np.array([t.vertices[:] for t in mesh.loop_triangles], np.int32).reshape(-1, 3)
    evaluated.to_mesh_clear()
    return co @ matrix[:3, :3].T + matrix[:3, 3], triangles


def surface_distance(objects, points):
    """Distance from each point to the nearest surface of the objects (world units)."""
    trees = []
    for obj in objects:
        v, f = world_mesh(obj)
        trees.append(BVHTree.FromPolygons(v.tolist(), f.tolist()))  # plain floats and ints
    result = []
    for p in points:
        best = float("inf")
        for tree in trees:
            hit = tree.find_nearest(Vector(p))
            if hit[0] is not None:
                best = min(best, hit[3])
        result.append(best)
    return np.array(result)


def mesh_area(objects):
    total = 0.0
    for obj in objects:
        v, f = world_mesh(obj)
        a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
        total += 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    return total


def bbox_longest_side(obj):
    v, _ = world_mesh(obj)
    return float((v.max(axis=0) - v.min(axis=0)).max())


def generated_lights():
    return [o for o in bpy.data.objects if o.type == "LIGHT" and RUN_KEY in o.keys()]


def example_lights(collection):
    return [o for o in collection.all_objects if o.type == "LIGHT" and o.data.type == "POINT"]


def example_parts(collection):
    return [o for o in collection.all_objects if o.type == "MESH"]


def snapshot():
    """Everything a run may change: objects, light datablocks, collections, meshes, settings."""

    def matrix(m):
        return tuple(round(x, 6) for row in m for x in row)

    objects = sorted(
        (o.name, o.type, o.data.name if o.data else "", o.parent.name if o.parent else "",
         matrix(o.matrix_world), tuple(sorted(c.name for c in o.users_collection)),
         tuple(sorted(o.keys())))
        for o in bpy.data.objects)
    lights = sorted((d.name, tuple(round(c, 6) for c in d.color), round(d.energy, 6), d.users,
                     tuple(sorted(d.keys()))) for d in bpy.data.lights)
    collections = sorted((c.name, tuple(sorted(o.name for o in c.objects)),
                          tuple(sorted(ch.name for ch in c.children)), tuple(sorted(c.keys())))
                         for c in bpy.data.collections)
    scene = bpy.context.scene
    settings = scene.light_transfer
    return {
        "objects": objects,
        "lights": lights,
        "collections": collections,
        "meshes": sorted(m.name for m in bpy.data.meshes),
        "scene_children": sorted(c.name for c in scene.collection.children),
        "run_count": settings.run_count,
    }
