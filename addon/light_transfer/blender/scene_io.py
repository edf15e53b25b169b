"""Reading the scene into the core's plain data and writing the result back as point lights.

Everything here runs on Blender's main thread.  Reading copies evaluated meshes (modifiers,
constraints and drivers applied) into world-space numpy arrays through ``foreach_get``; writing
happens only after the core has returned, and either completes or leaves the scene as it was.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import hashlib
import time

import bpy
import numpy as np

from .. import api, run_summary

# Custom properties that mark what the add-on made (and nothing else is ever touched).
RUN_KEY = "light_transfer_run"  # on light objects and light datablocks: the run id
TARGET_KEY = "light_transfer_target"  # on light objects: target name; on collections: the object
PART_KEY = "light_transfer_example_part"  # on light objects: example part (object) name
METHOD_KEY = "light_transfer_layout"  # on light objects: layout method that placed it
# What earlier builds (0.1.0) wrote for METHOD_KEY.  It is also the name of the registered enum
# Object.light_transfer_method, whose storage it shares before Blender 5.0, so reading the enum
# dropped the tag: read on old lights (transferred_method), removed when a run rewrites them.
OLD_METHOD_KEY = "light_transfer_method"
ROLE_KEY = "light_transfer_role"  # on collections: "root" or "target"
OUTPUT_KEY = "light_transfer_output"  # on objects of the instanced/emissive output modes
COUNT_KEY = "light_transfer_lights"  # on those objects: the lights each stands for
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


@contextlib.contextmanager
def gc_paused():
    """Python's cyclic garbage collector off for a block that makes (or lists) many bpy
    wrappers: otherwise it rescans every wrapper kept so far, again and again, while
    100k lights are made or removed.  Nests; the previous state is restored."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def is_generated(obj) -> bool:
    """True for objects the add-on made (transferred lights)."""
    return RUN_KEY in obj.keys()


def _shareable(obj) -> bool:
    """True when obj's evaluated mesh is its mesh datablock as stored (no modifiers, no shape
    keys), so that every object sharing that datablock (linked duplicates) has the same one."""
    data = obj.data
    return (obj.type == "MESH" and not obj.modifiers and data is not None
            and getattr(data, "shape_keys", None) is None)


def _local_mesh(obj, depsgraph):
    """(vertices (n, 3) float64 in object space, faces (m, 3) int32, world matrix (4, 4))."""
    evaluated = obj.evaluated_get(depsgraph) if hasattr(obj, "evaluated_get") else obj
    matrix = np.array(evaluated.matrix_world, dtype=np.float64)
    mesh = evaluated.to_mesh()
    try:
        if mesh is None:
            return np.zeros((0, 3)), np.zeros((0, 3), np.int32), matrix
        if hasattr(mesh, "calc_loop_triangles"):
            mesh.calc_loop_triangles()
        co = np.empty(len(mesh.vertices) * 3, dtype=np.float64)
        mesh.vertices.foreach_get("co", co)
        faces = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
        mesh.loop_triangles.foreach_get("vertices", faces)
    finally:
        evaluated.to_mesh_clear()
    return co.reshape(-1, 3), faces.reshape(-1, 3), matrix


def world_mesh(obj, depsgraph, cache=None, matrix=None, name=None) -> api.Mesh:
    """The evaluated mesh of obj in world space: vertices (n, 3) float64, faces (m, 3) int32.
    The faces of a mirrored object (world matrix of negative determinant) are reversed, so that
    their normals point outwards in world space.  With matrix (an instance's world matrix), the
    mesh is placed there instead of at the object's own world matrix.

    With a cache dict, objects sharing an unmodified mesh datablock (linked duplicates) read
    it once; each is then moved to world space in numpy."""
    key = obj.data.name_full if cache is not None and _shareable(obj) else None
    if key is not None and key in cache:
        co, faces = cache[key]
        if matrix is None:
            evaluated = obj.evaluated_get(depsgraph) if hasattr(obj, "evaluated_get") else obj
            own = np.array(evaluated.matrix_world, dtype=np.float64)
    else:
        co, faces, own = _local_mesh(obj, depsgraph)
        if key is not None:
            cache[key] = (co, faces)
    matrix = own if matrix is None else np.array(matrix, dtype=np.float64)
    vertices = co @ matrix[:3, :3].T + matrix[:3, 3]
    if np.linalg.det(matrix[:3, :3]) < 0.0:
        # A mirrored object (negative determinant): the world mesh keeps its normals pointing
        # outwards only with every triangle's winding reversed, as Blender itself shades it.
        faces = faces[:, ::-1].copy()
    return api.Mesh(vertices, faces, obj.name if name is None else name)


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


def _tagged_outside_our_collections(scene, example):
    """The name of an object of the example collection that carries the add-on's tags but is in
    none of its output collections (a transferred light copied there with Shift+D), or None."""
    tagged = [o for o in example.all_objects if is_generated(o)]
    if not tagged:
        return None
    root = _root_collection(scene, create=False)[0]
    ours = set()
    for coll in [root, *root.children] if root is not None else []:
        ours.update(o.as_pointer() for o in coll.objects)
    outside = [o.name for o in tagged if o.as_pointer() not in ours]
    return outside[0] if outside else None


def _singular(matrix):
    """A transform that flattens an axis: its smallest singular value is 0 or below 1e-12 of its
    largest (relative: an object scaled by 1e-4, determinant 1e-12, is not singular)."""
    values = np.linalg.svd(np.array(matrix.to_3x3(), dtype=float), compute_uv=False)
    return not values[-1] > 1e-12 * values[0]


