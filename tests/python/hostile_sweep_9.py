"""Session 9's hostile sweep (issue 9): input classes not in the earlier sweeps
(hostile_sweep.py, test_hostile_*.py), through the mesh reader (Python API), the lights JSON
reader, the Python API's transfer and the command line.  Re-run it with

    PYTHONPATH=addon:tests/python python3 tests/python/hostile_sweep_9.py [NAME ...]

Every case says what the right outcome is: the mesh read with this many triangles and vertices
(so a file read wrong counts as a failure, not only a crash), a one-line ValueError containing
given words, a result, or exit 0 / exit 2 with one line on stderr for the command line.  It
prints one line per case and the counts; the exit status is the number of failures.  The
Blender side of the sweep is tests/blender/hostile_sweep_9_scenes.py.
``test_hostile_sweep_9.py`` runs the cases marked ci in CI (about 6 s at load 12; the
command-line cases, 0.5 s each, only two of them)."""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from shapes import box, obj_text  # noqa: E402

CASES = []


def case(name, ci=True):
    """Registers a case; ci=False: left out of test_hostile_sweep_9.py (a command-line run of
    about 0.5 s each; the sweep script runs them)."""
    def register(fn):
        CASES.append((name, fn, ci))
        return fn

    return register


def outcome(fn):
    """Runs fn(); ("result", value) or ("error", message) for a ValueError; any other exception
    ("crash", text)."""
    try:
        return "result", fn()
    except ValueError as error:
        text = str(error)
        return ("error", text) if "\n" not in text.strip() else ("crash", "two lines: " + text)
    except Exception as error:  # noqa: BLE001 - the sweep classifies every outcome
        return "crash", f"{type(error).__name__}: {error}"


# --- mesh files ---------------------------------------------------------------------------------

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
QUAD = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"


def mesh_case(name, filename, content, expect):
    """expect: (triangles, vertices) for a file that must read so, or a string that the one-line
    ValueError must contain."""

    @case(f"mesh {filename}: {name}")
    def _(d):
        from light_transfer import meshes
        p = d / filename
        if isinstance(content, str):
            p.write_bytes(content.encode("utf-8", "surrogateescape"))
        else:
            p.write_bytes(content)
        kind, value = outcome(lambda: meshes.read_mesh_file(p))
        if kind == "crash":
            return False, value[:300]
        if isinstance(expect, tuple):
            if kind == "error":
                return False, f"refused, should read {expect}: {value[:200]}"
            got = (len(value.F), len(value.V))
            finite = bool(np.isfinite(value.V).all())
            return got == expect and finite, f"read {got} (expected {expect})"
        if kind == "result":
            return False, f"read {len(value.F)} triangles, should be refused ({expect!r})"
        return expect in value, value[:200]


