"""Writes the seed corpora of the fuzz harnesses into tests/fuzz/corpus/<target>/ (seed-*).

Seeds are small real meshes cut down (a connected patch of a few dozen faces of a CGAL sample or
a Kenney model, read with the project's own reader) plus hand-made malformed files.  The files
are committed; this script documents and regenerates them:
``PYTHONPATH=addon python3 tests/fuzz/make_seeds.py`` (needs the built module).  Inputs the
fuzzers found (crash-*, timeout-*, oom-*) are added by hand beside them and never regenerated.
"""

from __future__ import annotations

import pathlib
import struct

import numpy as np
from light_transfer.meshes import read_mesh_file

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
CORPUS = ROOT / "tests" / "fuzz" / "corpus"


def patch(path, faces, start=0):
    """A connected patch of about `faces` faces around face `start`, vertices renumbered."""
    mesh = read_mesh_file(DATA / path)
    V, F = np.asarray(mesh.V), np.asarray(mesh.F)
    taken, frontier, used = [], [start], set()
    by_vertex = {}
    for f, tri in enumerate(F):
        for v in tri:
            by_vertex.setdefault(int(v), []).append(f)
    while frontier and len(taken) < faces:
        f = frontier.pop(0)
        if f in used:
            continue
        used.add(f)
        taken.append(f)
        for v in F[f]:
            frontier.extend(g for g in by_vertex[int(v)] if g not in used)
    sub = F[taken]
    keep, inverse = np.unique(sub, return_inverse=True)
    return V[keep], inverse.reshape(-1, 3)


def cube():
    V = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    F = np.array([[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
                  [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]])
    return V, F


def shapes():
    """(name, V, F) of the meshes the seeds are made from."""
    out = [("cube", *cube())]
    out.append(("cactus", *patch("cgal/cactus.off", 40)))
    out.append(("hand", *patch("cgal/hand.off", 30, start=500)))
    out.append(("lantern", *patch("kenney_graveyard_kit/obj/lanternSingle.obj", 36)))
    out.append(("road", *patch("kenney_city_builder/obj/road-straight.obj", 24)))
    return out


# ---- text formats ---------------------------------------------------------------------------

def obj(V, F):
    return "".join(f"v {x:.6g} {y:.6g} {z:.6g}\n" for x, y, z in V) + "".join(
        f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F)


def off(V, F):
    return f"OFF\n{len(V)} {len(F)} 0\n" + "".join(
        f"{x:.6g} {y:.6g} {z:.6g}\n" for x, y, z in V) + "".join(
        f"3 {a} {b} {c}\n" for a, b, c in F)


def ply_ascii(V, F):
    head = (f"ply\nformat ascii 1.0\nelement vertex {len(V)}\nproperty float x\nproperty float y\n"
            f"property float z\nelement face {len(F)}\nproperty list uchar int vertex_indices\n"
            "end_header\n")
    return head + "".join(f"{x:.6g} {y:.6g} {z:.6g}\n" for x, y, z in V) + "".join(
        f"3 {a} {b} {c}\n" for a, b, c in F)


def ply_binary(V, F):
    head = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(V)}\nproperty float x\n"
            f"property float y\nproperty float z\nelement face {len(F)}\n"
            "property list uchar int vertex_indices\nend_header\n").encode()
    body = b"".join(struct.pack("<3f", *v) for v in V)
    body += b"".join(struct.pack("<B3i", 3, *f) for f in F)
    return head + body


def stl_ascii(V, F):
    out = ["solid seed\n"]
    for tri in F:
        out.append("facet normal 0 0 0\nouter loop\n")
        out.extend(f"vertex {x:.6g} {y:.6g} {z:.6g}\n" for x, y, z in V[tri])
        out.append("endloop\nendfacet\n")
    return "".join(out) + "endsolid seed\n"


def stl_binary(V, F):
    out = [b"seed".ljust(80, b" "), struct.pack("<I", len(F))]
    for tri in F:
        out.append(struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *V[v]) for v in tri)
                   + b"\0\0")
    return b"".join(out)


