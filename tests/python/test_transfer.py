"""End-to-end tests of light_transfer.api.transfer() on generated shapes with known answers."""


import numpy as np
import pytest
import shapes
from light_transfer.api import Cancelled, Lights, Mesh, TransferOptions, transfer
from shapes import found_extra, rotation

# ---------------------------------------------------------------------------------------------
# Generated shapes


def box(lo, hi, name=""):
    """A closed axis-aligned box with outward-facing triangles."""
    return Mesh(*shapes.box(lo, hi), name)


def combine(*meshes):
    vs, fs, n = [], [], 0
    for m in meshes:
        vs.append(m.vertices)
        fs.append(m.faces + n)
        n += len(m.vertices)
    return Mesh(np.vstack(vs), np.vstack(fs).astype(np.int32))


def moved(mesh, R=None, scale=1.0, shift=(0, 0, 0)):
    R = np.eye(3) if R is None else R
    return Mesh(scale * mesh.vertices @ R.T + np.asarray(shift, float), mesh.faces.copy())


def box_signed_distance(points, lo, hi):
    """Signed distance to an axis-aligned box: positive outside."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c, h = (lo + hi) / 2, (hi - lo) / 2
    q = np.abs(points - c) - h
    outside = np.linalg.norm(np.maximum(q, 0), axis=1)
    inside = np.minimum(q.max(axis=1), 0)
    return outside + inside


def lights_of(positions, colors=None, energies=None, radii=None):
    positions = np.asarray(positions, float)
    k = len(positions)
    colors = np.tile([1.0, 0.8, 0.5], (k, 1)) if colors is None else np.asarray(colors, float)
    energies = np.full(k, 25.0) if energies is None else np.asarray(energies, float)
    radii = np.full(k, 0.05) if radii is None else np.asarray(radii, float)
    return Lights(positions, colors, energies, radii)


# A lamp post: an unlit pole and a lit head box above it.
POLE = box([-0.1, -0.1, 0.0], [0.1, 0.1, 4.0], "pole")
HEAD_LO, HEAD_HI = np.array([-0.4, -0.4, 4.1]), np.array([0.4, 0.4, 4.7])
HEAD = box(HEAD_LO, HEAD_HI, "head")


def head_lights():
    """Four lights floating 5 cm off the head's sides, one inside it (15 cm below the top face)
    and one on the bottom face, with distinct colours and energies."""
    p = [[0.45, 0, 4.4], [-0.45, 0, 4.4], [0, 0.45, 4.4], [0, -0.45, 4.4], [0, 0, 4.55],
         [0.2, 0.2, 4.08]]  # fmt: skip
    colors = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, 1, 1], [0.5, 0.5, 0.5]]
    return lights_of(p, colors, energies=[10, 20, 30, 40, 50, 60])


def facade(width=10.0, height=6.0, depth=0.5):
    return box([0, 0, 0], [width, depth, height], "facade")


def winged_facade(width=10.0, height=6.0, depth=0.5):
    """The facade with a wing behind its right end: no symmetry, so alignment is unique."""
    wing = box([0.8 * width, depth, 0], [width, depth + 2.0, 0.5 * height])
    return combine(facade(width, height, depth), wing)


def outline_lights(width=10.0, height=6.0, step=0.5, off=0.05):
    """Lights every `step` along the outline of the facade's front face (y = -off)."""
    pts = []
    nw, nh = round(width / step), round(height / step)
    inset = 0.25
    w, h = width - 2 * inset, height - 2 * inset
    nw, nh = round(w / step), round(h / step)
    for i in range(nw):
        pts.append([inset + i * w / nw, -off, inset])
        pts.append([inset + (i + 1) * w / nw, -off, inset + h])
    for i in range(nh):
        pts.append([inset + w, -off, inset + i * h / nh])
        pts.append([inset, -off, inset + (i + 1) * h / nh])
    return lights_of(pts)


def window_lights(width=10.0, height=6.0, sx=1.0, sz=1.0, off=0.05):
    """A lit window in every cell of a sx x sz lattice on the facade's front face."""
    xs = np.arange(sx / 2, width, sx)
    zs = np.arange(sz / 2, height, sz)
    pts = [[x, -off, z] for z in zs for x in xs]
    return lights_of(pts)


