"""Output modes for big scenes: how a run's lights are written into the scene.

* ``POINT_LIGHTS``: one point light object per light (scene_io.LightWriter).
* ``INSTANCED``: per target and per light datablock (colour, power, radius), one mesh of
  vertices at the lights with vertex instancing ("Instancing > Vertices") of one shared point
  light parented to it.  Cycles and EEVEE render instanced lights (checked by a Cycles render in
  tests/blender/test_output_modes.py on Blender 3.4.1, bpy 4.5 and 5.0).
* ``EMISSIVE``: per target, one mesh of small octahedra at the lights with a shared emission
  material that reads the light's colour and strength from point attributes.

Every object made carries the same run metadata as a point light (RUN_KEY, TARGET_KEY, PART_KEY,
METHOD_KEY), plus OUTPUT_KEY (the mode) and COUNT_KEY (the lights it stands for), and is parented
to its target inside the target's "Lights: TARGET" collection, so Clear, re-runs and rollback
treat every mode alike.
"""

from __future__ import annotations

import time

import bpy
import numpy as np

from . import scene_io

OUTPUT_ITEMS = (
    ("POINT_LIGHTS", "Point Lights",
     "One light object per light: every light can be picked and edited on its own. Slowest to "
     "make and to render in big scenes; EEVEE shows only a limited number of lights"),
    ("INSTANCED", "Instanced Lights",
     "One shared light per colour and power, repeated on points: far fewer objects and less "
     "memory, renders the same in Cycles. Edit one shared light to change all its copies; single "
     "lights cannot be picked"),
    ("EMISSIVE", "Glowing Points",
     "Small glowing shapes instead of lights: fast in the viewport and EEVEE (no light limit), "
     "for previews. They light the scene only in Cycles, and noisily"),
)
OUTPUT_IDS = tuple(item[0] for item in OUTPUT_ITEMS)
OUTPUT_KEY = scene_io.OUTPUT_KEY  # on objects of the instanced and emissive modes
COUNT_KEY = scene_io.COUNT_KEY  # on those objects: how many lights they stand for
PART_ATTR = "light_transfer_part"  # point attribute: index into the object's PART_KEY list
COLOR_ATTR = "light_transfer_color"
STRENGTH_ATTR = "light_transfer_strength"
GLOW_MATERIAL = "Light Transfer Glow"
MIN_GLOW_SIZE = 0.02  # metres: octahedron radius for lights without a soft-shadow radius

_OCTA = np.array([(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)],
                 np.float64)
_OCTA_FACES = np.array([(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4),
                        (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)], np.int64)
_OCTA_AREA = 4.0 * np.sqrt(3.0)  # surface of the unit octahedron (8 faces of sqrt(3)/2)


def make_writer(mode, scene, inputs, result, run_id):
    """The writer of a run for an output mode (all have step/fraction/commit/rollback)."""
    if mode not in OUTPUT_IDS:
        raise ValueError(f"output: unknown mode '{mode}' (one of {', '.join(OUTPUT_IDS)})")
    if mode == "POINT_LIGHTS":
        return scene_io.LightWriter(scene, inputs, result, run_id)
    return MeshOutputWriter(scene, inputs, result, run_id, mode)


