"""Patch-synthesis transfer (METHOD.md 6b) through the compiled bindings, on generated buildings."""

import numpy as np
import pytest
from shapes import box, cylinder, found_extra, window_lights

SPACING = 3.0


def part(native, V, F, h):
    shell = native.voxelize_shell(V, F, h)
    frame = native.pca_frame(shell.centers)
    return shell, frame


def test_identity_on_a_building(native):
    V, F = box((0, 0, 0), (15, 9, 30))
    lights = window_lights(15, 9, 30)
    h = native.voxel_size_for(V, 64)
    shell, frame = part(native, V, F, h)
    out = native.transfer_synthesis(shell, frame, lights, shell, frame)
    found, extra = found_extra(out["positions"], lights, 1.5 * h)
    assert found >= 0.95 and extra <= 0.05, (found, extra)
    assert np.array_equal(out["source_a"], out["source_b"])
    assert np.all(out["blend"] == 0)
    # Placements are continuous surface points (on a wall, beside the voxel they belong to).
    assert np.allclose(native.signed_surface_offsets(V, F, out["positions"]), 0, atol=1e-6 * h)
    assert np.all(np.linalg.norm(out["positions"] - shell.centers[out["voxel"]], axis=1) <= h)
    # Each placement inherits from the example light it sits on.
    near = np.linalg.norm(lights[out["source_a"]] - out["positions"], axis=1)
    assert np.mean(near <= 1.5 * h) >= 0.95


def test_taller_target_keeps_density_and_is_deterministic(native):
    Ve, Fe = box((0, 0, 0), (15, 9, 30))
    Vt, Ft = box((0, 0, 0), (15, 9, 60))
    lights = window_lights(15, 9, 30)
    h = native.voxel_size_for(np.vstack([Ve, Vt]), 64)
    es, ef = part(native, Ve, Fe, h)
    ts, tf = part(native, Vt, Ft, h)
    tf = native.align_frame(ef, es.centers, tf, ts.centers)
    out = native.transfer_synthesis(es, ef, lights, ts, tf, seed=3)
    n = len(out["positions"])
    density_ratio = (n / (2 * 24 * 60)) / (len(lights) / (2 * 24 * 30))
    assert 1 / 1.25 < density_ratio < 1.25
    assert 1.6 < n / len(lights) < 2.4
    again = native.transfer_synthesis(es, ef, lights, ts, tf, seed=3)
    for key in ("voxel", "positions", "source_a"):
        assert np.array_equal(out[key], again[key])
    # Every output sits on the target's shell, beside a wall.
    assert np.all(out["positions"][:, 2] > -h) and np.all(out["positions"][:, 2] < 60 + h)


def test_texel_grid_of_a_tower_covers_its_walls(native):
    V, F = box((0, 0, 0), (15, 9, 30))
    h = native.voxel_size_for(V, 64)
    shell, frame = part(native, V, F, h)
    g = native.shell_texel_grid(shell, frame, window_lights(15, 9, 30))
    assert g["kind"] == "cylinder"
    assert abs(abs(frame.axes[2, g["axis"]]) - 1) < 1e-6  # unwrapped around the height
    wall_area = 2 * (15 + 9) * 30
    assert g["valid_texels"] * h * h == pytest.approx(wall_area, rel=0.08)


def test_quilt_image_binding(native):
    rng = np.random.default_rng(1)
    value = (rng.random((30, 30)) > 0.9).astype(np.float32)
    valid = np.ones((30, 30), np.uint8)
    label = np.arange(900, dtype=np.int32).reshape(30, 30)
    out, lab, blocks = native.quilt_image(value, valid, label, np.ones((50, 40), np.uint8), 10, 2)
    assert out.shape == (50, 40) and lab.shape == (50, 40)
    # Every output texel is a copy of the source texel its label names.
    assert np.array_equal(out, value.reshape(-1)[lab])
    assert blocks.shape[1] == 4