TOWER = (6.0, 4.0, 12.0)


def tower(w=TOWER[0], d=TOWER[1], h=TOWER[2]):
    return box([0, 0, 0], [w, d, h], "tower")


def tower_windows(w=TOWER[0], d=TOWER[1], h=TOWER[2], spacing=1.0, off=0.05):
    """A lit window every `spacing` on all four walls, half a spacing from every edge."""
    pts = []
    for f in range(int(h / spacing + 1e-9)):
        z = (f + 0.5) * spacing
        for c in range(int(w / spacing + 1e-9)):
            a = (c + 0.5) * spacing
            pts += [[a, -off, z], [w - a, d + off, z]]
        for c in range(int(d / spacing + 1e-9)):
            a = (c + 0.5) * spacing
            pts += [[w + off, a, z], [-off, d - a, z]]
    return lights_of(pts)


def median_mst_edge(points):
    n = len(points)
    d = np.linalg.norm(points[:, None] - points[None], axis=2)
    inside = np.zeros(n, bool)
    inside[0] = True
    best = d[0].copy()
    edges = []
    for _ in range(n - 1):
        best[inside] = np.inf
        j = int(np.argmin(best))
        edges.append(best[j])
        inside[j] = True
        best = np.minimum(best, d[j])
    return float(np.median(edges))


def target_report(result, target):
    parts = [p for p in result.report["target_parts"] if p["target"] == target]
    assert parts, f"no report for target {target}"
    return parts


# ---------------------------------------------------------------------------------------------
# Multi-part: lit and unlit example parts


def test_lit_parts_get_lights_and_unlit_parts_none():
    tall_pole = box([2.0, 3.0, 0.0], [2.3, 3.3, 6.5])
    big_head = box([1.55, 2.55, 6.6], [2.75, 3.75, 7.5])
    turned_head = moved(HEAD, rotation([0.2, 0.3, 1.0], 0.7), 1.7, [10, -4, 2])
    result = transfer(
        [POLE, HEAD],
        head_lights(),
        [tall_pole, big_head, turned_head],
        TransferOptions(segment_targets=False),
    )
    assert set(result.example_part.tolist()) == {1}
    assert np.count_nonzero(result.target == 0) == 0
    pole_report = target_report(result, 0)[0]
    assert pole_report["example_part"] == 0 and pole_report["skipped"]
    for t, mesh in ((1, big_head), (2, turned_head)):
        rep = target_report(result, t)[0]
        assert rep["example_part"] == 1 and rep["method"] == "mst"
        mine = result.lights.positions[result.target == t]
        assert len(mine) >= 4
        centre = mesh.vertices.mean(axis=0)
        size = np.ptp(mesh.vertices, axis=0).max()
        assert np.all(np.linalg.norm(mine - centre, axis=1) < size)
    # The example part of each light is reported with its figures.
    assert result.report["example_parts"][1]["figures"]["light_count"] == 6
    assert result.report["example_parts"][0]["figures"]["light_count"] == 0


def test_every_light_keeps_its_side_offset_and_attributes():
    example = head_lights()
    offsets = box_signed_distance(example.positions, HEAD_LO, HEAD_HI)
    lo, hi = np.array([5.0, 5.0, 1.0]), np.array([6.2, 5.9, 1.9])  # a larger, squatter head
    R = rotation([1, 2, 0.5], 1.1)
    shift = np.array([-3.0, 7.0, 0.5])
    for mesh, to_box in (
        (box(lo, hi), lambda p: p),
        (moved(box(lo, hi), R, 1.0, shift), lambda p: (p - shift) @ R),
    ):
        result = transfer([POLE, HEAD], example, [mesh], TransferOptions(segment_targets=False))
        assert len(result.lights) >= 4
        h = result.report["target_parts"][0]["voxel_size"]
        got = box_signed_distance(to_box(result.lights.positions), lo, hi)
        a, b, t = result.source_a, result.source_b, result.blend
        want = (1 - t) * offsets[a] + t * offsets[b]
        assert np.all(np.abs(got - want) <= h + 1e-9), (got, want, h)
        assert np.all(np.sign(got) == np.sign(want))
        colors = (1 - t)[:, None] * example.colors[a] + t[:, None] * example.colors[b]
        np.testing.assert_allclose(result.lights.colors, colors, atol=1e-12)
        energies = (1 - t) * example.energies[a] + t * example.energies[b]
        np.testing.assert_allclose(result.lights.energies, energies, atol=1e-9)


