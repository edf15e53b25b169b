"""Writes a night city .blend for benchmarks/bench_city.py: N towers of about 2,000 triangles
with recessed windows, one example tower lit by hand (a light in every window).

    blender -b --factory-startup --python-exit-code 1 --python benchmarks/make_city.py -- \
        --buildings 1000 --linked-share 0.5 --copies distinct --out city.blend [--seed 0]

The scene has an "Example" collection (the lit example tower and its lights), a "Targets"
collection (the N buildings, on a street grid) and a "Set" collection (ground), and its Light
Transfer settings preset to them (`--method`, default mst; targets unsegmented), so that the
headless script runs with `--example Example --targets Targets` alone.

How the targets' meshes relate (what the benchmark compares):
- `--linked-share F`: that fraction of the targets are linked duplicates: objects sharing one of
  `--linked-meshes` mesh datablocks, each placed with its own rotation and uniform scale;
- the other targets follow `--copies`: `distinct` (each its own mesh, its proportions scaled by
  0.8-1.25 per axis, so no two are congruent; the window grid, hence the triangle count, stays),
  `identical` (each its own mesh datablock, all with the example's vertices, placed with their
  own rotation and uniform scale: congruent unlinked copies) or `kenney` (the Kenney city
  builder houses of tests/data/kenney_city_builder, CC0, subdivided to about 2,000 triangles and
  scaled 0.8-1.25 per axis) or `mixed` (buildings of several styles and sizes: towers of 2-7 by
  2-6 window columns and 2-12 floors, 600 to 6,000 triangles, each scaled 0.8-1.25 per axis,
  and one in five a Kenney house; the linked duplicates then share `--linked-meshes` towers of
  random sizes too, each placed with its own rotation and uniform scale) or `varied` (a city
  unlike the others, see below).
`--copies varied`: the Example collection holds three child collections of examples, each lit
by hand: "Example Towers" (the 5 x 4 x 6 tower, a wide 7 x 6 x 3 slab and a thin 2 x 2 x 12
needle, a light in every window), "Example Houses" (the Kenney small-a house, two wall lamps on
each side, placed on its walls by ray casts) and "Example Props" (a generated lamp post, one
light in its head).  The targets are towers of 2-7 by 2-6 window columns and 2-12 floors, the
five Kenney city-builder buildings (houses a-d, the garage) and identical copies of the example
towers, each reshaped 0.8-1.25 per axis (not the identical copies), turned about Z by any angle,
uniformly scaled 0.8-1.25 and one in six mirrored (a negative X scale); the `--linked-share`
are linked duplicates of `--linked-meshes` shared towers and houses, placed the same way; and
`--props` lamp posts per building (half linked duplicates of one post, half their own mesh of
another height), turned, scaled and some mirrored, in the Targets collection too.
Writes OUT.json beside OUT.blend: buildings, triangles, example lights, meshes by kind.
Deterministic for a seed.
"""

import argparse
import json
import math
import pathlib
import sys

import bpy
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
KENNEY = ROOT / "tests" / "data" / "kenney_city_builder" / "obj"
KENNEY_FILES = ("building-small-a.obj", "building-small-b.obj", "building-small-c.obj",
                "building-small-d.obj")
sys.path.insert(0, str(ROOT / "addon"))

CELL_W, FLOOR_H, COLUMNS, FLOORS = 3.0, 3.4, (5, 4), 6
MARGIN_U, MARGIN_Z, RECESS = 0.55, 0.75, 0.35


