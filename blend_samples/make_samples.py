"""Writes the sample scenes: street.blend, bridge.blend and lampposts.blend from generated
geometry, and night_town.blend from the Kenney CC0 kits in assets/ (see assets/SOURCES.md).

    blender -b --factory-startup --python-exit-code 1 --python blend_samples/make_samples.py

Run it with the oldest supported Blender (3.4) so that the files open in 3.4 to 5.0.  Each scene
has an "Example" collection (lit example parts), a "Targets" collection, a ground, a camera and
the Light Transfer settings preset, so that one click on Transfer Lights lights it; night_town has
four such pairs (buildings, lamp posts, fences, castle towers), the preset set to the buildings.
Every 3D view of a sample opens looking through its camera.
"""

import math
import pathlib
import sys

import bmesh
import bpy
from mathutils import Matrix, Vector
from mathutils.bvhtree import BVHTree

HERE = pathlib.Path(__file__).resolve().parent
ASSETS = HERE / "assets"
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


def look_through_camera():
    """Every 3D view of the file shows the scene's camera, so that opening it shows the subject."""
    for screen in bpy.data.screens:
        for area in screen.areas:
            if area.type != "VIEW_3D":
                continue
            for space in area.spaces:
                if space.type == "VIEW_3D" and space.region_3d is not None:
                    space.region_3d.view_perspective = "CAMERA"
                    space.shading.type = "SOLID"


def save(name):
    bpy.context.view_layer.update()  # the file stores up-to-date world matrices
    look_through_camera()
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


# ---------------------------------------------------------------------------------------------
# night_town.blend: the Kenney CC0 kits (assets/), one example of each kind lit by hand here.

KIT_COLORS = {"wall": (0.42, 0.4, 0.37), "wallDark": (0.26, 0.25, 0.24), "roof": (0.3, 0.1, 0.07),
              "wood": (0.25, 0.15, 0.08), "metal": (0.05, 0.05, 0.055), "stone": (0.35, 0.34, 0.32),
              "light": (0.9, 0.85, 0.7)}
WARM, AMBER = (1.0, 0.72, 0.42), (1.0, 0.6, 0.25)


