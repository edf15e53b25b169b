"""Writes the sample scenes street.blend, bridge.blend and lampposts.blend from generated
geometry (no third-party assets).

    blender -b --factory-startup --python-exit-code 1 --python blend_samples/make_samples.py

Run it with the oldest supported Blender (3.4) so that the files open in 3.4 to 5.0.  Each scene
has an "Example" collection (lit example parts), a "Targets" collection, a ground, a camera and
the Light Transfer settings preset, so that one click on Transfer Lights lights it.
"""

import math
import pathlib
import sys

import bmesh
import bpy
from mathutils import Vector

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "addon"))

import light_transfer  # noqa: E402


def fresh_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if not hasattr(bpy.types.Scene, "light_transfer"):
        light_transfer.register()
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    world = bpy.data.worlds.new("Dusk")
    world.color = (0.02, 0.025, 0.05)
    world.use_nodes = True
    background = world.node_tree.nodes.get("Background")
    if background is not None:
        background.inputs["Color"].default_value = (0.015, 0.02, 0.045, 1.0)
        background.inputs["Strength"].default_value = 1.0
    scene.world = world
    return scene


def collection(scene, name):
    coll = bpy.data.collections.new(name)
    scene.collection.children.link(coll)
    return coll


def material(name, color, roughness=0.7):
    mat = bpy.data.materials.get(name)
    if mat is None:
        mat = bpy.data.materials.new(name)
        mat.diffuse_color = (*color, 1.0)
        mat.use_nodes = True
        bsdf = mat.node_tree.nodes.get("Principled BSDF")
        if bsdf is not None:
            bsdf.inputs["Base Color"].default_value = (*color, 1.0)
            bsdf.inputs["Roughness"].default_value = roughness
    return mat


def mesh_object(name, bm, coll, location=(0, 0, 0), color=(0.55, 0.55, 0.55)):
    mesh = bpy.data.meshes.new(name)
    bm.to_mesh(mesh)
    bm.free()
    mesh.materials.append(material("Grey {:.2f} {:.2f} {:.2f}".format(*color), color))
    obj = bpy.data.objects.new(name, mesh)
    obj.location = location
    coll.objects.link(obj)
    return obj


def box(bm, size, center, cuts=0):
    """Adds an axis-aligned box of size (x, y, z) centred at center, its edges cut `cuts` times."""
    geom = bmesh.ops.create_cube(bm, size=1.0)
    verts = geom["verts"]
    bmesh.ops.scale(bm, vec=Vector(size), verts=verts)
    bmesh.ops.translate(bm, vec=Vector(center), verts=verts)
    if cuts:
        edges = list({e for v in verts for e in v.link_edges})
        bmesh.ops.subdivide_edges(bm, edges=edges, cuts=cuts, use_grid_fill=True)
    return verts


def tube(bm, points, radius, sides=8):
    """Adds a closed tube of circular section through a polyline of points."""
    rings = []
    for i, p in enumerate(points):
        a = points[max(i - 1, 0)]
        b = points[min(i + 1, len(points) - 1)]
        axis = (Vector(b) - Vector(a)).normalized()
        helper = Vector((0, 0, 1)) if abs(axis.z) < 0.9 else Vector((1, 0, 0))
        u = axis.cross(helper).normalized()
        v = axis.cross(u)
        ring = []
        for s in range(sides):
            t = 2 * math.pi * s / sides
            ring.append(bm.verts.new(Vector(p) + radius * (math.cos(t) * u + math.sin(t) * v)))
        rings.append(ring)
    for r0, r1 in zip(rings[:-1], rings[1:], strict=True):
        for s in range(sides):
            bm.faces.new((r0[s], r0[(s + 1) % sides], r1[(s + 1) % sides], r1[s]))
    bm.faces.new(list(reversed(rings[0])))
    bm.faces.new(rings[-1])


def cylinder(bm, radius, z0, z1, segments=12, rings=4, center=(0, 0)):
    points = [(center[0], center[1], z0 + (z1 - z0) * i / rings) for i in range(rings + 1)]
    tube(bm, points, radius, segments)


