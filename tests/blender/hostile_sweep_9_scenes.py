"""Session 9's Blender-side hostile sweep (issue 9): scene classes not in hostile_scenes.py, each
through Transfer Lights as a script calls it (and, where the case says so, a second run or
Clear).  Run it in a Blender:

    blender -b --factory-startup --python tests/blender/hostile_sweep_9_scenes.py [-- NAME ...]

or with a bpy venv's Python.  Every case says what the right outcome is: ("lit", targets that
get lights), ("skip", {target: words of its skip reason}) or ("error", words of the one-line
message, the full scene listing unchanged); a success must also give finite lights parented to
their targets, keep their names on a re-run, and print no traceback.  A case may check more
(its `check`).  It prints one line per case and the counts; the exit status is the number of
failures.  The cases that failed and were fixed have tests in test_hostile_inputs.py."""

import contextlib
import io
import math
import pathlib
import sys
import traceback

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parents[1] / "addon"))

import bpy  # noqa: E402
from helpers import generated_lights, listing_difference, scene_listing  # noqa: E402
from hostile_scenes import Base, cube_mesh  # noqa: E402

CASES = {}


def case(expect, check=None):
    def register(fn):
        CASES[fn.__name__] = (fn, expect, check)
        return fn

    return register


def transfer():
    try:
        ok = bpy.ops.light_transfer.transfer() == {"FINISHED"}
    except RuntimeError:
        ok = False
    return ok, bpy.context.window_manager.light_transfer_last.message


def lit_targets():
    return {o.parent.name for o in generated_lights() if o.parent is not None}


# --- meshes and modifiers -----------------------------------------------------------------------

@case(("lit", {"Target"}))
def target_subdivision_modifier(b):
    b.target.modifiers.new("Subsurf", "SUBSURF").levels = 1


@case(("lit", {"Target"}))
def target_solidify_modifier(b):
    b.target.modifiers.new("Solidify", "SOLIDIFY").thickness = 0.1


@case(("lit", {"Target"}))
def target_boolean_modifier(b):
    cutter = b.add(b.scene.collection, "Cutter", cube_mesh("Cutter", 0.3, (0.5, 0.5, 0.5)))
    cutter.hide_render = True
    mod = b.target.modifiers.new("Bool", "BOOLEAN")
    mod.object, mod.operation = cutter, "DIFFERENCE"


@case(("lit", {"Target"}))
def target_bevel_modifier(b):
    b.target.modifiers.new("Bevel", "BEVEL").width = 0.05


@case(("lit", {"Target"}))
def target_with_ngon_caps(b):
    import bmesh
    bm = bmesh.new()
    bmesh.ops.create_circle(bm, cap_ends=True, segments=12, radius=0.5)
    bmesh.ops.extrude_face_region(bm, geom=bm.faces[:])
    for v in bm.verts[12:]:
        v.co.z += 1.0
    bm.to_mesh(b.target.data)
    bm.free()


@case(("lit", {"Target"}))
def target_with_loose_vertices_and_edges(b):
    mesh = b.target.data
    n = len(mesh.vertices)
    mesh.vertices.add(3)
    for i, co in enumerate([(3, 3, 3), (4, 3, 3), (-3, -3, -3)]):
        mesh.vertices[n + i].co = co
    mesh.edges.add(1)
    mesh.edges[-1].vertices = (n, n + 1)
    mesh.update()


@case(("skip", {"Plane": ""}))
def target_single_face(b):
    mesh = bpy.data.meshes.new("Plane")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], [], [(0, 1, 2, 3)])
    b.add(b.targets, "Plane", mesh).location = (0, 5, 0)


@case(("lit", {"Target"}))
def target_with_zero_area_faces(b):
    old = b.target.data
    verts = [tuple(v.co) for v in old.vertices] + [(0.5, 0.5, 1.0)] * 3  # three at one point
    faces = [tuple(p.vertices) for p in old.polygons] + [(len(old.vertices) + k for k in range(3))]
    mesh = bpy.data.meshes.new("With zero-area face")
    mesh.from_pydata(verts, [], [tuple(f) for f in faces])
    b.target.data = mesh


@case(("error", "Flat"))
def targets_all_degenerate(b):
    b.targets.objects.unlink(b.target)
    mesh = bpy.data.meshes.new("Flat")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)], [], [(0, 1, 2), (1, 2, 3)])
    b.add(b.targets, "Flat", mesh)


