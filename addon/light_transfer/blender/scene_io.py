"""Reading the scene into the core's plain data and writing the result back as point lights.

Everything here runs on Blender's main thread.  Reading copies evaluated meshes (modifiers,
constraints and drivers applied) into world-space numpy arrays through ``foreach_get``; writing
happens only after the core has returned, and either completes or leaves the scene as it was.
"""

from __future__ import annotations

import dataclasses

import bpy
import numpy as np

from .. import api

# Custom properties that mark what the add-on made (and nothing else is ever touched).
RUN_KEY = "light_transfer_run"  # on light objects and light datablocks: the run id
TARGET_KEY = "light_transfer_target"  # on light objects: target name; on collections: the object
PART_KEY = "light_transfer_example_part"  # on light objects: example part (object) name
METHOD_KEY = "light_transfer_method"  # on light objects: layout method that placed it
ROLE_KEY = "light_transfer_role"  # on collections: "root" or "target"
ROOT_NAME = "Transferred Lights"
MESH_LIKE = {"MESH", "CURVE", "SURFACE", "META", "FONT"}


@dataclasses.dataclass
class Inputs:
    """What one run reads from the scene (plain data for the core plus the objects it names)."""

    example_parts: list[api.Mesh]
    part_objects: list  # bpy Object per example part
    lights: api.Lights
    targets: list[api.Mesh]
    target_objects: list  # bpy Object per target mesh
    skipped: dict[str, str]  # target name -> reason it was not passed to the core
    method_overrides: dict[int, str]
    part_names: list[str] = dataclasses.field(default_factory=list)  # read before the run


def is_generated(obj) -> bool:
    """True for objects the add-on made (transferred lights)."""
    return RUN_KEY in obj.keys()


def world_mesh(obj, depsgraph) -> api.Mesh:
    """The evaluated mesh of obj in world space: vertices (n, 3) float64, faces (m, 3) int32."""
    evaluated = obj.evaluated_get(depsgraph) if hasattr(obj, "evaluated_get") else obj
    mesh = evaluated.to_mesh()
    try:
        if mesh is None:
            return api.Mesh(np.zeros((0, 3)), np.zeros((0, 3), np.int32), obj.name)
        if hasattr(mesh, "calc_loop_triangles"):
            mesh.calc_loop_triangles()
        co = np.empty(len(mesh.vertices) * 3, dtype=np.float64)
        mesh.vertices.foreach_get("co", co)
        faces = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
        mesh.loop_triangles.foreach_get("vertices", faces)
        matrix = np.array(evaluated.matrix_world, dtype=np.float64)
    finally:
        evaluated.to_mesh_clear()
    vertices = co.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3]
    return api.Mesh(vertices, faces.reshape(-1, 3), obj.name)


def light_radius(light) -> float:
    """Soft-shadow radius of a point light (``shadow_soft_size`` where the version has it)."""
    for name in ("shadow_soft_size", "radius"):
        if hasattr(light, name):
            return float(getattr(light, name))
    return 0.0


def _set_radius(light, radius: float):
    for name in ("shadow_soft_size", "radius"):
        if hasattr(light, name):
            setattr(light, name, radius)
            return


def example_objects(collection):
    """(mesh-like objects, point-light objects) of a collection and its children, by name."""
    objects = sorted(collection.all_objects, key=lambda o: o.name)
    parts = [o for o in objects if o.type in MESH_LIKE and not is_generated(o)]
    lights = [
        o for o in objects
        if o.type == "LIGHT" and o.data.type == "POINT" and not is_generated(o)
    ]
    return parts, lights


def target_candidates(context, source, collection, example):
    """Target objects named by the settings: the selection or a collection, minus the example."""
    if source == "COLLECTION":
        if collection is None:
            raise ValueError("no target collection is set")
        objects = list(collection.all_objects)
    else:
        objects = list(getattr(context, "selected_objects", None) or [])
    excluded = set(example.all_objects) if example is not None else set()
    seen, result = set(), []
    for obj in sorted(objects, key=lambda o: o.name):
        if obj in excluded or obj.name in seen or is_generated(obj) or obj.type == "LIGHT":
            continue
        seen.add(obj.name)
        result.append(obj)
    return result