def test_segmented_example_lights_only_the_matching_target_part():
    example = combine(POLE, HEAD)
    target = combine(box([0, 0, 0], [0.25, 0.25, 5.0]), box([-0.4, -0.4, 5.1], [0.65, 0.65, 5.9]))
    options = TransferOptions(segment_example=True, segment_targets=True)
    result = transfer([example], head_lights(), [target], options)
    parts = result.report["example_parts"]
    assert len(parts) >= 2
    lit = [p["index"] for p in parts if p["figures"]["light_count"] > 0]
    assert set(result.example_part.tolist()) <= set(lit)
    assert len(result.lights) >= 4
    # Every light is at the head (z >= 5), none along the pole.
    assert np.all(result.lights.positions[:, 2] > 4.9)
    for rep in result.report["target_parts"]:
        if rep["figures"]["light_count"] > 0:
            assert rep["example_part"] in lit


# ---------------------------------------------------------------------------------------------
# Matching


def test_a_moved_part_matches_its_original_over_other_parts(native):
    parts = [POLE, HEAD, facade(), box([0, 0, 0], [3, 3, 0.2])]
    descriptors = [native.describe_part(p.vertices, p.faces) for p in parts]
    R = rotation([1, -1, 0.4], 2.1)
    copies = [moved(p, R, 3.3, [7, 8, -9]) for p in parts]
    moved_descriptors = [native.describe_part(p.vertices, p.faces, seed=5) for p in copies]
    match, distances = native.match_parts(descriptors, moved_descriptors)
    assert match.tolist() == [0, 1, 2, 3]
    assert np.all(distances < 0.1)


def test_no_match_beyond_max_match_distance():
    result = transfer(
        [HEAD],
        head_lights(),
        [POLE],
        TransferOptions(segment_targets=False, max_match_distance=0.01),
    )
    assert len(result.lights) == 0
    rep = result.report["target_parts"][0]
    assert rep["example_part"] == -1 and "max_match_distance" in rep["skipped"]


# ---------------------------------------------------------------------------------------------
# Auto method and end-to-end identity / rigid / stretch per method


def _voxel(result):
    return result.report["target_parts"][0]["voxel_size"]


@pytest.mark.parametrize(
    "mesh, lights, method",
    [(facade(), outline_lights(), "mst"), (tower(), tower_windows(), "synthesis")],
)
def test_auto_method_classifies(mesh, lights, method):
    result = transfer([mesh], lights, [mesh], TransferOptions(segment_targets=False))
    assert result.report["example_parts"][0]["method"] == method
    assert set(result.method) == {method}


_ROTATE = (rotation([0.3, 1.0, 0.2], 0.9), np.array([20.0, -5.0, 3.0]))
# One MST and one synthesis example, each on its own place and moved (rigid).
_LAYOUT_CASES = [
    (winged_facade(), outline_lights(), "mst", False),
    (winged_facade(), outline_lights(), "mst", True),
    (tower(), tower_windows(), "synthesis", False),
    (tower(), tower_windows(), "synthesis", True),
]


@pytest.mark.parametrize(
    "example, lights, method, moved_target",
    _LAYOUT_CASES,
    ids=["mst-identity", "mst-rigid", "synthesis-identity", "synthesis-rigid"],
)
def test_identity_and_rigid_motion(example, lights, method, moved_target):
    R, shift = _ROTATE
    target, back = example, (lambda p: p)
    if moved_target:
        target, back = moved(example, R, 1.0, shift), (lambda p: (p - shift) @ R)
    result = transfer([example], lights, [target], TransferOptions(segment_targets=False))
    assert set(result.method) == {method}
    found, extra = found_extra(
        back(result.lights.positions), lights.positions, 1.5 * _voxel(result)
    )
    assert found >= 0.95 and extra <= 0.05, (found, extra)