def test_bad_input_and_cancel(native):
    V, F = box((0, 0, 0), (15, 9, 30))
    h = native.voxel_size_for(V, 32)
    shell, frame = part(native, V, F, h)
    lights = window_lights(15, 9, 30)
    with pytest.raises(ValueError, match="synthesis"):
        native.transfer_synthesis(shell, frame, np.zeros((0, 3)), shell, frame)
    with pytest.raises(ValueError, match="threshold"):
        native.transfer_synthesis(shell, frame, lights, shell, frame, threshold=2.0)
    with pytest.raises(ValueError, match="shape"):
        native.transfer_synthesis(shell, frame, np.zeros((4, 2)), shell, frame)
    with pytest.raises(native.Cancelled):
        native.transfer_synthesis(shell, frame, lights, shell, frame, progress=lambda f, s: False)


@pytest.mark.parametrize(("angle", "tilt"), [(1.0, 0.0), (2.5, 0.4)])
def test_rigid_motion_moves_the_lights_with_the_target(native, angle, tilt):
    # Off the voxel lattice on purpose: see the report on lattice-aligned boxes.
    V, F = box((0, 0, 0), (15, 9, 30))
    V, lights = V + 0.1234, window_lights(15, 9, 30) + 0.1234
    h = native.voxel_size_for(V, 64)
    es, ef = part(native, V, F, h)
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
    R = R @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    t = np.array([3.3, -7.1, 2.2])
    ts, tf = part(native, V @ R.T + t, F, h)
    tf = native.align_frame(ef, es.centers, tf, ts.centers)
    out = native.transfer_synthesis(es, ef, lights, ts, tf)
    moved = lights @ R.T + t
    snapped = ts.closest_point[out["voxel"]]  # what refinement starts from
    assert abs(len(snapped) / len(lights) - 1) <= 0.08
    assert found_extra(snapped, moved, 1.5 * h)[0] >= 0.9


def facade_lights(native, shell, frame, every=6):
    """One light per `every` x `every` texels of the tower unwrap, on outward-facing voxels only
    (windows on the facade), 2 % of a voxel off the surface."""
    g = native.shell_texel_grid(shell, frame)
    assert g["kind"] == "cylinder"
    local = (shell.closest_point - frame.centroid) @ frame.axes
    normal = shell.normal @ frame.axes
    radial = local.copy()
    radial[:, g["axis"]] = 0
    length = np.linalg.norm(radial, axis=1)
    outward = np.einsum("ij,ij->i", normal, radial) > 0.7 * np.maximum(length, 1e-12)
    off = np.linalg.norm(shell.centers - shell.closest_point, axis=1)
    chosen = {}
    for k in np.argsort(off, kind="stable"):
        t = g["voxel_texel"][k]
        r, c = divmod(int(t), g["cols"])
        if t >= 0 and outward[k] and r % every == every // 2 and c % every == every // 2:
            chosen.setdefault(t, k)
    ks = np.array(sorted(chosen.values()))
    return shell.closest_point[ks] + 0.02 * shell.voxel_size * shell.normal[ks]


@pytest.mark.parametrize("name", ["towerSquare.obj", "towerBase.obj"])
def test_real_tower_identity_and_stretch(native, shared_data, name):
    from light_transfer.meshes import read_mesh

    V, F, _ = read_mesh(shared_data / "kenney_castle_kit" / "obj" / name)
    h = native.voxel_size_for(V, 64)
    shell, frame = part(native, V, F, h)
    lights = facade_lights(native, shell, frame)
    assert len(lights) > 100
    out = native.transfer_synthesis(shell, frame, lights, shell, frame)
    snapped = shell.closest_point[out["voxel"]]
    found, extra = found_extra(snapped, lights, 1.5 * h)
    assert found >= 0.95 and extra <= 0.05, (found, extra)

    # Twice as tall (Kenney models are y-up): the lights per unwrapped area stay.
    Vt = V.copy()
    Vt[:, 1] *= 2
    h2 = native.voxel_size_for(np.vstack([V, Vt]), 64)
    es, ef = part(native, V, F, h2)
    ts, tf = part(native, Vt, F, h2)
    tf = native.align_frame(ef, es.centers, tf, ts.centers)
    ge = native.shell_texel_grid(es, ef, lights)
    gt = native.shell_texel_grid(ts, tf, lights)
    out = native.transfer_synthesis(es, ef, lights, ts, tf)
    density = (len(out["voxel"]) / gt["valid_texels"]) / (len(lights) / ge["valid_texels"])
    assert 1 / 1.25 < density < 1.25
    assert 1.5 < len(out["voxel"]) / len(lights) < 2.5


