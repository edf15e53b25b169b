"""Generated buildings and lighting rules for the facade tests and benchmarks (plain numpy).

Buildings are closed outward triangle soups, z up, in metres: rectilinear blocks of any height
per cell (towers, low wide blocks, L, U, T, courtyards, setbacks, plinths), prisms on any convex
footprint (hexagon, octagon, chamfered rectangle), rectangles with gable, hipped or shed roofs,
balconies, a round tower joined to a box.  A lighting rule (``light_building``) lights any of
them the same way, so a rule applied to the example and to a target gives the example's lights
and the lights a target is expected to get.  ``region_of`` names the region each light stands
off (wall by world facing and floor band, roof, underside) and ``score_regions`` scores a
transfer region by region: found, extra, density and spacing against the expected lights.
"""

import dataclasses

import numpy as np
from shapes import box, cylinder, merge


def _outward(V, F, centre):
    """Faces turned so that their normal points away from `centre` (convex pieces only)."""
    F = np.asarray(F, np.int32).copy()
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), (a + b + c) / 3 - centre) < 0
    F[flip] = F[flip][:, [0, 2, 1]]
    return F


def _quad(V, F, p):
    o = len(V)
    V += [np.asarray(q, float) for q in p]
    F += [[o, o + 1, o + 2], [o, o + 2, o + 3]]


def blocks(xs, ys, heights, z0=0.0):
    """Rectilinear blocks: cell (i, j) spans [xs[i], xs[i+1]] x [ys[j], ys[j+1]] and rises from
    z0 to z0 + heights[j][i] (0 = empty).  Only faces between a cell and air or a lower cell, so
    an L, a U, a courtyard or a setback is one closed surface (with T-junctions)."""
    xs, ys, H = np.asarray(xs, float), np.asarray(ys, float), np.asarray(heights, float)
    ny, nx = H.shape
    V, F = [], []

    def h(i, j):
        return H[j, i] if 0 <= i < nx and 0 <= j < ny else 0.0

    for j in range(ny):
        for i in range(nx):
            top = H[j, i]
            if top <= 0:
                continue
            x0, x1, y0, y1 = xs[i], xs[i + 1], ys[j], ys[j + 1]
            zt = z0 + top
            _quad(V, F, [(x0, y0, zt), (x1, y0, zt), (x1, y1, zt), (x0, y1, zt)])  # up
            _quad(V, F, [(x0, y0, z0), (x0, y1, z0), (x1, y1, z0), (x1, y0, z0)])  # down
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                lo = h(i + di, j + dj)
                if lo >= top:
                    continue
                zb = z0 + lo
                if di == 1:
                    q = [(x1, y0, zb), (x1, y1, zb), (x1, y1, zt), (x1, y0, zt)]
                elif di == -1:
                    q = [(x0, y1, zb), (x0, y0, zb), (x0, y0, zt), (x0, y1, zt)]
                elif dj == 1:
                    q = [(x1, y1, zb), (x0, y1, zb), (x0, y1, zt), (x1, y1, zt)]
                else:
                    q = [(x0, y0, zb), (x1, y0, zb), (x1, y0, zt), (x0, y0, zt)]
                _quad(V, F, q)
    return np.array(V), np.array(F, np.int32)


def prism(footprint, z0, z1):
    """A closed prism on a convex footprint (k x 2, counter-clockwise seen from above)."""
    P = np.asarray(footprint, float)
    k = len(P)
    V = np.r_[np.c_[P, np.full(k, z0)], np.c_[P, np.full(k, z1)]]
    F = []
    for i in range(k):
        j = (i + 1) % k
        F += [[i, j, k + j], [i, k + j, k + i]]
    for i in range(1, k - 1):
        F += [[0, i + 1, i], [k, k + i, k + i + 1]]
    return V, _outward(V, F, np.r_[P.mean(axis=0), 0.5 * (z0 + z1)])


