"""Example / target pairs the tests do not use (bench_quality.py --hidden): real kit meshes from
the research data folder (Kenney castle, graveyard and city-builder kits, CGAL samples, Princeton
models, read in place and never copied), lit with scattered, cable, lattice, row and 3-D scatter
lights, and targets made from them: moved, scaled, re-meshed (subdivided, diagonals flipped,
decimated), mirrored, stretched, jittered, with a base or a sign attached, with faces missing,
two or three copies joined in one mesh (apart and welded, one scaled) and another member of the
kit family.

Each case is (name, example Mesh, example light positions, target Mesh, expected positions or
None).  The expected lights are the example's carried by the similarity that made the target (for
a jittered or extended one the example's own).  A target stretched 1.3x along one axis and a
family member have no expected positions: only the density and spacing ratios are scored, since a
stretched copy keeps the example's spacing in world units (METHOD 6a, the paper's Fig. 8
invariance; issue 10 item 1 asks the example's exact lights of moved, turned, uniformly scaled and
re-meshed copies only).  The MST keeps a stretched copy's lights where the stretch puts their feet
when its own rounding keeps one light per example light (pair_placement.cpp).
"""

import os
import pathlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = pathlib.Path(os.environ.get("LIGHT_TRANSFER_DATA") or ROOT.parent / "shared" / "data")


def _api():
    from light_transfer import api, meshes

    return api, meshes


def read(relative):
    a, meshes = _api()
    V, F, _ = meshes.read_mesh(DATA / relative)
    return a.Mesh(np.asarray(V, float), np.asarray(F, np.int32), relative)


def mesh(V, F, name=""):
    a, _ = _api()
    return a.Mesh(np.asarray(V, float), np.asarray(F, np.int32), name)


def diagonal(m):
    return float(np.linalg.norm(np.ptp(m.vertices, axis=0)))


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


R = rotation([0.3, 1.0, -0.2], 1.1)
T = np.array([-12.0, 3.0, 7.5])


# ---------------------------------------------------------------- light patterns


def _samples(m, n, seed):
    """n area-weighted surface samples with their face normals."""
    V, F = m.vertices, m.faces
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    cross = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    rng = np.random.default_rng(seed)
    f = np.minimum(np.searchsorted(np.cumsum(area) / area.sum(), rng.random(n)), len(F) - 1)
    r1, r2 = np.sqrt(rng.random(n))[:, None], rng.random(n)[:, None]
    p = (1 - r1) * a[f] + r1 * (1 - r2) * b[f] + r1 * r2 * c[f]
    nrm = cross[f] / (np.linalg.norm(cross[f], axis=1, keepdims=True) + 1e-300)
    return p, nrm


def _farthest(points, n):
    keep = [0]
    d = np.linalg.norm(points - points[0], axis=1)
    while len(keep) < min(n, len(points)):
        keep.append(int(np.argmax(d)))
        d = np.minimum(d, np.linalg.norm(points - points[keep[-1]], axis=1))
    return points[keep]


def scattered(m, n=12, seed=5):
    """n lights spread over the surface (farthest points of 3000 samples), 1 % of the diagonal
    off it along the face normal: hand-placed lamps."""
    p, nrm = _samples(m, 3000, seed)
    keep = _farthest(np.c_[p, np.arange(len(p))], n)[:, 3].astype(int)
    return p[keep] + 0.01 * diagonal(m) * nrm[keep]


def cable(m, n=10):
    """A cable of n lights hung between the two top ends of the longest horizontal side (y up),
    sagging by 8 % of its length, in the middle of the depth."""
    V = m.vertices
    lo, hi = V.min(axis=0), V.max(axis=0)
    axis = 0 if hi[0] - lo[0] >= hi[2] - lo[2] else 2
    t = np.linspace(0.0, 1.0, n)
    out = np.zeros((n, 3))
    out[:, axis] = lo[axis] + t * (hi[axis] - lo[axis])
    out[:, 2 - axis] = np.median(V[:, 2 - axis])
    length = hi[axis] - lo[axis]
    out[:, 1] = hi[1] + 0.02 * length - 0.32 * length * t * (1 - t)
    return out