_FLOAT_MAX = float(np.finfo(np.float32).max)  # Blender stores an infinite location as this


def _finite(matrix) -> bool:
    return bool((np.abs(np.array(matrix, dtype=np.float64)) < _FLOAT_MAX).all())


def example_instancers(collection):
    """Objects of a collection (and its children) that instance a collection, by name."""
    return [o for o in sorted(collection.all_objects, key=lambda o: o.name)
            if o.instance_type == "COLLECTION" and o.instance_collection is not None
            and not is_generated(o)]


def evaluated_objects(view_layer):
    """Pointers of the objects Blender evaluates in this view layer (their modifiers, drivers,
    constraints and world matrices are current): in a collection that is neither excluded nor
    disabled in viewports (the monitor icon), and not disabled themselves.  Objects hidden with
    the eye icon are evaluated."""
    found = set()

    def walk(layer):
        if layer.exclude or layer.collection.hide_viewport:
            return
        found.update(o.as_pointer() for o in layer.collection.objects)
        for child in layer.children:
            walk(child)

    walk(view_layer.layer_collection)
    return found


NOT_EVALUATED = ("Blender does not evaluate it: it is disabled in viewports (the monitor icon), "
                 "or its collection is excluded or not in this view layer; hide it with the eye "
                 "icon instead")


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
        # name_full: a linked object named like a local one is kept, read_inputs says why it
        # is skipped (lights are keyed by target name).
        if obj in excluded or obj.name_full in seen or is_generated(obj) or obj.type == "LIGHT":
            continue
        seen.add(obj.name_full)
        result.append(obj)
    if objects and not result:  # "select mesh objects or set a target collection" misled here
        kinds = sorted({"the example's objects" if o in excluded else "lights made by a run"
                        if is_generated(o) else "lights" for o in objects
                        if o in excluded or is_generated(o) or o.type == "LIGHT"})
        where = (f"the target collection '{collection.name}'" if source == "COLLECTION"
                 else "the selection")
        raise ValueError(f"no targets: {where} holds only {' and '.join(kinds)}"
                         + (f" (the example is '{example.name}')" if example is not None else ""))
    return result


def read_inputs(context, example, target_objects, progress=None) -> Inputs:
    """Reads the example collection and the targets; raises ValueError with the reason when the
    example cannot be used.  Targets that cannot be used are listed in Inputs.skipped.  With
    progress, calls progress(fraction) after every object read."""
    reader = SceneReader(context, example, target_objects)
    while not reader.step(None if progress is None else 0.0):
        progress(reader.fraction)
    return reader.inputs


class _Seen:
    """An object of the example seen through a collection instance: the source object, its
    world matrix in the instance and its name there ("INSTANCER/OBJECT")."""

    def __init__(self, obj, matrix, name):
        self.obj, self.matrix, self.name = obj, matrix, name


def _instanced(depsgraph, instancers):
    """(mesh-like, point lights) seen through the collection instances `instancers` (nested
    instances included), as _Seen, in a stable order."""
    wanted = {o.as_pointer(): o for o in instancers}
    parts, lights = [], []
    for instance in depsgraph.object_instances:
        if not instance.is_instance or instance.parent is None:
            continue
        top = instance.parent.original
        if top.as_pointer() not in wanted:
            continue
        source = instance.object.original
        if is_generated(source):
            continue
        seen = _Seen(source, instance.matrix_world.copy(), f"{top.name}/{source.name}")
        if source.type in MESH_LIKE:
            parts.append(seen)
        elif source.type == "LIGHT" and source.data.type == "POINT":
            lights.append(seen)
    key = lambda seen: (seen.name, tuple(seen.matrix.translation))  # noqa: E731
    return sorted(parts, key=key), sorted(lights, key=key)


def _light_problem(position, color, energy, radius):
    """Why an example light cannot be transferred, or None."""
    if not np.isfinite(position).all():
        return "its position is not finite (NaN or infinity)"
    if not (np.isfinite(color).all() and np.isfinite(energy) and np.isfinite(radius)):
        return "its colour, power or radius is not finite (NaN or infinity)"
    if energy < 0:
        return f"its power is negative ({energy:g} W); only lights of power 0 or more are copied"
    if (color < 0).any() or radius < 0:
        return "its colour or radius is negative"
    return None