MALFORMED = {
    "read_obj": {
        "empty": "",
        "no-faces": "v 0 0 0\nv 1 0 0\nv 0 1 0\n",
        "index-past-end": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
        "negative-index": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -3\nf 1 2 -9\n",
        "slashes": "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3//1\n",
        "nan-huge": "v nan 0 0\nv 1e400 0 0\nv 0 -inf 0\nf 1 2 3\n",
        "two-point-face": "v 0 0 0\nv 1 0 0\nf 1 2\nf 1\n",
        "garbage": "o x\ng y\nusemtl z\nmtllib w.mtl\nv 0 0\nf a b c\n",
    },
    "read_off": {
        "empty": "",
        "counts-too-big": "OFF\n3 5 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        "index-past-end": "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
        "negative-counts": "OFF\n-3 -1 0\n0 0 0\n",
        "coff-noff": "COFF\n3 1 0\n0 0 0 1 0 0 1\n1 0 0 0 1 0 1\n0 1 0 0 0 1 1\n3 0 1 2\n",
        "face-size-zero": "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n0\n3 0 1 2\n",
        "nan": "OFF\n3 1 0\nnan 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n",
    },
    "read_ply": {
        "empty": "",
        "header-only": "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n",
        "counts-too-big": ("ply\nformat ascii 1.0\nelement vertex 9\nproperty float x\n"
                           "property float y\nproperty float z\nelement face 1\n"
                           "property list uchar int vertex_indices\nend_header\n0 0 0\n"),
        "unknown-type": ("ply\nformat ascii 1.0\nelement vertex 3\nproperty quad x\n"
                         "end_header\n0\n0\n0\n"),
    },
    "read_stl": {
        "empty": "",
        "solid-only": "solid x\nendsolid x\n",
        "truncated-binary": b"x".ljust(80, b" ") + struct.pack("<I", 1000) + b"\0" * 50,
        "missing-vertex": ("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                           "endloop\nendfacet\nendsolid x\n"),
    },
}


# ---- binary layouts of tests/fuzz/fuzz_common.h ---------------------------------------------

def raw_mesh(V, F):
    """fuzz::raw_mesh: u8 nv, u8 nf, float32 vertices, u8 index triples."""
    V, F = V[:64], F[(F < 64).all(axis=1)][:96]
    return (struct.pack("<BB", len(V), len(F)) + b"".join(struct.pack("<3f", *v) for v in V)
            + bytes(int(i) for i in F.ravel()))


def grid_mesh(V, F, max_vertices, max_faces):
    """fuzz::grid_mesh: float32 scale, u8 nv - 3, u8 nf - 1, int8 vertices, u8 index triples."""
    V = V[:max_vertices - 3]
    F = F[(F < len(V)).all(axis=1)][:max_faces]
    lo, hi = V.min(axis=0), V.max(axis=0)
    scale = float((hi - lo).max() / 250.0) or 1.0
    q = np.clip(np.round((V - (lo + hi) / 2) / scale), -127, 127).astype(np.int8)
    return (struct.pack("<fBB", scale, len(V) - 3, len(F) - 1) + q.tobytes()
            + bytes(int(i) for i in F.ravel()))


def write(target, name, content):
    folder = CORPUS / target
    folder.mkdir(parents=True, exist_ok=True)
    data = content.encode() if isinstance(content, str) else content
    (folder / f"seed-{name}").write_bytes(data)


def main():
    meshes = shapes()
    for name, V, F in meshes:
        write("read_obj", name, obj(V, F))
        write("read_off", name, off(V, F))
        write("read_ply", name, ply_ascii(V, F))
        write("read_ply", name + "-binary", ply_binary(V, F))
        write("read_stl", name, stl_ascii(V, F))
        write("read_stl", name + "-binary", stl_binary(V, F))
        write("intake", name, struct.pack("<B", 40) + raw_mesh(V, F))
        # cone, rays, clusters, smoothing, min_part_area, then the mesh.
        write("segmentation", name, bytes([170, 8, 4, 20, 2]) + grid_mesh(V, F, 48, 80))
        # mode 4 * 16: h from resolution 17 of a grid mesh; the raw h is unused.
        write("voxelize", name, bytes([4 * 16]) + struct.pack("<f", 0.1) + grid_mesh(V, F, 24, 32))
    for target, files in MALFORMED.items():
        for name, content in files.items():
            write(target, name, content)
    # Transfers: example = target (identity), and example -> another shape; lights just off
    # the example's first vertices (same grid as the example, whose scale the lights share).
    for (a, Va, Fa), (b, Vb, Fb) in [(meshes[0], meshes[0]), (meshes[1], meshes[2]),
                                     (meshes[3], meshes[3]), (meshes[4], meshes[0])]:
        example = grid_mesh(Va, Fa, 24, 40)
        scale = struct.unpack("<f", example[:4])[0]
        count = 3
        lights = b""
        for v in range(count):
            lights += example[6 + 3 * v:9 + 3 * v]
            lights += bytes([255, 200, 128, 10, 25])  # r g b, energy, radius
        for flags in (0, 1 | 8, 2 | 8 | 64):
            head = bytes([flags, 4, 3, 8, 7, count - 1]) + struct.pack("<f", scale)
            target = grid_mesh(Vb, Fb, 24, 40)
            write("transfer", f"{a}-{b}-{flags}", head + lights + example + target + target)


if __name__ == "__main__":
    main()
