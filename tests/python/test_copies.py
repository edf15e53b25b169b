"""Issue 10 item 1: a copy of the example is lit exactly like the example with the default options
(targets segmented, example not; METHOD.md 2).  Copies of real meshes (CGAL's cactus, Kenney lamp
post, iron fence and house, a Princeton model) with scattered, chain and lattice lights: moved and
rotated, re-triangulated (every triangle split at its centroid), with every face doubled,
uniformly scaled, and mirrored (with the winding turned outward again, and with it inverted as a
negative scale leaves it).  Copy reuse is off (reuse_copies), so no copy borrows another target's
lights: each is recognised as the example part up to a similarity (surface_congruence) and gets
the example's lights mapped by it, whichever layout method the example part has: the example's
count, every example light with an output light within a quarter of the example's median light
spacing (one to one), radii x s and energies x s^2 for a copy scaled by s (issue 10 item 1's
decision: what reuse_copies gives a scaled copy of a target).

Copies stretched along an axis (4 %, 15-30 %: no similarity) with the example's own triangles,
whose lights the MST lays one per example light, are stretched copies: every light where the
stretch puts its foot, its offset from the surface in world units (a sparse string along the
fence: 8 of 8 in place, 7 by the MST alone; CGAL's elephant 1.3x: 12 of 12, 2 by the MST).
"""

import numpy as np
import pytest
import shapes
from light_transfer import meshes
from light_transfer.api import Lights, Mesh, TransferOptions, transfer
from shapes import found_extra, rotation

R = rotation([0.2, 1.0, 0.4], 0.7)
SHIFT = np.array([30.0, -4.0, 2.0])


def read(folder, relative):
    V, F, _ = meshes.read_mesh(folder / relative)
    return Mesh(np.asarray(V, float), np.asarray(F, np.int32), relative)


def lights_of(positions):
    p = np.asarray(positions, float)
    k = len(p)
    t = np.linspace(0, 1, k)
    return Lights(p, np.stack([1 - t, np.full(k, 0.5), t], 1), 10 + 90 * t, np.full(k, 0.05))


def spacing(points):
    d = np.linalg.norm(points[:, None] - points[None], axis=2)
    np.fill_diagonal(d, np.inf)
    return float(np.median(d.min(axis=1)))


def scattered(mesh, n=20):
    """n seeded area-weighted points of the surface."""
    return shapes.surface_samples(mesh.vertices, mesh.faces, n=n, seed=3)


def resolvable(points, mesh, voxels=6.0):
    """Farthest-point order over `points`, stopped before two lights come closer than `voxels`
    voxels of the default resolution (64 along the longest side): a pattern finer than the
    voxels cannot be told apart on the shell."""
    h = np.ptp(mesh.vertices, axis=0).max() / 64
    keep = [0]
    d = np.linalg.norm(points - points[0], axis=1)
    while d.max() >= voxels * h:
        keep.append(int(np.argmax(d)))
        d = np.minimum(d, np.linalg.norm(points - points[keep[-1]], axis=1))
    return points[keep]


def chain(mesh, height=0.5, across="thinnest"):
    """A string on the mesh, 2 cm off it: where the plane at `height` of its extent along one
    axis (the thinnest: the mesh's outline; the longest: rings round its body) cuts the faces
    (points along each cut, offset along the face normal), spaced at least 6 voxels apart."""
    V, F = mesh.vertices, mesh.faces
    extent = np.ptp(V, axis=0)
    axis = int(np.argmin(extent) if across == "thinnest" else np.argmax(extent))
    c = V[:, axis].min() + height * np.ptp(V[:, axis])
    pts = []
    for tri in V[F]:
        s = tri[:, axis] - c
        n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
        n /= np.linalg.norm(n) + 1e-300
        cut = [
            tri[i] + (tri[j] - tri[i]) * (s[i] / (s[i] - s[j]))
            for i, j in ((0, 1), (1, 2), (2, 0))
            if (s[i] < 0) != (s[j] < 0)
        ]
        if len(cut) == 2:
            pts += [cut[0] + (cut[1] - cut[0]) * t + 0.02 * n for t in (0.25, 0.5, 0.75)]
    return resolvable(np.array(pts), mesh)