def polygon(n, radius, centre=(0.0, 0.0), phase=None):
    """A regular n-gon footprint; by default a flat side faces -y."""
    if phase is None:
        phase = -np.pi / 2 + np.pi / n
    a = phase + 2 * np.pi * np.arange(n) / n
    return np.c_[centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)]


def chamfered(w, d, c):
    """A w x d rectangle footprint at the origin with its corners cut by c."""
    return np.array([[c, 0], [w - c, 0], [w, c], [w, d - c], [w - c, d], [c, d], [0, d - c],
                     [0, c]], float)  # fmt: skip


def roofed(w, d, eaves, ridge, kind):
    """A w x d box to `eaves` with a roof to `ridge`: 'gable' (ridge along x), 'hipped' (ridge
    along x, inset d / 2 at both ends) or 'shed' (one slope rising to +y)."""
    if kind == "gable":
        top = [[0, d / 2, ridge], [w, d / 2, ridge]]
    elif kind == "hipped":
        top = [[d / 2, d / 2, ridge], [w - d / 2, d / 2, ridge]]
    elif kind == "shed":
        top = [[0, d, ridge], [w, d, ridge]]
    else:
        raise ValueError(kind)
    V = np.array([[0, 0, 0], [w, 0, 0], [w, d, 0], [0, d, 0], [0, 0, eaves], [w, 0, eaves],
                  [w, d, eaves], [0, d, eaves]] + top, float)  # fmt: skip
    if kind == "shed":
        # the back wall rises to the ridge: vertices 6, 7 are replaced by 9, 8
        polys = [[0, 1, 2, 3], [0, 1, 5, 4], [3, 2, 9, 8], [1, 2, 9, 5], [0, 3, 8, 4],
                 [4, 5, 9, 8]]  # fmt: skip
    else:
        polys = [[0, 1, 2, 3], [0, 1, 5, 4], [3, 2, 6, 7], [1, 2, 6, 5], [0, 3, 7, 4],
                 [4, 5, 9, 8], [7, 6, 9, 8], [5, 6, 9], [4, 7, 8]]  # fmt: skip
        if kind == "gable":  # end walls are pentagons
            polys = polys[:3] + [[1, 2, 6, 9, 5], [0, 3, 7, 8, 4]] + polys[5:7]
    F = []
    for p in polys:
        for q in range(1, len(p) - 1):
            F.append([p[0], p[q], p[q + 1]])
    return V, _outward(V, F, np.array([w / 2, d / 2, eaves / 2]))


def balconies(w, d, height, floor, depth=1.2, width=2.4, thick=0.2):
    """A w x d x height box with a slab balcony centred on its -y face below each floor line
    above the ground floor."""
    parts = [box((0, 0, 0), (w, d, height))]
    for z in np.arange(floor, height - 0.5 * floor, floor):
        parts.append(box((w / 2 - width / 2, -depth, z - thick), (w / 2 + width / 2, 0, z)))
    return merge(parts)


def box_and_round_tower(w, d, height, r, tower_height):
    """A w x d x height box with a round tower of radius r touching its +x wall."""
    Vc, Fc = cylinder(r, tower_height)
    Vc = Vc + [w + r, d / 2, 0]
    return merge([box((0, 0, 0), (w, d, height)), (Vc, Fc)])