class SceneReader:
    """Reads a run's inputs in steps that the modal operator spreads over timer events, so that
    a scene of many or big objects never freezes the interface for long: step(seconds) reads
    objects (evaluated meshes into world-space arrays) for about that long.  Reading changes
    nothing in the scene, so stopping half-way (a cancel) needs no undoing.  Raises ValueError
    (as read_inputs) when the example cannot be used or no target is left; ReferenceError when
    an object was deleted between two steps.

    Collection instances in the example are expanded (their objects, nested instances too, at
    the instance's transform).  Example objects Blender does not evaluate (see
    evaluated_objects) are refused; such targets are skipped with the reason."""

    def __init__(self, context, example, target_objects):
        if example is None:
            raise ValueError("no example collection is set")
        self.context = context
        self.example = example
        parts, lights = example_objects(example)
        copied = _tagged_outside_our_collections(context.scene, example)
        if copied is not None:
            raise ValueError(
                f"example object '{copied}' carries Light Transfer's tags (a transferred light or "
                "mesh copied into the example?): a run would not read it and the next run would "
                "take it for one of its own; delete its light_transfer_* custom properties")
        instancers = example_instancers(example)
        enabled = evaluated_objects(context.view_layer)
        for obj in (*parts, *lights, *instancers):
            if obj.hide_viewport or obj.as_pointer() not in enabled:
                raise ValueError(f"example object '{obj.name}': {NOT_EVALUATED}")
        self._enabled = enabled
        if instancers:
            seen_parts, seen_lights = _instanced(context.evaluated_depsgraph_get(), instancers)
            parts, lights = parts + seen_parts, lights + seen_lights
        self.part_objects, self.light_objects = parts, lights
        if not self.light_objects:
            others = sorted({o.data.type.lower() for o in example.all_objects
                             if o.type == "LIGHT" and o.data.type != "POINT"})
            why = (f" (its {', '.join(others)} lights are not transferred: only point lights "
                   "are)" if others else "")
            raise ValueError(f"the example collection '{example.name}' has no point lights{why}")
        self.target_objects = list(target_objects)
        self.total = len(self.part_objects) + len(self.target_objects)
        self.done = 0
        self.inputs = None
        self._work = self._read()

    @property
    def fraction(self):
        return self.done / self.total if self.total else 1.0

    def step(self, seconds=None, context=None) -> bool:
        """Reads objects for about `seconds` (all with None; one object with 0); True when the
        inputs are read (then in self.inputs).  A modal operator passes the context of each
        event (a context is valid only during the call that received it)."""
        if context is not None:
            self.context = context
        if self.inputs is not None:
            return True
        start = time.perf_counter()
        for _ in self._work:
            self.done += 1
            if seconds is not None and time.perf_counter() - start >= seconds:
                return False
        return True

    def _lights(self):
        depsgraph = self.context.evaluated_depsgraph_get()
        rows = []
        for item in self.light_objects:
            obj = item.obj if isinstance(item, _Seen) else item
            matrix = item.matrix if isinstance(item, _Seen) else obj.matrix_world
            data = obj.evaluated_get(depsgraph).data  # drivers and animation applied
            row = (np.array(matrix.translation[:], np.float64), np.array(data.color[:], np.float64),
                   float(data.energy), float(light_radius(data)))
            problem = _light_problem(*row)
            if problem is not None:
                raise ValueError(f"example light '{item.name}': {problem}")
            rows.append(row)
        return api.Lights(np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                          np.array([r[2] for r in rows]), np.array([r[3] for r in rows]))

    def _read(self):
        """Yields after each object read; ends with self.inputs set."""
        example, cache = self.example, {}  # mesh datablock -> local arrays (linked duplicates)
        parts, kept_parts, kept_names = [], [], []
        for item in self.part_objects:
            depsgraph = self.context.evaluated_depsgraph_get()
            if isinstance(item, _Seen):
                mesh = world_mesh(item.obj, depsgraph, cache, item.matrix, item.name)
                obj = item.obj
            else:
                obj = item
                mesh = world_mesh(obj, depsgraph, cache)
            if len(mesh.faces):
                parts.append(mesh)
                kept_parts.append(obj)
                kept_names.append(item.name)
            yield
        if not parts:
            raise ValueError(f"the example collection '{example.name}' has no mesh with faces")
        lights = self._lights()

        overrides = {}
        for index, obj in enumerate(kept_parts):
            value = getattr(obj, "light_transfer_method", "default")
            if value != "default":
                overrides[index] = value

        targets, kept_targets, skipped, kept_names_t = [], [], {}, set()
        for obj in self.target_objects:
            if obj.name in kept_names_t:  # a linked object named like a local one
                skipped[obj.name_full] = ("another target has the same name (one is linked "
                                          "from a library)")
                yield
                continue
            reason = _unusable(obj, self._enabled)
            if reason is None:
                mesh = world_mesh(obj, self.context.evaluated_depsgraph_get(), cache)
                if len(mesh.faces):
                    targets.append(mesh)
                    kept_targets.append(obj)
                    kept_names_t.add(obj.name)
                else:
                    reason = "its evaluated mesh has no faces"
            if reason is not None:
                skipped[obj.name] = reason
            yield
        if not targets:
            reasons = "; ".join(run_summary.summary_lines(skipped))
            raise ValueError("no target to light" + (f" ({reasons})" if reasons else ""))
        self.inputs = Inputs(parts, kept_parts, lights, targets, kept_targets, skipped, overrides,
                             kept_names)


def _unusable(obj, enabled=None):
    """Why a target object cannot be lit, or None.  enabled: evaluated_objects() of the view
    layer (None: not checked)."""
    if obj.type not in MESH_LIKE:
        if obj.instance_type == "COLLECTION" and obj.instance_collection is not None:
            return ("a collection instance (its objects cannot hold lights of their own; "
                    "make it real with Object > Apply > Make Instances Real)")
        return f"not a mesh ({obj.type.lower()})"
    if enabled is not None and (obj.hide_viewport or obj.as_pointer() not in enabled):
        return NOT_EVALUATED
    if not _finite(obj.matrix_world):
        return "its transform is not finite (NaN or infinity)"
    if _singular(obj.matrix_world):
        return "its transform is singular (zero scale)"
    return None


# ---------------------------------------------------------------------------------------------
# Writing

MAX_NAME_BYTES = 63  # Blender keeps at most 63 bytes of UTF-8 of an ID's name


