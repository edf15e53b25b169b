"""Issue 10 item 1, stretched copies: a target that is the example made taller or wider (scaled
along an axis, up to 2x the other axes) and moved, turned or mirrored gets the example's lights
under the same stretch, where the example part's lights are laid by the MST (which keeps each
light's place on the part: stretched_congruence finds the affine map and the lights are mapped
by it).  Lights laid by the synthesis (a facade lattice) keep the example's spacing instead: a
taller tower gets more floors of windows, not taller windows.  Real Kenney kit meshes, the
hidden-pair sweep's light patterns (benchmarks/hidden_pairs.py)."""

import pathlib
import sys

import numpy as np
import pytest
from buildings import Rule, light_building, nn_spacing
from light_transfer import meshes
from light_transfer.api import Lights, Mesh, TransferOptions, transfer
from shapes import box, found_extra, rotation

ROOT = pathlib.Path(__file__).resolve().parents[2]
R = rotation([0.2, 1.0, 0.4], 0.7)
SHIFT = np.array([30.0, -4.0, 2.0])


def pattern(name):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import hidden_pairs
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    return getattr(hidden_pairs, name)


def read(relative):
    V, F, _ = meshes.read_mesh(ROOT / "tests/data" / relative)
    return Mesh(np.asarray(V, float), np.asarray(F, np.int32), relative)


def lit(p):
    k = len(p)
    return Lights(p, np.tile([1.0, 0.8, 0.5], (k, 1)), np.full(k, 20.0), np.full(k, 0.05))


def spacing(p):
    d = np.linalg.norm(p[:, None] - p[None], axis=2)
    np.fill_diagonal(d, np.inf)
    return float(np.median(d.min(axis=1)))


MIRROR = np.diag([-1.0, 1.0, 1.0])
CASES = [
    # (mesh, light pattern, the map: linear part, moved)
    ("kenney_graveyard_kit/obj/lanternSingle.obj", "scattered", np.diag([1.3, 1.0, 1.0]), False),
    ("kenney_graveyard_kit/obj/lanternSingle.obj", "cable", R @ np.diag([1.0, 1.6, 1.0]), True),
    ("kenney_graveyard_kit/obj/fenceIron.obj", "cable", R @ MIRROR @ np.diag([1.3, 1, 1]), True),
    ("kenney_castle_kit/obj/gate.obj", "lattice", np.diag([1.3, 1.0, 1.0]), False),
    ("kenney_castle_kit/obj/towerSquare.obj", "scattered", np.diag([1.3, 1.0, 1.0]), False),
]


@pytest.mark.parametrize(("relative", "lights", "linear", "move"), CASES,
                         ids=["lantern 1.3x", "lantern 1.6x tall, turned", "fence mirrored",
                              "gate", "symmetric tower"])  # fmt: skip
def test_a_stretched_copy_gets_the_examples_lights_stretched(relative, lights, linear, move):
    # Before: found 1.00, 1.00 (not turned), 0.30, 0.92, 1.00 by the MST on the in-place 1.3x
    # copies (hidden sweep, session 6), extra up to 0.90.
    example = read(relative)
    p = pattern(lights)(example)
    shift = SHIFT if move else np.zeros(3)
    faces = example.faces[:, ::-1].copy() if np.linalg.det(linear) < 0 else example.faces.copy()
    target = Mesh(example.vertices @ linear.T + shift, faces)
    result = transfer([example], lit(p), [target], TransferOptions(reuse_copies=False))
    assert set(result.method) == {"mst"}
    want = p @ linear.T + shift
    found, extra = found_extra(result.lights.positions, want, 0.25 * spacing(p))
    assert len(result.lights.positions) == len(p) and found == 1.0 and extra == 0.0, (found, extra)
    np.testing.assert_allclose(result.lights.positions, want, atol=1e-3 * np.ptp(want, 0).max())


def test_a_stretch_beyond_twice_is_left_to_the_methods():
    # max_stretch = 2: a lantern 2.6x as tall is no stretched copy (the MST lays it; its lights
    # do not all sit where the stretch would put them).
    example = read("kenney_graveyard_kit/obj/lanternSingle.obj")
    p = pattern("scattered")(example)
    linear = np.diag([1.0, 2.6, 1.0])
    target = Mesh(example.vertices @ linear.T, example.faces.copy())
    result = transfer([example], lit(p), [target], TransferOptions(reuse_copies=False))
    found, _ = found_extra(result.lights.positions, p @ linear.T, 0.05 * spacing(p))
    assert found < 1.0, found


def test_a_taller_tower_lit_by_facades_gets_more_floors_not_taller_windows():
    # A box tower is an affine image of every other box: the stretch must not take a facade
    # lattice (the synthesis keeps the example's spacing and adds floors).
    example = box((0, 0, 0), (8, 6, 18))
    rule = Rule()
    lights = light_building(*example, rule)
    target = box((0, 0, 0), (8, 6, 18 * 1.3))
    result = transfer([Mesh(*example)], lit(lights), [Mesh(*target)], TransferOptions())
    got = result.lights.positions
    assert set(result.method) == {"synthesis"}
    expected = light_building(*target, rule)
    assert len(got) > 1.15 * len(lights), (len(got), len(lights))
    assert abs(nn_spacing(got) / nn_spacing(lights) - 1.0) < 0.1
    found, extra = found_extra(got, expected, 0.3 * rule.spacing)
    assert found >= 0.85 and extra <= 0.15, (found, extra)