def test_stretch_keeps_mst_spacing():
    lights = outline_lights()
    result = transfer(
        [facade()],
        lights,
        [facade(width=20.0)],
        TransferOptions(segment_targets=False, method="mst"),
    )
    ratio = median_mst_edge(result.lights.positions) / median_mst_edge(lights.positions)
    assert 1 / 1.25 <= ratio <= 1.25, ratio
    assert len(result.lights) >= 1.3 * len(lights)
    rep = result.report["target_parts"][0]
    assert rep["ratios"]["median_mst_edge"] == pytest.approx(ratio, rel=1e-6)


def test_stretch_keeps_synthesis_density():
    lights = tower_windows()
    w, d, h = TOWER
    result = transfer(
        [tower()],
        lights,
        [tower(h=2 * h)],
        TransferOptions(segment_targets=False, method="synthesis"),
    )
    # Lights per unit of wall area (the lit walls) on the example and the target.
    walls = 2 * (w + d)
    ratio = (len(result.lights) / (walls * 2 * h)) / (len(lights) / (walls * h))
    assert 1 / 1.25 <= ratio <= 1.25, ratio
    assert len(result.lights) >= 1.5 * len(lights)


# ---------------------------------------------------------------------------------------------
# Determinism, errors, cancel


def test_same_inputs_same_output_for_any_thread_count():
    targets = [tower(h=18.0), moved(tower(), rotation([0, 0, 1], 0.5), 1.2, [5, 5, 0])]
    runs = [
        transfer([tower()], tower_windows(), targets, TransferOptions(threads=t, seed=3))
        for t in (1, 2, 1)
    ]
    for r in runs[1:]:
        np.testing.assert_array_equal(r.lights.positions, runs[0].lights.positions)
        np.testing.assert_array_equal(r.target, runs[0].target)
        assert r.method == runs[0].method


@pytest.mark.parametrize(
    "field, value",
    [
        ("resolution", 0),
        ("resolution", 100000),
        ("insertion_factor", -1.0),
        ("merge_ratio", 2.0),
        ("threshold", 0.0),
        ("overlap", 0.9),
        ("clusters", 0),
        ("smoothing", float("nan")),
        ("max_match_distance", -0.5),
        ("block_size", 2),
        ("threads", -1),
        ("voxel_budget", 10),
        ("seed", -1),
        ("method", "quilt"),
        ("resolution", 6.5),
        ("segment_targets", "yes"),
    ],
)
def test_bad_parameters_raise_value_error_naming_them(field, value):
    with pytest.raises(ValueError, match=field):
        transfer([HEAD], head_lights(), [HEAD], TransferOptions(**{field: value}))


def test_bad_method_override_and_unknown_part():
    with pytest.raises(ValueError, match="method_overrides"):
        transfer([HEAD], head_lights(), [HEAD], TransferOptions(method_overrides={0: "x"}))
    with pytest.raises(ValueError, match="method_overrides"):
        transfer([HEAD], head_lights(), [HEAD], TransferOptions(method_overrides={5: "mst"}))


def test_method_override_wins_over_auto():
    result = transfer(
        [facade()],
        window_lights(),
        [facade()],
        TransferOptions(segment_targets=False, method_overrides={0: "mst"}),
    )
    assert result.report["example_parts"][0]["method"] == "mst"
    assert result.report["example_parts"][0]["method_source"] == "override"
    assert set(result.method) == {"mst"}


def test_bad_input_raises_value_error():
    with pytest.raises(ValueError, match="no lights"):
        transfer([HEAD], lights_of(np.zeros((0, 3))), [HEAD])
    with pytest.raises(ValueError, match="no targets"):
        transfer([HEAD], head_lights(), [])
    with pytest.raises(ValueError, match="no example"):
        transfer([], head_lights(), [HEAD])
    broken = Mesh(HEAD.vertices.copy(), HEAD.faces)
    broken.vertices[0, 0] = np.nan
    with pytest.raises(ValueError, match="target 0"):
        transfer([HEAD], head_lights(), [broken])
    nan_lights = head_lights()
    nan_lights.positions[0, 1] = np.inf
    with pytest.raises(ValueError, match="non-finite"):
        transfer([HEAD], nan_lights, [HEAD])
    with pytest.raises(ValueError, match="colors"):
        transfer([HEAD], Lights(np.zeros((3, 3)), np.zeros((2, 3)), np.ones(3), np.ones(3)), [HEAD])