def _front(m, xs, ys, off=0.02):
    """Points `off` in front of the first surface a ray along -z meets at each (x, y)."""
    from test_copies import _first_hit_z

    V, F = m.vertices, m.faces
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    top = V[:, 2].max() + 1.0
    out = []
    for y in ys:
        for x in xs:
            try:
                z = _first_hit_z(np.array([x, y, top]), a, b, c)
            except ValueError:  # no face under the ray
                continue
            out.append([x, y, z + off])
    return np.array(out)


def lattice(m, cols=6, rows=4):
    """A cols x rows window grid on the front (+z) side."""
    lo, hi = m.vertices.min(axis=0), m.vertices.max(axis=0)
    xs = np.linspace(lo[0], hi[0], cols + 2)[1:-1]
    ys = np.linspace(lo[1], hi[1], rows + 2)[1:-1]
    return _front(m, xs, ys)


def rows(m, gap=2.75, cols=8):
    """Two rows of cols lights on the front, `gap` column spacings apart (issue 10 item 4)."""
    lo, hi = m.vertices.min(axis=0), m.vertices.max(axis=0)
    w, h = hi[0] - lo[0], hi[1] - lo[1]
    s = min(w / (cols + 1), 0.8 * h / gap)
    xs = 0.5 * (lo[0] + hi[0]) + s * (np.arange(cols) - 0.5 * (cols - 1))
    yc = 0.5 * (lo[1] + hi[1])
    return _front(m, xs, [yc - 0.5 * gap * s, yc + 0.5 * gap * s])


def grid_2xn(m):
    return rows(m, gap=1.0, cols=10)


def scatter_3d(m, n=16, seed=7):
    """n lights spread through the bounding box (fairy lights in a tree): farthest points of
    random points in the box shrunk by 10 %."""
    lo, hi = m.vertices.min(axis=0), m.vertices.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.45 * (hi - lo)
    rng = np.random.default_rng(seed)
    return _farthest(mid + half * (2 * rng.random((4000, 3)) - 1), n)


# ---------------------------------------------------------------- target makers


def weld(m, digits=6):
    """Vertices at one position (to `digits` decimals of the diagonal) merged."""
    key = np.round(m.vertices / max(diagonal(m), 1e-12), digits)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    F = inverse.reshape(-1)[m.faces]
    ok = (F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 2] != F[:, 0])
    return mesh(m.vertices[first], F[ok], m.name)


def join(parts, welded=False):
    V, F, n = [], [], 0
    for p in parts:
        V.append(p.vertices)
        F.append(p.faces + n)
        n += len(p.vertices)
    out = mesh(np.vstack(V), np.vstack(F))
    return weld(out) if welded else out


def moved(m, M=R, t=T):
    faces = m.faces[:, ::-1].copy() if np.linalg.det(M) < 0 else m.faces.copy()
    return mesh(m.vertices @ M.T + t, faces)


def subdivided(m):
    """Every triangle split into four at its edge midpoints (the same surface)."""
    V, F = m.vertices, m.faces
    edges = np.sort(np.r_[F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], axis=1)
    uniq, inv = np.unique(edges, axis=0, return_inverse=True)
    mid = len(V) + inv.reshape(3, -1).T  # per face: mids of (01, 12, 20)
    a, b, c = F[:, 0], F[:, 1], F[:, 2]
    ab, bc, ca = mid[:, 0], mid[:, 1], mid[:, 2]
    faces = np.r_[np.c_[a, ab, ca], np.c_[ab, b, bc], np.c_[ca, bc, c], np.c_[ab, bc, ca]]
    return mesh(np.r_[V, 0.5 * (V[uniq[:, 0]] + V[uniq[:, 1]])], faces)


def flipped(m):
    """The same surface triangulated differently: the diagonal of every pair of coplanar
    triangles forming a convex quad is flipped (each triangle in at most one flip)."""
    w = weld(m)
    V, F = w.vertices, w.faces.copy()
    normal = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    unit = normal / (np.linalg.norm(normal, axis=1, keepdims=True) + 1e-300)
    owner = {}
    for f in range(len(F)):
        for k in range(3):
            owner.setdefault((F[f, k], F[f, (k + 1) % 3]), f)
    done = np.zeros(len(F), bool)
    for f in range(len(F)):
        if done[f]:
            continue
        for k in range(3):
            a, b, c = F[f, k], F[f, (k + 1) % 3], F[f, (k + 2) % 3]
            g = owner.get((b, a))
            if g is None or g == f or done[g] or unit[f] @ unit[g] < 1 - 1e-9:
                continue
            d = next(v for v in F[g] if v not in (a, b))
            t1, t2 = np.array([a, d, c]), np.array([d, b, c])
            n1 = np.cross(V[t1[1]] - V[t1[0]], V[t1[2]] - V[t1[0]])
            n2 = np.cross(V[t2[1]] - V[t2[0]], V[t2[2]] - V[t2[0]])
            if n1 @ unit[f] <= 1e-12 * (normal[f] @ unit[f]) or n2 @ unit[f] <= 1e-12 * (
                normal[f] @ unit[f]
            ):
                continue  # not convex
            F[f], F[g] = t1, t2
            done[f] = done[g] = True
            break
    return mesh(V, F)