def kit_object(name, file, coll, scale, location, turn=0.0, color=None):
    """Imports an OBJ of assets/ (Y up) as a Z-up object standing on z = 0 around its x/y centre,
    scaled by `scale`, turned `turn` degrees about z, at `location`; materials by name."""
    bpy.ops.object.select_all(action="DESELECT")
    bpy.ops.wm.obj_import(filepath=str(ASSETS / file))
    obj = bpy.context.selected_objects[0]
    obj.data.transform(obj.matrix_world)
    obj.matrix_world = Matrix.Identity(4)
    xs, ys, zs = zip(*(v.co for v in obj.data.vertices), strict=True)
    centre = Vector(((min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2, min(zs)))
    obj.data.transform(Matrix.Translation(-centre))
    obj.data.transform(Matrix.Rotation(math.radians(turn), 4, "Z") @ Matrix.Scale(scale, 4))
    obj.name = obj.data.name = name
    for c in list(obj.users_collection):
        c.objects.unlink(obj)
    coll.objects.link(obj)
    obj.location = location
    bpy.context.view_layer.update()  # matrix_world now holds the location (the lights use it)
    for slot in obj.material_slots:
        kit = slot.material.name.split(".")[0] if slot.material else "wall"
        rgb = color if color is not None and kit in ("colormap", "wall") else KIT_COLORS.get(
            kit, (0.5, 0.5, 0.5))
        slot.material = material(f"Kenney {kit} {rgb[0]:.2f} {rgb[1]:.2f} {rgb[2]:.2f}", rgb)
        if kit == "light":  # lantern glass lets its light out
            bsdf = slot.material.node_tree.nodes.get("Principled BSDF")
            if bsdf is not None and "Transmission" in bsdf.inputs:
                bsdf.inputs["Transmission"].default_value = 1.0
                bsdf.inputs["Roughness"].default_value = 0.3
    return obj


def world_tree(obj):
    mesh = obj.data
    verts = [obj.matrix_world @ v.co for v in mesh.vertices]
    return BVHTree.FromPolygons(verts, [tuple(p.vertices) for p in mesh.polygons])


def facade_lights(obj, coll, name, spacing, floor_height, first_floor, offset, color, energy):
    """Window lights by hand: a lattice on each side wall, cast onto the wall and set off it."""
    tree = world_tree(obj)
    lo = Vector([min((obj.matrix_world @ v.co)[i] for v in obj.data.vertices) for i in range(3)])
    hi = Vector([max((obj.matrix_world @ v.co)[i] for v in obj.data.vertices) for i in range(3)])
    data, made = None, 0
    for axis, side in ((0, -1), (0, 1), (1, -1), (1, 1)):
        other = 1 - axis
        extent = hi[other] - lo[other]
        columns = max(1, int(extent // spacing))
        for floor in range(int((hi.z - first_floor) // floor_height)):
            z = first_floor + floor * floor_height
            for c in range(columns):
                start = Vector((0, 0, z))
                start[other] = (lo[other] + hi[other]) / 2 + (c - (columns - 1) / 2) * spacing
                start[axis] = (hi if side > 0 else lo)[axis] + side * 5.0
                direction = Vector((0, 0, 0))
                direction[axis] = -side
                hit, normal, _, _ = tree.ray_cast(start, direction)
                if hit is None or abs(normal.z) > 0.3 or normal.dot(direction) > 0:
                    continue
                _, data = point_light(coll, f"{name} {made}", hit + offset * normal, color,
                                      energy, 0.1, data)
                made += 1
    return made


def outline_lights(obj, coll, name, height, step, offset, color, energy):
    """A light string by hand around an object at one height, cast inwards from all around."""
    tree = world_tree(obj)
    centre = sum((obj.matrix_world @ v.co for v in obj.data.vertices), Vector()) / len(
        obj.data.vertices)
    radius = max((obj.matrix_world @ v.co - centre).length for v in obj.data.vertices)
    hits = []
    for k in range(720):
        t = 2 * math.pi * k / 720
        start = Vector((centre.x + 2 * radius * math.cos(t), centre.y + 2 * radius * math.sin(t),
                        height))
        hit, normal, _, _ = tree.ray_cast(start, Vector((centre.x, centre.y, height)) - start)
        if hit is not None:
            hits.append(hit + offset * normal)
    data, kept = None, []
    for p in hits:
        if all((p - q).length >= step for q in kept):
            kept.append(p)
    for i, p in enumerate(kept):
        _, data = point_light(coll, f"{name} {i}", p, color, energy, 0.06, data)
    return len(kept)


def top_lights(obj, coll, name, step, offset, color, energy):
    """A light string by hand along the top of a fence: cast down every `step` along its length."""
    tree = world_tree(obj)
    world = [obj.matrix_world @ v.co for v in obj.data.vertices]
    lo = Vector([min(v[i] for v in world) for i in range(3)])
    hi = Vector([max(v[i] for v in world) for i in range(3)])
    along = 0 if hi.x - lo.x >= hi.y - lo.y else 1
    data, made = None, 0
    for k in range(int((hi[along] - lo[along]) // step) + 1):
        start = (lo + hi) / 2
        start[along] = lo[along] + step * (k + 0.5)
        start.z = hi.z + 1
        hit, _, _, _ = tree.ray_cast(start, Vector((0, 0, -1)), 2.0)
        if hit is None or hit.z < hi.z - 0.4:
            continue
        _, data = point_light(coll, f"{name} {made}", hit + Vector((0, 0, offset)), color,
                              energy, 0.05, data)
        made += 1
    return made


def lantern_light(obj, coll, name, color, energy):
    """One light in the middle of each lantern's glass (faces of the material "light")."""
    glass = [p for p in obj.data.polygons
             if obj.material_slots[p.material_index].material.name.startswith("Kenney light")]
    centre = sum((obj.matrix_world @ p.center for p in glass), Vector()) / len(glass)
    point_light(coll, name, centre, color, energy, 0.08)
    return 1


def make_night_town():
    """A night street from the Kenney kits, one example of each kind lit here by hand: houses
    (lit windows: synthesis), lamp posts (only the lantern lit), iron fences (a light string
    along the top: MST) and castle towers (a string round the battlements: MST)."""
    scene = fresh_scene()
    groups = {}
    for kind in ("Buildings", "Lamp Posts", "Fences", "Towers"):
        groups[kind] = (collection(scene, f"Example {kind}"), collection(scene, kind))
    street = collection(scene, "Street")
    for i in range(9):
        kit_object(f"Road {i + 1}", "road-straight.obj", street, 8.0, (0, -16 + 8 * i, 0), 0,
                   (0.1, 0.1, 0.11))
    ex, tg = groups["Buildings"]
    houses = (("building-small-a.obj", (0.55, 0.36, 0.28)),
              ("building-small-b.obj", (0.5, 0.47, 0.4)),
              ("building-small-c.obj", (0.42, 0.34, 0.3)),
              ("building-small-d.obj", (0.46, 0.42, 0.36)),
              ("building-small-b.obj", (0.38, 0.32, 0.28)))
    example = kit_object("Example House", houses[0][0], ex, 7.5, (-10, -8, 0), 90, houses[0][1])
    facade_lights(example, ex, "Window", 1.8, 2.2, 1.4, 0.12, WARM, 12.0)
    for i, (file, rgb) in enumerate(houses[1:]):
        kit_object(f"House {i + 1}", file, tg, 7.5, (-10, 2 + 10 * i, 0), 90, rgb)
    ex, tg = groups["Lamp Posts"]
    post = kit_object("Example Lamp Post", "lanternSingle.obj", ex, 0.32, (-4.6, -10, 0), -90)
    lantern_light(post, ex, "Lantern", AMBER, 40.0)
    for i in range(4):
        file = "lanternDouble.obj" if i % 2 else "lanternSingle.obj"
        kit_object(f"Lamp Post {i + 1}", file, tg, 0.32, (-4.6, 0 + 10 * i, 0), -90)
    ex, tg = groups["Fences"]
    fence = kit_object("Example Fence", "fenceIron.obj", ex, 0.35, (5.2, -12.25, 0), 90)
    top_lights(fence, ex, "Fence Light", 0.7, 0.12, WARM, 3.0)
    for i, file in enumerate(("fenceIron.obj", "fenceIronGate.obj", "fenceIron.obj",
                              "fenceIronBorder.obj", "fenceIron.obj", "fenceIron.obj")):
        kit_object(f"Fence {i + 1}", file, tg, 0.35, (5.2, -8.75 + 3.5 * i, 0), 90)
    ex, tg = groups["Towers"]
    tower = kit_object("Example Tower", "towerSquare.obj", ex, 0.8, (-6, 46, 0))
    outline_lights(tower, ex, "Battlement", 9.6, 0.9, 0.2, AMBER, 10.0)
    for i, (file, scale) in enumerate((("towerBase.obj", 0.8), ("towerSquareRoof.obj", 0.8),
                                       ("towerSquare.obj", 1.0), ("towerBalcony.obj", 0.8))):
        kit_object(f"Tower {i + 1}", file, tg, scale, ((5, 15, 25, 11)[i], (49, 46, 49, 62)[i], 0))
    ground_and_camera(scene, 140, (3.5, -28, 4.5), (-3, 14, 5), lens=26)
    bpy.data.lights["Moon"].energy = 0.01  # a dark night: the lights carry the picture
    scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.2
    preset(scene, groups["Buildings"][0], groups["Buildings"][1], method="synthesis",
           segment_targets=False, resolution=48, max_match_distance=2.0)
    save("night_town.blend")


make_street()
make_bridge()
make_lampposts()
make_night_town()