def sphere(bm, radius, center, segments=12, rings=8):
    geom = bmesh.ops.create_uvsphere(bm, u_segments=segments, v_segments=rings, radius=radius)
    bmesh.ops.translate(bm, vec=Vector(center), verts=geom["verts"])


def cone(bm, r0, r1, depth, center, segments=12):
    geom = bmesh.ops.create_cone(bm, cap_ends=True, segments=segments, radius1=r0, radius2=r1,
                                 depth=depth)
    bmesh.ops.translate(bm, vec=Vector(center), verts=geom["verts"])


def point_light(coll, name, position, color, energy, radius, data=None):
    if data is None:
        data = bpy.data.lights.new(name, type="POINT")
        data.color = color
        data.energy = energy
        if hasattr(data, "shadow_soft_size"):
            data.shadow_soft_size = radius
    obj = bpy.data.objects.new(name, data)
    obj.location = position
    coll.objects.link(obj)
    return obj, data


def ground_and_camera(scene, size, camera_location, look_at, lens=35):
    setting = collection(scene, "Set")
    bm = bmesh.new()
    bmesh.ops.create_grid(bm, x_segments=1, y_segments=1, size=size)
    mesh_object("Ground", bm, setting, color=(0.08, 0.08, 0.09))
    cam_data = bpy.data.cameras.new("Camera")
    cam_data.lens = lens
    cam = bpy.data.objects.new("Camera", cam_data)
    cam.location = camera_location
    direction = Vector(look_at) - Vector(camera_location)
    cam.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
    setting.objects.link(cam)
    scene.camera = cam
    moon = bpy.data.lights.new("Moon", type="SUN")
    moon.energy = 0.05
    moon_obj = bpy.data.objects.new("Moon", moon)
    moon_obj.rotation_euler = (math.radians(50), 0, math.radians(30))
    setting.objects.link(moon_obj)


def preset(scene, example, targets, **options):
    settings = scene.light_transfer
    settings.example = example
    settings.target_source = "COLLECTION"
    settings.target_collection = targets
    for name, value in options.items():
        setattr(settings, name, value)


def save(name):
    path = HERE / name
    bpy.ops.wm.save_as_mainfile(filepath=str(path), compress=True)
    print(f"make_samples: wrote {path} ({path.stat().st_size // 1024} KB)")


def building(name, coll, width, depth, height, x):
    bm = bmesh.new()
    box(bm, (width, depth, height), (0, 0, height / 2), cuts=2)
    return mesh_object(name, bm, coll, location=(x, 0, 0))


