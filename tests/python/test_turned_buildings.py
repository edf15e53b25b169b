"""A building that stands turned about the vertical is read and lit as it would be standing
square to the axes (native/facade_turn.h): the synthesis voxelizes each side with its walls on
the voxel axes, and "reads as a building" is asked of the squared mesh."""

import numpy as np
import pytest
from light_transfer import api
from test_facades import hand_windows, kenney, kinds


def turn_z(degrees):
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def lit_count(native, example, lights, target, degrees):
    """Lights on the target with the whole scene turned; the target unsegmented (the SDF's ray
    cones are not invariant under turns, see the README's Known limits)."""
    R = turn_z(degrees)
    (Ve, Fe), (Vt, Ft) = example, target
    k = len(lights)
    lit = api.Lights(lights @ R.T, np.tile([1.0, 0.8, 0.5], (k, 1)), np.full(k, 20.0),
                     np.full(k, 0.05))
    out = api.transfer([api.Mesh(Ve @ R.T, Fe)], lit, [api.Mesh(Vt @ R.T, Ft)],
                       api.TransferOptions(segment_targets=False))
    got = out.lights.positions @ R  # back to the square scene
    return got, kinds(native, Vt, Ft, got)


def test_facade_turn_squares_a_turned_box_and_leaves_square_and_round_ones(native):
    from test_facades import stepped_block

    V, F = stepped_block([[1, 1], [1, 0]], 4.0, 3.0)  # an L of three blocks, two floors
    V = np.asarray(V, float)
    for degrees in (0.0, 15.0, 37.0, -40.0):
        R = turn_z(degrees)
        got = np.asarray(native.facade_turn(V @ R.T, F))
        # The turn takes the turned L back to square (up to a quarter turn) about +Z.
        back = got @ R
        angle = np.degrees(np.arctan2(back[1, 0], back[0, 0]))
        assert abs(angle - 90.0 * np.round(angle / 90.0)) < 1e-6, (degrees, angle)
        np.testing.assert_allclose(got[2], [0, 0, 1], atol=1e-12)
    assert np.array_equal(np.asarray(native.facade_turn(V, F)), np.eye(3))  # to the bit
    # A 64-sided round tower has no facing of its own: no turn.
    n = 64
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.c_[np.cos(a), np.sin(a)]
    Vc = np.r_[np.c_[ring, np.zeros(n)], np.c_[ring, np.full(n, 5.0)]] @ turn_z(7.0).T
    Fc = np.array([f for i in range(n) for f in ((i, (i + 1) % n, n + i),
                                                 ((i + 1) % n, n + (i + 1) % n, n + i))])
    assert np.array_equal(np.asarray(native.facade_turn(Vc, Fc)), np.eye(3))


@pytest.mark.parametrize("degrees", [15.0, 45.0])
def test_a_turned_street_is_lit_like_the_square_one(native, degrees):
    # Before: small-c turned 15 or 45 degrees with its example got no light at all (it reads as a
    # building only on a square voxel lattice, and lies 1.23 from small-a, past the default 1.2),
    # and the synthesis alone gave 141-181 lights over six turns.
    example = kenney("building-small-a")
    lights = hand_windows(native, *example, 1.5)
    Vt, Ft = kenney("building-small-c")
    target = (Vt + [20.0, 0.0, 0.0], Ft)
    square, _ = lit_count(native, example, lights, target, 0.0)
    got, k = lit_count(native, example, lights, target, degrees)
    assert abs(len(got) / len(square) - 1.0) <= 0.06, (degrees, len(got), len(square))
    # At most one light off the walls (under a cornice), as turned 180 degrees, which no turn
    # changes.
    assert np.count_nonzero(k != "wall") <= 1, np.unique(k, return_counts=True)