def test_cancel_from_progress():
    calls = []

    def stop_at_third(fraction, stage):
        calls.append((fraction, stage))
        return len(calls) < 3

    with pytest.raises(Cancelled):
        transfer([tower()], tower_windows(), [tower(), tower(w=8.0)], progress=stop_at_third)
    assert len(calls) == 3

    seen = []
    transfer([HEAD], head_lights(), [HEAD], progress=lambda f, s: seen.append(f))
    assert seen and seen[-1] == 1.0
    assert all(0.0 <= f <= 1.0 for f in seen)


def test_options_defaults_are_the_native_defaults(native):
    import dataclasses

    params = native.TransferParameters()
    for field in dataclasses.fields(TransferOptions):
        value, native_value = getattr(TransferOptions(), field.name), getattr(params, field.name)
        if isinstance(value, float):
            assert value == pytest.approx(native_value, rel=1e-12), field.name
        else:
            assert value == native_value, field.name


# ---------------------------------------------------------------------------------------------
# Real data: Kenney graveyard lanterns (glass faces carry the material "light")


def _kenney_lantern(shared_data, name):
    from light_transfer import meshes

    path = shared_data / "kenney_graveyard_kit" / "obj" / name
    V, F, face_to_polygon = meshes.read_mesh(path)
    material, glass = None, []
    for line in path.read_text().splitlines():
        if line.startswith("usemtl"):
            material = line.split()[1]
        elif line.startswith("f "):
            glass.append(material == "light")
    glass = np.array(glass)[face_to_polygon]
    return Mesh(V, F, name), V[np.unique(F[glass])]


def test_lantern_light_goes_inside_each_lantern_of_a_double_lantern(shared_data):
    single, single_glass = _kenney_lantern(shared_data, "lanternSingle.obj")
    double, double_glass = _kenney_lantern(shared_data, "lanternDouble.obj")
    centre = single_glass.mean(axis=0)  # one light in the middle of the lantern's glass
    lights = lights_of([centre])
    result = transfer([single], lights, [double], TransferOptions(segment_example=True))
    # The double lantern's glass: two boxes mirrored across z = 0.
    boxes = [double_glass[double_glass[:, 2] < 0], double_glass[double_glass[:, 2] > 0]]
    assert len(result.lights) == 2, result.lights.positions
    for glass in boxes:
        inside = np.all(
            (result.lights.positions >= glass.min(axis=0))
            & (result.lights.positions <= glass.max(axis=0)),
            axis=1,
        )
        assert np.count_nonzero(inside) == 1
    np.testing.assert_allclose(result.lights.colors, lights.colors[[0, 0]])


def _kenney_or_cgal(shared_data, relative):
    from light_transfer import meshes

    V, F, _ = meshes.read_mesh(shared_data / relative)
    return Mesh(np.asarray(V, float), np.asarray(F, np.int32), relative)


@pytest.mark.parametrize("relative, count", [("cgal/cactus.off", 12)])
def test_a_moved_copy_gets_the_examples_lights_with_default_options(shared_data, relative, count):
    # METHOD 2: the example is one part, the target is segmented (the defaults); a copy that
    # matches the example as a whole is lit as a whole, not once per part (before
    # take_whole_matches: 22 lights on 5 parts, none where the example has one).
    from light_transfer import segmentation

    example = _kenney_or_cgal(shared_data, relative)
    assert segmentation.segment(example.vertices, example.faces).part_count > 1, (
        "the target must be split by the default segmentation for this test to mean anything"
    )
    samples = shapes.surface_samples(example.vertices, example.faces, n=count, seed=3)
    lights = lights_of(samples)
    R, shift = rotation([0.2, 1.0, 0.4], 0.7), np.array([30.0, -4.0, 2.0])
    target = moved(example, R, 1.0, shift)
    result = transfer([example], lights, [target], TransferOptions())
    back = (result.lights.positions - shift) @ R
    found, extra = found_extra(back, lights.positions, 1.5 * _voxel(result))
    assert found >= 0.95 and extra <= 0.05, (relative, found, extra)
    assert len(result.lights) == count and len(result.report["target_parts"]) == 1


