"""Hostile scenes for the Blender side (tests/blender/test_hostile_scenes.py): each builder
turns a small base scene (an example cube lit by one point light, a target cube) into one
careless or hostile variant.  Every builder is a plain function of the base (SCENES maps its
name to it), so the sweep can be re-run on all of them, in the operator and the headless
script alike."""

import math
import tempfile

import bpy

LONG = "T" * 63  # Blender's longest name (63 bytes)
LONG_UTF8 = "Zielwürfel-灯籠-" * 3  # 3 x 20 bytes of UTF-8, non-ASCII


class Base:
    """The base scene: collections Example (cube 'Part', point light 'Lamp') and Targets
    (cube 'Target', the example's mesh moved by 5 along x)."""

    def __init__(self):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        self.scene = bpy.context.scene
        self.example = bpy.data.collections.new("Example")
        self.targets = bpy.data.collections.new("Targets")
        self.scene.collection.children.link(self.example)
        self.scene.collection.children.link(self.targets)
        self.mesh = cube_mesh("Cube")
        self.part = self.add(self.example, "Part", self.mesh)
        self.lamp = self.add(self.example, "Lamp", bpy.data.lights.new("Lamp", "POINT"))
        self.lamp.location = (1.1, 0.3, 0.2)
        self.lamp.data.energy = 100.0
        self.target = self.add(self.targets, "Target", self.mesh.copy())
        self.target.location = (5.0, 0.0, 0.0)
        self.settings = self.scene.light_transfer
        self.settings.example = self.example
        self.settings.target_collection = self.targets
        self.settings.target_source = "COLLECTION"
        self.settings.segment_targets = False
        self.settings.resolution = 24

    @staticmethod
    def add(collection, name, data=None):
        obj = bpy.data.objects.new(name, data)
        collection.objects.link(obj)
        return obj

    def layer(self, collection):
        """The view layer's LayerCollection of a collection."""
        def find(lc):
            if lc.collection == collection:
                return lc
            for child in lc.children:
                found = find(child)
                if found is not None:
                    return found
            return None

        return find(bpy.context.view_layer.layer_collection)


def cube_mesh(name, size=1.0, offset=(0.0, 0.0, 0.0)):
    """A cube of half-side `size` with one corner pulled out (a mesh of no symmetry)."""
    s = size
    verts = [(x * s + offset[0], y * s + offset[1], z * s + offset[2])
             for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    # One corner pulled out: no symmetry, so a copy's light has one right place.
    verts[7] = (1.5 * s + offset[0], 1.25 * s + offset[1], 1.1 * s + offset[2])
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    return mesh


def _node_group(name):
    """A geometry node group whose output is empty (its Group Output has nothing linked)."""
    group = bpy.data.node_groups.new(name, "GeometryNodeTree")
    if hasattr(group, "interface"):  # Blender 4.0+
        group.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
        group.interface.new_socket("Geometry", in_out="OUTPUT",
                                   socket_type="NodeSocketGeometry")
    else:
        group.inputs.new("NodeSocketGeometry", "Geometry")
        group.outputs.new("NodeSocketGeometry", "Geometry")
    group.nodes.new("NodeGroupInput")
    group.nodes.new("NodeGroupOutput")
    return group


def _curve(name, bevel):
    data = bpy.data.curves.new(name, "CURVE")
    data.dimensions = "3D"
    spline = data.splines.new("POLY")
    spline.points.add(3)
    for point, co in zip(spline.points, [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 1)],
                         strict=True):
        point.co = (*co, 1.0)
    data.bevel_depth = bevel
    return data


# --- Targets of other kinds -------------------------------------------------------------------


def target_curve_bevelled(b):
    b.add(b.targets, "Pipe", _curve("Pipe", 0.2)).location = (0, 5, 0)


def target_curve_without_faces(b):
    b.add(b.targets, "Wire", _curve("Wire", 0.0)).location = (0, 5, 0)


def target_text(b):
    text = bpy.data.curves.new("Sign", "FONT")
    text.body = "Lit"
    text.extrude = 0.2
    b.add(b.targets, "Sign", text).location = (0, 5, 0)


def target_metaball(b):
    data = bpy.data.metaballs.new("Blob")
    element = data.elements.new()
    element.radius = 1.5
    b.add(b.targets, "Blob", data).location = (0, 5, 0)


def example_part_metaball(b):
    data = bpy.data.metaballs.new("ExBlob")
    data.elements.new().radius = 1.5
    b.add(b.example, "ExBlob", data).location = (0, -5, 0)


def empties_and_cameras_everywhere(b):
    for coll, where in ((b.example, -4), (b.targets, 4)):
        b.add(coll, f"Empty {where}").location = (where, 0, 3)
        b.add(coll, f"Camera {where}", bpy.data.cameras.new(f"Cam {where}"))


