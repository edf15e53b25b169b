"""Light datablocks of the point-light output: shared per colour, power and radius (so a pattern
of like lights is one datablock to edit), never shared across different values, rebuilt from the
run's values on a re-run, and every name kept.  Lights are written from a synthetic result, so
each value is known."""

import bpy
import numpy as np
from helpers import generated_lights
from light_transfer import api
from light_transfer.blender import scene_io

COLORS = np.array([[1.0, 0.8, 0.5], [0.5, 0.7, 1.0], [1.0, 0.8, 0.5]])


def _scene(targets=3):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    objects = []
    for t in range(targets):
        mesh = bpy.data.meshes.new(f"Tower {t}")
        mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
        obj = bpy.data.objects.new(f"Tower {t}", mesh)
        obj.location = (4.0 * t, 0.0, 1.0)
        scene.collection.objects.link(obj)
        objects.append(obj)
    bpy.context.view_layer.update()  # the targets' world matrices
    return scene, objects


def _result(objects, count, energies=None, seed=0):
    rng = np.random.default_rng(seed)
    target = np.sort(rng.integers(0, len(objects), count))
    positions = np.array([objects[t].location[:] for t in target]) + rng.random((count, 3))
    colors = COLORS[np.arange(count) % 3]
    energies = np.where(np.arange(count) % 2, 10.0, 25.0) if energies is None else energies
    radii = np.full(count, 0.05)
    lights = api.Lights(positions, colors, energies, radii)
    result = api.TransferResult(lights, target, np.zeros(count, np.int64), ["mst"] * count, {})
    inputs = scene_io.Inputs([], [], lights, [], list(objects), {}, {}, ["Example"])
    return inputs, result


def _by_name(result, objects):
    """Light index per generated light name ("TARGET light N", N-th light of that target)."""
    names, seen = {}, {}
    for k, t in enumerate(np.asarray(result.target).tolist()):
        seen[t] = seen.get(t, 0) + 1
        names[f"{objects[t].name} light {seen[t]}"] = k
    return names


def _check_values(result, objects):
    lights = result.lights
    made = {o.name: o for o in generated_lights()}
    index = _by_name(result, objects)
    assert set(made) == set(index)
    for name, k in index.items():
        data = made[name].data
        assert np.allclose(data.color[:], lights.colors[k], atol=1e-5), name
        assert abs(data.energy - lights.energies[k]) < 1e-4, name
        assert abs(scene_io.light_radius(data) - lights.radii[k]) < 1e-5, name
        assert np.allclose(made[name].matrix_world.translation[:], lights.positions[k],
                           atol=1e-4), name


def test_like_lights_share_one_datablock_and_unlike_ones_never_do():
    scene, objects = _scene()
    inputs, result = _result(objects, 60)
    scene_io.write_lights(scene, inputs, result, "run-1")
    bpy.context.view_layer.update()
    _check_values(result, objects)
    made = generated_lights()
    # Colours 0 and 2 are equal: 2 colours x 2 energies = 4 looks, one datablock each.
    looks = {(tuple(np.round(o.data.color[:], 5)), round(o.data.energy, 5)) for o in made}
    assert len(looks) == 4
    assert len({o.data.name for o in made}) == 4
    for data in {o.data for o in made}:
        users = [o for o in made if o.data == data]
        assert len({(tuple(np.round(o.data.color[:], 5)), o.data.energy) for o in users}) == 1
        assert data.users == len(users)


def test_values_equal_after_rounding_share_and_the_rest_get_their_own():
    scene, objects = _scene(1)
    count = 8
    energies = np.array([10.0, 10.0 + 1e-9, 10.0 - 1e-9, 11.0, 12.0, 12.0, 13.0, 13.0])
    inputs, result = _result(objects, count, energies)
    result.lights.colors[:] = [1.0, 0.8, 0.5]
    scene_io.write_lights(scene, inputs, result, "run-1")
    bpy.context.view_layer.update()
    _check_values(result, objects)
    assert len({o.data for o in generated_lights()}) == 4  # 10, 11, 12, 13 W