# ---------------------------------------------------------------------------------------------
# Issue 10: auto method on 3-D scatters, stray lights, open facades


def test_a_3d_scatter_gets_mst_and_keeps_its_spacing():
    # Fairy lights through a tree's crown: a 3-D scatter, no lattice; the MST keeps each light
    # where a copy's light is and the spacing on a crown 1.5 x 1.375 x 1.375 as large (a crown
    # uniformly scaled is a copy and gets the example's lights scaled, issue 10 item 1).
    crown = box([0, 0, 2], [4, 4, 6], "crown")
    rng = np.random.default_rng(5)
    lights = lights_of(rng.uniform([0.3, 0.3, 2.3], [3.7, 3.7, 5.7], size=(40, 3)))
    result = transfer([crown], lights, [crown], TransferOptions(segment_targets=False))
    assert result.report["example_parts"][0]["method"] == "mst"
    found, extra = found_extra(result.lights.positions, lights.positions, 1.5 * _voxel(result))
    assert found == 1.0 and extra == 0.0, (found, extra)
    big = transfer([crown], lights, [box([0, 0, 2], [6, 5.5, 7.5], "big")], TransferOptions())
    nn = [np.median(np.sort(np.linalg.norm(p[:, None] - p[None], axis=2), axis=1)[:, 1])
          for p in (lights.positions, big.lights.positions)]  # fmt: skip
    assert 0.7 <= nn[1] / nn[0] <= 1.3, nn
    assert len(big.lights) > len(lights)
    scaled = transfer([crown], lights, [moved(crown, scale=1.5)], TransferOptions())
    found, extra = found_extra(scaled.lights.positions, 1.5 * lights.positions, 0.05)
    assert found == 1.0 and extra == 0.0, (found, extra)  # main before session 11: 51 by the MST


def test_a_stray_example_light_is_refused_naming_the_stage():
    lights = lights_of([[0.0, 0.0, 4.4], [0.0, 0.0, 40.0]])  # the second is 35 m above the head
    with pytest.raises(ValueError, match=r"light assignment: example light 1 .*diagonal"):
        transfer([HEAD], lights, [HEAD])


def open_facade(width=10.0, height=6.0, ledge=1.0, flip=False):
    """A single-sided wall (y = 0, normals towards -y) with a ledge sticking out at its foot on
    the lit side (so the two sides differ), open: no back, no ends."""
    V = np.array([[0, 0, 0], [width, 0, 0], [width, 0, height], [0, 0, height],
                  [0, -ledge, 0], [width, -ledge, 0]], float)  # fmt: skip
    F = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 1], [4, 1, 0]], np.int32)
    if flip:
        F = F[:, [0, 2, 1]]
    return Mesh(V, F, "facade")


def test_an_open_facade_is_lit_on_the_same_side_when_flipped_or_rotated():
    # Lights 0.3 m in front of the wall (on the ledge's side, y < 0).
    xs, zs = np.arange(1.0, 10.0, 2.0), np.arange(2.0, 6.0, 1.5)
    pts = np.array([[x, -0.3, z] for z in zs for x in xs])
    lights = lights_of(pts)
    R = rotation([0, 0, 1], 2.2)
    shift = np.array([5.0, 3.0, 0.0])
    for target, back in [
        (open_facade(flip=True), lambda p: p),
        (moved(open_facade(), R, 1.0, shift), lambda p: (p - shift) @ R),
        (moved(open_facade(flip=True), R, 1.0, shift), lambda p: (p - shift) @ R),
    ]:
        result = transfer([open_facade()], lights, [target], TransferOptions(segment_targets=False))
        got = back(result.lights.positions)
        assert len(got) == len(pts)
        assert np.all(got[:, 1] < -0.2), got[:, 1]  # in front, where the example's are
        found, extra = found_extra(got, pts, 0.25)
        assert found == 1.0 and extra == 0.0, (found, extra)


def _rows_on_facade(rows, gap, cols=12, step=0.6):
    """rows x cols lights 5 cm in front of the facade, `step` apart along a row, the rows
    gap x step apart."""
    return np.array([[1.0 + c * step, -0.05, 1.0 + r * gap * step]
                     for r in range(rows) for c in range(cols)])  # fmt: skip


