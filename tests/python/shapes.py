"""Generated shapes, light sets and measures shared by the Python tests (plain numpy)."""

import numpy as np

# Outward triangles of the box whose vertex i has coordinate a at hi when bit a of i is set.
_BOX_FACES = np.array(
    [
        [0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
        [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5],
    ],
    dtype=np.int32,
)  # fmt: skip


def box(lo, hi):
    """A closed axis-aligned box [lo, hi]: (V (8, 3) float64, F (12, 3) int32), outward."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    V = np.array([[(hi if i & (1 << a) else lo)[a] for a in range(3)] for i in range(8)])
    return V, _BOX_FACES.copy()


def cylinder(r, height, n=64):
    """Closed outward round tower: n facets of radius r around +Z, from z = 0 to height."""
    a = np.linspace(-np.pi, np.pi, n, endpoint=False) + np.pi / n
    ring = np.c_[r * np.cos(a), r * np.sin(a)]
    V = np.r_[np.c_[ring, np.zeros(n)], np.c_[ring, np.full(n, height)],
              [[0, 0, 0], [0, 0, height]]]  # fmt: skip
    F = []
    for i in range(n):
        j = (i + 1) % n
        F += [[i, j, n + j], [i, n + j, n + i], [2 * n, j, i], [2 * n + 1, n + i, n + j]]
    return V, np.array(F, np.int32)


def merge(parts):
    """Several (V, F) meshes as one."""
    Vs, Fs, n = [], [], 0
    for V, F in parts:
        Vs.append(V)
        Fs.append(F + n)
        n += len(V)
    return np.vstack(Vs), np.vstack(Fs).astype(np.int32)


def rotation(axis, angle):
    """Rotation matrix by `angle` radians about `axis` (Rodrigues)."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def light_set(positions):
    """Lights at `positions` whose colour, energy and radius vary along the list (so that
    inheritance and interpolation are visible), as the bindings take them."""
    k = len(positions)
    t = np.linspace(0.0, 1.0, k)
    return {
        "positions": positions,
        "colors": np.stack([1 - t, np.full(k, 0.5), t], axis=1),
        "energies": 10 + 90 * t,
        "radii": 0.05 + 0.1 * t,
    }


def window_lights(w=15.0, d=9.0, h=30.0, spacing=3.0, offset=0.1):
    """A grid of window lights `offset` off the four walls of box((0, 0, 0), (w, d, h)), half a
    spacing from every edge."""
    out = []
    floors = int(np.floor(h / spacing + 1e-9))

    def wall(length, at):
        for f in range(floors):
            for c in range(int(np.floor(length / spacing + 1e-9))):
                out.append(at((c + 0.5) * spacing, (f + 0.5) * spacing))

    wall(w, lambda a, z: (a, -offset, z))
    wall(d, lambda a, z: (w + offset, a, z))
    wall(w, lambda a, z: (w - a, d + offset, z))
    wall(d, lambda a, z: (-offset, d - a, z))
    return np.array(out)


def found_extra(got, expected, radius):
    """Share of expected lights with an output light within radius (one-to-one, greedy by
    distance), and the unmatched outputs as a share of the expected count."""
    if len(got) == 0:
        return 0.0, 0.0
    dist = np.linalg.norm(expected[:, None, :] - got[None, :, :], axis=2)
    pairs = sorted(zip(*np.nonzero(dist <= radius), strict=True), key=lambda p: dist[p])
    used_a, used_b = set(), set()
    for a, b in pairs:
        if a not in used_a and b not in used_b:
            used_a.add(a)
            used_b.add(b)
    n = len(used_a)
    return n / len(expected), (len(got) - n) / len(expected)


def surface_samples(V, F, n=20000, seed=0):
    """Area-weighted seeded samples of the triangles (barycentric per face), as the pipeline's
    frames use: a rigidly moved copy with the same faces gets the moved samples."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    rng = np.random.default_rng(seed)
    face = np.searchsorted(np.cumsum(area) / area.sum(), rng.random(n))
    r1, r2 = np.sqrt(rng.random(n))[:, None], rng.random(n)[:, None]
    f = np.minimum(face, len(F) - 1)
    return (1 - r1) * a[f] + r1 * (1 - r2) * b[f] + r1 * r2 * c[f]


def obj_text(V, F):
    """An OBJ file's text for the triangles (V (n, 3), F (m, 3)), coordinates written exactly."""
    return ("".join(f"v {float(x)!r} {float(y)!r} {float(z)!r}\n" for x, y, z in V)
            + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F))