def read_inputs(context, example, target_objects) -> Inputs:
    """Reads the example collection and the targets; raises ValueError with the reason when the
    example cannot be used.  Targets that cannot be used are listed in Inputs.skipped."""
    if example is None:
        raise ValueError("no example collection is set")
    depsgraph = context.evaluated_depsgraph_get()
    part_objects, light_objects = example_objects(example)
    if not light_objects:
        raise ValueError(f"the example collection '{example.name}' has no point lights")
    parts, kept_parts = [], []
    for obj in part_objects:
        mesh = world_mesh(obj, depsgraph)
        if len(mesh.faces):
            parts.append(mesh)
            kept_parts.append(obj)
    if not parts:
        raise ValueError(f"the example collection '{example.name}' has no mesh with faces")
    positions = np.array([o.matrix_world.translation[:] for o in light_objects], np.float64)
    colors = np.array([o.data.color[:] for o in light_objects], np.float64)
    energies = np.array([o.data.energy for o in light_objects], np.float64)
    radii = np.array([light_radius(o.data) for o in light_objects], np.float64)
    lights = api.Lights(positions, colors, energies, radii)

    overrides = {}
    for index, obj in enumerate(kept_parts):
        value = getattr(obj, "light_transfer_method", "default")
        if value != "default":
            overrides[index] = value

    targets, kept_targets, skipped = [], [], {}
    for obj in target_objects:
        if obj.type not in MESH_LIKE:
            skipped[obj.name] = f"not a mesh ({obj.type.lower()})"
            continue
        if abs(obj.matrix_world.determinant()) < 1e-12:
            skipped[obj.name] = "its transform is singular (zero scale)"
            continue
        mesh = world_mesh(obj, depsgraph)
        if not len(mesh.faces):
            skipped[obj.name] = "its evaluated mesh has no faces"
            continue
        targets.append(mesh)
        kept_targets.append(obj)
    if not targets:
        reasons = "; ".join(f"{k}: {v}" for k, v in skipped.items())
        raise ValueError("no target to light" + (f" ({reasons})" if reasons else ""))
    return Inputs(parts, kept_parts, lights, targets, kept_targets, skipped, overrides,
                  [o.name for o in kept_parts])


# ---------------------------------------------------------------------------------------------
# Writing


def _root_collection(scene, create):
    for coll in scene.collection.children:
        if coll.get(ROLE_KEY) == "root":
            return coll, False
    if not create:
        return None, False
    coll = bpy.data.collections.new(ROOT_NAME)
    coll[ROLE_KEY] = "root"
    scene.collection.children.link(coll)
    return coll, True


def _target_collection(root, target, created):
    for coll in root.children:
        if coll.get(ROLE_KEY) == "target" and coll.get(TARGET_KEY) == target:
            return coll
    coll = bpy.data.collections.new(f"Lights: {target.name}")
    coll[ROLE_KEY] = "target"
    coll[TARGET_KEY] = target
    root.children.link(coll)
    created.append(coll)
    return coll


def generated_lights(targets=None):
    """Light objects the add-on made; with targets, only those made for these objects."""
    names = None if targets is None else {t.name for t in targets}
    result = []
    for obj in bpy.data.objects:
        if obj.type != "LIGHT" or not is_generated(obj):
            continue
        parent = obj.parent.name if obj.parent else None
        if names is None or obj.get(TARGET_KEY) in names or parent in names:
            result.append(obj)
    return result