@dataclasses.dataclass
class Rule:
    """How a building is lit.  Windows: per floor (floor height `floor`, the ground floor
    `ground` high), one row at `sill` above each floor line, columns `spacing` apart centred on
    each run of wall at that height (whole count that fits, none closer than `margin` to the
    wall's edge), on every floor that fits under the top of its wall (a 12 m box beside a 15 m
    tower gets the floors of a 12 m box standing alone, not a floor cut by its roof).
    ground_mode: 'windows' (as above), 'doors' (one row at door level, `door_spacing` apart) or
    'dark'.  upper: False leaves the floors above the ground floor dark.  roof_edge: a row
    `roof_edge` apart 0.25 m below each wall's top.  corners: one light per floor 0.2 m in from
    each end of each run of wall.  roof: a lattice `roof` apart on flat roofs.  facing: only
    walls whose normal is within 25 degrees of this (x, y) direction."""

    spacing: float = 1.5
    floor: float = 3.0
    ground: float = 3.0
    sill: float = 1.5
    margin: float = 0.4
    ground_mode: str = "windows"
    door_spacing: float = 4.0
    door_height: float = 2.4
    upper: bool = True
    roof_edge: float = 0.0
    corners: bool = False
    roof: float = 0.0
    facing: tuple | None = None
    offset: float = 0.05


def _triangles(V, F):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    cr = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cr, axis=1)
    n = cr / np.maximum(2 * area, 1e-12)[:, None]
    return a, b, c, n, area


def _wall_planes(V, F):
    """Groups of vertical triangles by plane: {(azimuth key, offset key): (normal, [faces])}."""
    a, _, _, n, area = _triangles(V, F)
    planes = {}
    for t in np.flatnonzero((np.abs(n[:, 2]) < 0.05) & (area > 1e-9)):
        nn = n[t] / np.linalg.norm(n[t, :2])
        key = (round(float(np.degrees(np.arctan2(nn[1], nn[0]))) * 4) % 1440,
               round(float(nn @ a[t]) * 100))
        planes.setdefault(key, (nn, []))[1].append(t)
    return planes


def _runs(tri2d, z):
    """Intervals of s where the horizontal line at height z crosses the plane's triangles,
    merged (triangles given in (s, z))."""
    iv = []
    for p in tri2d:
        pts = []
        for q in range(3):
            (s0, z0), (s1, z1) = p[q], p[(q + 1) % 3]
            if (z0 - z) * (z1 - z) <= 0 and z0 != z1:
                pts.append(s0 + (z - z0) / (z1 - z0) * (s1 - s0))
        if len(pts) >= 2:
            iv.append((min(pts), max(pts)))
    iv.sort()
    out = []
    for lo, hi in iv:
        if out and lo <= out[-1][1] + 1e-6:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return [(lo, hi) for lo, hi in out if hi - lo > 1e-6]


def _centred(lo, hi, spacing, margin):
    room = hi - lo - 2 * margin
    if room < -1e-9:
        return []
    n = int(np.floor(room / spacing + 1e-9)) + 1
    start = lo + 0.5 * (hi - lo - (n - 1) * spacing)
    return [start + k * spacing for k in range(n)]