@case(("lit", {"Target"}))
def target_shares_the_example_mesh(b):
    b.target.data = b.part.data


@case(("error", "vertex 0 has a non-finite coordinate"))
def target_mesh_with_nan_vertex(b):
    b.target.data.vertices[0].co = (math.nan, 0, 0)


@case(("lit", {"Target"}))
def target_with_many_materials(b):
    for i in range(4):
        b.target.data.materials.append(bpy.data.materials.new(f"M{i}"))
    for i, poly in enumerate(b.target.data.polygons):
        poly.material_index = i % 4


@case(("lit", {"Target"}))
def target_instances_on_vertices(b):
    # The target instances a small cube on its vertices (the evaluated target is its own mesh).
    b.target.instance_type = "VERTS"
    child = b.add(b.scene.collection, "Instanced", cube_mesh("Small", 0.1))
    child.parent = b.target


# --- collections, scenes, parents ---------------------------------------------------------------

@case(("lit", {"Target"}))
def target_parented_to_the_example_part(b):
    b.target.parent = b.part


@case(("lit", {"Target"}))
def lamp_parented_to_the_target(b):
    world = b.lamp.matrix_world.copy()
    b.lamp.parent = b.part
    b.lamp.matrix_world = world


@case(("lit", {"Target"}))
def targets_nested_three_deep(b):
    b.targets.objects.unlink(b.target)
    child = bpy.data.collections.new("Child")
    grandchild = bpy.data.collections.new("Grandchild")
    b.targets.children.link(child)
    child.children.link(grandchild)
    grandchild.objects.link(b.target)


@case(("lit", {"Target"}))
def example_nested_in_the_targets(b):
    b.scene.collection.children.unlink(b.example)
    b.targets.children.link(b.example)


@case(("error", "not in this view layer"))
def example_collection_not_in_the_scene(b):
    b.scene.collection.children.unlink(b.example)


@case(("error", "Target: Blender does not evaluate it"))
def target_collection_not_in_the_scene(b):
    b.scene.collection.children.unlink(b.targets)


@case(("lit", {"Target"}))
def target_linked_in_an_excluded_and_an_included_collection(b):
    other = bpy.data.collections.new("Excluded")
    b.scene.collection.children.link(other)
    other.objects.link(b.target)
    b.layer(other).exclude = True


@case(("lit", {"Target"}))
def target_unselectable(b):
    b.target.hide_select = True


@case(("lit", {"Target"}))
def scene_unit_scale_centimetres(b):
    b.scene.unit_settings.scale_length = 0.01


@case(("lit", {"Target"}))
def target_rotated_and_mirrored_parent(b):
    parent = b.add(b.scene.collection, "Mirror")
    parent.scale = (-1, 1, 1)
    parent.rotation_euler = (0.3, 0.2, 0.1)
    b.target.parent = parent


@case(("error", ""))
def run_in_a_second_scene_without_the_collections(b):
    other = bpy.data.scenes.new("Other")
    other.light_transfer.example = b.example
    other.light_transfer.target_collection = b.targets
    other.light_transfer.target_source = "COLLECTION"
    bpy.context.window.scene = other if bpy.context.window else other


@case(("error", "example"))
def example_setting_empty(b):
    b.settings.example = None


# --- names and earlier runs ---------------------------------------------------------------------

@case(("lit", {"Tar\nget"}))
def target_named_with_a_newline(b):
    b.target.name = "Tar\nget"


@case(("lit", {"Target", "Target light 1"}))
def a_target_named_like_a_light_of_another(b):
    b.add(b.targets, "Target light 1", b.mesh.copy()).location = (0, 5, 0)


@case(("error", "example object 'Lamp copy' carries Light Transfer's tags"))
def example_lamp_copied_from_a_transferred_light(b):
    """Shift+D on a transferred light, moved into the example: it carries our custom properties.
    The run skipped it as an example light and the re-run removed it as one of its own lights
    (the user's lamp was lost); now the run says so and changes nothing."""
    assert transfer()[0]
    light = generated_lights()[0]
    copy = light.copy()
    copy.name = "Lamp copy"
    copy.parent = None
    copy.location = (1.0, -0.4, 0.3)
    b.example.objects.link(copy)


def _user_light_kept(b):
    obj = bpy.data.objects.get("Mine")
    assert obj is not None and obj.data is not None, "the user's light lost its datablock"
    assert bpy.ops.light_transfer.clear("EXEC_DEFAULT") == {"FINISHED"}
    obj = bpy.data.objects.get("Mine")
    assert obj is not None and obj.data is not None, "Clear removed the user's light or its data"


