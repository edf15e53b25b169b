"""MST transfer and refinement through the bindings: identity and rigid motion (METHOD.md 6a, 7)."""

import numpy as np
import pytest
from shapes import box, found_extra, light_set, rotation

# A 10 m bar (1 m wide, 0.6 m thick) with a tall tab at one end: skewed along all three axes, so
# pca_frame's skewness signs and align_frame recover a rotated copy.
RESOLUTION = 64
BAR_TOP = 0.6
TAB_TOP = 1.8


def bar_with_tab():
    (V1, F1), (V2, F2) = box((0, 0, 0), (10, 1, BAR_TOP)), box((0, 1, 0), (1, 2.5, TAB_TOP))
    return np.vstack([V1, V2]), np.vstack([F1, F2 + len(V1)])


def bar_lights():
    """Lights 1 m apart along the bar's top and two on the tab's top, all 0.25 m above."""
    pts = [(x, 0.5, BAR_TOP + 0.25) for x in np.arange(9.5, 0.49, -1.0)]
    pts += [(0.5, y, TAB_TOP + 0.25) for y in (1.5, 2.0)]
    return np.array(pts, dtype=float)


def run(native, V, F, lights, Vt, Ft, **kw):
    h = max(np.ptp(V, axis=0).max(), np.ptp(Vt, axis=0).max()) / RESOLUTION
    es = native.voxelize_shell(V, F, h)
    ts = native.voxelize_shell(Vt, Ft, h)
    ef = native.pca_frame(es.centers)
    tf = native.align_frame(ef, es.centers, native.pca_frame(ts.centers), ts.centers)
    placed = native.transfer_mst(es, ef, lights["positions"], ts, tf, **kw)
    offsets = native.signed_surface_offsets(V, F, lights["positions"])
    refined = native.refine_lights(Vt, Ft, placed, lights, offsets)
    return h, placed, refined


def test_identity_reproduces_lights(native):
    V, F = bar_with_tab()
    lights = light_set(bar_lights())
    h, placed, refined = run(native, V, F, lights, V, F)
    found, extra = found_extra(refined["positions"], lights["positions"], 1.5 * h)
    assert found >= 0.95
    assert extra <= 0.05
    # every light copies one example light: same colour and energy
    idx = refined["kept"]
    a = placed["source_a"][idx]
    assert np.allclose(
        refined["colors"],
        lights["colors"][a] * (1 - placed["blend"][idx, None])
        + lights["colors"][placed["source_b"][idx]] * placed["blend"][idx, None],
    )


@pytest.mark.parametrize(
    "angle,axis,shift",
    [(0.7, (0.3, -0.5, 1.0), (4.0, -2.0, 7.5)), (2.2, (1.0, 1.0, 0.2), (-30.0, 11.0, 0.5))],
)
def test_rigid_motion_moves_lights(native, angle, axis, shift):
    V, F = bar_with_tab()
    lights = light_set(bar_lights())
    R = rotation(axis, angle)
    t = np.array(shift)
    Vt = V @ R.T + t
    h, placed, refined = run(native, V, F, lights, Vt, F)
    expected = lights["positions"] @ R.T + t
    found, extra = found_extra(refined["positions"], expected, 1.5 * h)
    assert found >= 0.95, (found, extra, len(refined["positions"]))
    assert extra <= 0.05, (found, extra, len(refined["positions"]))
    # offsets survive the motion: the lights float 0.25 above the tops, on the same side
    got = native.signed_surface_offsets(Vt, F, refined["positions"])
    assert np.all(got > 0)
    assert np.allclose(got, 0.25, atol=h)


def test_stretch_keeps_spacing(native):
    V, F = bar_with_tab()
    lights = light_set(bar_lights())
    Vt = V * np.array([2.0, 1.0, 1.0])
    h, placed, refined = run(native, V, F, lights, Vt, F)
    n_ex, n_out = len(lights["positions"]), len(refined["positions"])
    assert 1.5 <= n_out / n_ex <= 2.3
    tree = placed["tree"]
    assert tree["edges"].shape == (n_ex - 1, 2)
    ex_spacing = np.median(tree["example_length"])
    d = np.linalg.norm(refined["positions"][:, None] - refined["positions"][None], axis=2)
    np.fill_diagonal(d, np.inf)
    out_spacing = np.median(d.min(axis=1))
    assert 1 / 1.25 <= out_spacing / ex_spacing <= 1.25


def test_bad_input_is_a_value_error(native):
    V, F = bar_with_tab()
    h = 10.0 / 32
    s = native.voxelize_shell(V, F, h)
    f = native.pca_frame(s.centers)
    with pytest.raises(ValueError):
        native.transfer_mst(s, f, np.zeros((0, 3)), s, f)
    with pytest.raises(ValueError):
        native.transfer_mst(s, f, np.zeros((2, 2)), s, f)
    with pytest.raises(ValueError):
        native.transfer_mst(s, f, bar_lights(), s, f, insertion_factor=-1.0)
    with pytest.raises(ValueError):
        native.refine_lights(
            V,
            F,
            {"positions": np.zeros((1, 3))},
            light_set(bar_lights()),
            np.zeros(len(bar_lights())),
        )
    with pytest.raises(ValueError):
        native.signed_surface_offsets(V, F + 100, np.zeros((1, 3)))


def test_cancel(native):
    V, F = bar_with_tab()
    s = native.voxelize_shell(V, F, 10.0 / 32)
    f = native.pca_frame(s.centers)
    with pytest.raises(native.Cancelled):
        native.transfer_mst(s, f, bar_lights(), s, f, progress=lambda fraction, stage: False)


def test_same_inputs_same_lights(native):
    V, F = bar_with_tab()
    lights = light_set(bar_lights())
    Vt = V * np.array([1.7, 1.0, 1.0])
    _, p1, r1 = run(native, V, F, lights, Vt, F)
    _, p2, r2 = run(native, V, F, lights, Vt, F)
    for key in ("voxel", "positions", "source_a", "source_b", "blend"):
        assert np.array_equal(p1[key], p2[key]), key
    for key in ("positions", "colors", "energies", "radii", "kept"):
        assert np.array_equal(r1[key], r2[key]), key


def test_merge_distance_drops_near_duplicates(native):
    V, F = bar_with_tab()
    lights = light_set(bar_lights())
    h, placed, refined = run(native, V, F, lights, V, F)
    doubled = {key: np.concatenate([placed[key], placed[key]]) for key in placed if key != "tree"}
    offsets = native.signed_surface_offsets(V, F, lights["positions"])
    merged = native.refine_lights(V, F, doubled, lights, offsets, merge_distance=0.5 * h)
    assert np.array_equal(merged["kept"], np.arange(len(placed["positions"])))
    assert np.allclose(merged["positions"], refined["positions"])