def decimated(m, cells=60):
    """Vertex clustering on a grid of `cells` along the longest side (a coarser surface)."""
    V = m.vertices
    h = np.ptp(V, axis=0).max() / cells
    key = np.floor((V - V.min(axis=0)) / h).astype(np.int64)
    _, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    counts = np.bincount(inv)
    centre = np.zeros((counts.size, 3))
    np.add.at(centre, inv, V)
    centre /= counts[:, None]
    F = inv[m.faces]
    ok = (F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 2] != F[:, 0])
    F = F[ok]
    F = F[np.unique(np.sort(F, axis=1), axis=0, return_index=True)[1]]
    return mesh(centre, F)


def jittered(m, amount=0.002, seed=11):
    """Every vertex (welded) moved by up to `amount` x the diagonal in each coordinate."""
    w = weld(m)
    rng = np.random.default_rng(seed)
    return mesh(w.vertices + amount * diagonal(m) * (2 * rng.random(w.vertices.shape) - 1),
                w.faces)  # fmt: skip


def _box(lo, hi):
    import shapes

    return mesh(*shapes.box(lo, hi))


def with_base(m):
    """A slab under the mesh (y up), 1.6 x its footprint, 6 % of its height thick."""
    lo, hi = m.vertices.min(axis=0), m.vertices.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.8 * (hi - lo)
    t = 0.06 * (hi[1] - lo[1])
    base = _box([mid[0] - half[0], lo[1] - t, mid[2] - half[2]],
                [mid[0] + half[0], lo[1], mid[2] + half[2]])
    return join([m, base])


def with_sign(m):
    """A board beside the mesh on an arm from where the mesh is at 60 % of its height (y up),
    reaching 20 % past its side (a shop sign)."""
    lo, hi = m.vertices.min(axis=0), m.vertices.max(axis=0)
    size = hi - lo
    y = lo[1] + 0.6 * size[1]
    p, _ = _samples(m, 20000, 17)
    band = p[np.abs(p[:, 1] - y) <= 0.03 * size[1]]
    at = band[np.argmax(band[:, 0])] if len(band) else p[np.argmin(np.abs(p[:, 1] - y))]
    y, z0 = at[1], at[2]
    t = 0.02 * size.max()
    x0 = at[0] - 2 * t  # the arm starts inside the mesh's side
    arm = _box([x0, y, z0 - t], [hi[0] + 0.2 * size[0], y + t, z0 + t])
    board = _box([hi[0] + 0.05 * size[0], y - 0.15 * size[1], z0 - 0.5 * t],
                 [hi[0] + 0.25 * size[0], y, z0 + 0.5 * t])
    return join([m, arm, board])  # fmt: skip


def open_bottom(m):
    """The faces looking down (y) removed: a mesh open underneath."""
    V, F = m.vertices, m.faces
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-300
    return mesh(V, F[n[:, 1] > -0.9])


def holes(m, share=0.05, seed=13):
    """A seeded `share` of the faces removed."""
    rng = np.random.default_rng(seed)
    return mesh(m.vertices, m.faces[rng.random(len(m.faces)) >= share])


def copies_apart(m, p, count, scales=None, welded=False):
    """`count` copies side by side along x in one mesh (touching when welded, else a width
    apart), and the lights of each."""
    scales = scales or [1.0] * count
    w = np.ptp(m.vertices, axis=0)[0]
    lo = m.vertices[:, 0].min()
    parts, lights, x = [], [], 0.0
    for s in scales:
        shift = np.array([x - s * lo, 0.0, 0.0])
        parts.append(mesh(s * m.vertices + shift, m.faces))
        lights.append(s * p + shift)
        x += s * w * (1.0 if welded else 2.0)
    lights = np.vstack(lights)
    if welded:  # a light where two copies meet is one light (METHOD 7 merges them): a cable's ends
        d = np.linalg.norm(lights[:, None] - lights[None], axis=2)
        close = np.triu(d <= 1e-9 * diagonal(m), 1)
        lights = lights[~close.any(axis=0)]
    return join(parts, welded), lights