@case(("lit", {"Target"}), check=_user_light_kept)
def user_light_sharing_our_light_datablock(b):
    assert transfer()[0]
    b.add(b.scene.collection, "Mine", generated_lights()[0].data).location = (9, 9, 9)


def _no_orphans(b):
    orphans = [o.name for o in generated_lights() if not o.users_collection]
    assert not orphans, orphans


@case(("lit", {"Target"}), check=_no_orphans)
def output_collection_removed_between_runs(b):
    assert transfer()[0]
    bpy.data.collections.remove(bpy.data.collections["Transferred Lights"])


@case(("lit", {"Target"}), check=_no_orphans)
def lights_collection_removed_between_runs(b):
    assert transfer()[0]
    bpy.data.collections.remove(bpy.data.collections["Lights: Target"])


def _one_light_each(b):
    lights = generated_lights()
    assert len(lights) == 1, [o.name for o in lights]


@case(("lit", {"Target"}), check=_one_light_each)
def a_light_moved_to_the_users_collection_between_runs(b):
    assert transfer()[0]
    mine = bpy.data.collections.new("Mine")
    b.scene.collection.children.link(mine)
    light = generated_lights()[0]
    for coll in light.users_collection:
        coll.objects.unlink(light)
    mine.objects.link(light)


@case(("lit", {"Target"}), check=_one_light_each)
def a_light_renamed_between_runs(b):
    assert transfer()[0]
    generated_lights()[0].name = "My favourite"


@case(("lit", {"Target"}), check=_one_light_each)
def a_light_deleted_between_runs(b):
    assert transfer()[0]
    bpy.data.objects.remove(generated_lights()[0])


def _both_targets_kept(b):
    assert {o.parent.name for o in generated_lights()} == {"Target", "Other"}


@case(("lit", {"Target", "Other"}), check=_both_targets_kept)
def two_runs_on_different_target_collections(b):
    other_coll = bpy.data.collections.new("Others")
    b.scene.collection.children.link(other_coll)
    b.add(other_coll, "Other", b.mesh.copy()).location = (0, 5, 0)
    b.settings.target_collection = other_coll
    assert transfer()[0]
    b.settings.target_collection = b.targets


@case(("lit", {"Target"}))
def lamp_radius_huge(b):
    b.lamp.data.shadow_soft_size = 1e6


@case(("lit", {"Target"}))
def lamp_energy_1e30(b):
    b.lamp.data.energy = 1e30


@case(("lit", {"Target"}))
def lamp_on_the_part_surface(b):
    b.lamp.location = (1.0, 0.3, 0.2)  # the cube's face


@case(("lit", {"Target"}))
def lamp_inside_the_part(b):
    b.lamp.location = (0.5, 0.5, 0.5)


@case(("error", "farther than 1 x its bounding-box diagonal"))
def lamp_far_from_the_part(b):
    b.lamp.location = (100.0, 0.3, 0.2)


@case(("lit", {"Target"}))
def hundred_lamps_at_one_point(b):
    for i in range(100):
        b.add(b.example, f"Same {i}", b.lamp.data).location = b.lamp.location


# --- parameters at the edges of their range: the headless script and the panel's properties ---