def rings(mesh):
    return chain(mesh, across="longest")


def top_string(mesh, n=12):
    """n lights 5 cm above the top of the mesh (y up), along its longest horizontal side."""
    V = mesh.vertices
    xs = np.linspace(V[:, 0].min(), V[:, 0].max(), n)
    return np.array([[x, V[:, 1].max() + 0.05, np.median(V[:, 2])] for x in xs])


def wall_lattice(mesh, cols=5, rows=4, off=0.02):
    """A cols x rows grid over the mesh's front (+z) side, each light `off` in front of the first
    surface a ray along -z meets (window lights on a facade)."""
    V, F = mesh.vertices, mesh.faces
    lo, hi = V.min(axis=0), V.max(axis=0)
    xs = np.linspace(lo[0], hi[0], cols + 2)[1:-1]
    ys = np.linspace(lo[1], hi[1], rows + 2)[1:-1]
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    out = []
    for y in ys:
        for x in xs:
            o = np.array([x, y, hi[2] + 1.0])
            z = _first_hit_z(o, a, b, c)
            out.append([x, y, z + off])
    return np.array(out)


def _first_hit_z(o, a, b, c):
    """Largest z where the vertical line through o (x, y) crosses a triangle (Moller-Trumbore)."""
    d = np.array([0.0, 0.0, -1.0])
    e1, e2 = b - a, c - a
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = np.abs(det) > 1e-12
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = o - a
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ d) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return o[2] - t[hit].min()


def retriangulated(mesh):
    """Every triangle split into three at its centroid (the same surface, other triangles)."""
    V, F = mesh.vertices, mesh.faces
    c = V[F].mean(axis=1)
    k = len(V) + np.arange(len(F))
    faces = np.vstack([np.c_[F[:, 0], F[:, 1], k], np.c_[F[:, 1], F[:, 2], k],
                       np.c_[F[:, 2], F[:, 0], k]])  # fmt: skip
    return Mesh(np.vstack([V, c]), faces.astype(np.int32))


def doubled(mesh):
    return Mesh(mesh.vertices, np.vstack([mesh.faces, mesh.faces]))


MIRROR = np.diag([-1.0, 1.0, 1.0])
IDENTITY = np.eye(3)


def placed(mesh, scale=1.0, linear=IDENTITY, flip=False):
    """The mesh under x -> scale R linear x + SHIFT (faces turned round when flip)."""
    faces = mesh.faces[:, ::-1].copy() if flip else mesh.faces.copy()
    return Mesh(scale * mesh.vertices @ (R @ linear).T + SHIFT, faces)


def unplace(points, scale=1.0, linear=IDENTITY):
    return (points - SHIFT) @ np.linalg.inv(scale * R @ linear).T


# name: (make the copy, its scale, its linear part before R)
COPIES = {
    "rotated": (placed, 1.0, np.eye(3)),
    "retriangulated": (lambda m: placed(retriangulated(m)), 1.0, np.eye(3)),
    "doubled": (lambda m: placed(doubled(m)), 1.0, np.eye(3)),
    "scaled": (lambda m: placed(m, 1.7), 1.7, np.eye(3)),
    "mirrored, outward": (lambda m: placed(m, 0.6, MIRROR, flip=True), 0.6, MIRROR),
    "mirrored, inverted": (lambda m: placed(m, 1.0, MIRROR), 1.0, MIRROR),
}


def similarity(x, y):
    """Least-squares y ~ s Q x + t over corresponding rows (Umeyama; Q may be a reflection)."""
    mx, my = x.mean(axis=0), y.mean(axis=0)
    u, sigma, vt = np.linalg.svd((y - my).T @ (x - mx) / len(x))
    q = u @ vt
    s = sigma.sum() / ((x - mx) ** 2).sum(axis=1).mean()
    return s, q, my - s * q @ mx