def tower_template(columns=COLUMNS, floors=FLOORS):
    """A tower centred on x = y = 0 standing on z = 0, every facade cell a recessed window:
    returns (vertices (V, 3) float, faces list of vertex-index tuples, window centres (W, 3) at the
    window's back wall, their outward normals (W, 3)). 5 x 4 columns x 6 floors: 2,084 triangles."""
    cx, cy = columns
    width, depth = cx * CELL_W, cy * CELL_W
    index, verts, faces, centres, normals = {}, [], [], [], []

    def vertex(p):
        key = tuple(round(c, 6) for c in p)
        if key not in index:
            index[key] = len(verts)
            verts.append(key)
        return index[key]

    # Facades counter-clockwise seen from above: origin corner, along (u), outward normal.
    sides = (((-width / 2, -depth / 2), (1, 0), (0, -1), cx),
             ((width / 2, -depth / 2), (0, 1), (1, 0), cy),
             ((width / 2, depth / 2), (-1, 0), (0, 1), cx),
             ((-width / 2, depth / 2), (0, -1), (-1, 0), cy))
    for (ox, oy), (ux, uy), (nx, ny), count in sides:
        def at(u, z, n, ox=ox, oy=oy, ux=ux, uy=uy, nx=nx, ny=ny):
            return (ox + u * ux + n * nx, oy + u * uy + n * ny, z)

        for f in range(floors):
            z0, z1 = f * FLOOR_H, (f + 1) * FLOOR_H
            for c in range(count):
                u0, u1 = c * CELL_W, (c + 1) * CELL_W
                o = [vertex(at(u, z, 0)) for u, z in ((u0, z0), (u1, z0), (u1, z1), (u0, z1))]
                iu0, iu1, iz0, iz1 = u0 + MARGIN_U, u1 - MARGIN_U, z0 + MARGIN_Z, z1 - MARGIN_Z
                ring = ((iu0, iz0), (iu1, iz0), (iu1, iz1), (iu0, iz1))
                i = [vertex(at(u, z, 0)) for u, z in ring]
                r = [vertex(at(u, z, -RECESS)) for u, z in ring]
                for k in range(4):
                    faces.append((o[k], o[(k + 1) % 4], i[(k + 1) % 4], i[k]))
                    faces.append((i[k], i[(k + 1) % 4], r[(k + 1) % 4], r[k]))
                faces.append(tuple(r))
                centres.append(at((u0 + u1) / 2, (z0 + z1) / 2, -RECESS))
                normals.append((nx, ny, 0.0))
    # A parapet (1 m high, 0.3 m thick) round a flat roof, and the floor: n-gons over the rings.
    ring = [(ox + c * CELL_W * ux, oy + c * CELL_W * uy)
            for (ox, oy), (ux, uy), _n, count in sides for c in range(count)]
    inner = [(min(max(x, -width / 2 + 0.3), width / 2 - 0.3),
              min(max(y, -depth / 2 + 0.3), depth / 2 - 0.3)) for x, y in ring]
    top = floors * FLOOR_H
    rings = [[vertex((x, y, z)) for x, y in pts]
             for pts, z in ((ring, top), (ring, top + 1.0), (inner, top + 1.0), (inner, top))]
    for a in range(len(ring)):
        b = (a + 1) % len(ring)
        for r0, r1 in zip(rings[:-1], rings[1:], strict=True):
            faces.append((r0[a], r0[b], r1[b], r1[a]))
    faces.append(tuple(rings[3]))
    faces.append(tuple(reversed([vertex((x, y, 0.0)) for x, y in ring])))
    return (np.array(verts, dtype=np.float64), faces, np.array(centres), np.array(normals))


def triangles(faces):
    return sum(len(f) - 2 for f in faces)


def new_mesh(name, verts, faces):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts.tolist(), [], faces)
    mesh.update()
    return mesh


def reshaped(template, name, scale):
    """A copy of `template` with its vertices scaled per axis (x, y, z)."""
    mesh = template.copy()
    mesh.name = name
    co = np.empty(3 * len(mesh.vertices))
    template.vertices.foreach_get("co", co)
    mesh.vertices.foreach_set("co", (co.reshape(-1, 3) * scale).ravel())
    mesh.update()
    return mesh


def kenney_templates(files=KENNEY_FILES):
    """The Kenney houses as Z-up meshes standing on z = 0 about their x/y centre, about 11 m
    wide, subdivided (simple) to about 2,000 triangles."""
    import bmesh
    from mathutils import Matrix

    meshes = []
    for file in files:
        bpy.ops.object.select_all(action="DESELECT")
        if hasattr(bpy.ops.wm, "obj_import"):
            bpy.ops.wm.obj_import(filepath=str(KENNEY / file))
        else:
            bpy.ops.import_scene.obj(filepath=str(KENNEY / file))
        obj = bpy.context.selected_objects[0]
        mesh = obj.data
        mesh.transform(obj.matrix_world)
        bpy.data.objects.remove(obj)
        bm = bmesh.new()
        bm.from_mesh(mesh)
        bmesh.ops.remove_doubles(bm, verts=bm.verts, dist=1e-5)
        while sum(len(f.verts) - 2 for f in bm.faces) < 1500:
            bmesh.ops.subdivide_edges(bm, edges=bm.edges, cuts=1, use_grid_fill=True)
        bmesh.ops.triangulate(bm, faces=bm.faces)
        bm.to_mesh(mesh)
        bm.free()
        co = np.array([v.co[:] for v in mesh.vertices])
        lo, hi = co.min(axis=0), co.max(axis=0)
        centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
        mesh.transform(Matrix.Translation(-centre))
        mesh.transform(Matrix.Scale(11.0 / max(hi[0] - lo[0], hi[1] - lo[1]), 4))
        mesh.name = f"Kenney {file}"
        meshes.append(mesh)
    return meshes