@pytest.mark.parametrize(
    "rows, gap, method",
    [(2, 2.5, "mst"), (4, 3.0, "mst"), (2, 1.0, "synthesis"), (2, 2.0, "synthesis")],
    ids=["2-rows-2.5-apart", "4-rows-3-apart", "2xN-grid", "2xN-grid-2-apart"],
)
def test_auto_method_of_rows_and_2xn_grids_through_the_pipeline(rows, gap, method):
    # Issue 10 item 4 end to end: rows 2.5-3 spacings apart are strings (mst), a 2 x N grid up to
    # 2 spacings apart is a lattice (synthesis); the stretched target keeps the method.
    lights = lights_of(_rows_on_facade(rows, gap))
    target = box([0, 0, 0], [13.0, 0.5, 6.0], "wider facade")
    result = transfer([facade()], lights, [target], TransferOptions(segment_targets=False))
    assert result.report["example_parts"][0]["method"] == method
    assert set(result.method) == {method}
    assert len(result.lights) >= len(lights)


def chandelier():
    """A hub (a vertical rod) with three tiers of 12 arms (thin boxes, 0.3, 0.6 and 0.9 long,
    0.4 apart in height), and a lamp 3 cm above the tip of every arm: a 3-D scatter."""
    parts, lamps = [box([-0.05, -0.05, -0.2], [0.05, 0.05, 1.0])], []
    for tier in range(3):
        r, z = 0.3 * (tier + 1), 0.4 * tier
        for i in range(12):
            t = 2 * np.pi * (i + 0.5 * tier) / 12
            d = np.array([np.cos(t), np.sin(t), 0.0])
            arm = box([0.0, -0.015, z - 0.015], [r, 0.015, z + 0.015])
            c, s = d[0], d[1]
            Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
            parts.append(moved(arm, Rz))
            lamps.append(r * d + [0, 0, z + 0.045])
    return combine(*parts), np.array(lamps)


def test_a_chandelier_gets_mst_and_keeps_its_lamps_on_a_taller_copy():
    # A 3-D scatter goes to mst, never to a lattice; a chandelier 1.3x taller (not a similarity)
    # keeps one lamp per arm tip: the count and the spacing within 25 %.
    mesh, lamps = chandelier()
    lights = lights_of(lamps)
    taller = Mesh(mesh.vertices * [1.0, 1.0, 1.3], mesh.faces.copy())
    result = transfer([mesh], lights, [taller], TransferOptions(segment_targets=False))
    assert result.report["example_parts"][0]["method"] == "mst"
    assert len(result.lights) == len(lamps)
    want = lamps * [1.0, 1.0, 1.3]
    found, extra = found_extra(result.lights.positions, want, 0.1)
    assert found >= 0.9, (found, extra)


# ---------------------------------------------------------------------------------------------
# Issue 10 session 5: the example's segments, buildings past max_match_distance, near copies


def test_a_double_lantern_gets_a_light_in_each_glass_with_the_default_options(shared_data):
    # The example is one part, the target is segmented (the defaults): the whole double lantern
    # lies 0.45 from the single one, its parts 0.03 (area-weighted) from the single lantern's
    # segments cut by the same rules, so it is lit part by part (before: one light).
    single, single_glass = _kenney_lantern(shared_data, "lanternSingle.obj")
    double, double_glass = _kenney_lantern(shared_data, "lanternDouble.obj")
    lights = lights_of([single_glass.mean(axis=0)])
    result = transfer([single], lights, [double], TransferOptions())
    boxes = [double_glass[double_glass[:, 2] < 0], double_glass[double_glass[:, 2] > 0]]
    assert len(result.lights) == 2, result.lights.positions
    for glass in boxes:
        inside = np.all((result.lights.positions >= glass.min(axis=0))
                        & (result.lights.positions <= glass.max(axis=0)), axis=1)  # fmt: skip
        assert np.count_nonzero(inside) == 1
    # The example's own copy is still lit whole, by its one light.
    copy = transfer([single], lights, [moved(single, shift=(3.0, 0.0, 0.0))], TransferOptions())
    np.testing.assert_allclose(copy.lights.positions, lights.positions + [3.0, 0.0, 0.0], atol=1e-9)


