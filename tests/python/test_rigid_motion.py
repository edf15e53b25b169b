"""Rigid motion (issue 3): an example transferred onto a rotated and translated copy of itself
reproduces >= 95 % of its lights within 1.5 voxels with <= 5 % extra, for an `mst` example (a
bridge: deck + two arches, light strings along the deck edges and the arches) and a `synthesis`
example (a box building with a window grid on its four walls).  The whole chain runs through the
bindings: voxelize_shell, pca_frame + align_frame, transfer_mst / transfer_synthesis,
signed_surface_offsets, refine_lights.  h = longest bbox side of the larger part / 64.  Frames
come from seeded surface samples (as the pipeline, transfer_lights, computes them) or from the
shell voxel centres (METHOD.md 4; a rotation biases these by up to a voxel per wall).

Run as a script (`PYTHONPATH=addon python3 tests/python/test_rigid_motion.py`) for the table.
"""

import numpy as np
import pytest
from shapes import box, found_extra, light_set, merge, rotation, surface_samples, window_lights

RESOLUTION = 64
TOL = 1.5  # voxels

# ---------------------------------------------------------------- geometry


def box_at(center, half, R=None):
    """A closed box (8 vertices, 12 outward triangles) with half extents `half`, rotated by R."""
    R = np.eye(3) if R is None else R
    V, F = box(-np.asarray(half, float), np.asarray(half, float))
    return V @ R.T + np.asarray(center), F


DECK_L, DECK_W, DECK_T, RISE, RIB, LIFT, STEP = 64.0, 6.0, 1.0, 14.0, 0.6, 0.2, 2.5
RIB_Y = (0.6, DECK_W - 0.6)


def arch_z(x):
    return DECK_T + RISE * (1 - (2 * x / DECK_L - 1) ** 2)


def arch_dz(x):
    return -RISE * 2 * (2 * x / DECK_L - 1) * 2 / DECK_L


def bridge():
    parts = [box_at((DECK_L / 2, DECK_W / 2, DECK_T / 2), (DECK_L / 2, DECK_W / 2, DECK_T / 2))]
    xs = np.linspace(0, DECK_L, 33)
    for y in RIB_Y:
        for x0, x1 in zip(xs[:-1], xs[1:], strict=True):
            a = np.array([x0, y, arch_z(x0) - RIB / 2])
            b = np.array([x1, y, arch_z(x1) - RIB / 2])
            d = b - a
            ang = np.arctan2(d[2], d[0])
            c, s = np.cos(ang), np.sin(ang)
            R = np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
            half = (np.linalg.norm(d) / 2 + RIB / 4, RIB / 2, RIB / 2)  # overlapping joints
            parts.append(box_at((a + b) / 2, half, R))
        for x in np.arange(8.0, DECK_L - 1, 8.0):
            top = arch_z(x) - RIB
            parts.append(box_at((x, y, (DECK_T + top) / 2), (0.1, 0.1, (top - DECK_T) / 2)))
    return merge(parts)


def bridge_lights():
    pts = []
    n = int(round(DECK_L / STEP))
    for y in (0.15, DECK_W - 0.15):  # along the deck's long edges
        pts += [((i + 0.5) * DECK_L / n, y, DECK_T + LIFT) for i in range(n)]
    # along each rib's top at equal arc length, LIFT above it along the rib's normal
    x = np.linspace(0, DECK_L, 4001)
    z = arch_z(x)
    arc = np.concatenate([[0], np.cumsum(np.hypot(np.diff(x), np.diff(z)))])
    m = int(round(arc[-1] / STEP))
    for y in RIB_Y:
        for i in range(m):
            s = (i + 0.5) * arc[-1] / m
            xi = np.interp(s, arc, x)
            t = np.array([1.0, arch_dz(xi)])
            t /= np.linalg.norm(t)
            nrm = np.array([-t[1], t[0]])
            p = np.array([xi, arch_z(xi)]) + LIFT * nrm
            if abs(xi - DECK_L / 2) < DECK_L / 2 - 4:  # not where the rib meets the deck
                pts.append((p[0], y, p[1]))
    return np.array(pts)


SPACING = 3.0


def building():
    w, d, h = 15.0, 9.0, 30.0
    return box_at((w / 2, d / 2, h / 2), (w / 2, d / 2, h / 2))


