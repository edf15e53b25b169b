"""The stage API (light_transfer.stages): stage by stage equals the one call bit for bit, shards
merge to the whole, a cached preparation is reused, and every shipped object pickles."""

import pickle

import numpy as np
import pytest
from light_transfer import api, meshes, stages


def _kenney(shared_data, name):
    V, F, _ = meshes.read_mesh(shared_data / name)
    return V, F


def _turn(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture
def scene(shared_data):
    """A Kenney building lit on every 15th face; targets: a turned copy, a copy scaled 1.5, the
    other building and a turned copy of that (two classes of copies, two solved targets)."""
    V, F = _kenney(shared_data, "kenney_city_builder/obj/building-small-a.obj")
    W, G = _kenney(shared_data, "kenney_city_builder/obj/building-small-c.obj")
    tri = V[F[::15]]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    keep = np.linalg.norm(normal, axis=1) > 1e-9
    normal = normal[keep] / np.linalg.norm(normal[keep], axis=1)[:, None]
    positions = tri[keep].mean(axis=1) + 0.05 * normal
    k = len(positions)
    lights = api.Lights(positions, np.ones((k, 3)), np.linspace(5, 11, k), np.full(k, 0.1))
    targets = [
        api.Mesh(V @ _turn(0.4).T + [8, 0, 0], F, "a turned"),
        api.Mesh(1.5 * V @ _turn(1.2).T + [20, 5, 0], F, "a scaled"),
        api.Mesh(W + [0, 15, 0], G, "c"),
        api.Mesh(W @ _turn(2.0).T + [12, 15, 0], G, "c turned"),
    ]
    return [api.Mesh(V, F, "example")], lights, targets


def _same(a: api.TransferResult, b: api.TransferResult):
    for name in ("positions", "colors", "energies", "radii"):
        np.testing.assert_array_equal(getattr(a.lights, name), getattr(b.lights, name))
    for name in ("target", "example_part", "source_a", "source_b", "blend"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.method == b.method
    strip = ()
    rows_a = [{k: v for k, v in r.items() if k not in strip} for r in a.report["target_parts"]]
    rows_b = [{k: v for k, v in r.items() if k not in strip} for r in b.report["target_parts"]]
    assert rows_a == rows_b


def test_stage_by_stage_equals_the_one_call(scene):
    examples, lights, targets = scene
    options = api.TransferOptions()
    one = api.transfer(examples, lights, targets, options)
    copies = stages.find_copies(targets, options)
    meshes_in = stages.intake(examples, targets, copies)
    assert len(meshes_in.targets[1][0]) == 0  # a copy is not taken through intake
    assert copies.solve == [True, False, True, False]
    assert copies.source == [-1, 0, -1, 2]
    assert copies.scale[1] == pytest.approx(1.5)
    plan = stages.plan(meshes_in, lights, copies, options)
    assert set(plan.target_part_meshes) == {0, 2}
    cache = stages.PreparationCache()
    solved = stages.execute(plan, options, cache=cache)
    built = solved["report"]["preparations"]
    assert built >= 1 and len(cache) == built
    staged = stages.finish(solved, copies, examples, targets, options)
    _same(one, staged)
    assert staged.report["solved_targets"] == one.report["solved_targets"] == 2
    assert len(one.lights) > 0 and set(one.target.tolist()) == {0, 1, 2, 3}
    # The cached preparations are reused: nothing is built again, the lights are the same.
    again = stages.execute(plan, options, cache=cache)
    assert again["report"]["preparations"] == 0
    np.testing.assert_array_equal(again["positions"], solved["positions"])


def test_shards_merge_to_the_whole_and_everything_shipped_pickles(scene):
    examples, lights, targets = scene
    options = api.TransferOptions(method="mst")
    copies = pickle.loads(pickle.dumps(stages.find_copies(targets, options)))
    meshes_in = pickle.loads(pickle.dumps(stages.intake(examples, targets, copies)))
    plan = stages.plan(meshes_in, lights, copies, options)
    whole = stages.execute(plan, options)
    shipped = pickle.loads(pickle.dumps(plan))
    assert shipped.state().keys() == plan.state().keys()
    shards = [pickle.loads(pickle.dumps(stages.select(shipped, t))) for t in ([0], [1, 2, 3])]
    results = [pickle.loads(pickle.dumps(stages.execute(s, options))) for s in shards]
    merged = stages.merge(results)
    for key in ("positions", "colors", "energies", "radii", "target", "source_a", "blend"):
        np.testing.assert_array_equal(merged[key], whole[key])
    assert merged["method"] == whole["method"]
    a = stages.finish(merged, copies, examples, targets, options)
    b = api.transfer(examples, lights, targets, options)
    _same(a, b)
    # The scaled copy: its source's lights, positions by the similarity, radii x1.5, energies
    # x1.5^2.
    src, dst = a.target == 0, a.target == 1
    assert src.sum() == dst.sum() > 0
    np.testing.assert_allclose(a.lights.radii[dst], 1.5 * a.lights.radii[src])
    np.testing.assert_allclose(a.lights.energies[dst], 2.25 * a.lights.energies[src])


def test_bad_stage_input_is_a_value_error(scene):
    examples, lights, targets = scene
    meshes_in = stages.intake(examples, targets)
    copies = stages.find_copies(targets[:2])
    with pytest.raises(ValueError, match="copies are for 2 targets"):
        stages.plan(meshes_in, lights, copies)
    with pytest.raises(ValueError, match="solve has 2 entries for 4 targets"):
        stages.intake(examples, targets, copies)
    with pytest.raises(ValueError, match="select_targets"):
        stages.select(stages.plan(meshes_in, lights, stages.find_copies(targets)), [-1])
    with pytest.raises(ValueError, match="has no 'matches'"):
        stages.TransferPlan.from_state({"example_parts": [], "target_parts": [],
                                        "example_lights": {"lights": [], "offsets": [],
                                                           "rows": []}})