def light_building(V, F, rule):
    """Positions (n x 3) of the lights `rule` gives the building (V, F)."""
    V = np.asarray(V, float)
    zmin = V[:, 2].min()
    pts = []
    for nn, faces in _wall_planes(V, F).values():
        if rule.facing is not None:
            f = np.asarray(rule.facing, float)
            if nn[:2] @ f / np.linalg.norm(f) < 0.9:
                continue
        s_dir = np.array([-nn[1], nn[0], 0.0])
        T = V[F[faces]]
        tri2d = np.stack([T @ s_dir, T[..., 2]], axis=-1)
        plane = float(nn @ T[0, 0])
        ztop = T[..., 2].max()

        def put(s, z, plane=plane, s_dir=s_dir, nn=nn):
            pts.append(plane * nn + s * s_dir + np.array([0, 0, z]) + rule.offset * nn)

        def runs_at(z, tri2d=tri2d, half=0.0):
            # runs wide at z and `half` above and below (a window's height)
            out = []
            for lo, hi in _runs(tri2d, z):
                for dz in (-half, half):
                    if half:
                        inner = [r for r in _runs(tri2d, z + dz) if r[0] <= hi and r[1] >= lo]
                        if not inner:
                            lo, hi = 1.0, 0.0
                            break
                        lo, hi = max(lo, min(r[0] for r in inner)), min(hi, max(r[1]
                                                                                for r in inner))
                if hi > lo:
                    out.append((lo, hi))
            return out

        rows = []  # (z, spacing, corners)
        if rule.ground_mode == "windows":
            rows.append((zmin + min(rule.sill, 0.5 * rule.ground), rule.spacing))
        elif rule.ground_mode == "doors":
            rows.append((zmin + rule.door_height, rule.door_spacing))
        if rule.upper:  # every floor that fits under its wall's top
            base = zmin + rule.ground
            while base + rule.floor <= ztop + 1e-6:
                rows.append((base + rule.sill, rule.spacing))
                base += rule.floor
        for z, spacing in rows:
            for lo, hi in runs_at(z, half=0.4):
                if rule.corners:
                    if hi - lo > 1.0:
                        put(lo + 0.2, z)
                        put(hi - 0.2, z)
                else:
                    for s in _centred(lo, hi, spacing, rule.margin):
                        put(s, z)
        if rule.roof_edge > 0:
            z = ztop - 0.25
            for lo, hi in _runs(tri2d, z):
                for s in _centred(lo, hi, rule.roof_edge, 0.3):
                    put(s, z)
    if rule.roof > 0:
        a, b, c, n, area = _triangles(V, F)
        flat = np.flatnonzero((n[:, 2] > 0.99) & (area > 1e-9))
        for zk in np.unique(np.round(a[flat, 2], 3)):
            tri = flat[np.abs(a[flat, 2] - zk) < 1e-3]
            T = np.stack([a[tri], b[tri], c[tri]], axis=1)
            lo, hi = T[..., :2].reshape(-1, 2).min(axis=0), T[..., :2].reshape(-1, 2).max(axis=0)
            for x in _centred(lo[0], hi[0], rule.roof, rule.margin + 0.6):
                for y in _centred(lo[1], hi[1], rule.roof, rule.margin + 0.6):
                    if _inside_any(T[..., :2], np.array([x, y])):
                        pts.append([x, y, zk + rule.offset])
    return np.array(pts, float).reshape(-1, 3)


def _inside_any(tris, p):
    def cross(u, v):  # the z of the 2-D cross product (np.cross of 2-vectors is deprecated)
        return u[0] * v[1] - u[1] * v[0]

    for a, b, c in tris:
        d1 = cross(b - a, p - a)
        d2 = cross(c - b, p - b)
        d3 = cross(a - c, p - c)
        if (d1 >= -1e-9 and d2 >= -1e-9 and d3 >= -1e-9) or (
                d1 <= 1e-9 and d2 <= 1e-9 and d3 <= 1e-9):
            return True
    return False