def test_round_tower_seam_is_periodic(native):
    """A round tower's unwrap is quilted periodically in u (issue 10 item 2): blocks cross the
    seam and the last block of a row is cut into the first, so across the seam (u = 0, angle -pi
    about the frame's height axis from the next axis) the lights are as far apart as elsewhere.
    Example: radius 5 m, a light every 1.5 m of arc, rows 3 m apart; targets of 9 radii from 4.2
    to 8 m (perimeters that are no multiple of the spacing).  Measured: the gap across the seam
    was off [0.6, 1.4] spacings in 83 % of the rows (mean 3.0 spacings: bunched or gapped), 25 %
    now, where other gaps are off in 10 % (lights the quilting loses at its inner seams)."""
    Ve, Fe = cylinder(5.0, 12.0)
    n = int(round(2 * np.pi * 5.0 / 1.5))
    a = 2 * np.pi * np.arange(n) / n
    lights = np.array([[5.05 * np.cos(t), 5.05 * np.sin(t), z] for z in (1.5, 4.5, 7.5, 10.5)
                       for t in a])  # fmt: skip
    spacing = 2 * np.pi * 5.0 / n
    seam_gaps, other_gaps = [], []
    for rt in np.linspace(4.2, 8.0, 9):
        Vt, Ft = cylinder(rt, 12.0)
        h = native.voxel_size_for(np.vstack([Ve, Vt]), 64)
        es, ef = part(native, Ve, Fe, h)
        ts, tf = part(native, Vt, Ft, h)
        tf = native.align_frame(ef, es.centers, tf, ts.centers)
        out = native.transfer_synthesis(es, ef, lights, ts, tf)
        assert out["kind"] == "cylinder"
        P = out["positions"]
        height = int(np.argmax(np.abs(tf.axes[2])))
        seam = -tf.axes[:, (height + 1) % 3]
        seam_angle = np.arctan2(seam[1], seam[0])
        for z in (1.5, 4.5, 7.5, 10.5):
            q = P[np.abs(P[:, 2] - z) < 0.75]
            assert len(q) >= 3
            ang = np.sort((np.arctan2(q[:, 1], q[:, 0]) - seam_angle) % (2 * np.pi))
            gaps = np.diff(np.r_[ang, ang[0] + 2 * np.pi]) * rt / spacing
            seam_gaps.append(gaps[-1])  # from the last light before the seam to the first after
            other_gaps += list(gaps[:-1])
    seam_gaps, other_gaps = np.array(seam_gaps), np.array(other_gaps)

    def off(g):
        return float(np.mean((g < 0.6) | (g > 1.4)))

    print(f"[ synthesis ] seam off {off(seam_gaps):.2f}, elsewhere {off(other_gaps):.2f}")
    assert off(seam_gaps) <= 0.35, (off(seam_gaps), off(other_gaps))
    assert np.mean(seam_gaps) <= 1.5 * np.mean(other_gaps), seam_gaps