def farthest_from(points, cloud):
    """The largest distance of a point to its nearest point of the cloud."""
    return max(np.linalg.norm(cloud - p, axis=1).min() for p in points)


def check_copies(example, positions, options=None, copies=COPIES):
    """Each copy gets every example light once, at T(light) for one similarity T that brings the
    example's surface onto the copy: the copy's own map (where the copy kept its vertex order,
    which tells a mirror image of the symmetric lantern from a turn that fits it as well), or
    that map after a symmetry of the example for the re-triangulated copy; radius x s, energy x
    s^2, the colour as it is."""
    lights = lights_of(positions)
    options = options or TransferOptions(reuse_copies=False)
    targets = [make(example) for make, _, _ in copies.values()]
    result = transfer([example], lights, targets, options)
    size = np.linalg.norm(np.ptp(example.vertices, axis=0))
    probe = example.vertices[:: max(1, len(example.vertices) // 500)]
    for t, (name, (_, scale, linear)) in enumerate(copies.items()):
        mine = result.target == t
        src = result.source_a[mine]
        assert sorted(src) == list(range(len(lights))), (example.name, name, sorted(src))
        got = result.lights.positions[mine]
        want = placed(Mesh(lights.positions[src], np.zeros((0, 3), np.int32)), scale, linear)
        # Only where the vertex order is lost (the re-triangulated copy) may another symmetry
        # stand in for the copy's own map: otherwise vertex i tells the mirror from a turn.
        if name == "retriangulated" and np.abs(got - want.vertices).max() > 1e-6 * size * scale:
            s, q, shift = similarity(lights.positions[src], got)
            residual = np.abs(got - (s * lights.positions[src] @ q.T + shift)).max()
            assert residual < 1e-6 * size * scale and abs(s - scale) < 1e-6, (name, residual, s)
            onto = farthest_from(s * probe @ q.T + shift, targets[t].vertices)
            assert onto < 1e-6 * size * scale, (example.name, name, onto)
        else:
            np.testing.assert_allclose(got, want.vertices, atol=1e-6 * size * scale,
                                       err_msg=f"{example.name} {name}")  # fmt: skip
        np.testing.assert_allclose(result.lights.radii[mine], scale * lights.radii[src])
        np.testing.assert_allclose(result.lights.energies[mine], scale**2 * lights.energies[src])
        np.testing.assert_array_equal(result.lights.colors[mine], lights.colors[src])
    return result


@pytest.mark.parametrize(
    "relative, pattern",
    [
        ("cgal/cactus.off", scattered),
        ("cgal/cactus.off", rings),
        ("kenney_graveyard_kit/obj/lanternSingle.obj", scattered),
        ("kenney_graveyard_kit/obj/lanternSingle.obj", chain),
        ("kenney_graveyard_kit/obj/fenceIron.obj", scattered),
        ("kenney_graveyard_kit/obj/fenceIron.obj", chain),
        ("kenney_graveyard_kit/obj/fenceIron.obj", top_string),
        ("kenney_city_builder/obj/building-small-a.obj", scattered),
    ],
)
def test_copies_of_real_meshes_get_exactly_the_examples_lights(shared_data, relative, pattern):
    example = read(shared_data, relative)
    check_copies(example, pattern(example))


def test_copies_of_a_princeton_model(princeton_data):
    example = read(princeton_data, "off/1.off")
    for pattern in (scattered, rings):
        check_copies(example, pattern(example))


def test_copies_are_exact_with_reuse_on_too(shared_data):
    example = read(shared_data, "cgal/cactus.off")
    result = check_copies(example, scattered(example), TransferOptions())
    assert result.report["solved_targets"] >= 2  # the re-triangulated copies are not congruent


def test_copies_of_a_lit_facade_lattice(shared_data):
    # A window lattice goes to synthesis; its copies are lit exactly too (before
    # surface_congruence: 18 of 20 on the rotated copy, the quilting re-deriving the pattern from
    # texel grids that differ with the copy's voxel lattice; 0.30 found on a mirrored cactus).
    example = read(shared_data, "kenney_city_builder/obj/building-small-a.obj")
    result = check_copies(example, wall_lattice(example))
    assert set(result.method) == {"synthesis"}


def test_a_scaled_copy_of_the_example_is_lit_like_a_scaled_copy_of_a_target(shared_data):
    # Issue 10 item 1's decision: one rule for both (before: the example's copy 2x the size got
    # about 2x the lights at the example's spacing, METHOD 6a, while a copy of a target reused
    # its lights scaled).
    example = read(shared_data, "kenney_graveyard_kit/obj/fenceIron.obj")
    lights = lights_of(top_string(example))
    first, second = placed(example, 2.0), placed(example, 2.0)
    second = Mesh(second.vertices * 1.5 - 7.0, second.faces)  # a copy of the first, scaled 1.5
    for reuse in (False, True):
        result = transfer([example], lights, [first, second], TransferOptions(reuse_copies=reuse))
        assert result.report["solved_targets"] == (1 if reuse else 2)
        a, b = (result.lights.positions[result.target == t] for t in (0, 1))
        assert len(a) == len(b) == len(lights)
        np.testing.assert_allclose(unplace(a, 2.0), lights.positions, atol=1e-6)
        np.testing.assert_allclose(b, 1.5 * a - 7.0, atol=1e-6)
        np.testing.assert_allclose(result.lights.radii[result.target == 1], 3.0 * lights.radii)


def stretched(mesh, factor=1.04):
    """The mesh stretched along x then placed: no similarity maps the example onto it."""
    return placed(Mesh(mesh.vertices * [factor, 1.0, 1.0], mesh.faces.copy()))


@pytest.mark.parametrize(
    "relative, pattern",
    [
        ("kenney_graveyard_kit/obj/fenceIron.obj", lambda m: top_string(m, n=8)),
        ("cgal/cactus.off", scattered),
    ],
)
def test_near_copies_stretched_4_percent_get_the_lights_stretched(shared_data, relative, pattern):
    # A sparse string along the fence (8 lights, about 9 spike spacings apart) on a copy 4 %
    # longer, turned: the MST got 7 lights, 2 of 8 in place, before its chord check (kDetour),
    # then 8, one of them 0.44 (1.2 quarter spacings) off; as a stretched copy, all 8 in place.
    example = read(shared_data, relative)
    lights = lights_of(pattern(example))
    result = transfer([example], lights, [stretched(example)], TransferOptions(reuse_copies=False))
    assert result.report["target_parts"][0]["method"] == "mst"
    want = lights.positions * [1.04, 1.0, 1.0]
    got = unplace(result.lights.positions)
    found, extra = found_extra(got, want, 0.25 * spacing(lights.positions))
    assert len(got) == len(lights) and found == 1.0 and extra == 0.0, (found, extra, len(got))


def joined(meshes):
    V, F, n = [], [], 0
    for m in meshes:
        V.append(m.vertices)
        F.append(m.faces + n)
        n += len(m.vertices)
    return Mesh(np.vstack(V), np.vstack(F).astype(np.int32))


@pytest.mark.parametrize("scales", [(1.0, 1.0, 1.0), (1.0, 1.5)], ids=["three", "two, one 1.5x"])
def test_several_copies_of_the_example_in_one_target_mesh_each_get_lights(shared_data, scales):
    # Issue 10 item 1: lamp posts joined into one mesh (Ctrl+J), lit from one post with the
    # defaults.  The whole target matches the one post poorly (1.54 three, 0.46 two), its parts
    # match the post's segments closely (0.04), so it is lit part by part: every copy gets
    # lights (before: three posts 21 lights, found 0.04).
    example = read(shared_data, "kenney_graveyard_kit/obj/lanternSingle.obj")
    lights = lights_of(scattered(example, n=8))
    w = np.ptp(example.vertices, axis=0)[0]
    offsets = [np.array([2.0 * i * w * max(scales), 0.0, 0.0]) for i in range(len(scales))]
    pairs = list(zip(scales, offsets, strict=True))
    target = joined([Mesh(example.vertices * s + o, example.faces.copy()) for s, o in pairs])
    result = transfer([example], lights, [target], TransferOptions(reuse_copies=False))
    got = result.lights.positions
    for s, o in pairs:
        lo, hi = example.vertices.min(axis=0) * s + o, example.vertices.max(axis=0) * s + o
        inside = np.all((got >= lo - 0.1 * s) & (got <= hi + 0.1 * s), axis=1)
        assert np.count_nonzero(inside) >= 4, (s, np.count_nonzero(inside))


def _post_copies(example, scales, welded):
    """Copies of the post side by side along x in one mesh, touching (welded by intake) or a
    width apart, and each copy's map."""
    w = np.ptp(example.vertices, axis=0)[0]
    lo = example.vertices[:, 0].min()
    parts, maps, x = [], [], 0.0
    for s in scales:
        shift = np.array([x - s * lo, 0.0, 0.0])
        parts.append(Mesh(s * example.vertices + shift, example.faces.copy()))
        maps.append((s, shift))
        x += s * w * (1.0 if welded else 2.0)
    return joined(parts), maps


@pytest.mark.parametrize(
    "scales, welded",
    [((1.0, 1.0), False), ((1.0, 1.0, 1.0), False), ((1.0, 1.0), True), ((1.0, 1.5), False)],
    ids=["two", "three", "two welded", "two, one 1.5x"],
)
def test_copies_joined_in_one_mesh_each_get_exactly_the_examples_lights(shared_data, scales,
                                                                         welded):
    # Issue 10 item 1: each copy of the example inside a target mesh is found
    # (find_contained_copies) and lit as the example (before: two posts found 0.42 with extra
    # 0.92, two welded 0.12, one 1.5x 0.58; three 0.67).
    example = read(shared_data, "kenney_graveyard_kit/obj/lanternSingle.obj")
    lights = lights_of(scattered(example, n=12))
    target, maps = _post_copies(example, scales, welded)
    result = transfer([example], lights, [target], TransferOptions(reuse_copies=False))
    want = np.vstack([s * lights.positions + shift for s, shift in maps])
    found, extra = found_extra(result.lights.positions, want, 1e-6)
    assert found == 1.0 and extra == 0.0, (found, extra)
    radii = np.concatenate([s * lights.radii for s, _ in maps])
    np.testing.assert_allclose(np.sort(result.lights.radii), np.sort(radii))


def test_a_copy_with_a_base_attached_is_lit_and_the_base_is_not(shared_data):
    # The slab under the post touches the copy: it is part of that object, which the example
    # shows without it (before: found 0.00, 16 lights, several on the slab).
    example = read(shared_data, "kenney_graveyard_kit/obj/lanternSingle.obj")
    lights = lights_of(scattered(example, n=12))
    lo, hi = example.vertices.min(axis=0), example.vertices.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.8 * (hi - lo)
    slab = Mesh(*shapes.box([mid[0] - half[0], lo[1] - 0.5, mid[2] - half[2]],
                            [mid[0] + half[0], lo[1], mid[2] + half[2]]))  # fmt: skip
    result = transfer([example], lights, [joined([example, slab])],
                      TransferOptions(reuse_copies=False))  # fmt: skip
    found, extra = found_extra(result.lights.positions, lights.positions, 1e-6)
    assert found == 1.0 and extra == 0.0, (found, extra)
    rows = result.report["target_parts"]
    assert any("attached to a copy" in (r["skipped"] or "") for r in rows), rows


def _fairy_lights(mesh, n=16, seed=7):
    """n lights spread through the bounding box shrunk by 10 % (farthest of 4,000 seeded points:
    the hidden sweep's `scatter_3d`)."""
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    p = 0.5 * (lo + hi) + 0.45 * (hi - lo) * (2 * np.random.default_rng(seed).random((4000, 3)) - 1)
    keep = [0]
    d = np.linalg.norm(p - p[0], axis=1)
    while len(keep) < n:
        keep.append(int(np.argmax(d)))
        d = np.minimum(d, np.linalg.norm(p - p[keep[-1]], axis=1))
    return p[keep]


def test_a_copy_with_a_sign_on_an_arm_is_lit_and_the_sign_is_not(shared_data):
    # A shop sign: an arm from inside the copy's side (touching it) and a board on the arm's end
    # (touching only the arm, not joined to it).  The board is attached through the arm, so it
    # stays unlit like the arm.  Before: the board was matched to the obelisk and got 2 of the
    # MST's lights (18 for 16, extra 0.12).
    example = read(shared_data, "kenney_graveyard_kit/obj/pillarObelisk.obj")
    lights = lights_of(_fairy_lights(example))
    V, F = example.vertices, example.faces
    lo, hi = V.min(axis=0), V.max(axis=0)
    size = hi - lo
    p = shapes.surface_samples(V, F, n=20000, seed=17)
    band = p[np.abs(p[:, 1] - (lo[1] + 0.6 * size[1])) <= 0.03 * size[1]]
    x, y, z = band[np.argmax(band[:, 0])]  # the obelisk's side at 60 % of its height
    t = 0.02 * size.max()
    arm = Mesh(*shapes.box([x - 2 * t, y, z - t], [hi[0] + 0.2 * size[0], y + t, z + t]))
    board = Mesh(*shapes.box([hi[0] + 0.05 * size[0], y - 0.15 * size[1], z - 0.5 * t],
                             [hi[0] + 0.25 * size[0], y, z + 0.5 * t]))  # fmt: skip
    result = transfer([example], lights, [joined([example, arm, board])],
                      TransferOptions(reuse_copies=False))  # fmt: skip
    found, extra = found_extra(result.lights.positions, lights.positions, 1e-4 * size.max())
    assert found == 1.0 and extra == 0.0, (found, extra, len(result.lights.positions))
    skipped = [r["skipped"] or "" for r in result.report["target_parts"]]
    assert sum("attached to a copy" in s for s in skipped) == 2, skipped


def _lattice_where_hit(mesh, cols=6, rows=4, off=0.02):
    """wall_lattice's grid, keeping the rays that meet the mesh."""
    V, F = mesh.vertices, mesh.faces
    lo, hi = V.min(axis=0), V.max(axis=0)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    out = []
    for y in np.linspace(lo[1], hi[1], rows + 2)[1:-1]:
        for x in np.linspace(lo[0], hi[0], cols + 2)[1:-1]:
            try:
                out.append([x, y, _first_hit_z(np.array([x, y, hi[2] + 1.0]), a, b, c) + off])
            except ValueError:  # the ray meets nothing
                continue
    return np.array(out)


@pytest.mark.parametrize("damage", ["jittered", "faces missing"])
def test_near_copies_jittered_or_with_faces_missing_get_the_examples_lights(shared_data, damage):
    # near_congruence: a copy whose vertices moved by up to 0.2 % of its diagonal, or with 5 % of
    # its faces gone, gets the example's lights mapped by the similarity that fits it (before:
    # the Kenney crypt's window lattice found 0.06 jittered, 0.00 with faces missing).
    example = read(shared_data, "kenney_graveyard_kit/obj/crypt.obj")
    lights = lights_of(_lattice_where_hit(example))
    rng = np.random.default_rng(11)
    V, F = example.vertices, example.faces
    if damage == "jittered":
        key = np.round(V / np.linalg.norm(np.ptp(V, axis=0)), 6)
        _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
        size = np.linalg.norm(np.ptp(V, axis=0))
        V = V[first] + 0.002 * size * (2 * rng.random((len(first), 3)) - 1)
        F = inverse.reshape(-1)[F]
    else:
        F = F[rng.random(len(F)) >= 0.05]
    # Moved, not turned: a turned crypt with faces missing is not found yet (README, Known
    # limits); the jittered one is turned too.
    turned = damage == "jittered"
    target = placed(Mesh(V, F.astype(np.int32))) if turned else Mesh(V + SHIFT, F.astype(np.int32))
    result = transfer([example], lights, [target], TransferOptions(reuse_copies=False))
    got = unplace(result.lights.positions) if turned else result.lights.positions - SHIFT
    found, extra = found_extra(got, lights.positions, 0.25 * spacing(lights.positions))
    assert found == 1.0 and extra == 0.0, (found, extra, len(got))


def subdivided(mesh):
    """Every triangle split into four at its edge midpoints (the same surface, the same edges
    halved; intake's weld renumbers the vertices, so vertex i no longer tells the map)."""
    V, F = mesh.vertices, mesh.faces
    edges = np.sort(np.r_[F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    mid = len(V) + inverse.reshape(3, -1).T
    a, b, c, ab, bc, ca = F[:, 0], F[:, 1], F[:, 2], mid[:, 0], mid[:, 1], mid[:, 2]
    faces = np.r_[np.c_[a, ab, ca], np.c_[ab, b, bc], np.c_[ca, bc, c], np.c_[ab, bc, ca]]
    V = np.r_[V, 0.5 * (V[unique[:, 0]] + V[unique[:, 1]])]
    return Mesh(V, faces.astype(np.int32))


@pytest.mark.parametrize(
    "relative, pattern",
    [("kenney_castle_kit/obj/gate.obj", "lattice"),
     ("kenney_city_builder/obj/road-straight-lightposts.obj", "lamps")],
)  # fmt: skip
def test_a_subdivided_copy_of_a_symmetric_part_gets_its_own_lights(shared_data, relative, pattern):
    # surface_congruence: of a symmetric part's images that fit a re-meshed copy alike (the gate's
    # mirror and half turn, the road's half turn), the one that keeps the example's edges on the
    # copy's edges.  Before: every light on the symmetric image (found 0, extra 1 both).
    example = read(shared_data, relative)
    want = _lattice_where_hit(example) if pattern == "lattice" else _lamps_off_the_surface(example)
    result = transfer([example], lights_of(want), [placed(subdivided(example))],
                      TransferOptions(reuse_copies=False))  # fmt: skip
    found, extra = found_extra(unplace(result.lights.positions), want, 0.25 * spacing(want))
    assert found == 1.0 and extra == 0.0, (found, extra, len(result.lights.positions))


@pytest.mark.parametrize("pattern", ["lattice", "lamps"])
def test_a_copy_open_underneath_gets_the_examples_lights(shared_data, pattern):
    # near_congruence: the Kenney castle wall with its downward faces gone (14 % of its area) has
    # moments 0.07 off the example's (its nearly tied axes turned), so its map comes from the
    # triangles the two share.  Before: the MST's lights (found 0 with either pattern).
    example = read(shared_data, "kenney_castle_kit/obj/wall.obj")
    want = _lattice_where_hit(example) if pattern == "lattice" else _lamps_off_the_surface(example)
    V, F = example.vertices, example.faces
    normal = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    down = normal[:, 1] < -0.9 * np.linalg.norm(normal, axis=1)
    result = transfer([example], lights_of(want), [Mesh(V + SHIFT, F[~down].copy())],
                      TransferOptions(reuse_copies=False))  # fmt: skip
    found, extra = found_extra(result.lights.positions - SHIFT, want, 0.25 * spacing(want))
    assert found == 1.0 and extra == 0.0, (found, extra, len(result.lights.positions))


def test_a_princeton_model_open_underneath_is_lit_as_a_copy(princeton_data):
    # The Princeton model 142 (flat, 19,600 small triangles) without the faces looking down,
    # 37 % of its area: under near_congruence's overlap share, but every place a light of the
    # cable hung over it is at keeps its surface (partial copy, lit_places).  Before: found 0.4,
    # extra 0.6 (the MST's lights).
    example = read(princeton_data, "off/142.off")
    V, F = example.vertices, example.faces
    lo, hi = V.min(axis=0), V.max(axis=0)
    t = np.linspace(0.0, 1.0, 10)
    length = hi[0] - lo[0]
    cable = np.c_[lo[0] + t * length, hi[1] + 0.02 * length - 0.32 * length * t * (1 - t),
                  np.full(10, np.median(V[:, 2]))]  # fmt: skip
    normal = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    down = normal[:, 1] <= -0.9 * np.linalg.norm(normal, axis=1)
    result = transfer([example], lights_of(cable), [placed(Mesh(V, F[~down].copy()))],
                      TransferOptions(reuse_copies=False))  # fmt: skip
    found, extra = found_extra(unplace(result.lights.positions), cable, 0.25 * spacing(cable))
    assert found == 1.0 and extra == 0.0, (found, extra, len(result.lights.positions))


def _lamps_off_the_surface(mesh, n=12, seed=5):
    """n lamps spread over the surface (farthest of 3,000 seeded samples), 1 % of the diagonal off
    it along the face normal (the hidden sweep's `scattered`)."""
    V, F = mesh.vertices, mesh.faces
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    cross = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    rng = np.random.default_rng(seed)
    f = np.minimum(np.searchsorted(np.cumsum(area) / area.sum(), rng.random(3000)), len(F) - 1)
    r1, r2 = np.sqrt(rng.random(3000))[:, None], rng.random(3000)[:, None]
    p = (1 - r1) * a[f] + r1 * (1 - r2) * b[f] + r1 * r2 * c[f]
    normal = cross[f] / (np.linalg.norm(cross[f], axis=1, keepdims=True) + 1e-300)
    keep = [0]
    d = np.linalg.norm(p - p[0], axis=1)
    while len(keep) < n:
        keep.append(int(np.argmax(d)))
        d = np.minimum(d, np.linalg.norm(p - p[keep[-1]], axis=1))
    return p[keep] + 0.01 * np.linalg.norm(np.ptp(V, axis=0)) * normal[keep]


@pytest.mark.parametrize(
    "linear",
    [np.diag([1.3, 1.0, 1.0]), np.diag([1.15, 1.0, 0.9]), np.diag([-1.3, 1.0, 1.0])],
    ids=["1.3x long", "1.15x long, 0.9x wide", "1.3x long, mirrored"],
)
def test_a_stretched_copy_gets_the_lights_where_the_stretch_puts_them(native, shared_data, linear):
    # CGAL's elephant (one part) under an affine map with its own triangles (turned and moved
    # too; mirrored with the winding turned outward), 12 lamps 1 % of the diagonal off it laid
    # by the MST one per example lamp: each at the stretch's image of its foot, its offset from
    # the surface kept in world units (METHOD 7), colour, energy and radius its example lamp's.
    # Before (the MST alone): 2, 1 and 0 of the 12 within a tenth of the spacing.
    relative = "cgal/elephant.off"
    example = read(shared_data, relative)
    lights = lights_of(_lamps_off_the_surface(example))
    flip = np.linalg.det(linear) < 0
    target = placed(Mesh(example.vertices @ linear.T, example.faces.copy()), flip=flip)
    result = transfer([example], lights, [target], TransferOptions(reuse_copies=False))
    assert result.report["target_parts"][0]["method"] == "mst"
    assert len(result.lights) == len(lights)
    want = lights.positions @ linear.T
    got = unplace(result.lights.positions)
    found, extra = found_extra(got, want, 0.1 * spacing(lights.positions))
    assert found == 1.0 and extra == 0.0, (found, extra)
    offsets = native.signed_surface_offsets(example.vertices, example.faces, lights.positions)
    mapped = native.signed_surface_offsets(target.vertices, target.faces, result.lights.positions)
    # The offset is laid along the lamp's direction carried as a normal: its distance to the
    # surface is within 2 % of the example's (one lamp, where the stretched surface bends nearer,
    # 0.8 % under); the stretch itself would have made it up to 1.3x.
    np.testing.assert_allclose(mapped, offsets[result.source_a], rtol=0.02, atol=1e-9)
    np.testing.assert_array_equal(result.source_a, result.source_b)
    np.testing.assert_allclose(result.lights.radii, lights.radii[result.source_a])
    np.testing.assert_allclose(result.lights.energies, lights.energies[result.source_a])