# OBJ: the forms of a face corner, whitespace and line ends, and what must be refused.
for _name, _text, _expect in [
    ("relative indices", TRI + "f -3 -2 -1\n", (1, 3)),
    ("relative indices after more vertices", TRI + "f -3 -2 -1\n" + TRI + "f -3 -2 -1\n", (2, 6)),
    ("v/vt corners", TRI + "vt 0 0\nf 1/1 2/1 3/1\n", (1, 3)),
    ("v//vn corners", TRI + "vn 0 0 1\nf 1//1 2//1 3//1\n", (1, 3)),
    ("v/vt/vn corners", TRI + "vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\n", (1, 3)),
    ("mixed corner forms", TRI + "f 1 2/1 3//1\n", (1, 3)),
    ("v/ corner (empty texture)", TRI + "f 1/ 2/ 3/\n", (1, 3)),
    ("negative v/vt/vn", TRI + "f -3/-1/-1 -2/-1/-1 -1/-1/-1\n", (1, 3)),
    ("+1 corner", TRI + "f +1 +2 +3\n", (1, 3)),
    ("leading zeros", TRI + "f 001 002 003\n", (1, 3)),
    ("CRLF line ends", (TRI + "f 1 2 3\n").replace("\n", "\r\n"), (1, 3)),
    ("CR-only line ends", (TRI + "f 1 2 3\n").replace("\n", "\r"), (1, 3)),
    ("mixed line ends", "v 0 0 0\r\nv 1 0 0\rv 0 1 0\nf 1 2 3", (1, 3)),
    ("no final newline", TRI + "f 1 2 3", (1, 3)),
    ("tabs between corners", TRI + "f\t1\t2\t3\n", (1, 3)),
    ("tabs in v lines", "v\t0\t0\t0\nv\t1\t0\t0\nv\t0\t1\t0\nf 1 2 3\n", (1, 3)),
    ("tab after f then spaces", TRI + "f\t 1  2   3\n", (1, 3)),
    ("form feed and vertical tab", TRI + "f\f1\v2 3\n", (1, 3)),
    ("leading blanks", "  v 0 0 0\n\tv 1 0 0\n v 0 1 0\n   f 1 2 3\n", (1, 3)),
    ("trailing blanks", "v 0 0 0  \nv 1 0 0\t\nv 0 1 0 \nf 1 2 3   \n", (1, 3)),
    ("a UTF-8 BOM", "\ufeff" + TRI + "f 1 2 3\n", (1, 3)),
    ("a BOM then a comment", "\ufeff# made by x\n" + TRI + "f 1 2 3\n", (1, 3)),
    ("a line continued with a backslash", TRI + "f 1 2 \\\n3\n", (1, 3)),
    ("a v line continued", "v 0 \\\n0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", (1, 3)),
    ("a continuation with CRLF", TRI + "f 1 \\\r\n2 3\r\n", (1, 3)),
    ("a backslash inside a line", TRI + "g a\\b\nf 1 2 3\n", (1, 3)),
    ("a comment after a face", TRI + "f 1 2 3 # four\n", (1, 3)),
    ("a comment glued to a corner", TRI + "f 1 2 3#4\n", (1, 3)),
    ("a comment after a vertex", "v 0 0 0 # origin\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", (1, 3)),
    ("comment-only lines", "#\n# x\n" + TRI + "#\nf 1 2 3\n#end", (1, 3)),
    ("polyline 'l' statements (Blender's loose edges)", TRI + "l 1 2\nl 2 3 1\nf 1 2 3\n",
     (1, 3)),
    ("a continued polyline", TRI + "l 1 \\\n2\nf 1 2 3\n", (1, 3)),
    ("an indented polyline", TRI + "  \tl 1 2\nf 1 2 3\n", (1, 3)),
    ("a statement starting with l (lod)", TRI + "lod 1\nf 1 2 3\n", (1, 3)),
    ("points 'p', groups, objects, materials", TRI + "p 1\no obj\ng grp\ns 1\nusemtl m\n"
     "mtllib m.mtl\nf 1 2 3\n", (1, 3)),
    ("a vertex with w", "v 0 0 0 1\nv 1 0 0 1\nv 0 1 0 1\nf 1 2 3\n", (1, 3)),
    ("a quad", QUAD + "f 1 2 3 4\n", (2, 4)),
    ("an n-gon of 1000 corners", "".join(f"v {float(np.cos(t))!r} {float(np.sin(t))!r} 0\n" for t in
                                          np.linspace(0, 6, 1000)) +
     "f " + " ".join(map(str, range(1, 1001))) + "\n", (998, 1000)),
    ("a forward reference", "f 1 2 3\n" + TRI, (1, 3)),
    ("exponent coordinates", "v 1e-3 0 0\nv 1E+2 0 0\nv 0 .5 0.\nf 1 2 3\n", (1, 3)),
    ("a denormal coordinate", "v 1e-320 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", (1, 3)),
    ("a 1e308 coordinate", "v 1e308 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", (1, 3)),
    ("non-UTF-8 bytes in a comment and a name", TRI + "# caf\udce9\no na\udcefme\nf 1 2 3\n",
     (1, 3)),
    ("a 1 MB comment line", "#" + "x" * 1_000_000 + "\n" + TRI + "f 1 2 3\n", (1, 3)),
    ("a face of 3.5", TRI + "f 1 2 3.5\n", "a face corner '3.5' that is not a vertex index"),
    ("a face of 2.0", TRI + "f 1 2.0 3\n", "'2.0'"),
    ("a face with a word", TRI + "f 1 two 3\n", "'two'"),
    ("a face of 1e0", TRI + "f 1 2 1e0\n", "'1e0'"),
    ("a face of four slashes", TRI + "f 1/1/1/1 2 3\n", "'1/1/1/1'"),
    ("a face with a fraction texture index", TRI + "f 1/0.5 2 3\n", "'1/0.5'"),
    ("a face of index 0", TRI + "f 0 1 2\n", "OBJ counts from 1"),
    ("a face past the vertices", TRI + "f 1 2 4\n", "refers to vertex 4, the file has 3"),
    ("a face one past (CGAL's off-by-one)", TRI + "f 2 3 4\n", "the file has 3"),
    ("a relative index before the first vertex", TRI + "f -1 -2 -4\n", "refers back past"),
    ("a relative index before any vertex", "f -1 -2 -3\n" + TRI, "refers back past"),
    ("an index past 2^31", TRI + "f 1 2 2147483648\n", "2^31 - 1"),
    ("an index of 40 digits", TRI + "f 1 2 " + "9" * 40 + "\n", "2^31 - 1"),
    ("a corner of 300 bytes", TRI + "f 1 2 3/" + "0" * 300 + "\n", "a face corner of 302 bytes"),
    ("a face with 2 corners", TRI + "f 1 2\nf 1 2 3\n", "faces could not be read"),
    ("an empty face", TRI + "f\nf 1 2 3\n", "faces could not be read"),
    ("v 1e309", TRI + "v 1e309 0 0\nf 1 2 3\n", "line 4: 'v' coordinate '1e309' overflows"),
    ("v -1e309", TRI + "v 0 -1e309 0\nf 1 2 3\n", "overflows a double"),
    ("v 1e99999", "v 1e99999 0 0\n" + TRI + "f 1 2 3\n", "line 1"),
    ("v nan", "v nan 0 0\n" + TRI + "f 2 3 4\n", "'nan' is not a number"),
    ("v inf", "v inf 0 0\n" + TRI + "f 2 3 4\n", "'inf' is not a number"),
    ("v hex float", "v 0x1p3 0 0\n" + TRI + "f 2 3 4\n", "'0x1p3' is not a number"),
    ("v decimal comma", "v 0,5 0 0\n" + TRI + "f 2 3 4\n", "'0,5' is not a number"),
    ("v 1-2-3 glued", "v 1-2-3\n" + TRI + "f 2 3 4\n", "'1-2-3' is not a number"),
    ("v with 2 numbers", "v 0 0\n" + TRI + "f 2 3 4\n", "line 1: a 'v' line with 2 coordinates"),
    ("v with none", "v\n" + TRI + "f 2 3 4\n", "a 'v' line with 0 coordinates"),
    ("an unknown statement", TRI + "call x.obj\nf 1 2 3\n", "line 4: an OBJ statement 'call'"),
    ("a keyword of non-UTF-8 bytes", TRI + "\udcff\udcfe 1\nf 1 2 3\n", "'\\xff\\xfe'"),
    ("NUL bytes in a line", TRI + "f 1 2 3\x00\n", "'3\\x00'"),
    ("a UTF-16 file", ("\ufeff" + TRI + "f 1 2 3\n").encode("utf-16"), "UTF-16 or UTF-32"),
    ("only 'l' lines, no face", TRI + "l 1 2 3\n", "no 'f' line"),
    ("a BOM and nothing else", "\ufeff", "the file is empty" if False else "no 'f' line"),
    ("only blank lines and tabs", "\n\t\n  \n", "no 'f' line"),
    ("a zero-area face", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", (1, 3)),
    ("duplicated vertices", TRI + TRI + "f 1 2 3\nf 4 5 6\n", (2, 6)),
    ("a face repeating a vertex", TRI + "f 1 1 2\nf 1 2 3\n", (2, 3)),
]:
    mesh_case(_name, "t.obj", _text, _expect)

# OFF variants.
for _name, _text, _expect in [
    ("plain", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", (1, 3)),
    ("comments and blank lines", "OFF\n# c\n\n3 1 0\n0 0 0 # v\n1 0 0\n0 1 0\n\n3 0 1 2\n",
     (1, 3)),
    ("counts on the OFF line", "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", (1, 3)),
    ("CRLF", "OFF\r\n3 1 0\r\n0 0 0\r\n1 0 0\r\n0 1 0\r\n3 0 1 2\r\n", (1, 3)),
    ("tabs", "OFF\n3\t1\t0\n0\t0\t0\n1 0 0\n0 1 0\n3\t0\t1\t2\n", (1, 3)),
    ("face colours", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 255 0 0\n", (1, 3)),
    ("COFF vertex colours", "COFF\n3 1 0\n0 0 0 1 0 0 1\n1 0 0 1 0 0 1\n0 1 0 1 0 0 1\n"
     "3 0 1 2\n", (1, 3)),
    ("NOFF normals", "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n", (1, 3)),
    ("a quad", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n", (2, 4)),
    ("an index past the vertices", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "vertex"),
    ("a negative index", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "line 6"),
    ("a face count past the body", "OFF\n3 5 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "cannot read"),
    ("a fractional index", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 1.5\n", "cannot read"),
    ("a nan vertex", "OFF\n3 1 0\nnan 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "cannot read"),
    ("a BOM", "\ufeffOFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "cannot read"),
    ("the header only", "OFF\n", "cannot read"),
    ("zero counts", "OFF\n0 0 0\n", "no vertices or no faces"),
]:
    mesh_case(_name, "t.off", _text, _expect)


def ply(body_format, props, faces_prop, vertices, faces, extra_elements=b""):
    """A PLY file: vertex properties `props` [(type, name)], the face list property type pair."""
    head = [b"ply", f"format {body_format} 1.0".encode(),
            f"element vertex {len(vertices)}".encode()]
    head += [f"property {t} {n}".encode() for t, n in props]
    head += [f"element face {len(faces)}".encode(), f"property list {faces_prop}".encode()]
    head += [extra_elements] if extra_elements else []
    head.append(b"end_header")
    text = b"\n".join(head) + b"\n"
    codes = {"float": "f", "double": "d", "uchar": "B", "int": "i", "uint": "I", "short": "h",
             "ushort": "H", "char": "b"}
    count_type, index_type = faces_prop.split()[:2]
    if body_format == "ascii":
        body = "".join(" ".join(repr(x) for x in v) + "\n" for v in vertices)
        body += "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in faces)
        return text + body.encode()
    e = "<" if body_format == "binary_little_endian" else ">"
    body = b"".join(struct.pack(e + "".join(codes[t] for t, _ in props), *v) for v in vertices)
    for f in faces:
        body += struct.pack(e + codes[count_type] + codes[index_type] * len(f), len(f), *f)
    return text + body


XYZ = [("float", "x"), ("float", "y"), ("float", "z")]
V3 = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
for _name, _data, _expect in [
    ("ascii", ply("ascii", XYZ, "uchar int vertex_indices", V3, [(0, 1, 2)]), (1, 3)),
    ("binary little endian", ply("binary_little_endian", XYZ, "uchar int vertex_indices", V3,
                                 [(0, 1, 2)]), (1, 3)),
    ("binary big endian", ply("binary_big_endian", XYZ, "uchar int vertex_indices", V3,
                              [(0, 1, 2)]), (1, 3)),
    ("double coordinates", ply("binary_little_endian", [("double", "x"), ("double", "y"),
                                                        ("double", "z")],
                               "uchar int vertex_indices", V3, [(0, 1, 2)]), (1, 3)),
    ("uint indices", ply("binary_little_endian", XYZ, "uchar uint vertex_indices", V3,
                         [(0, 1, 2)]), (1, 3)),
    ("int count and int indices", ply("binary_little_endian", XYZ, "int int vertex_indices", V3,
                                      [(0, 1, 2)]), (1, 3)),
    ("ushort indices (CGAL reads int and uint only)",
     ply("binary_little_endian", XYZ, "uchar ushort vertex_indices", V3, [(0, 1, 2)]),
     "whose indices are not int or uint"),
    ("uchar indices", ply("ascii", XYZ, "uchar uchar vertex_indices", V3, [(0, 1, 2)]),
     "whose indices are not int or uint"),
    ("an ascii nan coordinate", ply("ascii", XYZ, "uchar int vertex_indices",
                                    [(float("nan"), 0.0, 0.0)] + V3[1:], [(0, 1, 2)]),
     "cannot read"),
    ("extra vertex properties (normals, colours)",
     ply("binary_little_endian", XYZ + [("float", "nx"), ("float", "ny"), ("float", "nz"),
                                        ("uchar", "red"), ("uchar", "green"), ("uchar", "blue")],
         "uchar int vertex_indices", [v + (0.0, 0.0, 1.0, 255, 0, 0) for v in V3], [(0, 1, 2)]),
     (1, 3)),
    ("properties in another order (z y x)",
     ply("ascii", [("float", "z"), ("float", "y"), ("float", "x")], "uchar int vertex_indices",
         V3, [(0, 1, 2)]), (1, 3)),
    ("vertex_index instead of vertex_indices",
     ply("ascii", XYZ, "uchar int vertex_index", V3, [(0, 1, 2)]), (1, 3)),
    ("an extra element after the faces",
     ply("ascii", XYZ, "uchar int vertex_indices", V3, [(0, 1, 2)],
         extra_elements=b"element edge 0\nproperty int vertex1\nproperty int vertex2"), (1, 3)),
    ("a comment and obj_info in the header",
     ply("ascii", XYZ, "uchar int vertex_indices", V3, [(0, 1, 2)]).replace(
         b"format ascii 1.0\n", b"format ascii 1.0\ncomment made by x\nobj_info y\n"), (1, 3)),
    ("CRLF header", ply("ascii", XYZ, "uchar int vertex_indices", V3, [(0, 1, 2)]).replace(
        b"\n", b"\r\n"), (1, 3)),
    ("an index past the vertices", ply("ascii", XYZ, "uchar int vertex_indices", V3,
                                       [(0, 1, 3)]), "vertex"),
    ("a negative index", ply("binary_little_endian", XYZ, "uchar int vertex_indices", V3,
                             [(0, 1, -1)]), "a face refers to a vertex the file does not have"),
    ("a nan coordinate", ply("binary_little_endian", XYZ, "uchar int vertex_indices",
                             [(float("nan"), 0.0, 0.0)] + V3[1:], [(0, 1, 2)]),
     "vertex 0 has a coordinate that is not finite"),
    ("an inf coordinate", ply("binary_big_endian", XYZ, "uchar int vertex_indices",
                              [(0.0, float("inf"), 0.0)] + V3[1:], [(0, 1, 2)]),
     "vertex 0 has a coordinate that is not finite"),
    ("truncated binary body", ply("binary_little_endian", XYZ, "uchar int vertex_indices", V3,
                                  [(0, 1, 2)])[:-5], "cannot read"),
    # CGAL reads the body whatever the version says (there is only 1.0): read as 1.0.
    ("a format version 2.0", ply("ascii", XYZ, "uchar int vertex_indices", V3,
                                 [(0, 1, 2)]).replace(b"1.0", b"2.0"), (1, 3)),
    ("no face element", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
     b"property float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n", "no faces"),
    ("a quad and a triangle", ply("ascii", XYZ, "uchar int vertex_indices",
                                  V3 + [(1.0, 1.0, 0.0)], [(0, 1, 3, 2), (0, 1, 2)]), (3, 4)),
]:
    mesh_case(_name, "t.ply", _data, _expect)


def stl_binary(triangles, header=b"\0" * 80, count=None):
    data = bytearray(header[:80].ljust(80, b"\0"))
    data += struct.pack("<I", len(triangles) if count is None else count)
    for t in triangles:
        data += struct.pack("<3f", 0, 0, 1)
        for v in t:
            data += struct.pack("<3f", *v)
        data += b"\0\0"
    return bytes(data)


def stl_ascii(triangles, name="x", eol="\n"):
    out = [f"solid {name}"]
    for t in triangles:
        out += ["facet normal 0 0 1", "outer loop", *[f"vertex {a} {b} {c}" for a, b, c in t],
                "endloop", "endfacet"]
    out.append(f"endsolid {name}")
    return eol.join(out) + eol


T1 = [(V3[0], V3[1], V3[2])]
T2 = T1 + [((1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0))]
for _name, _data, _expect in [
    ("ascii", stl_ascii(T1), (1, 3)),
    ("ascii CRLF", stl_ascii(T1, eol="\r\n"), (1, 3)),
    ("ascii two facets sharing vertices", stl_ascii(T2), (2, 4)),
    ("ascii with no name", stl_ascii(T1, name=""), (1, 3)),
    ("binary", stl_binary(T1), (1, 3)),
    ("binary two facets sharing vertices", stl_binary(T2), (2, 4)),
    ("binary whose header starts with 'solid'", stl_binary(T1, header=b"solid made by x"),
     (1, 3)),
    ("binary with a header of 'solid' and newlines",
     stl_binary(T2, header=b"solid x\nfacet normal 0 0 1\n"), (2, 4)),
    ("binary, a zero-area facet", stl_binary([(V3[0], V3[0], V3[1])]), (1, 2)),
    ("binary, count larger than the body", stl_binary(T1, count=2), "cannot read"),
    # The count is the format's: bytes after its triangles are not triangles (as other readers).
    ("binary, count smaller than the body", stl_binary(T2, count=1), (1, 3)),
    ("ascii, a facet of 4 vertices", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
     "vertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid x\n", "cannot read"),
    ("ascii, a nan vertex", stl_ascii([((float("nan"), 0, 0), V3[1], V3[2])]), "cannot read"),
    ("binary, a nan vertex", stl_binary([((float("nan"), 0, 0), V3[1], V3[2])]),
     "vertex 0 has a coordinate that is not finite"),
    ("binary, an inf vertex", stl_binary([(V3[0], (0, float("inf"), 0), V3[2])]),
     "vertex 1 has a coordinate that is not finite"),
    ("ascii, no endsolid (truncated)", stl_ascii(T1).replace("endsolid x\n", ""), "cannot read"),
    ("ascii, 'solid' only", "solid x\nendsolid x\n", "no vertices or no faces"),
]:
    mesh_case(_name, "t.stl", _data, _expect)

mesh_case("an upper-case extension", "T.OBJ", TRI + "f 1 2 3\n", (1, 3))
mesh_case("a file named .obj", ".obj", TRI + "f 1 2 3\n", (1, 3))
mesh_case("no extension", "t", TRI + "f 1 2 3\n", "cannot read")
mesh_case("an unknown extension", "t.xyz", TRI + "f 1 2 3\n", "cannot read")
mesh_case("an OBJ named .off", "t.off", TRI + "f 1 2 3\n", "cannot read")
mesh_case("a name with spaces and unicode", "ü mesh é.obj", TRI + "f 1 2 3\n", (1, 3))


@case("mesh: a directory named t.obj")
def _(d):
    from light_transfer import meshes
    (d / "t.obj").mkdir()
    kind, value = outcome(lambda: meshes.read_mesh_file(d / "t.obj"))
    return kind == "error" and "not a regular file" in value, value[:200]


@case("mesh: a file without read permission")
def _(d):
    from light_transfer import meshes
    if os.geteuid() == 0:
        return True, "skipped in effect: root reads every file (a mode 000 file is readable)"
    p = d / "t.obj"
    p.write_text(TRI + "f 1 2 3\n")
    p.chmod(0)
    kind, value = outcome(lambda: meshes.read_mesh_file(p))
    return kind == "error" and "cannot open" in value, value[:200]


@case("mesh: a symlink to a mesh, and a dangling one")
def _(d):
    from light_transfer import meshes
    (d / "real.obj").write_text(TRI + "f 1 2 3\n")
    (d / "link.obj").symlink_to(d / "real.obj")
    (d / "dangling.obj").symlink_to(d / "gone.obj")
    a = outcome(lambda: meshes.read_mesh_file(d / "link.obj"))
    b = outcome(lambda: meshes.read_mesh_file(d / "dangling.obj"))
    return (a[0] == "result" and b[0] == "error" and "no such file" in b[1]), f"{a[0]}; {b[1]}"


@case("mesh: a fifo named t.obj")
def _(d):
    from light_transfer import meshes
    os.mkfifo(d / "t.obj")
    kind, value = outcome(lambda: meshes.read_mesh_file(d / "t.obj"))
    return kind == "error" and "not a regular file" in value, value[:200]


@case("mesh: the file removed while a progress callback runs")
def _(d):
    from light_transfer import meshes
    p = d / "t.obj"
    p.write_text(TRI * 20000 + "f 1 2 3\n")
    removed = []

    def progress(f, s):
        if not removed:
            p.unlink()
            removed.append(True)
        return True
    kind, value = outcome(lambda: meshes.read_mesh_file(p, progress))
    # Open before the callback: the reading goes on from the open file (POSIX), or says why not.
    ok = kind == "result" and len(value.F) == 1 or kind == "error"
    return ok, f"{kind}: {str(value)[:150]}"


@case("mesh: the file truncated while a progress callback runs")
def _(d):
    from light_transfer import meshes
    p = d / "t.obj"
    p.write_text(TRI * 20000 + "f 1 2 3\n")
    done = []

    def progress(f, s):
        if not done:
            with open(p, "r+") as stream:
                stream.truncate(100)
            done.append(True)
        return True
    kind, value = outcome(lambda: meshes.read_mesh_file(p, progress))
    ok = kind == "error" or (kind == "result" and len(value.F) <= 1)
    return ok, f"{kind}: {str(value)[:150]}"


# --- the lights JSON ----------------------------------------------------------------------------

def lights_case(name, text, expect):
    """expect: the number of lights read, or words of the one-line ValueError."""

    @case(f"lights json: {name}")
    def _(d):
        from light_transfer import lights_json
        p = d / "l.json"
        p.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8", "surrogatepass"))
        kind, value = outcome(lambda: lights_json.read_lights(p))
        if kind == "crash":
            return False, value[:300]
        if isinstance(expect, int):
            if kind == "error":
                return False, f"refused: {value[:200]}"
            return len(value.positions) == expect, f"{len(value.positions)} lights"
        if kind == "result":
            return False, f"read {len(value.positions)} lights, should be refused ({expect!r})"
        return expect in value, value[:200]


P = '"position": [0.5, 0.5, 1.2]'
for _name, _text, _expect in [
    ("minimal", f'{{"lights": [{{{P}}}]}}', 1),
    ("every field", f'{{"lights": [{{{P}, "color": [1, 0.5, 0], "energy": 5, "radius": 0}}]}}',
     1),
    ("integers for numbers", '{"lights": [{"position": [0, 1, 2], "energy": 5}]}', 1),
    ("an OUT.json read back", f'{{"lights": [{{{P}, "target": 0, "example_part": 1, '
     '"method": "mst"}]}', 1),
    ("an extra top-level field", f'{{"version": 3, "lights": [{{{P}}}]}}', 1),
    ("CRLF and tabs", f'{{\r\n\t"lights": [\r\n\t{{{P}}}\r\n]\r\n}}\r\n', 1),
    ("a misspelt field", f'{{"lights": [{{{P}, "colour": [1, 1, 1]}}]}}', "unknown field"),
    ("position missing", '{"lights": [{"energy": 5}]}', '"position" is missing'),
    ("position as a string", '{"lights": [{"position": "0 0 0"}]}', "expected a list of 3"),
    ("position with strings", '{"lights": [{"position": ["0", "0", "0"]}]}', "finite numbers"),
    ("position of 2", '{"lights": [{"position": [0, 0]}]}', "expected a list of 3"),
    ("position of 4", '{"lights": [{"position": [0, 0, 0, 1]}]}', "expected a list of 3"),
    ("position nested", '{"lights": [{"position": [[0], [0], [0]]}]}', "finite numbers"),
    ("position of booleans", '{"lights": [{"position": [true, false, true]}]}', "finite"),
    ("position null", '{"lights": [{"position": null}]}', "expected a list of 3"),
    ("NaN literal", '{"lights": [{"position": [NaN, 0, 0]}]}', "finite numbers"),
    ("Infinity literal", '{"lights": [{"position": [Infinity, 0, 0]}]}', "finite numbers"),
    ("-Infinity energy", f'{{"lights": [{{{P}, "energy": -Infinity}}]}}', "finite number >= 0"),
    ("1e400 (overflows to inf)", '{"lights": [{"position": [1e400, 0, 0]}]}', "finite numbers"),
    ("an integer of 400 digits", '{"lights": [{"position": [' + "9" * 400 + ', 0, 0]}]}',
     "finite numbers"),
    ("an integer of 5000 digits", '{"lights": [{"position": [' + "9" * 5000 + ', 0, 0]}]}',
     "too many digits"),
    ("energy as a string", f'{{"lights": [{{{P}, "energy": "5"}}]}}', "expected a number"),
    ("energy negative", f'{{"lights": [{{{P}, "energy": -1}}]}}', "finite number >= 0"),
    ("energy true", f'{{"lights": [{{{P}, "energy": true}}]}}', "expected a number"),
    ("radius null", f'{{"lights": [{{{P}, "radius": null}}]}}', "expected a number"),
    ("colour negative", f'{{"lights": [{{{P}, "color": [-1, 0, 0]}}]}}', ">= 0.0"),
    ("colour of 4 (RGBA)", f'{{"lights": [{{{P}, "color": [1, 1, 1, 1]}}]}}', "list of 3"),
    ("duplicate key in a light", f'{{"lights": [{{{P}, {P}}}]}}', "appears twice"),
    ("duplicate lights key", f'{{"lights": [], "lights": [{{{P}}}]}}', "appears twice"),
    ("lights an object", f'{{"lights": {{{P}}}}}', 'a "lights" list'),
    ("lights null", '{"lights": null}', 'a "lights" list'),
    ("a top-level list", f'[{{{P}}}]', 'a "lights" list'),
    ("a top-level string", '"lights"', 'a "lights" list'),
    ("empty list", '{"lights": []}', "is empty"),
    ("a light that is a list", '{"lights": [[0, 0, 0]]}', "expected an object"),
    ("a light that is null", '{"lights": [null]}', "expected an object"),
    ("trailing comma", f'{{"lights": [{{{P}}},]}}', "not valid JSON"),
    ("single quotes", "{'lights': []}", "not valid JSON"),
    ("a comment", f'// lights\n{{"lights": [{{{P}}}]}}', "not valid JSON"),
    ("two documents", f'{{"lights": [{{{P}}}]}} {{}}', "not valid JSON"),
    ("truncated", f'{{"lights": [{{{P}', "not valid JSON"),
    ("empty file", "", "not valid JSON"),
    ("a BOM", f'\ufeff{{"lights": [{{{P}}}]}}', 1),
    ("UTF-16 with a BOM", f'{{"lights": [{{{P}}}]}}'.encode("utf-16"), "not UTF-8"),
    ("latin-1 bytes in a string", b'{"lights": [{"position": [0, 0, 0], "method": "caf\xe9"}]}',
     "not UTF-8"),
    ("a lone surrogate escape", f'{{"lights": [{{{P}, "method": "\\ud800"}}]}}', 1),
    ("a NUL byte", f'{{"lights": [{{{P}}}]}}\x00', "not valid JSON"),
    ("a key with an escaped NUL", f'{{"lights": [{{{P}, "a\\u0000": 1}}]}}', "unknown field"),
    ("10^5 lights", '{"lights": [' + ",".join([f"{{{P}}}"] * 100_000) + "]}", 100_000),
    ("garbage nested 10^4 deep in an extra field",
     '{"x": ' + "[" * 10_000 + "]" * 10_000 + f', "lights": [{{{P}}}]}}', "nested too deeply"),
]:
    lights_case(_name, _text, _expect)


# --- the Python API at the edges of every parameter ---------------------------------------------

def api_transfer(**options):
    from light_transfer import api
    lights = api.Lights(positions=np.array([[0.5, 0.5, 1.2]]), colors=np.ones((1, 3)),
                        energies=np.full(1, 10.0), radii=np.full(1, 0.05))
    return api.transfer([api.Mesh(*box((0, 0, 0), (1, 1, 1)))], lights,
                        [api.Mesh(*box((0, 0, 0), (1.3, 1.3, 1.3)))],
                        api.TransferOptions(**options))


def api_case(name, options, expect):
    """expect: "result" (a finite light at least) or the words of the ValueError."""

    @case(f"api: {name}")
    def _(d):
        kind, value = outcome(lambda: api_transfer(**options))
        if kind == "crash":
            return False, value[:300]
        if expect == "result":
            if kind == "error":
                return False, f"refused: {value[:200]}"
            P = np.asarray(value.lights.positions)
            return len(P) > 0 and bool(np.isfinite(P).all()), f"{len(P)} lights"
        if kind == "result":
            return False, f"accepted, should be refused ({expect!r})"
        return expect in value, value[:200]


def _ranges():
    from light_transfer.api import PARAMETER_RANGES
    return PARAMETER_RANGES


def _edges(name, spec):
    """(value, expected) at and just past both ends of a parameter's range."""
    lo, hi, is_int = spec["min"], spec["max"], spec["type"] == "int"
    step_lo = 1 if is_int else max(abs(lo) * 1e-6, 1e-9)
    step_hi = 1 if is_int else max(abs(hi) * 1e-6, 1e-9)
    out = []
    if spec["min_exclusive"]:
        out += [(lo, name), (lo + step_lo, "result")]
    else:
        out += [(lo, "result"), (lo - step_lo, name)]
    if hi != float("inf") and name not in ("resolution", "voxel_budget", "threads", "seed"):
        out += [(hi, name), (hi - step_hi, "result")] if spec["max_exclusive"] else \
            [(hi, "result"), (hi + step_hi, name)]
    elif hi != float("inf"):  # too slow or too big to run at the top: only past it
        out.append((hi + step_hi, name))
    if not is_int:
        out += [(float("nan"), name), (float("-inf"), name)]
    return out


def _transfer_fields():
    import dataclasses

    from light_transfer.api import TransferOptions
    return {f.name for f in dataclasses.fields(TransferOptions)}


for _name, _spec in _ranges().items():
    if _name not in _transfer_fields():
        continue
    for _value, _expect in _edges(_name, _spec):
        if _name == "voxel_budget" and _value == _spec["min"]:
            _expect = "exceed the budget of 1000"  # a clear refusal of this pair at 1000
        if _name == "block_size" and _value == _spec["min"] - 1:
            _expect = "block_size"
        api_case(f"{_name}={_value!r}", {_name: _value}, _expect)
    if _spec["zero_allowed"]:
        api_case(f"{_name}=0", {_name: 0}, "result")


def segment_case(name, options, expect):
    @case(f"api segment: {name}")
    def _(d):
        from light_transfer import segmentation
        V, F = box((0, 0, 0), (1, 1, 1))
        kind, value = outcome(lambda: segmentation.segment(V, F, **options))
        if kind == "crash":
            return False, value[:300]
        if expect == "result":
            return kind == "result" and len(value.labels) == len(F), f"{kind}"
        return kind == "error" and expect in value, str(value)[:200]


for _name in ("cone_angle", "rays", "weld_tolerance", "clusters", "smoothing", "min_part_area"):
    for _value, _expect in _edges(_name, _ranges()[_name]):
        segment_case(f"{_name}={_value!r}", {_name: _value}, _expect)

for _name, _options, _expect in [
    ("seed a float", {"seed": 1.5}, "seed"),
    ("seed a string", {"seed": "1"}, "seed"),
    ("seed True", {"seed": True}, "seed"),
    ("resolution a numpy int", {"resolution": np.int64(24)}, "result"),
    ("resolution a float", {"resolution": 24.0}, "resolution"),
    ("method unknown", {"method": "best"}, "method"),
    ("method upper-case", {"method": "MST"}, "method"),
]:
    api_case(_name, _options, _expect)


# --- the command line ---------------------------------------------------------------------------

def cli(d, *extra, target_text=None, lights_text=None, limit=120.0, out=None):
    V, F = box((0, 0, 0), (1, 1, 1))
    (d / "e.obj").write_text(obj_text(V, F))
    (d / "t.obj").write_text(target_text or obj_text(V * 1.3, F))
    (d / "l.json").write_text(lights_text or '{"lights": [{"position": [0.5, 0.5, 1.2]}]}')
    cmd = [sys.executable, "-m", "light_transfer", "transfer", "--example", str(d / "e.obj"),
           "--lights", str(d / "l.json"), "--target", str(d / "t.obj"), "--out",
           str(out or d / "out.json"), "--quiet", *extra]
    t0 = time.monotonic()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=limit)
    except subprocess.TimeoutExpired:
        return None, f"hung past {limit:.0f} s"
    return p, f"exit {p.returncode} in {time.monotonic() - t0:.1f} s: {p.stderr.strip()[-200:]}"


def cli_case(name, extra, expect, ci=False, **kw):
    """expect: 0 (and an OUT.json with a light) or the words of the one error line (exit 2)."""

    @case(f"cli: {name}", ci=ci)
    def _(d):
        p, what = cli(d, *extra, **kw)
        if p is None:
            return False, what
        err = p.stderr.strip()
        if expect == 0:
            ok = p.returncode == 0 and "lights" in json.loads(
                (kw.get("out") or d / "out.json").read_text())
            return ok, what
        one = p.returncode == 2 and len(err.splitlines()) == 1 and "Traceback" not in err
        return one and expect in err, what


for _name, _extra, _expect in [
    ("--seed with spaces", ["--seed", " 7 "], 0),
    ("--seed empty", ["--seed", ""], "--seed"),
    ("--seed +7", ["--seed", "+7"], 0),
    ("--seed 1_000 (Python's int reads it)", ["--seed", "1_000"], 0),
    ("--resolution 24.0", ["--resolution", "24.0"], "--resolution"),
    ("--resolution 0x18", ["--resolution", "0x18"], "--resolution"),
    ("--resolution given twice", ["--resolution", "24", "--resolution", "32"], 0),
    ("--threads -1", ["--threads", "-1"], "--threads"),
    ("--tolerance -1e-06 (argparse: 'expected one argument')", ["--tolerance", "-1e-06"],
     "--tolerance: must be in [0, 10] (got -1e-06)"),
    ("--max-match-distance -inf", ["--max-match-distance", "-inf"], "must be in [0, inf]"),
    ("--smoothing -1E+2", ["--smoothing", "-1E+2"], "must be in [0, 1]"),
    ("--threads -0x1", ["--threads", "-0x1"], "--threads: expected an integer"),
    ("--tolerance 1e-320", ["--tolerance", "1e-320"], 0),
    ("--tolerance -0", ["--tolerance", "-0"], 0),
    ("--tolerance infinity", ["--tolerance", "infinity"], "--tolerance"),
    ("--max-match-distance 1e308", ["--max-match-distance", "1e308"], 0),
    ("--max-match-distance 1e309", ["--max-match-distance", "1e309"], 0),
    ("--max-match-distance -1", ["--max-match-distance", "-1"], "--max-match-distance"),
    ("--method unknown", ["--method", "best"], "--method"),
    ("--method-override to a part that is not there", ["--method-override", "5=mst"], "5"),
    ("--method-override without =", ["--method-override", "mst"], "PART=METHOD"),
    ("--method-override -1=mst", ["--method-override", "-1=mst"], "--method-override"),
    ("an unknown option", ["--colour", "red"], "unrecognized arguments"),
    ("an option abbreviated", ["--resol", "24"], 0),
]:
    cli_case(_name, _extra, _expect)

cli_case("a target OBJ with a BOM, tabs and CRLF", [], 0, ci=True,
         target_text="\ufeff" + obj_text(*box((0, 0, 0), (1.3, 1.3, 1.3))).replace(
             " ", "\t").replace("\n", "\r\n"))
cli_case("a target OBJ of 'f 1 2 3.5'", [], "'3.5'", ci=True, target_text=TRI + "f 1 2 3.5\n")
cli_case("a target OBJ of v 1e309", [], "overflows a double", target_text=TRI + "v 1e309 0 0\n"
         "f 1 2 3\n")
cli_case("lights json with NaN", [], "finite numbers",
         lights_text='{"lights": [{"position": [NaN, 0, 0]}]}')


@case("cli: --out in a folder that does not exist", ci=False)
def _(d):
    p, what = cli(d, out=d / "no" / "such" / "out.json")
    err = p.stderr.strip() if p else ""
    return p is not None and p.returncode == 2 and len(err.splitlines()) == 1, what


@case("cli: --out in a read-only folder", ci=False)
def _(d):
    if os.geteuid() == 0:
        return True, "root writes into a read-only folder: nothing to refuse"
    (d / "ro").mkdir()
    (d / "ro").chmod(0o500)
    p, what = cli(d, out=d / "ro" / "out.json")
    err = p.stderr.strip() if p else ""
    return p is not None and p.returncode == 2 and len(err.splitlines()) == 1, what


@case("cli: --out onto an existing read-only file", ci=False)
def _(d):
    if os.geteuid() == 0:
        return True, "root writes over a read-only file: nothing to refuse"
    (d / "out.json").write_text("{}")
    (d / "out.json").chmod(0o400)
    p, what = cli(d)
    err = p.stderr.strip() if p else ""
    return p is not None and p.returncode == 2 and len(err.splitlines()) == 1, what


@case("cli: --out /dev/full (disk full)", ci=False)
def _(d):
    p, what = cli(d, out=Path("/dev/full"))
    err = p.stderr.strip() if p else ""
    return p is not None and p.returncode == 2 and len(err.splitlines()) == 1, what


@case("cli: --out is a folder", ci=False)
def _(d):
    (d / "dir").mkdir()
    p, what = cli(d, out=d / "dir")
    err = p.stderr.strip() if p else ""
    return p is not None and p.returncode == 2 and len(err.splitlines()) == 1, what


def main(argv):
    from hostile_sweep import run_sweep

    return run_sweep([(name, fn, False) for name, fn, _ci in CASES], argv)


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    sys.exit(min(main(sys.argv[1:]), 100))