def _remove_orphans():
    """Removes light datablocks and target collections the add-on made that nothing uses."""
    for light in list(bpy.data.lights):
        if RUN_KEY in light.keys() and light.users == 0:
            bpy.data.lights.remove(light)
    for coll in list(bpy.data.collections):
        if coll.get(ROLE_KEY) == "target" and not coll.all_objects:
            bpy.data.collections.remove(coll)
    for coll in list(bpy.data.collections):
        if coll.get(ROLE_KEY) == "root" and not coll.children and not coll.objects:
            bpy.data.collections.remove(coll)


def remove_lights(objects):
    """Removes the given generated light objects and then what they leave unused."""
    for obj in objects:
        bpy.data.objects.remove(obj, do_unlink=True)
    _remove_orphans()


def _part_names(inputs, report):
    """Object name per example part number (parts are objects, or their segments with
    segment_example; the core's report maps each part to its mesh)."""
    names = inputs.part_names
    parts = report.get("example_parts") if isinstance(report, dict) else None
    if not parts:
        return names
    result = []
    for part in parts:
        mesh = part.get("mesh", -1) if isinstance(part, dict) else -1
        result.append(names[mesh] if 0 <= mesh < len(names) else str(mesh))
    return result


def write_lights(scene, inputs: Inputs, result: api.TransferResult, run_id: str):
    """Replaces the lights made earlier for these targets by the result's lights.

    Returns {target name: lights created}.  On any error nothing is left half-made: the new
    objects, datablocks and collections are removed and the old lights stay."""
    created_objects, created_data, created_colls = [], [], []
    targets = []
    for obj in inputs.target_objects:
        try:
            obj.name  # noqa: B018 - raises ReferenceError when the object was deleted meanwhile
        except ReferenceError:
            obj = None
        targets.append(obj)
    counts = {t.name: 0 for t in targets if t is not None}
    old = generated_lights([t for t in targets if t is not None])
    root_created = False
    try:
        root, root_created = _root_collection(scene, create=True)
        datablocks = {}
        lights = result.lights
        part_names = _part_names(inputs, result.report)
        target_colls = {}
        for k in range(len(lights)):
            target = targets[int(result.target[k])]
            if target is None:
                continue
            color = tuple(round(float(c), 5) for c in lights.colors[k])
            key = (color, round(float(lights.energies[k]), 5), round(float(lights.radii[k]), 5))
            data = datablocks.get(key)
            if data is None:
                data = bpy.data.lights.new(f"Transferred {len(datablocks) + 1}", type="POINT")
                created_data.append(data)
                data.color = key[0]
                data.energy = key[1]
                _set_radius(data, key[2])
                data[RUN_KEY] = run_id
                datablocks[key] = data
            coll = target_colls.get(target.name)
            if coll is None:
                coll = _target_collection(root, target, created_colls)
                target_colls[target.name] = coll
            obj = bpy.data.objects.new(f"{target.name} light {counts[target.name] + 1}", data)
            created_objects.append(obj)
            coll.objects.link(obj)
            obj.parent = target
            obj.matrix_parent_inverse = target.matrix_world.inverted()
            obj.location = tuple(float(x) for x in lights.positions[k])
            part = int(result.example_part[k])
            obj[RUN_KEY] = run_id
            obj[TARGET_KEY] = target.name
            obj[PART_KEY] = part_names[part] if 0 <= part < len(part_names) else str(part)
            obj[METHOD_KEY] = str(result.method[k])
            counts[target.name] += 1
    except BaseException:
        for obj in created_objects:
            bpy.data.objects.remove(obj, do_unlink=True)
        for data in created_data:
            bpy.data.lights.remove(data)
        for coll in created_colls:
            bpy.data.collections.remove(coll)
        if root_created:
            bpy.data.collections.remove(root)
        raise
    remove_lights(old)
    return counts


def clear_all():
    """Removes every light, light datablock and collection the add-on made; returns the count of
    light objects removed."""
    objects = generated_lights()
    count = len(objects)
    remove_lights(objects)
    for coll in list(bpy.data.collections):
        if coll.get(ROLE_KEY) in ("root", "target") and not coll.all_objects:
            bpy.data.collections.remove(coll)
    return count