def fitted_name(base: str, suffix: str = "") -> str:
    """base + suffix as a name Blender keeps whole (at most 63 bytes of UTF-8).  A base too long
    for it is cut on a character boundary and followed by "~" and 6 hex digits of the whole
    base, so that two long names sharing their first 50 bytes stay apart and a re-run makes
    the same name again."""
    name = base + suffix
    if len(name.encode("utf-8")) <= MAX_NAME_BYTES:
        return name
    digest = "~" + hashlib.sha1(base.encode("utf-8")).hexdigest()[:6]
    room = max(MAX_NAME_BYTES - len((digest + suffix).encode("utf-8")), 0)
    return base.encode("utf-8")[:room].decode("utf-8", "ignore") + digest + suffix


def _light_number(obj):
    """(target name, number) of a point light the add-on made ("TARGET light N", maybe with a
    ".001" Blender gave it because the name was taken), or None."""
    head, found, number = obj.name.rpartition(" light ")
    if not found:
        return None
    number = number.partition(".")[0]
    if not number.isdigit() or not number.isascii():
        return None
    target = obj.get(TARGET_KEY)
    if not isinstance(target, str):
        target = obj.parent.name if obj.parent is not None else None
    return target, int(number)


def _inverse(matrix):
    """The inverse of a world matrix in float64 (mathutils inverts in float32, where a scale of
    1e30 overflows the determinant and gives NaN)."""
    from mathutils import Matrix  # noqa: PLC0415 - Blender's, beside bpy

    values = np.array(matrix, dtype=np.float64)
    try:
        inverse = np.linalg.inv(values)
    except np.linalg.LinAlgError:
        return matrix.inverted_safe()
    if not np.isfinite(inverse).all():
        return matrix.inverted_safe()
    return Matrix(inverse.tolist())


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


def generated_lights(targets=None):
    """Light objects the add-on made; with targets, only those made for these objects."""
    names = None if targets is None else {t.name for t in targets}
    result = []
    for obj in bpy.data.objects:
        if obj.type != "LIGHT" or RUN_KEY not in obj:
            continue
        if names is None:
            result.append(obj)
            continue
        parent = obj.parent
        if obj.get(TARGET_KEY) in names or (parent is not None and parent.name in names):
            result.append(obj)
    return result


def generated_objects(targets=None):
    """Objects of any type the add-on made (lights, and the meshes of output_modes); with
    targets, only those made for these objects."""
    names = None if targets is None else {t.name for t in targets}
    return [o for o in bpy.data.objects if RUN_KEY in o and (
        names is None or o.get(TARGET_KEY) in names
        or (o.parent is not None and o.parent.name in names))]


def light_count(objects):
    """Lights the given generated objects stand for (a point light object is one)."""
    return sum(int(o.get(COUNT_KEY, 1)) for o in objects)


def remove_ids(ids, chunk_seconds=None):
    """Removes datablocks with ``bpy.data.batch_remove`` (one pass over the file's data;
    removing one at a time rescans it for every datablock, which is quadratic).

    With chunk_seconds this returns a generator that removes in chunks sized to take about that
    long and yields the count removed so far after each (for a modal loop); otherwise it removes
    everything at once and returns the count."""
    ids = [i for i in ids if i is not None and alive(i)]
    if chunk_seconds is None:
        _batch_remove(ids)
        return len(ids)
    return _remove_in_chunks(ids, chunk_seconds)


def alive(block):
    """Whether a datablock's Python object still refers to data: a script may remove it between
    two steps of a modal run (bpy.data.batch_remove given a removed one crashed Blender 3.4.1)."""
    try:
        block.name  # noqa: B018 - the access is the test
    except ReferenceError:
        return False
    return True


_COLLECTION_OF = {"Object": "objects", "PointLight": "lights", "Collection": "collections",
                  "Mesh": "meshes", "Material": "materials"}


def _batch_remove(ids):
    if not ids:
        return
    if hasattr(bpy.data, "batch_remove"):  # feature, not version: every release we test has it
        unlinked = _detach_collections([i for i in ids if isinstance(i, bpy.types.Collection)])
        try:
            bpy.data.batch_remove(ids)
        except BaseException:  # nothing removed: the collections go back where they were
            for parent, child in unlinked:
                parent.children.link(child)
            raise
        return
    for datablock in ids:
        getattr(bpy.data, _COLLECTION_OF[type(datablock).__name__]).remove(datablock)


def _detach_collections(colls):
    """Unlinks collections about to be removed from the scenes and collections that hold them,
    and updates the view layers that showed them; returns the (parent, child) links undone.
    Blender 4.5+ then frees the evaluated copies of their objects in that one update and
    removes objects no view layer shows; removed while shown, they cost a slower removal and a
    slower update after it (100k lights after a file load, bpy 4.5 / 5.0: 3.3-3.8 s in all
    against 1.7-2.1 s detached first; 3.4.1 the same either way)."""
    gone = set(colls)
    if not gone:
        return []
    parents = [scene.collection for scene in bpy.data.scenes]
    parents += [coll for coll in bpy.data.collections if coll not in gone]
    unlinked = []
    for parent in parents:
        for child in [child for child in parent.children if child in gone]:
            parent.children.unlink(child)
            unlinked.append((parent, child))
    touched = {parent for parent, _ in unlinked}
    for scene in bpy.data.scenes:
        inside = getattr(scene.collection, "children_recursive", None)
        if scene.collection in touched or inside is None or any(c in touched for c in inside):
            for view_layer in scene.view_layers:
                view_layer.update()
    return unlinked