# --- Modifiers and shape keys -----------------------------------------------------------------


def target_array_modifier(b):
    modifier = b.target.modifiers.new("Array", "ARRAY")
    modifier.count = 3


def target_mirror_modifier(b):
    b.target.modifiers.new("Mirror", "MIRROR")
    b.target.location = (5, 3, 0)


def target_geometry_nodes_delete_all(b):
    b.target.modifiers.new("Nothing", "NODES").node_group = _node_group("Nothing")


def example_geometry_nodes_delete_all(b):
    b.part.modifiers.new("Nothing", "NODES").node_group = _node_group("Nothing")


def target_shape_key(b):
    b.target.shape_key_add(name="Basis")
    key = b.target.shape_key_add(name="Up")
    for point in key.data:
        point.co.z += 3.0
    key.value = 1.0


# --- Transforms -------------------------------------------------------------------------------


def target_zero_scale(b):
    b.target.scale = (0.0, 1.0, 1.0)


def target_negative_scale(b):
    b.target.scale = (-1.0, 1.0, 1.0)


def target_nan_scale(b):
    b.target.scale = (math.nan, 1.0, 1.0)


def target_nan_location(b):
    b.target.location = (math.nan, 0.0, 0.0)


def target_inf_location(b):
    b.target.location = (math.inf, 0.0, 0.0)


def target_huge_scale(b):
    b.target.scale = (1e30, 1e30, 1e30)


def target_huge_location(b):
    b.target.location = (1e12, 0.0, 0.0)


def example_part_nan_scale(b):
    b.part.scale = (1.0, math.nan, 1.0)


def lamp_nan_location(b):
    b.lamp.location = (math.nan, 0.0, 0.0)


def second_target_nan_scale(b):
    """One good target and one broken one: the good one is lit, the broken one skipped."""
    bad = b.add(b.targets, "Broken", b.mesh.copy())
    bad.scale = (math.nan, 1.0, 1.0)


def deep_parent_chain(b):
    parent = None
    for i in range(120):
        empty = b.add(b.targets, f"Chain {i:03d}")
        empty.location = (0.05, 0, 0)
        empty.parent = parent
        parent = empty
    b.target.parent = parent


def parent_cycle_by_constraints(b):
    one = b.add(b.targets, "Cycle A")
    two = b.add(b.targets, "Cycle B")
    one.constraints.new("CHILD_OF").target = two
    two.constraints.new("CHILD_OF").target = one
    b.target.parent = one


# --- Visibility -------------------------------------------------------------------------------


def target_hidden_in_viewport(b):
    b.target.modifiers.new("Array", "ARRAY").count = 2
    b.target.hide_viewport = True


def target_hidden_by_eye(b):
    bpy.context.view_layer.update()
    b.target.hide_set(True)


def target_disabled_in_renders(b):
    b.target.hide_render = True


def targets_collection_excluded(b):
    b.layer(b.targets).exclude = True


def example_collection_excluded(b):
    b.part.modifiers.new("Array", "ARRAY").count = 2
    b.layer(b.example).exclude = True


def example_collection_hidden(b):
    b.example.hide_viewport = True


def example_collection_moved_while_excluded(b):
    """The example is excluded and its parent empty moved afterwards: its objects' stored
    world matrices are stale."""
    holder = b.add(b.example, "Holder")
    b.part.parent = holder
    b.lamp.parent = holder
    bpy.context.view_layer.update()
    b.layer(b.example).exclude = True
    holder.location = (0, 0, 7)


def object_in_both_collections(b):
    b.targets.objects.link(b.part)


# --- The example collection -------------------------------------------------------------------


def example_collection_empty(b):
    for obj in list(b.example.objects):
        b.example.objects.unlink(obj)


def example_lights_without_mesh(b):
    b.example.objects.unlink(b.part)


def example_only_spot_area_sun(b):
    b.example.objects.unlink(b.lamp)
    for kind in ("SPOT", "AREA", "SUN"):
        b.add(b.example, kind.title(), bpy.data.lights.new(kind, kind)).location = (1.2, 0, 0)


def example_point_and_spot(b):
    b.add(b.example, "Spot", bpy.data.lights.new("Spot", "SPOT")).location = (0, 1.2, 0)


def lamp_zero_energy(b):
    b.lamp.data.energy = 0.0


def lamp_negative_energy(b):
    b.lamp.data.energy = -10.0


def lamp_nan_energy(b):
    b.lamp.data.energy = math.nan


def lamp_energy_driver(b):
    """The energy is driven (var * 3, var = 7): the run reads the driven 21 W."""
    b.lamp.data.energy = 1.0
    driver = b.lamp.data.driver_add("energy").driver
    driver.type = "SCRIPTED"
    variable = driver.variables.new()
    variable.name = "var"
    variable.targets[0].id_type = "SCENE"
    variable.targets[0].id = b.scene
    variable.targets[0].data_path = "frame_current"
    b.scene.frame_current = 7
    driver.expression = "var * 3"