def _closest_on_triangles(p, a, b, c):
    """Closest points on each triangle to p (Ericson's region test, vectorised)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    denom = np.where(va + vb + vc == 0, 1e-30, va + vb + vc)
    v, w = vb / denom, vc / denom
    out = a + ab * v[:, None] + ac * w[:, None]
    conds = [
        ((d1 <= 0) & (d2 <= 0), a),
        ((d3 >= 0) & (d4 <= d3), b),
        ((d6 >= 0) & (d5 <= d6), c),
    ]
    # edges
    vcab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
    t = d1 / np.where(d1 - d3 == 0, 1e-30, d1 - d3)
    e_ab = a + ab * t[:, None]
    vbac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
    t2 = d2 / np.where(d2 - d6 == 0, 1e-30, d2 - d6)
    e_ac = a + ac * t2[:, None]
    vabc = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
    t3 = (d4 - d3) / np.where((d4 - d3) + (d5 - d6) == 0, 1e-30, (d4 - d3) + (d5 - d6))
    e_bc = b + (c - b) * t3[:, None]
    out = np.where(vabc[:, None], e_bc, out)
    out = np.where(vbac[:, None], e_ac, out)
    out = np.where(vcab[:, None], e_ab, out)
    for cond, pt in reversed(conds):
        out = np.where(cond[:, None], pt, out)
    return out


SECTORS = ("+x", "+y", "-x", "-y")


def region_of(V, F, points, ground):
    """Per point, the region it stands off: 'roof', 'underside' or 'wall <facing> <band>' with
    the facing the world sector (+x, +y, -x, -y) of the wall's normal and the band 'ground'
    (below zmin + ground) or 'upper'.  The surface it stands off: among the triangles within
    1.5 x the nearest one's distance (+ 2 cm), the one it lies farthest in front of."""
    V = np.asarray(V, float)
    a, b, c, n, area = _triangles(V, F)
    keep = area > 1e-12
    a, b, c, n = a[keep], b[keep], c[keep], n[keep]
    zmin = V[:, 2].min()
    out = []
    for p in np.asarray(points, float).reshape(-1, 3):
        q = _closest_on_triangles(p, a, b, c)
        off = p - q
        d = np.linalg.norm(off, axis=1)
        near = np.flatnonzero(d <= 1.5 * d.min() + 0.02)
        k = near[np.argmax(np.einsum("ij,ij->i", off[near], n[near]))]
        nz = n[k, 2]
        if nz >= 0.5:
            out.append("roof")
        elif nz <= -0.5:
            out.append("underside")
        else:
            az = np.degrees(np.arctan2(n[k, 1], n[k, 0])) + 1.0  # 45 degree facets go anticlockwise
            sector = SECTORS[int(np.floor(az / 90 + 0.5)) % 4]
            band = "ground" if p[2] < zmin + ground else "upper"
            out.append(f"wall {sector} {band}")
    return np.array(out, dtype=object)


def nn_spacing(points):
    """Median nearest-neighbour distance (nan below two points)."""
    if len(points) < 2:
        return float("nan")
    d = np.linalg.norm(points[:, None] - points[None], axis=2)
    np.fill_diagonal(d, np.inf)
    return float(np.median(d.min(axis=1)))


def match(got, expected, radius):
    """Greedy one-to-one matching by distance within radius: (matched got, matched expected)
    boolean masks."""
    mg, me = np.zeros(len(got), bool), np.zeros(len(expected), bool)
    if len(got) == 0 or len(expected) == 0:
        return mg, me
    dist = np.linalg.norm(expected[:, None, :] - got[None, :, :], axis=2)
    for a, b in sorted(zip(*np.nonzero(dist <= radius), strict=True), key=lambda p: dist[p]):
        if not me[a] and not mg[b]:
            me[a] = mg[b] = True
    return mg, me


def score_regions(V, F, got, expected, ground, radius):
    """Per region (region_of): expected and got counts, found (share of the expected matched
    within radius, one-to-one), extra (unmatched got over the expected count; a count where none
    is expected), density (got / expected) and spacing (median nearest-neighbour distance of the
    got lights over the expected's)."""
    got, expected = np.asarray(got, float).reshape(-1, 3), np.asarray(expected, float).reshape(
        -1, 3)
    mg, me = match(got, expected, radius)
    rg = region_of(V, F, got, ground) if len(got) else np.array([], object)
    re = region_of(V, F, expected, ground) if len(expected) else np.array([], object)
    out = {}
    for key in sorted(set(rg) | set(re)):
        g, e = rg == key, re == key
        ne, ng = int(e.sum()), int(g.sum())
        out[key] = dict(
            expected=ne, got=ng,
            found=float(me[e].mean()) if ne else float("nan"),
            extra=float((~mg[g]).sum() / ne) if ne else float((~mg[g]).sum()),
            density=ng / ne if ne else float("nan"),
            spacing=nn_spacing(got[g]) / nn_spacing(expected[e]) if ne >= 2 else float("nan"),
        )  # fmt: skip
    return out