def _remove_in_chunks(ids, chunk_seconds):
    done, size = 0, 256
    while done < len(ids):
        chunk = ids[done:done + size]
        start = time.perf_counter()
        _batch_remove(chunk)
        elapsed = time.perf_counter() - start
        done += len(chunk)
        # The next chunk grows or shrinks towards chunk_seconds (at most 4x per step).
        scale = chunk_seconds / elapsed if elapsed > 0 else 4.0
        size = max(64, int(size * min(4.0, max(0.25, scale))))
        yield done


def _orphans():
    """Light datablocks, meshes, materials and collections the add-on made that nothing uses
    any more (a material used only by an unused mesh is one the next call finds)."""
    result = [d for d in bpy.data.lights if RUN_KEY in d and d.users == 0]
    result += [d for d in (*bpy.data.meshes, *bpy.data.materials)
               if RUN_KEY in d and d.users == 0]
    colls = [c for c in bpy.data.collections if c.get(ROLE_KEY) == "target" and not c.all_objects]
    gone = set(colls)
    for coll in bpy.data.collections:
        if coll.get(ROLE_KEY) == "root" and not coll.objects and all(
                child in gone for child in coll.children):
            colls.append(coll)
    return result + colls


def left_unused(removed):
    """What the add-on made that nothing but the `removed` datablocks (and each other) uses:
    the light datablocks, meshes and materials they leave unused and the collections they
    empty, plus what is unused already; so that one batch_remove removes all of it."""
    gone = set(removed)
    made = [d for d in (*bpy.data.lights, *bpy.data.meshes, *bpy.data.materials)
            if RUN_KEY in d and not d.use_fake_user]
    result = []
    if not removed and all(d.users for d in made):
        # Nothing removed and nothing unused: no user_map (a pass over the whole file, 100k
        # objects after a first run) and only the empty collections.
        made = []
    elif made:
        # A light datablock whose every user is a removed object goes without user_map: its
        # user count equals the removed objects that use it (no fake user: see `made`).
        uses = {}
        for obj in removed:
            if obj.type == "LIGHT":
                data = obj.data
                uses[data] = uses.get(data, 0) + 1
        sure = [d for d in made if isinstance(d, bpy.types.Light) and d.users == uses.get(d, 0)]
        gone.update(sure)
        result += sure
        made = [d for d in made if d not in gone]
    users = bpy.data.user_map(subset=made) if made else {}
    changed = True
    while changed:  # a material used only by a removed mesh goes in the next pass
        changed = False
        for data in made:
            if data not in gone and users.get(data, set()) <= gone:
                gone.add(data)
                result.append(data)
                changed = True
    def emptied(objects):  # every object in `gone` (len first: no set of 100k wrappers)
        return not len(objects) or (bool(gone) and set(objects) <= gone)

    colls = [c for c in bpy.data.collections
             if c.get(ROLE_KEY) == "target" and emptied(c.all_objects)]
    gone.update(colls)
    for coll in bpy.data.collections:
        if coll.get(ROLE_KEY) == "root" and emptied(coll.objects) and all(
                child in gone for child in coll.children):
            colls.append(coll)
    return result + colls


def remove_orphans():
    """Removes what the add-on made that nothing uses (meshes first, then their materials)."""
    for _ in range(2):
        remove_ids(_orphans())


def remove_lights(objects):
    """Removes the given generated light objects and then what they leave unused."""
    remove_ids(objects)
    remove_orphans()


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


_KEYS = (RUN_KEY, TARGET_KEY, PART_KEY, METHOD_KEY, OLD_METHOD_KEY)


def transferred_method(obj):
    """The layout method tag of a light the add-on made ('mst', 'synthesis', or several joined
    by ', ' for the instanced and emissive modes), from this release's key or an older
    release's; None on other objects."""
    if RUN_KEY not in obj.keys():
        return None
    for key in (METHOD_KEY, OLD_METHOD_KEY):
        value = obj.get(key)
        if isinstance(value, str):
            return value
    return None


def _light_key(color, energy, radius):
    return (tuple(round(float(c), 5) for c in color), round(float(energy), 5),
            round(float(radius), 5))


def _key_groups(lights):
    """(keys, key_of): the distinct datablock keys (_light_key) of the lights, and per light the
    index of its key.  _light_key runs once per distinct colour/power/radius, not per light."""
    count = len(lights.positions)
    if count == 0:
        return [], []
    raw = np.column_stack([np.asarray(lights.colors, np.float64).reshape(count, 3),
                           np.asarray(lights.energies, np.float64).reshape(count),
                           np.asarray(lights.radii, np.float64).reshape(count)])
    values, inverse = np.unique(raw, axis=0, return_inverse=True)
    index, keys, of_value = {}, [], []
    for row in values.tolist():  # distinct raw values that round alike share one key
        key = _light_key(row[:3], row[3], row[4])
        if key not in index:
            index[key] = len(keys)
            keys.append(key)
        of_value.append(index[key])
    return keys, np.asarray(of_value, np.int64)[inverse.reshape(-1)].tolist()