# ---------------------------------------------------------------- the pairs

STRETCH = np.diag([1.3, 1.0, 1.0])
MIRROR = np.diag([-1.0, 1.0, 1.0])


def variants(m, p, dense=False):
    """(name, target, expected) for one example mesh m and its lights p."""
    out = [
        ("moved", moved(m), p @ R.T + T),
        ("scaled 0.6, turned", moved(m, 0.6 * R), 0.6 * p @ R.T + T),
        *([] if dense else [("subdivided", moved(subdivided(m)), p @ R.T + T)]),
        ("diagonals flipped", moved(flipped(m)), p @ R.T + T),
        ("mirrored", moved(m, R @ MIRROR), p @ (R @ MIRROR).T + T),
        ("stretched 1.3x", mesh(m.vertices @ STRETCH, m.faces), None),
        ("jittered", jittered(m), p),
        ("with a base", with_base(m), p),
        ("with a sign", with_sign(m), p),
        ("open underneath", open_bottom(m), p),
        ("5 % faces missing", holes(m), p),
        ("2 copies apart", *copies_apart(m, p, 2)),
        ("3 copies apart", *copies_apart(m, p, 3)),
        ("2 copies welded", *copies_apart(m, p, 2, welded=True)),
        ("2 copies, one 1.5x", *copies_apart(m, p, 2, [1.0, 1.5])),
    ]  # fmt: skip
    if dense:
        out.append(("decimated", decimated(m), p))
    return out


# (example file, light pattern, dense mesh, family members)
EXAMPLES = [
    ("kenney_graveyard_kit/obj/lanternSingle.obj", scattered, False, ["lanternDouble.obj"]),
    ("kenney_graveyard_kit/obj/lanternSingle.obj", cable, False, []),
    ("kenney_graveyard_kit/obj/fenceIron.obj", cable, False,
     ["fenceIronBorder.obj", "fenceIronBorderPillar.obj"]),
    ("kenney_graveyard_kit/obj/crypt.obj", lattice, False, []),
    ("kenney_graveyard_kit/obj/pillarObelisk.obj", scatter_3d, False, ["pillarSquare.obj"]),
    ("kenney_graveyard_kit/obj/gravestoneCross.obj", scattered, False,
     ["gravestoneCrossLarge.obj"]),
    ("kenney_castle_kit/obj/towerSquare.obj", scattered, False,
     ["towerSquareMid.obj", "towerSquareMidWindows.obj"]),
    ("kenney_castle_kit/obj/wall.obj", rows, False, ["wallHalf.obj", "wallNarrow.obj"]),
    ("kenney_castle_kit/obj/wall.obj", grid_2xn, False, []),
    ("kenney_castle_kit/obj/gate.obj", lattice, False, ["wallNarrowGate.obj"]),
    ("kenney_city_builder/obj/building-small-b.obj", lattice, False,
     ["building-small-c.obj", "building-small-d.obj"]),
    ("kenney_city_builder/obj/road-straight-lightposts.obj", scattered, False, []),
    ("cgal/elephant.off", scattered, True, []),
    ("cgal/camel.off", scatter_3d, True, []),
    ("cgal/u_arch.off", cable, False, []),
    ("princeton_segbench/off/101.off", scattered, True, []),
    ("princeton_segbench/off/142.off", cable, True, []),
]  # fmt: skip


def cases(only=None):
    """Every hidden pair (filtered by a substring of the name when `only`)."""
    out = []
    for relative, pattern, dense, family in EXAMPLES:
        path = DATA / relative
        if not path.exists():
            continue
        m = read(relative)
        p = pattern(m)
        stem = f"{pathlib.Path(relative).stem} ({pattern.__name__})"
        pairs = variants(m, p, dense)
        folder = pathlib.Path(relative).parent
        pairs += [(f"family {f}", read(str(folder / f)), None) for f in family]
        for name, target, expected in pairs:
            label = f"{stem}: {name}"
            if only and not any(o in label for o in only):
                continue
            out.append((label, m, p, target, expected))
    return out