def _castle_wall_case(shared_data):
    """The paper's synthesis case (benchmarks/bench_paper.py): Kenney's castle wall with 248
    lights on a 31 x 4 lattice over each broad face (0.39 apart), onto the wall stretched 1.5x
    along its length."""
    from light_transfer import api, meshes

    V, F, _ = meshes.read_mesh(shared_data / "kenney_castle_kit" / "obj" / "wall.obj")
    lo, hi = V.min(0), V.max(0)
    thin = int(np.argmin(hi - lo))
    a, b = [i for i in range(3) if i != thin]
    grid = []
    gap = 0.05 * (hi[thin] - lo[thin])
    for side, offset in ((hi[thin], gap), (lo[thin], -gap)):
        for s in np.linspace(0.05, 0.95, 31):
            for t in np.linspace(0.15, 0.85, 4):
                p = np.zeros(3)
                p[thin] = side + offset
                p[a] = lo[a] + s * (hi[a] - lo[a])
                p[b] = lo[b] + t * (hi[b] - lo[b])
                grid.append(p)
    P = np.array(grid)
    k = len(P)
    lights = api.Lights(P, np.ones((k, 3)), np.full(k, 10.0), np.full(k, 0.05))
    W = V.copy()
    long_axis = int(np.argmax(hi - lo))
    W[:, long_axis] *= 1.5
    return api.Mesh(V, F, "wall"), lights, api.Mesh(W, F, "stretched")


@pytest.mark.parametrize("resolution", [32, 64])
def test_castle_wall_keeps_its_sub_voxel_spacing(shared_data, resolution):
    """Issue 10: the castle wall's lights lie 0.39 apart, 0.62 of the METHOD's voxel at resolution
    32 (h 0.63): that run got 8 of about 372 lights (1.5 x 248) and nothing said why.  The
    synthesis pair's voxel is now refined to the spacing (example_preparation.h): the count and
    the spacing keep the example's at 32 as at 64."""
    from light_transfer import api

    example, lights, target = _castle_wall_case(shared_data)
    options = api.TransferOptions(method="synthesis", resolution=resolution,
                                  segment_targets=False, reuse_copies=False)
    r = api.transfer([example], lights, [target], options)
    row = r.report["target_parts"][0]
    assert row["skipped"] is None and row["warning"] is None
    assert row["voxel_size"] <= 0.393 / 1.4 * (1 + 1e-9)
    assert 0.9 * 372 <= len(r.lights) <= 1.15 * 372, len(r.lights)
    assert 0.9 <= row["ratios"]["median_nn_distance"] <= 1.1
    # The MST at the same settings keeps the METHOD's voxel (longest side of the pair / 32).
    mst = api.transfer([example], lights, [target], api.TransferOptions(
        method="mst", resolution=resolution, segment_targets=False, reuse_copies=False))
    side = float(np.ptp(target.vertices, axis=0).max())
    assert side / resolution * (1 - 1e-9) <= mst.report["target_parts"][0]["voxel_size"]
    assert mst.report["target_parts"][0]["voxel_size"] <= side / resolution * 2 ** (1 / 8) * 1.0001
    assert len(mst.lights) > 0


def test_castle_wall_budget_too_small_is_reported(shared_data):
    """Where the voxel budget forbids the voxel the spacing needs, the target part's report says
    so (a warning naming voxel_budget; most lights lost below a voxel per spacing) and the pair
    still runs at the finest voxel allowed."""
    from light_transfer import api

    example, lights, target = _castle_wall_case(shared_data)
    area = max(api_area(example), api_area(target))

    def budget_for(h):  # the budget whose finest voxel (finest_voxel_size) is h
        return int(2 * (1.3 * np.sqrt(3) * area / h**2 + 28))

    def run(budget):
        options = api.TransferOptions(method="synthesis", resolution=32, segment_targets=False,
                                      reuse_copies=False, voxel_budget=budget)
        return api.transfer([example], lights, [target], options)

    warned = run(budget_for(0.393 / 1.15))  # 1.15 voxels per spacing at best
    row = warned.report["target_parts"][0]
    assert row["warning"] and "may lose lights" in row["warning"], row
    assert "voxel_budget" in row["warning"]
    assert row["skipped"] is None and len(warned.lights) > 0
    assert 0.393 / 1.4 < row["voxel_size"] < 0.393
    lost = run(budget_for(0.393 / 0.8))  # under a voxel per spacing
    row = lost.report["target_parts"][0]
    assert row["warning"] and "loses most lights" in row["warning"], row
    assert row["voxel_size"] > 0.393


def api_area(mesh):
    V, F = mesh.vertices, mesh.faces
    return float(0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]),
                                      axis=1).sum())