@pytest.mark.parametrize("axis, degrees", [((0, 0, 1), 90), ((1, 0, 0), 37), ((1, 0, 0), -90),
                                            ((0, 1, 0), 90)])
def test_a_double_lantern_gets_a_light_in_each_glass_in_any_pose(shared_data, axis, degrees):
    # The single lantern's light sits at the centre of four identical glass panes: it belongs to
    # each (a tie of distances), so whichever pane a target pane matches brings it and the
    # duplicates merge; and a flat pane, which the frames align to either side, keeps its own
    # winding.  Before, both lanterns turned together got 4 lights about z and none 37 degrees
    # about x: the light went to one pane, and which target pane matched it was a tie.
    single, single_glass = _kenney_lantern(shared_data, "lanternSingle.obj")
    double, double_glass = _kenney_lantern(shared_data, "lanternDouble.obj")
    R = rotation(axis, np.radians(degrees))
    turned = [Mesh(m.vertices @ R.T, m.faces, m.name) for m in (single, double)]
    result = transfer([turned[0]], lights_of([R @ single_glass.mean(axis=0)]), [turned[1]])
    positions = result.lights.positions @ R  # back in the kit's pose
    centres = [g.mean(axis=0) for g in (double_glass[double_glass[:, 2] < 0],
                                        double_glass[double_glass[:, 2] > 0])]  # fmt: skip
    assert len(positions) == 2, positions
    for centre in centres:
        assert np.min(np.linalg.norm(positions - centre, axis=1)) < 0.05, (positions, centre)


def _stepped_setback():
    from test_facades import stepped_block

    return Mesh(*stepped_block([[1, 1, 1], [1, 3, 1], [1, 1, 1]], 4.0, 4.0), "setback")


def test_a_setback_tower_is_lit_from_a_plain_tower_at_the_default_max_match_distance(shared_data):
    # The setback (three stacked blocks) lies 1.48 from the 6 x 4 x 12 tower, past the default
    # 1.2; both read as upright buildings, so it is matched (kBuildingReach) and the facade
    # lattice lays its walls (before: no light).  A lamp post is no building: none of its parts
    # past 1.2 is matched to the tower.
    lights = tower_windows()
    result = transfer([tower()], lights, [_stepped_setback()], TransferOptions())
    rep = result.report["target_parts"]
    assert len(rep) == 1 and rep[0]["example_part"] == 0 and rep[0]["match_distance"] > 1.2
    assert len(result.lights) >= 250, len(result.lights)
    lamp, _ = _kenney_lantern(shared_data, "lanternSingle.obj")
    post = transfer([tower()], lights, [lamp], TransferOptions())
    for part in post.report["target_parts"]:
        assert part["match_distance"] <= 1.2 or part["example_part"] == -1, part


def _stretched(mesh, factor=1.03):
    return Mesh(mesh.vertices * [factor, 1.0, 1.0], mesh.faces.copy(), mesh.name)


@pytest.mark.parametrize(
    "example, lights, method, moved_target",
    _LAYOUT_CASES,
    ids=["mst-near", "mst-near-rigid", "synthesis-near", "synthesis-near-rigid"],
)
def test_near_copies_are_solved_by_the_layout_methods(example, lights, method, moved_target):
    # Exact copies are lit by mapping the example's lights (surface_congruence), so these near
    # copies (3 % longer: no similarity) are what runs the MST and the synthesis end to end.
    R, shift = _ROTATE
    target, back = _stretched(example), (lambda p: p)
    if moved_target:
        target, back = moved(_stretched(example), R, 1.0, shift), (lambda p: (p - shift) @ R)
    result = transfer([example], lights, [target], TransferOptions(segment_targets=False))
    assert set(result.method) == {method}
    assert result.report["timings"]["refinement"] > 0.0  # placed by the method, then refined
    want = lights.positions * [1.03, 1.0, 1.0]
    found, extra = found_extra(back(result.lights.positions), want, 1.5 * _voxel(result))
    assert found >= 0.95 and extra <= 0.05, (found, extra)
