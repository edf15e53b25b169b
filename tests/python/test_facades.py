"""Synthesis on buildings by facade regions (issue 10 item 2), through the whole API with the
default options: a tower's windows onto other building shapes and Kenney city-builder houses (CC0,
tests/data/kenney_city_builder): no light on a region kind the example leaves unlit, the wall
density kept."""

import pathlib

import numpy as np
import pytest
from light_transfer import api
from shapes import box
from test_transfer import tower_windows

DATA = pathlib.Path(__file__).resolve().parents[1] / "data" / "kenney_city_builder" / "obj"


def kinds(native, V, F, points):
    """Per point: 'roof', 'underside' or 'wall', by the normal of the surface it stands off
    from: among the shell voxels whose surface point lies within 1.5 x the nearest one's distance
    (+ 2 cm), the one the point lies farthest in front of."""
    h = native.voxel_size_for(V, 96)
    shell = native.voxelize_shell(V, F, h)
    out = []
    for p in points:
        off = p - shell.closest_point
        d = np.linalg.norm(off, axis=1)
        near = np.flatnonzero(d <= 1.5 * d.min() + 0.02)
        k = near[np.argmax(np.einsum("ij,ij->i", off[near], shell.normal[near]))]
        nz = shell.normal[k, 2]
        out.append("roof" if nz >= 0.5 else "underside" if nz <= -0.5 else "wall")
    return np.array(out)


def transfer(example, lights, target):
    """The default options (as a user runs it); positions of the target's lights."""
    k = len(lights)
    lit = api.Lights(lights, np.tile([1.0, 0.8, 0.5], (k, 1)), np.full(k, 20.0), np.full(k, 0.05))
    out = api.transfer([api.Mesh(*example)], lit, [api.Mesh(*target)])
    return out.lights.positions


def stepped_block(floors, cell, floor_height):
    """Closed outward soup of stacked blocks: floors[j][i] blocks of cell x cell x floor_height
    at (i, j); only faces between a block and air (an L or a U is one closed surface)."""
    floors = np.asarray(floors)
    ny, nx = floors.shape

    def occupied(i, j, k):
        return 0 <= i < nx and 0 <= j < ny and 0 <= k < floors[j, i]

    size = np.array([cell, cell, floor_height])
    V, F = [], []
    for j in range(ny):
        for i in range(nx):
            for k in range(floors[j, i]):
                for a in range(3):
                    for s in (-1, 1):
                        q = [i, j, k]
                        q[a] += s
                        if occupied(*q):
                            continue
                        b, c = (a + 1) % 3, (a + 2) % 3
                        base = np.array([i, j, k], float)
                        base[a] += s > 0
                        eb, ec = np.eye(3)[b], np.eye(3)[c]
                        o = len(V)
                        V += [base * size, (base + eb) * size, (base + eb + ec) * size,
                              (base + ec) * size]  # fmt: skip
                        F += [[o, o + 1, o + 2], [o, o + 2, o + 3]] if s > 0 else [
                            [o, o + 2, o + 1], [o, o + 3, o + 2]]  # fmt: skip
    return np.array(V), np.array(F, np.int32)


TOWER = box((0, 0, 0), (6, 4, 12))
WINDOWS = tower_windows(6, 4, 12).positions
DENSITY = len(WINDOWS) / (2 * (6 + 4) * 12)


@pytest.mark.parametrize(
    ("name", "target", "wall_area"),
    [
        ("low wide", box((0, 0, 0), (24, 12, 4)), 2 * (24 + 12) * 4),
        ("L-shape", stepped_block([[1, 1, 1], [1, 0, 0], [1, 0, 0]], 4.0, 12.0), 48 * 12),
        ("U-shape", stepped_block([[1, 1, 1], [1, 0, 1]], 4.0, 8.0), 48 * 8),
        # Narrow walls: 4.6 and 3.4 columns' worth (whole counts of 4 and 3 kept 0.875).
        ("narrow", box((0, 0, 0), (4.6, 3.4, 12)), 2 * (4.6 + 3.4) * 12),
        ("narrow, low", box((0, 0, 0), (3.6, 2.5, 9)), 2 * (3.6 + 2.5) * 9),
    ],
)
def test_tower_windows_onto_other_buildings(native, name, target, wall_area):
    got = transfer(TOWER, WINDOWS, target)
    k = kinds(native, *target, got)
    assert np.sum(k == "roof") == 0 and np.sum(k == "underside") == 0, name
    density = np.sum(k == "wall") / wall_area
    tolerance = 0.08 if name.startswith("narrow") else 0.15
    assert abs(density / DENSITY - 1) <= tolerance, (name, density / DENSITY)
    # Spacing kept within the packing limit (1.2): median nearest-neighbour distance / 1 m.
    d = np.linalg.norm(got[:, None] - got[None], axis=2)
    np.fill_diagonal(d, np.inf)
    assert 1 / 1.2 - 0.02 <= np.median(d.min(axis=1)) <= 1.2, name