def _headless():
    import importlib.util
    path = HERE.parents[1] / "addon" / "light_transfer" / "headless.py"
    spec = importlib.util.spec_from_file_location("light_transfer_headless_sweep", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _edges(spec):
    """(value, inside) at and just past both ends of a range (the top of resolution, threads
    and voxel_budget only past it: a run there is minutes long or starts 1024 threads)."""
    lo, hi, is_int = spec["min"], spec["max"], spec["type"] == "int"
    step = 1 if is_int else 1e-6
    out = [(lo + step, True), (lo, False)] if spec["min_exclusive"] else \
        [(lo, True), (lo - step, False)]
    if hi != float("inf"):
        out += [(hi - step, True), (hi, False)] if spec["max_exclusive"] else [(hi + step, False)]
        if not spec["max_exclusive"] and spec["stage"] == "transfer" and spec is not None:
            out.append((hi, True))
    if not is_int:
        out.append((float("nan"), False))
    return out


_SLOW_AT_THE_TOP = {"resolution", "threads", "voxel_budget", "seed"}


def _headless_case(flag, value, inside):
    def run(b):
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            try:
                code = _headless().run([flag, str(value), "--quiet"])
            except SystemExit as exit_info:
                code = exit_info.code
        text = err.getvalue().strip()
        if "Traceback" in text:
            return False, "traceback: " + text[-300:]
        if inside and flag == "--voxel-budget" and value == 1000:  # too few for this pair
            return code == 2 and text.startswith("light_transfer: error: voxelize: about"), text
        if inside:
            return code == 0 and bool(generated_lights()), f"exit {code}: {text[-150:]}"
        one = code == 2 and len(text.splitlines()) == 1
        return one and flag in text and "must be in" in text, f"exit {code}: {text}"
    return run


def _panel_case(name, value):
    def run(b):
        setattr(b.settings, name, value)
        got = getattr(b.settings, name)
        ok, message = transfer()
        one = "\n" not in message.strip()
        return one and (ok or "must be" in message or "budget" in message), \
            f"set {value!r} -> {got!r}: {'lit' if ok else 'error'}: {message[:150]}"
    return run


def _register_parameter_cases():
    from light_transfer.blender import properties
    for name, _label, _tooltip, _extra in properties.OPTION_SPECS:
        spec = properties.PARAMETER_RANGES.get(name)
        if spec is None:
            continue
        flag = "--" + name.replace("_", "-")
        for value, inside in _edges(spec):
            if inside and name in _SLOW_AT_THE_TOP and value == spec["max"]:
                continue
            CASES[f"headless {flag} {value!r}"] = (_headless_case(flag, value, inside), None, None)
        rna = bpy.types.Scene.bl_rna.properties["light_transfer"].fixed_type.properties[name]
        for value in (rna.hard_min, rna.hard_max):
            if name in _SLOW_AT_THE_TOP and value == rna.hard_max:
                continue
            CASES[f"panel {name} = {value!r}"] = (_panel_case(name, value), None, None)


def run_case(name):
    fn, expect, check = CASES[name]
    base = Base()
    if expect is None:  # a case that judges itself
        return fn(base)
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        fn(base)
        before = scene_listing()
        ok, message = transfer()
    if "Traceback" in err.getvalue():
        return False, "traceback: " + err.getvalue()[-300:]
    kind, words = expect
    if kind == "error":
        if ok:
            return False, f"lit {sorted(lit_targets())}, expected an error ({words!r})"
        after = scene_listing()
        if after != before:
            return False, "the scene changed: " + listing_difference(before, after)[:300]
        one = "\n" not in message.strip()
        return one and words in message, f"error: {message[:200]}"
    if not ok:
        return False, f"failed: {message[:200]}"
    lit = lit_targets()
    skipped = bpy.context.window_manager.light_transfer_last.skipped
    if kind == "lit" and not words <= lit:
        return False, f"lit {sorted(lit)}, expected {sorted(words)}; skipped: {skipped[:200]}"
    if kind == "skip":
        for target, why in words.items():
            if target in lit or f"{target}: " not in skipped or why not in skipped:
                return False, f"lit {sorted(lit)}; skipped {skipped[:200]!r}"
    for obj in generated_lights():
        if not all(map(math.isfinite, obj.matrix_world.translation)):
            return False, f"{obj.name} is not finite"
    first = sorted(o.name for o in generated_lights())
    with contextlib.redirect_stderr(err):
        ok, message = transfer()
    if not ok or sorted(o.name for o in generated_lights()) != first:
        return False, f"the re-run changed the lights: {message[:200]}"
    if check is not None:
        try:
            check(base)
        except AssertionError as error:
            return False, f"check: {error}"
    return "Traceback" not in err.getvalue(), f"{message[:120]}"


def main(names):
    import light_transfer
    if not hasattr(bpy.types.Scene, "light_transfer"):
        light_transfer.register()
    _register_parameter_cases()
    tried = failed = 0
    for name in CASES:
        if names and not any(n in name for n in names):
            continue
        tried += 1
        try:
            ok, what = run_case(name)
        except Exception as error:  # noqa: BLE001 - the sweep classifies every outcome
            ok, what = False, f"sweep error {type(error).__name__}: {error} " + \
                traceback.format_exc()[-300:]
        failed += 0 if ok else 1
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {' '.join(what.split())}", flush=True)
    print(f"{tried} tried, {failed} failed")
    return failed


if __name__ == "__main__":
    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    sys.exit(min(main(args), 100))