class MeshOutputWriter(scene_io.LightWriter):
    """Writes a run as instanced lights or glowing points.  Nothing earlier is reused: the
    earlier objects for these targets (of any mode) are removed by commit(), and rollback()
    removes what was made, so until commit() the scene is as it was."""

    def __init__(self, scene, inputs, result, run_id, mode):
        super().__init__(scene, inputs, result, run_id)
        self.mode = mode
        self._created_meshes, self._material = [], None
        self._renamed = None  # (datablock, name) moved aside by the first step()

    def _move_aside(self):
        """Renames the earlier objects (and meshes) of these modes for these targets, so that
        the new ones take their names (no ".001"); rollback() gives the names back."""
        self._renamed = []
        for obj in scene_io.generated_objects([t for t in self.targets if t is not None]):
            if OUTPUT_KEY not in obj:
                continue
            mesh = obj.data if obj.type == "MESH" else None  # light datablocks are reused
            for block in (obj, mesh):
                if block is not None and scene_io.RUN_KEY in block and not any(
                        block == b for b, _ in self._renamed):
                    self._renamed.append((block, block.name))
                    block.name = scene_io.fitted_name(block.name, " (replaced)")

    def _placements(self):
        """(target, light indices) per target, in target name order."""
        by_target = {}
        for k, t in enumerate(np.asarray(self.result.target, dtype=np.int64)):
            by_target.setdefault(int(t), []).append(k)
        for t in sorted(by_target, key=lambda t: self.targets[t].name if self.targets[t] else ""):
            if self.targets[t] is None:
                self.done += len(by_target[t])
                continue
            yield self.targets[t], np.array(by_target[t], np.int64)

    def step(self, seconds=None) -> bool:
        start = time.perf_counter()
        if self._renamed is None:
            self._move_aside()
        for target, ks in self._work:
            if self.mode == "INSTANCED":
                self._instanced(target, ks)
            else:
                self._emissive(target, ks)
            self.counts[target.name] += len(ks)
            self.done += len(ks)
            if seconds is not None and time.perf_counter() - start >= seconds:
                return False
        self.done = self.total
        return True

    def _mark(self, obj, target, ks, count):
        part = np.asarray(self.result.example_part, np.int64)[ks]
        names = self.part_names
        parts = sorted({names[p] if 0 <= p < len(names) else str(p) for p in part})
        obj[scene_io.RUN_KEY] = self.run_id
        obj[scene_io.TARGET_KEY] = target.name
        obj[scene_io.PART_KEY] = ", ".join(parts)
        obj[scene_io.METHOD_KEY] = ", ".join(sorted({str(self.result.method[k]) for k in ks}))
        obj[OUTPUT_KEY] = self.mode
        obj[COUNT_KEY] = count
        return parts, part

    def _mesh_object(self, name, target, vertices, faces, ks, marked=None):
        """A mesh object parented to target (its world shape is `vertices` now), in the target's
        collection, with the run metadata of the lights `marked` (default ks) and an
        example-part attribute per point of the lights ks."""
        mesh = bpy.data.meshes.new(name)
        mesh.from_pydata(vertices.tolist(), [], faces.tolist())
        mesh[scene_io.RUN_KEY] = self.run_id
        self._created_meshes.append(mesh)
        obj = bpy.data.objects.new(name, mesh)
        self._created.append(obj)
        coll, inverse = self._collection(target)
        coll.objects.link(obj)
        obj.parent = target
        obj.matrix_parent_inverse = inverse
        marked = ks if marked is None else marked
        parts, _ = self._mark(obj, target, marked, len(marked))
        part = np.asarray(self.result.example_part, np.int64)[ks]
        index = np.array([parts.index(self.part_names[p] if 0 <= p < len(self.part_names)
                                      else str(p)) for p in part], np.int32)
        per = len(vertices) // len(ks) if len(ks) else 0
        attr = mesh.attributes.new(PART_ATTR, "INT", "POINT")
        attr.data.foreach_set("value", np.repeat(index, per))
        return obj, mesh, per

    def _instanced(self, target, ks):
        lights = self.result.lights
        groups = {}
        for k in ks:
            groups.setdefault(self._datablock(lights, k).name, []).append(int(k))
        for number, name in enumerate(sorted(groups), 1):
            group = np.array(groups[name], np.int64)
            # A copy of the shared light on every vertex.  Renders hide the light itself (the
            # child of an instancer); the viewport also shows it at the instancer's origin, which
            # is the group's first light.
            origin = np.asarray(lights.positions[group[0]], np.float64)
            name_here = scene_io.fitted_name(target.name, f" lights {number}")
            obj, _, _ = self._mesh_object(name_here, target, lights.positions[group] - origin,
                                          np.zeros((0, 3), np.int64), group)
            obj.location = origin
            obj.instance_type = "VERTS"
            data = self._datablock(lights, int(group[0]))  # not by name: a library's may match
            light = bpy.data.objects.new(
                scene_io.fitted_name(target.name, f" lights {number} ({name})"), data)
            self._created.append(light)
            self._collection(target)[0].objects.link(light)
            light.parent = obj  # at the instancer's origin: each copy sits on a vertex
            self._mark(light, target, group, 0)

    def _glow_material(self):
        if self._material is None:
            found = [m for m in bpy.data.materials
                     if scene_io.RUN_KEY in m and m.get(OUTPUT_KEY) == "EMISSIVE"]
            self._material = found[0] if found else self._new_material()
        return self._material

    def _new_material(self):
        material = bpy.data.materials.new(GLOW_MATERIAL)
        material[scene_io.RUN_KEY] = self.run_id
        material[OUTPUT_KEY] = "EMISSIVE"
        self._created_data.append(material)
        if material.node_tree is None:  # Blender 5.0 gives every material nodes
            material.use_nodes = True
        nodes, links = material.node_tree.nodes, material.node_tree.links
        nodes.clear()
        color = nodes.new("ShaderNodeAttribute")
        color.attribute_name = COLOR_ATTR
        strength = nodes.new("ShaderNodeAttribute")
        strength.attribute_name = STRENGTH_ATTR
        emission = nodes.new("ShaderNodeEmission")
        output = nodes.new("ShaderNodeOutputMaterial")
        links.new(color.outputs["Color"], emission.inputs["Color"])
        links.new(strength.outputs["Fac"], emission.inputs["Strength"])
        links.new(emission.outputs["Emission"], output.inputs["Surface"])
        return material

    def _emissive(self, target, ks):
        lights = self.result.lights
        sizes = np.maximum(np.asarray(lights.radii, np.float64)[ks], MIN_GLOW_SIZE)
        centres = np.asarray(lights.positions, np.float64)[ks]
        vertices = (centres[:, None, :] + sizes[:, None, None] * _OCTA[None]).reshape(-1, 3)
        faces = (_OCTA_FACES[None] + 6 * np.arange(len(ks))[:, None, None]).reshape(-1, 3)
        obj, mesh, per = self._mesh_object(scene_io.fitted_name(target.name, " glow"), target,
                                           vertices, faces, ks)
        colors = np.ones((len(ks), 4), np.float32)
        colors[:, :3] = np.asarray(lights.colors, np.float64)[ks]
        # Radiant exitance that gives the light's power from the shape's surface (W / m^2).
        strength = np.asarray(lights.energies, np.float64)[ks] / (np.pi * _OCTA_AREA * sizes**2)
        attr = mesh.attributes.new(COLOR_ATTR, "FLOAT_COLOR", "POINT")
        attr.data.foreach_set("color", np.repeat(colors, per, axis=0).ravel())
        attr = mesh.attributes.new(STRENGTH_ATTR, "FLOAT", "POINT")
        attr.data.foreach_set("value", np.repeat(strength, per).astype(np.float32))
        mesh.materials.append(self._glow_material())

    def commit(self):
        self._old = {id(o): o for o in scene_io.generated_objects(
            [t for t in self.targets if t is not None])
            if o not in self._created}
        self._others = []
        counts = super().commit()
        self._created_meshes, self._material, self._renamed = [], None, []
        return counts

    def _undo_size(self):
        return super()._undo_size() + len(self._created_meshes)

    def _undo_pieces(self):
        """The point lights' undo (objects in chunks, then the light datablocks and the
        collections), then the meshes and the names moved aside."""
        yield from super()._undo_pieces()
        scene_io.remove_ids(self._created_meshes)
        self.undone += len(self._created_meshes)
        for block, name in reversed(self._renamed or []):
            if scene_io.alive(block):  # a script may have removed it during a modal run
                block.name = name
        self._created_meshes, self._material, self._renamed = [], None, []
        yield