def box(lo, hi, verts, faces):
    """Appends an axis-aligned box (lo, hi corners) to verts / faces, outward quads."""
    base = len(verts)
    verts.extend((x, y, z) for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0]))
    faces.extend(tuple(base + i for i in quad) for quad in (
        (0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)))


def lamp_post_template(height=5.0):
    """A lamp post standing on z = 0: a base, a pole and a head box over it (three touching
    boxes); returns (vertices, faces, light position under the head)."""
    verts, faces = [], []
    box((-0.25, -0.25, 0.0), (0.25, 0.25, 0.5), verts, faces)
    box((-0.08, -0.08, 0.5), (0.08, 0.08, height), verts, faces)
    box((-0.35, -0.35, height), (0.35, 0.35, height + 0.4), verts, faces)
    return np.array(verts, dtype=np.float64), faces, np.array([0.0, 0.0, height - 0.15])


def wall_lamps(mesh, per_side=2, height=0.45, offset=0.3):
    """Positions (local, (k, 3)) of wall lamps on a building mesh standing on z = 0: on each of
    its four sides, `per_side` rays cast inwards at `height` of its height find the wall; each
    lamp sits `offset` out from the hit along the wall's normal."""
    from mathutils import Vector
    from mathutils.bvhtree import BVHTree

    co = np.array([v.co[:] for v in mesh.vertices])
    tree = BVHTree.FromPolygons([tuple(v) for v in co], [tuple(p.vertices) for p in mesh.polygons])
    lo, hi = co.min(axis=0), co.max(axis=0)
    z = lo[2] + height * (hi[2] - lo[2])
    out = []
    for axis, sign in ((0, -1), (0, 1), (1, -1), (1, 1)):
        other = 1 - axis
        for k in range(per_side):
            t = (k + 0.5) / per_side
            origin = np.zeros(3)
            origin[axis] = (hi[axis] if sign > 0 else lo[axis]) + sign * 5.0
            origin[other] = lo[other] + (0.2 + 0.6 * t) * (hi[other] - lo[other])
            origin[2] = z
            direction = np.zeros(3)
            direction[axis] = -sign
            hit, normal, _index, _dist = tree.ray_cast(Vector(origin), Vector(direction))
            if hit is not None:
                n = np.array(normal[:])
                if n @ direction > 0:
                    n = -n
                out.append(np.array(hit[:]) + offset * n)
    return np.array(out)


def material(name, color):
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = (*color, 1.0)
    return mat


def place(obj, rng, turn=True, scale=True, mirror=True):
    """Turns obj about Z by any angle, scales it uniformly 0.8-1.25 and mirrors one in six (a
    negative X scale), each when asked; returns the kinds of placement applied."""
    kinds = []
    if turn:
        obj.rotation_euler = (0.0, 0.0, float(rng.uniform(0.0, 2.0 * math.pi)))
        kinds.append("turned")
    s = float(rng.uniform(0.8, 1.25)) if scale else 1.0
    flip = -1.0 if mirror and rng.uniform() < 1 / 6 else 1.0
    obj.scale = (flip * s, s, s)
    if scale:
        kinds.append("scaled")
    if flip < 0:
        kinds.append("mirrored")
    return kinds


def lit_example(name, mesh, location, collection, lights, data):
    """The example object `name` of `mesh` at `location` with a point light of `data` (a
    function of the light's number) at each local position in `lights`."""
    obj = bpy.data.objects.new(name, mesh)
    obj.location = location
    collection.objects.link(obj)
    for k, position in enumerate(lights):
        light = bpy.data.objects.new(f"{name} light {k:03d}", data(k))
        light.location = tuple(np.array(location) + position)
        collection.objects.link(light)
    return obj