def make_street():
    """(a) A street of box buildings; the example's windows are lit: synthesis."""
    scene = fresh_scene()
    example = collection(scene, "Example")
    targets = collection(scene, "Targets")
    width, depth, height, x0 = 10.0, 8.0, 15.0, -18.0
    building("Example Building", example, width, depth, height, x0)
    data = None
    floor_height, column_spacing, offset = 3.0, 2.5, 0.2
    for face, (normal, extent) in enumerate((((0, -1), width), ((0, 1), width),
                                             ((-1, 0), depth), ((1, 0), depth))):
        columns = int(extent // column_spacing)
        for floor in range(int(height // floor_height)):
            z = floor_height * (floor + 0.5)
            for c in range(columns):
                u = (c - (columns - 1) / 2) * column_spacing
                if normal[1]:
                    p = (x0 + u, normal[1] * (depth / 2 + offset), z)
                else:
                    p = (x0 + normal[0] * (width / 2 + offset), u, z)
                _, data = point_light(example, f"Window {face}.{floor}.{c}", p,
                                      (1.0, 0.75, 0.45), 40.0, 0.25, data)
    x = 0.0
    for i, (w, d, h) in enumerate(((7, 8, 9), (12, 8, 21), (9, 10, 30), (14, 8, 12))):
        x += w / 2
        building(f"Building {i + 1}", targets, w, d, h, x)
        x += w / 2 + 3.0
    ground_and_camera(scene, 120, (16, -72, 14), (16, 0, 10), lens=30)
    preset(scene, example, targets, method="synthesis", segment_targets=False, resolution=48,
           max_match_distance=2.0)
    save("street.blend")


def bridge_mesh(name, coll, span, tower_height, x, y):
    """A suspension bridge: deck, two towers and two sagging main cables, one mesh."""
    bm = bmesh.new()
    box(bm, (span + 2, 3.0, 0.4), (0, 0, 2.0), cuts=3)
    for side in (-1, 1):
        for yy in (-1.6, 1.6):
            box(bm, (0.6, 0.5, tower_height), (side * span / 2, yy, tower_height / 2), cuts=1)
    for yy in (-1.6, 1.6):
        points = []
        for i in range(25):
            t = i / 24
            z = 2.6 + (tower_height - 2.6) * (2 * t - 1) ** 2
            points.append(((t - 0.5) * span, yy, z))
        tube(bm, points, 0.12, sides=6)
    return mesh_object(name, bm, coll, location=(x, y, 0))


def make_bridge():
    """(b) A suspension bridge with light strings on its cables and towers: MST."""
    scene = fresh_scene()
    example = collection(scene, "Example")
    targets = collection(scene, "Targets")
    span, tower, x0, y0 = 30.0, 10.0, 0.0, 0.0
    bridge_mesh("Example Bridge", example, span, tower, x0, y0)
    data = None
    n = 0
    for yy in (-1.6, 1.6):
        for i in range(13):
            t = i / 12
            z = 2.6 + (tower - 2.6) * (2 * t - 1) ** 2 + 0.3
            _, data = point_light(example, f"Cable {n}", ((t - 0.5) * span + x0, yy + y0, z),
                                  (1.0, 0.9, 0.7), 15.0, 0.1, data)
            n += 1
        for side in (-1, 1):
            for k in range(1, 4):
                z = tower * k / 4
                p = (side * (span / 2 + 0.5) + x0, yy + y0, z)
                _, data = point_light(example, f"Tower {n}", p, (1.0, 0.9, 0.7), 15.0, 0.1, data)
                n += 1
    for i, (s, h) in enumerate(((40.0, 12.0), (24.0, 8.0), (50.0, 16.0))):
        bridge_mesh(f"Bridge {i + 1}", targets, s, h, 0.0, 14.0 * (i + 1))
    ground_and_camera(scene, 80, (-45, -30, 25), (0, 20, 4))
    preset(scene, example, targets, method="mst", segment_targets=False, resolution=64)
    save("bridge.blend")


def lamp_head(bm, design, height):
    if design == "lantern":
        box(bm, (0.45, 0.45, 0.55), (0, 0, height), cuts=2)
    elif design == "globe":
        sphere(bm, 0.32, (0, 0, height))
    else:  # "shade": a wide cone opening downwards
        cone(bm, 0.45, 0.12, 0.4, (0, 0, height), segments=16)


def make_lampposts():
    """(c) Lamp posts of different designs; only the example's lamp head is lit."""
    scene = fresh_scene()
    example = collection(scene, "Example")
    targets = collection(scene, "Targets")
    x0, pole_height = -4.0, 4.0
    bm = bmesh.new()
    cylinder(bm, 0.09, 0.0, pole_height, segments=12, rings=8)
    mesh_object("Example Pole", bm, example, location=(x0, 0, 0))
    bm = bmesh.new()
    lamp_head(bm, "lantern", pole_height + 0.3)
    mesh_object("Example Head", bm, example, location=(x0, 0, 0))
    data = None
    for i in range(6):
        t = 2 * math.pi * i / 6
        p = (x0 + 0.36 * math.cos(t), 0.36 * math.sin(t), pole_height + 0.3)
        _, data = point_light(example, f"Lamp {i}", p, (1.0, 0.85, 0.6), 25.0, 0.05, data)
    for i, (design, h) in enumerate((("globe", 3.5), ("lantern", 5.0), ("shade", 4.5),
                                     ("globe", 6.0))):
        bm = bmesh.new()
        cylinder(bm, 0.08 + 0.01 * i, 0.0, h, segments=12, rings=8)
        lamp_head(bm, design, h + 0.3)
        mesh_object(f"Lamp Post {i + 1}", bm, targets, location=(2.5 * i, 0, 0))
    ground_and_camera(scene, 20, (3, -14, 4), (3, 0, 3))
    preset(scene, example, targets, method="auto", segment_targets=True, resolution=48)
    save("lampposts.blend")


make_street()
make_bridge()
make_lampposts()