def kenney(name):
    from light_transfer.meshes import read_mesh

    V, F, _ = read_mesh(DATA / f"{name}.obj")
    V = 10.0 * np.c_[V[:, 0], -V[:, 2], V[:, 1]]  # y-up metres/10 -> z-up metres, as Blender
    return V, np.asarray(F, np.int32)


def hand_windows(native, V, F, spacing):
    """Windows lit by hand: on each of the four wall facings, a lattice `spacing` apart in
    (along, height) on the largest wall plane, kept where the nearest surface faces that way
    and lies on that plane; 5 cm off the wall."""
    h = native.voxel_size_for(V, 96)
    shell = native.voxelize_shell(V, F, h)
    pts = []
    for n in ([1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]):
        n = np.array(n, float)
        on = shell.normal @ n > 0.95
        values, counts = np.unique(np.round(shell.closest_point[on] @ n, 3), return_counts=True)
        plane = values[np.argmax(counts)]  # the main wall (not the base slab or a cornice)
        wall = on & (np.abs(shell.closest_point @ n - plane) < 0.5 * h)
        if wall.sum() < 20:
            continue
        s_dir = np.cross([0, 0, 1.0], n)
        s = shell.closest_point[wall] @ s_dir
        z = shell.closest_point[wall, 2]
        for a in np.arange(s.min() + 0.5 * spacing, s.max() - 0.25 * spacing, spacing):
            for b in np.arange(z.min() + 0.5 * spacing, z.max() - 0.25 * spacing, spacing):
                p = plane * n + a * s_dir + b * np.array([0, 0, 1.0])
                d = np.linalg.norm(shell.closest_point[wall] - p, axis=1)
                if d.min() < 0.5 * h:
                    pts.append(p + 0.05 * n)
    return np.array(pts)


@pytest.mark.parametrize("target", ["building-small-b", "building-small-c", "building-small-d"])
def test_kenney_houses_lit_from_a_hand_lit_one(native, target):
    Ve, Fe = kenney("building-small-a")
    lights = hand_windows(native, Ve, Fe, 1.5)
    assert len(lights) >= 12
    assert np.all(kinds(native, Ve, Fe, lights) == "wall")
    Vt, Ft = kenney(target)
    got = transfer((Ve, Fe), lights, (Vt, Ft))
    k = kinds(native, Vt, Ft, got)
    assert len(got) > 0
    # Through the default pipeline the target is segmented: small-c's wall block is a part with
    # holes where its window boxes (other parts, a ledge on top) sit.  A lattice point in such a
    # hole stood off the ledge's top after refinement onto the whole mesh (2 of 127 lights on
    # main); the lattice now needs its wall's surface around each light, so none is off a wall.
    assert np.all(k == "wall"), (target, np.unique(k, return_counts=True))
    # The synthesis itself, on the whole buildings, puts none off the walls.
    h = native.voxel_size_for(np.vstack([Ve, Vt]), 64)
    es, ts = native.voxelize_shell(Ve, Fe, h), native.voxelize_shell(Vt, Ft, h)
    ef, tf = native.pca_frame(es.centers), native.pca_frame(ts.centers)
    tf = native.align_frame(ef, es.centers, tf, ts.centers)
    direct = native.transfer_synthesis(es, ef, lights, ts, tf)
    assert direct["kind"] == "facade" and direct["facade_regions"] >= 6
    kd = kinds(native, Vt, Ft, direct["positions"])
    assert np.all(kd == "wall"), (target, np.unique(kd, return_counts=True))

    # Density per wall area of the outer walls (within 35 %: Kenney walls carry doors, awnings
    # and window frames that interrupt the lattice).
    def wall_area(V, F):
        e1, e2 = V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]
        c = np.cross(e1, e2)
        a = 0.5 * np.linalg.norm(c, axis=1)
        nz = c[:, 2] / np.maximum(2 * a, 1e-12)
        return a[np.abs(nz) < 0.1].sum()

    ratio = (len(got) / wall_area(Vt, Ft)) / (len(lights) / wall_area(Ve, Fe))
    print(f"[ facades ] {target}: {len(got)} lights, wall density ratio {ratio:.3f}")
    assert 0.65 <= ratio <= 1.35, ratio