def test_rerun_with_new_values_keeps_names_and_leaves_no_unused_datablock():
    """A re-run whose powers changed keeps every object and name; lights take datablocks of the
    new values, and an artist's edit of a shared datablock (or a single-user copy of one light's
    data) is replaced by the run's values, with nothing left unused."""
    scene, objects = _scene()
    inputs, result = _result(objects, 90)
    scene_io.write_lights(scene, inputs, result, "run-1")
    before = {o.name: o.as_pointer() for o in generated_lights()}
    one = generated_lights()[0]
    one.data = one.data.copy()  # the artist makes one light single-user and edits it
    one.data.energy = 99.0
    inputs, result = _result(objects, 90, energies=np.full(90, 40.0))
    scene_io.write_lights(scene, inputs, result, "run-2")
    bpy.context.view_layer.update()
    assert {o.name: o.as_pointer() for o in generated_lights()} == before
    _check_values(result, objects)
    assert len({o.data for o in generated_lights()}) == 2  # 2 colours x 40 W
    made = [d for d in bpy.data.lights if scene_io.RUN_KEY in d]
    assert all(d.users > 0 for d in made), [d.name for d in made if not d.users]
    assert not [d.name for d in made if "." in d.name]


def test_clear_all_removes_lights_data_and_collections_but_not_the_artists():
    scene, objects = _scene()
    own = bpy.data.objects.new("My lamp", bpy.data.lights.new("My lamp", "POINT"))
    scene.collection.objects.link(own)
    inputs, result = _result(objects, 50)
    scene_io.write_lights(scene, inputs, result, "run-1")
    assert scene_io.clear_all() == 50
    assert not scene_io.generated_objects()
    assert not [d for d in bpy.data.lights if scene_io.RUN_KEY in d]
    assert not [c for c in bpy.data.collections if scene_io.ROLE_KEY in c]
    assert bpy.data.objects.get("My lamp") == own and own.data.name == "My lamp"
    assert {o.name for o in bpy.data.objects} == {"My lamp", *(o.name for o in objects)}


def _listing(scene):
    """What a scene holds, by name: objects with their collections, parents and data."""
    return sorted((o.name, o.type, o.parent.name if o.parent else "",
                   o.data.name if o.data else "", tuple(sorted(c.name for c in o.users_collection)))
                  for o in scene.objects) + sorted(c.name for c in bpy.data.collections)


def test_a_write_in_many_small_steps_equals_one_step():
    """The modal operator writes in timed steps that end anywhere inside a target's lights;
    every transform is still set, names are as from one step, and a re-run in steps keeps them."""
    scene, objects = _scene()
    inputs, result = _result(objects, 70)
    for run in ("run-1", "run-2"):
        writer = scene_io.LightWriter(scene, inputs, result, run)
        writer.CHECK_EVERY = 3  # a step ends every 3 lights: 24 steps over 3 targets
        steps = 1
        while not writer.step(0.0):
            steps += 1
        assert steps > 10
        writer.commit()
        bpy.context.view_layer.update()
        _check_values(result, objects)
        assert all(o[scene_io.RUN_KEY] == run for o in generated_lights())
        assert not [o.name for o in generated_lights() if "." in o.name]


def test_a_first_write_removes_what_an_earlier_run_left_unused_and_nothing_else():
    scene, objects = _scene()
    stale = bpy.data.lights.new("Transferred 9", "POINT")  # unused, tagged by an earlier run
    stale[scene_io.RUN_KEY] = "run-0"
    kept = bpy.data.lights.new("Artist's spare", "POINT")  # unused, not ours: never touched
    inputs, result = _result(objects, 30)
    scene_io.write_lights(scene, inputs, result, "run-1")
    bpy.context.view_layer.update()
    names = {d.name for d in bpy.data.lights}
    assert "Transferred 9" not in names and kept.name in names
    _check_values(result, objects)