def motions(n_random=4, seed=7):
    """Named (R, t): oblique 35-degree turns about the up axis, tilts, and seeded random ones."""
    up = (0, 0, 1)
    out = [
        ("yaw35", rotation(up, np.radians(35)), np.array([3.3, -7.1, 2.2])),
        ("yaw35+tilt10", rotation((1, 0, 0), np.radians(10)) @ rotation(up, np.radians(35)),
         np.array([-12.0, 4.4, 0.37])),
        ("yaw57+tilt23", rotation((0.2, 1, 0), np.radians(23)) @ rotation(up, np.radians(57)),
         np.array([0.5, 0.25, -9.0])),
        ("shift", np.eye(3), np.array([0.37, -0.61, 0.23])),
    ]  # fmt: skip
    rng = np.random.default_rng(seed)
    for i in range(n_random):
        axis = rng.normal(size=3)
        angle = rng.uniform(0.3, np.pi)
        out.append((f"random{i}", rotation(axis, angle), rng.uniform(-20, 20, size=3)))
    return out


# ---------------------------------------------------------------- the chain


def fit_bounds(frame, V):
    local = (V - frame.centroid) @ frame.axes
    frame.lo, frame.hi = local.min(axis=0), local.max(axis=0)
    return frame


def frames(native, frame_source, V, F, Vt, Ft, es, ts):
    """(example, aligned target) frames: "voxels" = PCA of the shell voxel centres (METHOD.md 4);
    "surface" = PCA of seeded surface samples with the vertices' extremes (the pipeline's)."""
    if frame_source == "voxels":
        ef = native.pca_frame(es.centers)
        return ef, native.align_frame(ef, es.centers, native.pca_frame(ts.centers), ts.centers)
    se, st = surface_samples(V, F), surface_samples(Vt, Ft)
    ef = fit_bounds(native.pca_frame(se), V)
    tf = native.align_frame(ef, se, fit_bounds(native.pca_frame(st), Vt), st)
    return ef, fit_bounds(tf, Vt)


def transfer(native, method, V, F, positions, Vt, Ft, frame_source="surface"):
    h = native.voxel_size_for_pair(V, Vt, RESOLUTION)
    es = native.voxelize_shell(V, F, h)
    ts = native.voxelize_shell(Vt, Ft, h)
    ef, tf = frames(native, frame_source, V, F, Vt, Ft, es, ts)
    if method == "mst":
        placed = native.transfer_mst(es, ef, positions, ts, tf)
    else:
        placed = native.transfer_synthesis(es, ef, positions, ts, tf)
    lights = light_set(positions)
    offsets = native.signed_surface_offsets(V, F, positions)
    refined = native.refine_lights(Vt, Ft, placed, lights, offsets)
    return h, refined


CASES = {"mst": (bridge, bridge_lights), "synthesis": (building, window_lights)}


def measure(native, method, R, t, frame_source="surface"):
    make, make_lights = CASES[method]
    V, F = make()
    lights = make_lights()
    Vt = V @ R.T + t
    h, refined = transfer(native, method, V, F, lights, Vt, F, frame_source)
    return found_extra(refined["positions"], lights @ R.T + t, TOL * h)


# Frames as the pipeline computes them (surface samples) and frames of the voxel centres
# (METHOD.md 4, which a rotation biases): both methods meet the thresholds with either.
@pytest.mark.parametrize("method", ["mst", "synthesis"])
@pytest.mark.parametrize("frame_source", ["surface", "voxels"])
@pytest.mark.parametrize("name,R,t", motions(), ids=[m[0] for m in motions()])
def test_rigid_motion_reproduces_lights(native, method, frame_source, name, R, t):
    found, extra = measure(native, method, R, t, frame_source)
    assert found >= 0.95, (name, found, extra)
    assert extra <= 0.05, (name, found, extra)


def test_bridge_and_building_are_what_the_cases_need():
    """The bridge carries ~100 lights in four strings; the building 160 windows on four walls."""
    V, F = bridge()
    lights = bridge_lights()
    assert 90 <= len(lights) <= 140
    assert np.ptp(V, axis=0).max() == pytest.approx(DECK_L, rel=0.02)
    assert len(window_lights()) == 2 * (5 + 3) * 10


def test_lights_move_with_the_target(native):
    """Refined MST lights on a moved bridge keep their example offsets (same side, +- a voxel)."""
    name, R, t = motions()[2]
    V, F = bridge()
    lights = bridge_lights()
    Vt = V @ R.T + t
    h, refined = transfer(native, "mst", V, F, lights, Vt, F)
    got = native.signed_surface_offsets(Vt, F, refined["positions"])
    assert np.all(got > 0)
    assert np.allclose(got, LIFT, atol=h)


if __name__ == "__main__":
    from light_transfer import native as load

    nat = load()
    print(f"{'motion':14s} {'method':10s} {'frames':8s} found   extra")
    for method in CASES:
        for source in ("surface", "voxels"):
            for name, R, t in [("identity", np.eye(3), np.zeros(3)), *motions()]:
                found, extra = measure(nat, method, R, t, source)
                row = f"{name:14s} {method:10s} {source:8s}"
                print(f"{row} {100 * found:5.1f} % {100 * extra:5.1f} %")