class LightWriter:
    """Replaces the lights made earlier for a run's targets by the result's lights, in steps
    that the modal operator spreads over timer events.

    A target's lights are named "TARGET light N".  An earlier light of the same name is reused
    in place, so a re-run keeps every name (no ".001") and removes nothing when the count is
    unchanged; missing lights are created in name order (Blender keeps datablocks sorted by
    name, so this appends instead of searching), and earlier lights left over are removed by
    commit() in one batch.  Light datablocks are shared per colour/power/radius and reused
    across runs.  Until commit(), rollback() puts the scene back exactly as it was."""

    CHECK_EVERY = 256  # lights between two looks at the clock in step()
    UNDO_SECONDS = 0.1  # the aim for one removal chunk of a chunked undo (undo_step)
    UNDO_FIRST_CHUNK = 16  # objects in its first chunk (3.4.1: 3-11 ms each among 20k objects)
    # Whether undo_step removes the objects made in chunks over modal steps or in one batch.
    # Measured (benchmarks/bench_blender.py --cancel, and removal of k objects among n): every
    # Blender pays for each object removed in one batch_remove call a pass over the objects
    # left in the file (0.14 us per object left in bpy 5.0, 0.125-0.55 us in 3.4.1), so chunks
    # cost about n^2/2 of that in all.  One batch of everything costs Blender 4.5 and later
    # about 10-30 us an object (0.1 s for 10k where the window empties its notifier queue
    # between events), so there it is one batch; Blender 3.4's batch_remove is quadratic in
    # itself (1.2 s for 10k, 4.4 s for 20k, idle), so there the chunks (1.5-2.5x the time in
    # all) keep the window responsive.
    UNDO_IN_CHUNKS = bpy.app.version < (4, 0, 0)

    def __init__(self, scene, inputs: Inputs, result: api.TransferResult, run_id: str):
        self.scene, self.result, self.run_id = scene, result, run_id
        targets = []
        for obj in inputs.target_objects:
            try:
                obj.name  # noqa: B018 - raises ReferenceError when the object was deleted
            except ReferenceError:
                obj = None
            targets.append(obj)
        self.targets = targets
        self.counts = {t.name: 0 for t in targets if t is not None}
        self.part_names = _part_names(inputs, result.report)
        made = generated_objects([t for t in targets if t is not None])
        # Earlier point lights by (target name, number), whatever suffix Blender gave their
        # name; objects of the other output modes (and lights of no number) are removed by
        # commit(), never reused.
        self._old, self._others = {}, []
        for obj in made:
            key = _light_number(obj) if obj.type == "LIGHT" and OUTPUT_KEY not in obj else None
            if key is None or key in self._old:
                self._others.append(obj)
            else:
                self._old[key] = obj
        self._datablocks = {}
        for data in bpy.data.lights:
            if RUN_KEY in data and data.type == "POINT":
                self._datablocks.setdefault(
                    _light_key(data.color, data.energy, light_radius(data)), data)
        # Per light: its datablock's key (computed once per distinct value, not per light), its
        # example part's name and its method, so that placing a light is a few list lookups.
        self._keys, self._key_of = _key_groups(result.lights)
        self._group_data = [None] * len(self._keys)
        names = self.part_names
        self._part_of = [names[p] if 0 <= p < len(names) else str(p)
                         for p in np.asarray(result.example_part, np.int64).tolist()]
        self._method_of = [str(m) for m in result.method]
        self._last = (None,) * 6  # see _target_entry
        self._light_names = {d.name for d in bpy.data.lights}
        self._reused, self._created, self._created_data, self._created_colls = [], [], [], []
        self._relinked = []  # (collection, earlier light in no collection linked there)
        self._root, self._root_created = None, False
        self._target_colls = {}
        self._pending = {}  # collection name -> (collection, [(object name, light, inverse)])
        self.total = len(result.lights)
        self.done = 0
        self._work = self._placements()
        self._undo, self.undone, self.undo_total, self._undo_chunked = None, 0, 0, False
        self._data_at_start = (len(bpy.data.objects), len(bpy.data.meshes))

    def check_held(self):
        """Raises ReferenceError when a script removed, since the last step of a modal run, what
        this writer holds: a target, a collection it writes into, a light datablock or material
        it uses, a light or mesh it made or reuses (placing into a removed collection crashed
        Blender 3.4.1's undo, or left lights in no scene).  The few are looked at every time, the
        many objects only when bpy.data holds fewer objects or meshes than the writer left."""
        held = [t for t in self.targets if t is not None] + self._created_colls
        held += [coll for coll, _ in self._target_colls.values()] + self._created_data
        held += [d for d in self._group_data if d is not None]
        held += [self._root] if self._root is not None else []
        meshes = getattr(self, "_created_meshes", [])
        expected = (self._data_at_start[0] + len(self._created),
                    self._data_at_start[1] + len(meshes))
        counts = (len(bpy.data.objects), len(bpy.data.meshes))
        if counts[0] < expected[0] or counts[1] < expected[1]:
            held += self._created + meshes + list(self._old.values()) + self._others
            held += [reused[0] for reused in self._reused]
        for block in held:
            if not alive(block):
                raise ReferenceError(f"'{type(block).__name__}' removed while lights were written")
        # Something else was removed (or added): the next look compares with what is there now.
        self._data_at_start = (counts[0] - len(self._created), counts[1] - len(meshes))

    def _placements(self):
        """(light index, target, number) for every light, grouped by target and in name order."""
        by_target = {}
        for k, t in enumerate(np.asarray(self.result.target, dtype=np.int64)):
            by_target.setdefault(int(t), []).append(k)
        order = sorted(by_target, key=lambda t: self.targets[t].name if self.targets[t] else "")
        for t in order:
            target = self.targets[t]
            ks = by_target[t]
            if target is None:
                self.done += len(ks)
                continue
            numbers = sorted(range(1, len(ks) + 1), key=str)
            for number in numbers:
                yield ks[number - 1], target, number

    def step(self, seconds=None) -> bool:
        """Places lights for about `seconds` (all of them with None); True when all are placed."""
        start = time.perf_counter()
        lights = self.result.lights
        with gc_paused():
            try:
                for n, (k, target, number) in enumerate(self._work, 1):
                    self._place(lights, k, target, number)
                    self.done += 1
                    if (seconds is not None and n % self.CHECK_EVERY == 0
                            and time.perf_counter() - start >= seconds):
                        return False
            finally:
                self._set_transforms()
        self.done = self.total
        return True

    def _set_transforms(self):
        """Sets location and parent inverse of the objects made since the last call, one
        foreach_set per collection (raw values: no update call and no notifier per object; new
        objects are evaluated in full when the depsgraph first meets them)."""
        lights = self.result.lights
        for coll, made in self._pending.values():
            if not made:  # only reused lights (set in place): nothing to read back
                continue
            objects = coll.objects
            index = {name: i for i, name in enumerate(objects.keys())}
            count = len(index)
            location = np.empty(3 * count, np.float32)
            inverse = np.empty(16 * count, np.float32)
            objects.foreach_get("location", location)
            objects.foreach_get("matrix_parent_inverse", inverse)
            location, inverse = location.reshape(-1, 3), inverse.reshape(-1, 16)
            rows = np.array([index[name] for name, _, _ in made], np.int64)
            location[rows] = np.asarray(lights.positions, np.float64)[[k for _, k, _ in made]]
            # Flattened as foreach_get gives it (the matrix's columns one after another).
            flat = {}
            for row, (_, _, matrix) in zip(rows, made, strict=True):
                key = id(matrix)
                if key not in flat:
                    flat[key] = np.array(matrix.transposed(), np.float32).ravel()
                inverse[row] = flat[key]
            objects.foreach_set("location", location.ravel())
            objects.foreach_set("matrix_parent_inverse", inverse.ravel())
        self._pending = {}
        self._last = (None,) * 6  # it holds a list of _pending

    @property
    def fraction(self):
        return self.done / self.total if self.total else 1.0

    def _datablock(self, lights, k):
        group = self._key_of[k]
        data = self._group_data[group]
        if data is not None:
            return data
        key = self._keys[group]
        data = self._datablocks.get(key)
        if data is None:
            index = len(self._datablocks) + 1
            while f"Transferred {index}" in self._light_names:
                index += 1
            data = bpy.data.lights.new(f"Transferred {index}", type="POINT")
            self._light_names.add(data.name)
            self._created_data.append(data)
            data.color = key[0]
            data.energy = key[1]
            _set_radius(data, key[2])
            data[RUN_KEY] = self.run_id
            self._datablocks[key] = data
        self._group_data[group] = data
        return data

    def _collection(self, target):
        if target.name not in self.counts:  # a script renamed it during a modal run
            raise ReferenceError(f"the target '{target.name}' was renamed while it was lit")
        entry = self._target_colls.get(target.name)
        if entry is None:
            if self._root is None:
                self._root = _root_collection(self.scene, create=False)[0]
                if self._root is None:
                    self._root = bpy.data.collections.new(ROOT_NAME)
                    self._root[ROLE_KEY] = "root"
                    self._root_created = True
            coll = None
            for child in self._root.children:
                if child.get(ROLE_KEY) == "target" and child.get(TARGET_KEY) == target:
                    coll = child
            if coll is None:  # linked under the root by commit(), so nothing shows before
                coll = bpy.data.collections.new(fitted_name(f"Lights: {target.name}"))
                coll[ROLE_KEY] = "target"
                coll[TARGET_KEY] = target
                self._created_colls.append(coll)
            entry = (coll, _inverse(target.matrix_world))
            self._target_colls[target.name] = entry
        return entry

    def _target_entry(self, target):
        """(target, collection, parent inverse, target name, the collection's link method, the
        pending transforms of that collection): looked up once per target, not per light."""
        coll, inverse = self._collection(target)
        pending = self._pending.setdefault(coll.name, (coll, []))[1]
        self._last = (target, coll, inverse, target.name, coll.objects.link, pending)
        return self._last

    def _place(self, lights, k, target, number):
        last = self._last
        if target is not last[0]:  # lights come grouped by target
            last = self._target_entry(target)
        _, coll, inverse, target_name, link, pending = last
        data = self._group_data[self._key_of[k]]
        if data is None:
            data = self._datablock(lights, k)
        obj = self._old.pop((target_name, number), None) if self._old else None
        if obj is None:  # the common case of a first run: a few calls per light
            obj = bpy.data.objects.new(fitted_name(target_name, f" light {number}"), data)
            self._created.append(obj)
            link(obj)
            obj.parent = target
            # Its transform is set for the whole collection at the end of the step (see
            # _set_transforms): setting it here would queue one more notifier per object, and
            # Blender scans that queue for every datablock removed later in the same script.
            # The name is Blender's (".001" when a user's object has it).
            pending.append((obj.name, k, inverse))
        else:
            keys = {key: obj[key] for key in _KEYS if key in obj}
            self._reused.append((obj, obj.data, obj.parent, obj.matrix_parent_inverse.copy(),
                                 obj.location.copy(), keys))
            if obj.users == 0:  # the user removed its collection: back into the scene
                link(obj)
                self._relinked.append((coll, obj))
            if obj.data != data:
                obj.data = data
            if obj.parent != target:
                obj.parent = target
            obj.matrix_parent_inverse = inverse
            obj.location = lights.positions[k]
            if OLD_METHOD_KEY in keys:  # an older release's light (rollback restores the tag)
                del obj[OLD_METHOD_KEY]
        obj[RUN_KEY] = self.run_id
        obj[TARGET_KEY] = target_name
        obj[PART_KEY] = self._part_of[k]
        obj[METHOD_KEY] = self._method_of[k]
        self.counts[target_name] += 1

    def commit(self):
        """Links the new collections, removes the earlier lights not reused and what they leave
        unused; returns {target name: lights}."""
        if self._root_created:
            self.scene.collection.children.link(self._root)
        for coll in self._created_colls:
            self._root.children.link(coll)
        # One removal, the commit's last step: an error before it leaves rollback() exact.
        removed = list(self._old.values()) + self._others
        remove_ids(removed + left_unused(removed))
        self._old, self._reused, self._others, self._relinked = {}, [], [], []
        return self.counts

    def rollback(self):
        """Puts back every reused light and removes everything made; the scene is as before
        (the rest of an undo that undo_step() began, or all of it)."""
        self.undo_step()

    @property
    def undo_fraction(self):
        """The share of an undo (undo_step) done: lights put back and datablocks removed."""
        if self._undo is None:
            return 0.0
        return self.undone / self.undo_total if self.undo_total else 1.0

    def undo_step(self, seconds=None) -> bool:
        """Undoes the writing for about `seconds` (all of it with None), then stops between two
        pieces; True once the scene is as before.  Nothing is placed after the first call
        (step() is never called again), so a modal loop undoes a cancelled write over timer
        events.  With seconds and UNDO_IN_CHUNKS (Blender 3.x, whose one batch of 20k lights
        froze the window for 4-13 s) the objects made go in chunks over the steps; otherwise
        in one batch_remove, the cheapest in all (see UNDO_IN_CHUNKS)."""
        self._undo_chunked = seconds is not None and self.UNDO_IN_CHUNKS
        if self._undo is None:
            self._work = iter(())  # an undo begun: nothing more is placed
            self.undo_total = len(self._reused) + self._undo_size()
            self._undo = self._undo_pieces()
        start = time.perf_counter()
        for _ in self._undo:
            if seconds is not None and time.perf_counter() - start >= seconds:
                return False
        return True

    def _undo_size(self):
        return len(self._created) + len(self._created_data) + len(self._created_colls)

    def _undo_pieces(self):
        """The undo as a generator that yields between pieces of about UNDO_SECONDS each.

        Reused lights are put back CHECK_EVERY at a time; created objects are removed newest
        first, in one batch or (chunked) in batch_remove chunks whose size follows the time the
        last chunk took: a removed object costs Blender time for every object left in the file
        and for every notifier still queued by the objects a script made (background Blender
        never empties that queue), so chunks grow as the objects go; then the light
        datablocks and the collections made, in one batch each."""
        reused = self._reused
        while reused:
            for _ in range(min(self.CHECK_EVERY, len(reused))):
                obj, data, parent, inverse, location, keys = reused.pop()
                self.undone += 1
                if not alive(obj):  # a script removed it during a modal run
                    continue
                if alive(data):
                    obj.data = data
                obj.parent = parent if parent is None or alive(parent) else None
                obj.matrix_parent_inverse = inverse
                obj.location = location
                for key in _KEYS:
                    if key in keys:
                        obj[key] = keys[key]
                    elif key in obj:
                        del obj[key]
            yield
        for coll, obj in self._relinked:
            if alive(coll) and alive(obj) and obj.name in coll.objects:
                coll.objects.unlink(obj)
        self._relinked = []
        created, size = self._created, self.UNDO_FIRST_CHUNK
        while created:
            # undo_step(None) (rollback: nobody waits between pieces) takes the rest at once.
            count = min(size, len(created)) if self._undo_chunked else len(created)
            start = time.perf_counter()
            remove_ids(created[-count:])
            elapsed = time.perf_counter() - start
            del created[-count:]
            self.undone += count
            scale = self.UNDO_SECONDS / elapsed if elapsed > 0 else 4.0
            size = max(8, int(size * min(4.0, max(0.25, scale))))
            yield
        remove_ids(self._created_data)
        remove_ids(self._created_colls + ([self._root] if self._root_created else []))
        self.undone += len(self._created_data) + len(self._created_colls)
        self._created_data, self._created_colls, self._root_created = [], [], False
        yield


def write_lights(scene, inputs: Inputs, result: api.TransferResult, run_id: str):
    """Replaces the lights made earlier for these targets by the result's lights (LightWriter in
    one step).  Returns {target name: lights created}.  On any error the scene is left as it
    was and the error is raised again."""
    writer = LightWriter(scene, inputs, result, run_id)
    try:
        writer.step()
        return writer.commit()
    except BaseException:
        writer.rollback()
        raise


def clear_all():
    """Removes every light, light datablock, mesh, material and collection the add-on made;
    returns the count of lights removed (instanced and emissive objects count their lights).

    One ``batch_remove`` of everything (objects, what they leave unused and the emptied
    collections): Blender then remaps and frees in one pass instead of once per call."""
    with gc_paused():
        objects = generated_objects()
        count = light_count(objects)
        remove_ids(objects + left_unused(objects))
    return count