def test_a_cancelled_write_in_steps_leaves_the_scene_listing_as_it_was():
    scene, objects = _scene()
    inputs, result = _result(objects, 40)
    scene_io.write_lights(scene, inputs, result, "run-1")
    bpy.context.view_layer.update()
    before = _listing(scene)
    inputs, result = _result(objects, 55, seed=3)  # more lights, other places
    writer = scene_io.LightWriter(scene, inputs, result, "run-2")
    writer.CHECK_EVERY = 4
    while not writer.step(0.0) and writer.done < 50:
        pass
    writer.rollback()
    bpy.context.view_layer.update()
    assert _listing(scene) == before
    assert scene_io.clear_all() == 40
    assert _listing(scene) == _listing_of_targets(scene, objects)


def _listing_of_targets(scene, objects):
    names = {o.name for o in objects}
    return [row for row in _listing(scene) if isinstance(row, str) or row[0] in names]


def test_clear_all_keeps_a_shared_datablock_that_an_artists_light_also_uses():
    """Clear removes a light datablock only when every user goes with it: an artist who gave
    their own lamp one of the run's datablocks keeps lamp and datablock."""
    scene, objects = _scene()
    inputs, result = _result(objects, 40)
    scene_io.write_lights(scene, inputs, result, "run-1")
    shared = generated_lights()[0].data
    lamp = bpy.data.objects.new("My lamp", shared)
    scene.collection.objects.link(lamp)
    others = {o.data.name for o in generated_lights()} - {shared.name}
    assert scene_io.clear_all() == 40
    assert bpy.data.objects.get("My lamp") == lamp and lamp.data == shared
    assert bpy.data.lights.get(shared.name) == shared
    assert not others & {d.name for d in bpy.data.lights}


def _root():
    return next(c for c in bpy.data.collections if c.get(scene_io.ROLE_KEY) == "root")


def test_clear_all_of_a_root_linked_in_two_scenes_and_a_users_collection_keeps_theirs():
    """Clear unlinks the collections it removes from whatever holds them first (a faster removal
    in Blender 4.5+): an artist who also linked the lights' root into their own collection and a
    second scene keeps both, with their other contents and links, and nothing of the run is left."""
    scene, objects = _scene()
    inputs, result = _result(objects, 30)
    scene_io.write_lights(scene, inputs, result, "run-1")
    root = _root()
    night = bpy.data.collections.new("Night")
    scene.collection.children.link(night)
    night.children.link(root)
    props = bpy.data.collections.new("Props")
    night.children.link(props)
    other = bpy.data.scenes.new("Other")
    other.collection.children.link(root)
    other.collection.children.link(props)
    assert scene_io.clear_all() == 30
    assert not scene_io.generated_objects()
    assert not [c.name for c in bpy.data.collections if scene_io.ROLE_KEY in c]
    assert [c.name for c in night.children] == ["Props"]
    assert [c.name for c in other.collection.children] == ["Props"]
    assert [c.name for c in scene.collection.children] == ["Night"]
    assert {o.name for o in scene.objects} == {o.name for o in objects}


def test_clear_all_leaves_a_root_that_still_holds_an_artists_object_where_it_was():
    """A root collection that keeps an artist's object is not removed, so it is not unlinked
    either: it stays in the scene with the object visible."""
    scene, objects = _scene()
    inputs, result = _result(objects, 20)
    scene_io.write_lights(scene, inputs, result, "run-1")
    root = _root()
    own = bpy.data.objects.new("My lamp", bpy.data.lights.new("My lamp", "POINT"))
    root.objects.link(own)
    assert scene_io.clear_all() == 20
    assert root in scene.collection.children[:]
    assert own.name in bpy.context.view_layer.objects
    assert not scene_io.generated_objects()