def crypt_front(up):
    """Kenney's crypt (graveyard kit, CC0) and a 4 x 4 lattice of lights 2 cm in front of its
    front (of a 6 x 4 grid, where it meets the crypt): three rows on the recessed wall between
    the columns, the fourth on the pediment 0.33 m further out (bench hidden pairs' `lattice`).
    up "z": stood on z as Blender imports it; "y": the file's own axes (lying on its back, its
    front a roof)."""
    from light_transfer.meshes import read_mesh
    from test_copies import _first_hit_z

    path = DATA.parents[1] / "kenney_graveyard_kit" / "obj" / "crypt.obj"
    V, F, _ = read_mesh(path)
    V, F = np.asarray(V, float), np.asarray(F, np.int32)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    lo, hi = V.min(axis=0), V.max(axis=0)
    top = hi[2] + 1.0
    lights = []
    for y in np.linspace(lo[1], hi[1], 6)[1:-1]:
        for x in np.linspace(lo[0], hi[0], 8)[1:-1]:
            try:
                lights.append([x, y, _first_hit_z(np.array([x, y, top]), a, b, c) + 0.02])
            except ValueError:  # beside the crypt's body: no face on the ray
                continue
    turn = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]) if up == "z" else np.eye(3)
    return V @ turn.T, F, np.array(lights) @ turn.T


@pytest.mark.parametrize("up", ["z", "y"])
def test_kenney_crypt_front_identity_and_stretch(native, up):
    # Standing (z): the front wall's rows and the pediment's row are one lattice of floors; the
    # mixed median of their first rows (2.66 m for 1.06 m and 4.26 m) lost every row but one,
    # the top row under the entablature fell to the ledge test at 0.16 m (under h), and the
    # crypt's principal axis, 1.4 degrees off world up, tilted the rows: 1 light of 16 came
    # back.  Lying (y, the front a roof): the two regions' margins were averaged (0.78 m for
    # 0.27 m and 1.2 m), 9 lights of 16.  Both regions' columns lie on one lattice of the whole
    # front, which lays them back.
    from shapes import found_extra

    V, F, lights = crypt_front(up)
    assert len(lights) == 16
    spacing = np.median(np.sort(np.linalg.norm(lights[:, None] - lights[None], axis=2))[:, 1])
    h = native.voxel_size_for(V, 64)
    es = native.voxelize_shell(V, F, h)
    ef = native.pca_frame(es.centers)
    out = native.transfer_synthesis(es, ef, lights, es, ef)
    assert out["kind"] == "facade"
    found, extra = found_extra(out["positions"], lights, 0.25 * spacing)
    assert found >= 0.9 and extra <= 0.1, (len(out["positions"]), found, extra)
    # Stretched 1.3x across its front: about 1.3x the lights at the example's spacing.
    W = V * [1.3, 1.0, 1.0]
    ts = native.voxelize_shell(W, F, h)
    got = native.transfer_synthesis(es, ef, lights, ts, native.pca_frame(ts.centers))["positions"]
    assert 1.15 * 16 <= len(got) <= 1.45 * 16, len(got)
    nn = np.median(np.sort(np.linalg.norm(got[:, None] - got[None], axis=2))[:, 1])
    assert 0.8 * spacing <= nn <= 1.2 * spacing, (nn, spacing)