def lamp_animated(b):
    """The lamp is keyed at x 1.1 on frame 1 and x 1.4 on frame 10; the scene is on 10."""
    b.lamp.location.x = 1.1
    b.lamp.keyframe_insert("location", frame=1)
    b.lamp.location.x = 1.4
    b.lamp.keyframe_insert("location", frame=10)
    b.lamp.location.x = 9.0  # not keyed: the animation puts it back
    b.scene.frame_set(10)


def collection_instance_in_example(b):
    """The example is a collection instance of a collection holding the part and the lamp."""
    source = bpy.data.collections.new("Source")
    for obj in (b.part, b.lamp):
        b.example.objects.unlink(obj)
        source.objects.link(obj)
    instance = b.add(b.example, "Instance")
    instance.instance_type = "COLLECTION"
    instance.instance_collection = source
    instance.location = (0, 0, 0)


def collection_instance_moved_in_example(b):
    """The instance is moved and turned, and its collection's offset set: the example is the
    instanced copy, not the source where it lies (here, away from the target)."""
    collection_instance_in_example(b)
    source = bpy.data.collections["Source"]
    source.instance_offset = (0, 0, 1)
    b.part.location = (0, -20, 1)
    b.lamp.location = (1.1, -19.7, 1.2)
    instance = bpy.data.objects["Instance"]
    instance.location = (0, 20, 0)
    b.scene.collection.children.link(source)  # the source is in the scene too, far away


def collection_instance_as_target(b):
    source = bpy.data.collections.new("Target Source")
    source.objects.link(b.target)
    b.targets.objects.unlink(b.target)
    instance = b.add(b.targets, "Target Instance")
    instance.instance_type = "COLLECTION"
    instance.instance_collection = source
    b.add(b.targets, "Second", b.mesh.copy()).location = (0, 5, 0)


# --- Names ------------------------------------------------------------------------------------


def target_named_63_bytes(b):
    b.target.name = LONG


def two_targets_named_alike_past_the_limit(b):
    b.target.name = LONG[:-1] + "A"
    other = b.add(b.targets, LONG[:-1] + "B", b.mesh.copy())
    other.location = (0, 5, 0)


def target_named_non_ascii(b):
    b.target.name = LONG_UTF8
    b.lamp.name = "Lämpchen 灯"
    b.part.name = "Teil ü"


def user_objects_named_like_our_lights(b):
    b.add(b.scene.collection, "Target light 1")
    b.add(b.scene.collection, "Target light 2", bpy.data.lights.new("mine", "POINT"))
    b.scene.collection.children.link(bpy.data.collections.new("Transferred Lights"))
    bpy.data.collections.new("Lights: Target")


def user_light_data_named_like_ours(b):
    bpy.data.lights.new("Transferred 1", "POINT")


# --- Libraries --------------------------------------------------------------------------------


def _library_with(b, objects=(), collections=()):
    """Saves the scene as a library file and links the named objects and collections from it
    (their local copies are removed first, so the names stay as they were)."""
    path = tempfile.mkdtemp(prefix="light_transfer_lib_") + "/library.blend"
    bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)
    for name in objects:
        bpy.data.objects.remove(bpy.data.objects[name])
    for name in collections:
        for obj in list(bpy.data.collections[name].objects):
            bpy.data.objects.remove(obj)
        bpy.data.collections.remove(bpy.data.collections[name])
    with bpy.data.libraries.load(path, link=True) as (_src, dst):
        dst.objects = list(objects)
        dst.collections = list(collections)
    return dst


def target_linked_from_a_library(b):
    b.add(b.targets, "Libbed", b.mesh.copy()).location = (0, 5, 0)
    dst = _library_with(b, objects=["Libbed"])
    b.targets.objects.link(dst.objects[0])


def target_library_override(b):
    b.add(b.targets, "Overridden", b.mesh.copy()).location = (0, 5, 0)
    dst = _library_with(b, objects=["Overridden"])
    linked = dst.objects[0]
    b.targets.objects.link(linked)  # used locally, then replaced there by its override
    override = linked.override_create(remap_local_usages=True)
    assert override is not None and override.override_library is not None
    if override.name not in b.targets.objects:
        b.targets.objects.link(override)


def example_linked_from_a_library(b):
    dst = _library_with(b, collections=["Example"])
    linked = dst.collections[0]
    b.scene.collection.children.link(linked)
    b.settings.example = linked


SCENES = {name: value for name, value in dict(globals()).items()
          if callable(value) and not name.startswith("_") and name not in (
              "Base", "cube_mesh")}