def varied(args, colls, concrete, rng, spacing, window_data):
    """--copies varied (see the module's text): adds the example collections beside the tower
    example and the targets; returns the summary's extra fields."""
    warm, cool = window_data

    def window(k):
        return cool if k % 7 == 3 else warm

    lamp = bpy.data.lights.new("Lamp", "POINT")
    lamp.color, lamp.energy, lamp.shadow_soft_size = (1.0, 0.85, 0.6), 60.0, 0.15
    groups = {}
    for group in ("Example Towers", "Example Houses", "Example Props"):
        groups[group] = bpy.data.collections.new(group)
        colls["Example"].children.link(groups[group])
    examples = {"tower 5x4x6": 108}
    sizes = {"slab 7x6x3": ((7, 6), 3), "needle 2x2x12": ((2, 2), 12)}
    tower_meshes = {}
    for x, (label, (columns, floors)) in enumerate(sizes.items()):
        v, f, centres, normals = tower_template(columns, floors)
        mesh = new_mesh(f"Example {label}", v, f)
        mesh.materials.append(concrete)
        tower_meshes[label] = mesh
        lit_example(f"Example {label}", mesh, (-40.0 - 40.0 * (x + 1), -40.0, 0.0),
                    groups["Example Towers"], centres + 0.15 * normals, window)
        examples[label] = len(centres)
    kenney = kenney_templates(KENNEY_FILES + ("building-garage.obj",))
    for mesh in kenney:
        mesh.materials.append(concrete)
    house = kenney[0].copy()
    house.name = "Example house"
    lamps = wall_lamps(house)
    lit_example("Example house", house, (-40.0, -90.0, 0.0), groups["Example Houses"], lamps,
                lambda k: lamp)
    examples["kenney small-a"] = len(lamps)
    pv, pf, head = lamp_post_template()
    post = new_mesh("Lamp post", pv, pf)
    post.materials.append(concrete)
    lit_example("Example lamp post", post.copy(), (-80.0, -90.0, 0.0), groups["Example Props"],
                [head], lambda k: lamp)
    examples["lamp post"] = 1
    taller = new_mesh("Lamp post tall", *lamp_post_template(6.5)[:2])
    taller.materials.append(concrete)

    base = bpy.data.meshes["Tower"]
    identical = [base, *tower_meshes.values()]
    towers = {}

    def sized_tower(cx, cy, floors):
        if (cx, cy, floors) not in towers:
            v, f, _c, _n = tower_template((cx, cy), floors)
            towers[cx, cy, floors] = new_mesh(f"Tower {cx}x{cy}x{floors}", v, f)
            towers[cx, cy, floors].materials.append(concrete)
        return towers[cx, cy, floors]

    def random_size():
        return int(rng.integers(2, 8)), int(rng.integers(2, 7)), int(rng.integers(2, 13))

    shared = []
    for m in range(max(1, args.linked_meshes)):
        source = kenney[m % len(kenney)] if m % 3 == 2 else sized_tower(*random_size())
        mesh = source.copy()
        mesh.name = f"Shared {m}"
        shared.append(mesh)
    n = args.buildings
    linked = int(round(args.linked_share * n))
    rest = n - linked
    kinds = (["linked"] * linked + ["tower"] * int(round(0.65 * rest))
             + ["kenney"] * int(round(0.2 * rest)))
    kinds += ["identical"] * (n - len(kinds))
    kinds = np.array(kinds)
    rng.shuffle(kinds)
    per_row = max(1, math.ceil(math.sqrt(n)))
    counts, placements, total_tris = {}, {}, 0
    for t, kind in enumerate(kinds):
        name = f"Building {t:04d}"
        proportions = rng.uniform(0.8, 1.25, 3)
        if kind == "linked":
            mesh = shared[t % len(shared)]
        elif kind == "tower":
            mesh = reshaped(sized_tower(*random_size()), name, proportions)
        elif kind == "kenney":
            mesh = reshaped(kenney[int(rng.integers(len(kenney)))], name, proportions)
        else:
            mesh = identical[int(rng.integers(len(identical)))].copy()
            mesh.name = name
        obj = bpy.data.objects.new(name, mesh)
        obj.location = (spacing * (t % per_row), spacing * (t // per_row), 0.0)
        how = place(obj, rng, turn=rng.uniform() < 0.5, scale=rng.uniform() < 0.5)
        colls["Targets"].objects.link(obj)
        counts[kind] = counts.get(kind, 0) + 1
        for k in how:
            placements[k] = placements.get(k, 0) + 1
        total_tris += sum(len(p.vertices) - 2 for p in mesh.polygons)
    props = int(round(args.props * n))
    for k in range(props):
        t = int(rng.integers(n))
        mesh = post if k % 2 == 0 else reshaped(taller, f"Lamp post {k:04d}",
                                               (1.0, 1.0, float(rng.uniform(0.8, 1.1))))
        obj = bpy.data.objects.new(f"Lamp post {k:04d}", mesh)
        corner = rng.uniform(-1.0, 1.0, 2)
        obj.location = (spacing * (t % per_row) + 15.5 * np.sign(corner[0]),
                        spacing * (t // per_row) + 15.5 * np.sign(corner[1]), 0.0)
        place(obj, rng, scale=rng.uniform() < 0.5)
        colls["Targets"].objects.link(obj)
        total_tris += sum(len(p.vertices) - 2 for p in mesh.polygons)
    for mesh in (*towers.values(), *kenney, taller):
        if mesh.users == 0:
            bpy.data.meshes.remove(mesh)
    return {"per_row": per_row, "triangles": total_tris, "linked": linked, "props": props,
            "linked_meshes": len(shared),
            "kinds": counts, "placements": placements, "examples": examples,
            "example_lights": sum(examples.values())}


def build(args):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import light_transfer

    if not hasattr(bpy.types.Scene, "light_transfer"):
        light_transfer.register()
    scene = bpy.context.scene
    rng = np.random.default_rng(args.seed)
    colls = {}
    for name in ("Example", "Targets", "Set"):
        colls[name] = bpy.data.collections.new(name)
        scene.collection.children.link(colls[name])
    concrete = material("Concrete", (0.45, 0.44, 0.42))

    verts, faces, centres, normals = tower_template()
    template = new_mesh("Tower", verts, faces)
    template.materials.append(concrete)
    tris = triangles(faces)

    # The example tower, lit by hand: one warm (a few cool) light in every window's recess.
    example = bpy.data.objects.new("Example Tower", template.copy())
    example.data.name = "Example Tower"
    example.location = (-40.0, -40.0, 0.0)
    colls["Example"].objects.link(example)
    warm, cool = bpy.data.lights.new("Window warm", "POINT"), bpy.data.lights.new("Window cool",
                                                                                 "POINT")
    for data, color in ((warm, (1.0, 0.72, 0.42)), (cool, (0.62, 0.75, 1.0))):
        data.color, data.energy, data.shadow_soft_size = color, 25.0, 0.2
    for k, (c, n) in enumerate(zip(centres, normals, strict=True)):
        light = bpy.data.objects.new(f"Window {k:03d}", cool if k % 7 == 3 else warm)
        light.location = tuple(np.array(example.location) + c + 0.15 * n)
        colls["Example"].objects.link(light)

    spacing = 34.0  # a 22 x 18 m tower at scale 1.25 in a plot, a street between plots
    towers = {}
    if args.copies == "varied":
        summary = varied(args, colls, concrete, rng, spacing, (warm, cool))
        per_row = summary.pop("per_row")
        total_tris, linked, shared = summary["triangles"], summary["linked"], []
    else:
        summary = {}
        n = args.buildings
        linked = int(round(args.linked_share * n))

        def sized_tower(cx, cy, floors):
            """The tower template of that many window columns and floors (made once)."""
            if (cx, cy, floors) not in towers:
                v, f, _c, _n = tower_template((cx, cy), floors)
                towers[cx, cy, floors] = new_mesh(f"Tower {cx}x{cy}x{floors}", v, f)
                towers[cx, cy, floors].materials.append(concrete)
            return towers[cx, cy, floors]

        def random_size():
            return int(rng.integers(2, 8)), int(rng.integers(2, 7)), int(rng.integers(2, 13))

        mixed = args.copies == "mixed"
        shared = [(sized_tower(*random_size()) if mixed else template).copy()
                  for _ in range(max(1, args.linked_meshes))]
        for m, mesh in enumerate(shared):
            mesh.name = f"Shared Tower {m}"
        kenney = kenney_templates() if args.copies in ("kenney", "mixed") else []
        for mesh in kenney:
            mesh.materials.append(concrete)
        kinds = np.array(["linked"] * linked + [args.copies] * (n - linked))
        rng.shuffle(kinds)
        per_row = max(1, math.ceil(math.sqrt(n)))
        total_tris = 0
        for t, kind in enumerate(kinds):
            name = f"Building {t:04d}"
            turn, scale = math.radians(90 * int(rng.integers(4))), float(rng.uniform(0.8, 1.25))
            proportions = rng.uniform(0.8, 1.25, 3)
            if kind == "linked":
                mesh = shared[t % len(shared)]
            elif kind == "identical":
                mesh = template.copy()
                mesh.name = name
            elif kind == "distinct":
                mesh = reshaped(template, name, proportions)
                turn, scale = 0.0, 1.0
            elif kind == "mixed" and rng.uniform() >= 0.2:
                mesh = reshaped(sized_tower(*random_size()), name, proportions)
                turn, scale = 0.0, 1.0
            else:
                mesh = reshaped(kenney[t % len(kenney)], name, proportions)
                turn, scale = 0.0, 1.0
            obj = bpy.data.objects.new(name, mesh)
            obj.location = (spacing * (t % per_row), spacing * (t // per_row), 0.0)
            obj.rotation_euler = (0.0, 0.0, turn)
            obj.scale = (scale, scale, scale)
            colls["Targets"].objects.link(obj)
            total_tris += sum(len(p.vertices) - 2 for p in mesh.polygons)

    ground = new_mesh("Ground", np.array([(-60, -60, 0), (spacing * per_row, -60, 0),
                                          (spacing * per_row, spacing * per_row, 0),
                                          (-60, spacing * per_row, 0)], float), [(0, 1, 2, 3)])
    ground.materials.append(material("Asphalt", (0.08, 0.08, 0.09)))
    ground_obj = bpy.data.objects.new("Ground", ground)
    ground_obj.location.z = -0.05
    colls["Set"].objects.link(ground_obj)
    scene.world = bpy.data.worlds.new("Night")
    scene.world.color = (0.01, 0.012, 0.03)

    settings = scene.light_transfer
    settings.example = colls["Example"]
    settings.target_source = "COLLECTION"
    settings.target_collection = colls["Targets"]
    settings.method = args.method
    settings.segment_targets = False
    bpy.data.meshes.remove(template)
    for mesh in towers.values():
        bpy.data.meshes.remove(mesh)
    bpy.context.view_layer.update()
    out = pathlib.Path(args.out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=str(out))
    summary = {"buildings": args.buildings, "triangles": total_tris, "example_triangles": tris,
               "example_lights": len(centres), "linked": linked,
               "linked_meshes": len(shared), "others": args.copies, "method": args.method,
               "seed": args.seed, **summary}
    out.with_suffix(".json").write_text(json.dumps(summary, indent=1))
    print(f"make_city: wrote {out}: {json.dumps(summary)}", flush=True)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="blender -b --python make_city.py --",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--buildings", type=int, default=250, help="number of target buildings")
    parser.add_argument("--linked-share", type=float, default=0.5,
                        help="fraction of the targets that are linked duplicates (0-1)")
    parser.add_argument("--linked-meshes", type=int, default=4,
                        help="mesh datablocks the linked duplicates share")
    parser.add_argument("--copies", choices=("distinct", "identical", "kenney", "mixed", "varied"),
                        default="distinct", help="the other targets' meshes")
    parser.add_argument("--method", choices=("mst", "synthesis", "auto"), default="mst",
                        help="the scene's preset method (mst: one light per window, as lit; "
                             "synthesis under-fills the reshaped towers, about 30-60 of 108)")
    parser.add_argument("--props", type=float, default=0.5,
                        help="--copies varied: lamp posts per building (0 for none)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="out/city.blend", help="the .blend to write")
    args = parser.parse_args(argv)
    if not 0.0 <= args.linked_share <= 1.0:
        parser.error("--linked-share must lie in [0, 1]")
    if args.buildings < 1:
        parser.error("--buildings must be at least 1")
    build(args)


if __name__ == "__main__":
    main()
