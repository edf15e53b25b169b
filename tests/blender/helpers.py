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


# ---------------------------------------------------------------------------------------------
# A full listing of the file's data, for the atomicity tests (tests/blender/test_atomic.py).

# bpy.data collections left out: the user interface (a run changes no screen, and background
# Blender and a window differ there), and the library/volatile bookkeeping of the file.
_UI_DATA = {"window_managers", "screens", "workspaces", "libraries", "batch_remove"}


_SEQUENCES = ("Vector", "Color", "Euler", "Quaternion", "bpy_prop_array")


def _plain(value):
    """A custom property or RNA value as plain, comparable Python (floats to 6 decimals)."""
    if isinstance(value, bpy.types.ID):
        return ("ID", type(value).__name__, value.name_full)
    if hasattr(value, "to_dict"):  # IDPropertyGroup
        return tuple(sorted((k, _plain(v)) for k, v in value.to_dict().items()))
    if hasattr(value, "to_list"):  # IDPropertyArray
        return tuple(_plain(v) for v in value.to_list())
    if isinstance(value, float):
        return "nan" if value != value else round(value, 6)  # NaN equals itself here
    if isinstance(value, (list, tuple)) or type(value).__name__ in _SEQUENCES:
        return tuple(_plain(v) for v in value)
    if type(value).__name__ == "Matrix":
        return tuple(_plain(tuple(row)) for row in value)
    return value


def _custom(block):
    """Custom properties of a datablock (name -> value).  Before Blender 5.0 the storage of a
    registered property group (Scene.light_transfer) is listed here too, created empty when it
    is first read; its values are listed by _rna(), so it is left out."""
    props = block.bl_rna.properties
    return tuple(sorted((key, _plain(block[key])) for key in block.keys()
                        if not (key in props and props[key].type == "POINTER")))


def _rna(struct, depth=0):
    """Every stored RNA property of a property group (nested groups listed inside)."""
    result = []
    for prop in struct.bl_rna.properties:
        name = prop.identifier
        if name == "rna_type":
            continue
        value = getattr(struct, name)
        if prop.type == "POINTER":
            if isinstance(value, bpy.types.ID) or value is None:
                result.append((name, _plain(value)))
            elif depth < 3:
                result.append((name, _rna(value, depth + 1)))
        elif prop.type != "COLLECTION":
            result.append((name, _plain(value)))
    return tuple(result)


def _tree(collection):
    """A collection, its objects and its children, nested."""
    return (collection.name, tuple(sorted(o.name for o in collection.objects)),
            tuple(_tree(c) for c in sorted(collection.children, key=lambda c: c.name)))


def _nodes(tree):
    if tree is None:
        return None
    nodes = tuple(sorted((n.name, n.bl_idname, n.label) for n in tree.nodes))
    links = tuple(sorted((lk.from_node.name, lk.from_socket.identifier, lk.to_node.name,
                          lk.to_socket.identifier) for lk in tree.links))
    return nodes, links


def _mesh(mesh):
    co = np.empty(len(mesh.vertices) * 3, np.float64)
    mesh.vertices.foreach_get("co", co)
    return (len(mesh.vertices), len(mesh.edges), len(mesh.polygons),
            _plain(round(float(np.abs(co).sum()), 4)),
            tuple(sorted(a.name for a in mesh.attributes)),
            tuple(m.name if m else "" for m in mesh.materials))


def _method(obj):
    """The per-part method of an example part (Object.light_transfer_method).  Not read on the
    add-on's own objects: before Blender 5.0 registered properties share the custom property
    storage, where those objects carry a string light_transfer_method tag that reading the enum
    would drop (its value is listed with the custom properties)."""
    return None if RUN_KEY in obj else getattr(obj, "light_transfer_method", None)


def scene_listing():
    """Everything a run could change, as plain data: every datablock of every type (name, users,
    fake user, custom properties); objects (type, data, parent, parent inverse, transforms,
    collections, visibility, selection, per-part method); the scene's collection hierarchy;
    collections, lights (type, colour, power, radius), meshes (counts, coordinate sum,
    attributes, materials), materials and node groups (nodes and links); the selection and the
    active object; the scene's Light Transfer settings including Last Run and the run count."""
    view_layer = bpy.context.view_layer
    view_layer.update()  # objects just linked get their view-layer bases (selection state)
    listing = {}
    for attr in dir(bpy.data):
        if attr.startswith("_") or attr in _UI_DATA:
            continue
        blocks = getattr(bpy.data, attr, None)
        if not isinstance(blocks, bpy.types.bpy_prop_collection):
            continue
        items = list(blocks)
        if items and not isinstance(items[0], bpy.types.ID):
            continue
        listing[f"ids.{attr}"] = sorted((b.name_full, b.users, b.use_fake_user, _custom(b))
                                        for b in items)
    listing["objects"] = sorted(
        (o.name, o.type, o.data.name if o.data else "", o.parent.name if o.parent else "",
         o.parent_type, _plain(o.matrix_parent_inverse), _plain(o.matrix_world),
         _plain(o.location), _plain(o.rotation_euler), _plain(o.scale),
         tuple(sorted(c.name for c in o.users_collection)), o.hide_viewport, o.hide_render,
         o.instance_type, o.select_get(view_layer=view_layer)
         if o.name in view_layer.objects else None,
         _method(o))
        for o in bpy.data.objects)
    listing["collections"] = sorted(
        (c.name, tuple(sorted(o.name for o in c.objects)),
         tuple(sorted(ch.name for ch in c.children)), c.hide_viewport, c.hide_render)
        for c in bpy.data.collections)
    listing["lights"] = sorted(
        (d.name, d.type, _plain(d.color), _plain(d.energy),
         _plain(getattr(d, "shadow_soft_size", 0.0))) for d in bpy.data.lights)
    listing["meshes"] = sorted((m.name, _mesh(m)) for m in bpy.data.meshes)
    listing["materials"] = sorted(
        (m.name, _nodes(m.node_tree), tuple(_plain(m.diffuse_color))) for m in bpy.data.materials)
    listing["node_groups"] = sorted((g.name, g.bl_idname, _nodes(g)) for g in bpy.data.node_groups)
    listing["scenes"] = sorted(
        (s.name, _tree(s.collection), _rna(s.light_transfer)) for s in bpy.data.scenes)
    listing["selection"] = sorted(o.name for o in view_layer.objects if o.select_get())
    active = view_layer.objects.active
    listing["active"] = active.name if active is not None else None
    return listing


def listing_difference(before, after):
    """The keys whose entries differ, with what was added and removed (for assertion messages)."""
    lines = []
    for key in sorted(set(before) | set(after)):
        a, b = before.get(key), after.get(key)
        if a == b:
            continue
        if isinstance(a, list) and isinstance(b, list):
            gone = [x for x in a if x not in b][:3]
            new = [x for x in b if x not in a][:3]
            lines.append(f"{key}: removed {gone} added {new}")
        else:
            lines.append(f"{key}: {a!r} -> {b!r}")
    return "\n".join(lines)
