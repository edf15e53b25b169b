"""Hostile and careless inputs through the Python API, the native bindings and the command line:
each is a clear ValueError naming the stage and the parameter (one line and exit 2 on the CLI),
or the right result.  The table of ranges (native/parameter_ranges.h) is checked against every
front end that reads it."""

import dataclasses
import math
import re
import struct
import subprocess
import sys
import time

import numpy as np
import pytest
from light_transfer import api, cli
from light_transfer._native_loader import native
from light_transfer.api import PARAMETER_RANGES, Cancelled, TransferOptions, transfer
from light_transfer.meshes import intake, read_mesh_file
from shapes import box, obj_text
from test_transfer import HEAD, POLE, head_lights, lights_of

NUMERIC = [f.name for f in dataclasses.fields(TransferOptions) if f.name in PARAMETER_RANGES]


def _outside(spec):
    """Values just outside the range (below and above, where there is an outside)."""
    if spec["type"] == "int":
        out = [spec["min"] - 1, spec["max"] + 1] + ([-1] if spec["zero_allowed"] else [])
        return [v for v in out if not (spec["zero_allowed"] and v == 0)]
    out = []
    lo, hi = float(spec["min"]), float(spec["max"])
    out.append(lo if spec["min_exclusive"] else np.nextafter(lo, -np.inf))
    if math.isfinite(hi):
        out.append(hi if spec["max_exclusive"] else np.nextafter(hi, np.inf))
    out.append(float("nan"))
    return out


def _edges(spec):
    """Values at the edges that the range includes."""
    edges = []
    if spec["type"] == "int":
        return [spec["min"], spec["max"]] + ([0] if spec["zero_allowed"] else [])
    if not spec["min_exclusive"]:
        edges.append(float(spec["min"]))
    if not spec["max_exclusive"]:
        edges.append(float(spec["max"]))
    return edges


@pytest.mark.parametrize("name", [k for k, v in PARAMETER_RANGES.items()
                                  if v["stage"] == "segmentation"])
def test_segmentation_refuses_just_outside_its_table_ranges_and_accepts_the_edges(name):
    """The segmentation's own ranges (cone_angle, rays, merge_contrast, concavity_weight) are the
    table's (native/parameter_ranges.h), not constants of sdf_segmentation.cpp."""
    n = native()
    V, F = box((0, 0, 0), (1, 1, 1))
    spec = PARAMETER_RANGES[name]
    run = (n.segment_sdf if name in ("cone_angle", "rays")
           else lambda V, F, **k: n.segment_from_sdf(V, F, np.ones(len(F)), **k))
    for bad in _outside(spec):
        with pytest.raises(ValueError, match=f"segmentation: {name} must be in "
                           + re.escape(spec["text"])):
            run(V, F, **{name: bad})
    inside = _edges(spec) or [0.5 * (spec["min"] + spec["max"])]
    for edge in inside:
        labels = run(V, F, **{name: edge})[0]
        assert len(labels) == len(F)


def test_every_option_has_a_range_and_the_names_match():
    assert set(NUMERIC) == {f.name for f in dataclasses.fields(TransferOptions)} - {
        "method", "method_overrides", "segment_example", "segment_targets", "reuse_copies"}
    for name, spec in PARAMETER_RANGES.items():
        default = getattr(TransferOptions(), name, None)
        if default is not None:  # the defaults lie in the ranges
            assert api.check_option(name, default) == default, name
        low = 0 if spec["zero_allowed"] else spec["min"]
        assert low <= spec["soft_min"] <= spec["soft_max"] <= spec["max"], name
    assert PARAMETER_RANGES["seed"]["max"] == 2**64 - 1


@pytest.mark.parametrize("name", NUMERIC)
def test_api_and_core_refuse_just_outside_and_accept_the_edges(name):
    spec = PARAMETER_RANGES[name]
    for value in _outside(spec):
        with pytest.raises(ValueError, match=f"transfer: {name} must be in"):
            api._parameters(TransferOptions(**{name: value}))
        params = native().TransferParameters()
        if name == "seed":
            continue  # the type holds exactly [0, 2^64): pybind11 refuses the rest
        try:
            setattr(params, name, value)
        except TypeError:
            continue  # does not fit the core's field type at all
        with pytest.raises(ValueError, match=f"transfer: {name} must be in"):
            params.validate()
    for value in _edges(spec):
        params = api._parameters(TransferOptions(**{name: value}))
        assert getattr(params, name) == value


def test_oversized_and_wrong_type_values_name_the_parameter():
    for name, value, what in (("clusters", 2**70, "must be in"), ("seed", 2**64, "must be in"),
                              ("seed", -1, "must be in"), ("voxel_budget", 10**30, "must be in"),
                              ("smoothing", 10**400, "must be in"),
                              ("resolution", 64.0, "must be an integer"),
                              ("threads", True, "must be a number"),
                              ("overlap", "0.2", "must be a number")):
        with pytest.raises(ValueError, match=f"transfer: {name} {what}"):
            api._parameters(TransferOptions(**{name: value}))
    with pytest.raises(ValueError, match="transfer: segment_targets must be a bool"):
        api._parameters(TransferOptions(segment_targets=1))
    assert api._parameters(TransferOptions(seed=2**64 - 1)).seed == 2**64 - 1
    assert api._parameters(TransferOptions(resolution=np.int64(32))).resolution == 32


@pytest.mark.parametrize("name", NUMERIC)
def test_cli_refuses_just_outside_and_accepts_the_edges(name, capsys):
    spec = PARAMETER_RANGES[name]
    parser = cli.build_parser()
    base = ["transfer", "--example", "a.obj", "--lights", "l.json", "--target", "t.obj",
            "--out", "o.json"]
    flag = "--" + name.replace("_", "-")
    for value in _outside(spec):
        with pytest.raises(SystemExit) as exit_info:
            parser.parse_args([*base, f"{flag}={float(value)!r}" if spec["type"] == "float"
                               else f"{flag}={value}"])
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and flag in err and "must be in" in err, err
    for value in _edges(spec):
        args = parser.parse_args([*base, f"{flag}={value}"])
        assert getattr(args, name) == value


def test_cli_seed_edges_and_abuse_exit_2_with_one_line():
    def run(*args):
        return subprocess.run([sys.executable, "-m", "light_transfer", "transfer", "--example",
                               "a.obj", "--lights", "l.json", "--target", "t.obj", "--out",
                               "o.json", *args], capture_output=True, text=True)

    for args in (["--seed", "-1"], ["--threads", "100000"], ["--clusters", "0"],
                 ["--seed", str(2**64)], ["--resolution", "1e3"]):
        r = run(*args)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, (args, r.stderr)
        assert args[0] in r.stderr
    r = run("--seed", str(2**64 - 1))  # accepted; then the missing file is the error
    assert r.returncode == 2 and "a.obj" in r.stderr and "seed" not in r.stderr


# ---------------------------------------------------------------------------------------------
# Mesh files: counts are bounded by the file size, errors come fast.


def _timed_read(path):
    start = time.perf_counter()
    with pytest.raises(ValueError) as error:
        read_mesh_file(path)
    assert time.perf_counter() - start < 2.0
    return str(error.value)


def test_off_counts_past_the_file_size_are_refused_fast(tmp_path):
    face = tmp_path / "face.off"
    face.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2147483648 0 1 2\n")
    assert "more than its" in _timed_read(face) and "face.off" in _timed_read(face)
    header = tmp_path / "header.off"
    header.write_text("OFF\n1099511627776 1 0\n0 0 0\n")
    assert "header.off" in _timed_read(header)  # CGAL's scanner or the bound: fast either way
    faces = tmp_path / "faces.off"
    faces.write_text("OFF\n3 4000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    assert "faces.off" in _timed_read(faces)


def _ply(path, body, count_type="uint", fmt="ascii", faces=1):
    header = (f"ply\nformat {fmt} 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
              f"property float z\nelement face {faces}\n"
              f"property list {count_type} int vertex_indices\nend_header\n")
    path.write_bytes(header.encode() + body)
    return path


def test_ply_counts_past_the_file_size_are_refused_fast(tmp_path):
    ascii_ok = _ply(tmp_path / "ok.ply", b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    assert read_mesh_file(ascii_ok).F.tolist() == [[0, 1, 2]]
    huge = _ply(tmp_path / "ascii.ply", b"0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n")
    assert "list of 4000000000 entries" in _timed_read(huge)
    negative = _ply(tmp_path / "neg.ply", b"0 0 0\n1 0 0\n0 1 0\n-1 0 1 2\n", count_type="int")
    assert "entries" in _timed_read(negative)
    verts = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    binary_ok = _ply(tmp_path / "bin_ok.ply", verts + struct.pack("<I3i", 3, 0, 1, 2),
                     fmt="binary_little_endian")
    assert read_mesh_file(binary_ok).F.tolist() == [[0, 1, 2]]
    binary = _ply(tmp_path / "bin.ply", verts + struct.pack("<I3i", 2**31, 0, 1, 2),
                  fmt="binary_little_endian")
    assert "list of 2147483648 entries" in _timed_read(binary)
    big_endian = _ply(tmp_path / "be.ply", struct.pack(">9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) +
                      struct.pack(">I3i", 2**31, 0, 1, 2), fmt="binary_big_endian")
    assert "entries" in _timed_read(big_endian)
    elements = _ply(tmp_path / "many.ply", b"0 0 0\n", faces=10**15)
    assert "declares" in _timed_read(elements)


@pytest.mark.parametrize("content", [b"", b"\x00" * 100, b"solid x\nfacet normal 0 0 0\n",
                                     b"OFF\n3 1\n", b"OFF\n-3 -1 0\n", b"ply\nformat ascii\n",
                                     b"v 0 0 0\nv 1 0 0\nf 1 2 3\n", b"v nan 0 0\nf 1 1 1\n"])
@pytest.mark.parametrize("suffix", [".obj", ".off", ".ply", ".stl"])
def test_garbage_files_are_a_clear_error(tmp_path, content, suffix):
    path = tmp_path / f"garbage{suffix}"
    path.write_bytes(content)
    try:
        mesh = read_mesh_file(path)
    except ValueError as error:
        assert "mesh file:" in str(error)
        return
    with pytest.raises(ValueError, match="mesh intake"):  # read but unusable
        intake(mesh.V, mesh.F)


def test_a_binary_stl_declaring_4e9_triangles_is_refused_fast(tmp_path):
    path = tmp_path / "short.stl"
    path.write_bytes(b"\x00" * 80 + struct.pack("<I", 4_000_000_000) + b"\x00" * 50)
    _timed_read(path)


# ---------------------------------------------------------------------------------------------
# Native bindings: indices are never wrapped or truncated.

V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], np.int32)


@pytest.mark.parametrize("faces, match", [
    (F.astype(np.int64) + 2**32, "has vertex index 4294967296"),
    (F.astype(np.uint64) + np.uint64(2**63), "has vertex index 9223372036854775808"),
    (F.astype(np.float64) + 0.5, "must hold integer vertex indices"),
    (F.astype(np.float64), "must hold integer vertex indices"),
    (F.astype(bool), "must hold integer vertex indices"),
    (F[:, :2], "must have shape"),
    (F - 1, "has vertex index -1"),
])
def test_bindings_refuse_indices_they_would_wrap(faces, match):
    calls = [
        lambda: native().intake_mesh(V, faces),
        lambda: native().segment_sdf(V, faces),
        lambda: native().shape_diameter(V, faces),
        lambda: native().describe_part(V, faces),
        lambda: native().find_congruent_meshes([(V, faces), (V, F)]),
        lambda: native().transfer_lights([(V, faces)], V[:1], np.ones((1, 3)), np.ones(1),
                                         np.ones(1), [(V, F)]),
    ]
    for call in calls:
        with pytest.raises(ValueError, match=match):
            call()


def test_bindings_take_any_strides_and_integer_dtypes():
    big = np.zeros((4, 6))
    big[:, ::2] = V  # non-contiguous vertices
    out = native().intake_mesh(big[:, ::2], F.astype(np.uint16)[:, [0, 1, 2]])
    assert len(out["F"]) == 4
    fortran = np.asfortranarray(F.astype(np.int64))
    assert len(native().intake_mesh(V, fortran)["F"]) == 4
    with pytest.raises(ValueError, match="V must hold real numbers"):
        native().intake_mesh(V.astype(complex), F)


# ---------------------------------------------------------------------------------------------
# Scale is not an error; the progress callback's return value is taken by its truth.


def _lamp_run(scale, **options):
    def s(mesh):
        return mesh.__class__(mesh.vertices * scale, mesh.faces, mesh.name)

    lights = head_lights()
    lights = lights_of(lights.positions * scale, lights.colors, lights.energies,
                       lights.radii * scale)
    target = HEAD.__class__(HEAD.vertices * [1.4, 1.4, 1.3] * scale, HEAD.faces)
    return transfer([s(POLE), s(HEAD)], lights, [target], TransferOptions(seed=3, **options))


@pytest.mark.parametrize("scale", [2.0**-13, 2.0**13])
def test_a_model_8000_times_smaller_or_larger_gets_exactly_the_same_lights(scale):
    # A model 1e-4 across raised OpenVDB's "Non-zero scale values required".  At a power of two
    # every computation scales exactly, so the lights are the same up to the scale.
    base, scaled = _lamp_run(1.0), _lamp_run(scale)
    assert len(base.lights) > 0
    np.testing.assert_allclose(scaled.lights.positions / scale, base.lights.positions,
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(scaled.lights.radii / scale, base.lights.radii, rtol=1e-12)
    np.testing.assert_array_equal(scaled.lights.colors, base.lights.colors)
    np.testing.assert_array_equal(scaled.source_a, base.source_a)


@pytest.mark.parametrize("scale", [1e-4, 1e4])
def test_a_model_1e4_times_smaller_or_larger_is_lit_like_its_copy(scale):
    # At other scales the rounding differs: the MST's geodesics (steps h, h*sqrt(2), h*sqrt(3))
    # may break ties between equal paths differently, moving an inserted light along its chain.
    base, scaled = _lamp_run(1.0), _lamp_run(scale)
    assert len(scaled.lights) == len(base.lights) > 0
    assert scaled.method == base.method
    np.testing.assert_array_equal(scaled.source_a, base.source_a)
    np.testing.assert_array_equal(scaled.source_b, base.source_b)
    diagonal = np.linalg.norm(np.ptp(HEAD.vertices * [1.4, 1.4, 1.3], axis=0))
    assert np.abs(scaled.lights.positions / scale - base.lights.positions).max() < 0.1 * diagonal
    copied = base.blend == 0  # lights copied from one example light: exactly where it puts them
    np.testing.assert_allclose(scaled.lights.positions[copied] / scale,
                               base.lights.positions[copied], rtol=0, atol=1e-9)


def test_progress_return_value_is_taken_by_its_truth():
    calls = []

    def counting(value):
        def progress(fraction, stage):
            calls.append(stage)
            return value
        return progress

    for value in (1, np.bool_(True), "yes", None):
        calls.clear()
        transfer_result = transfer([POLE, HEAD], head_lights(), [HEAD], progress=counting(value))
        assert len(transfer_result.lights) > 0 and calls
    for value in (0, np.bool_(False), "", False):
        with pytest.raises(Cancelled):
            transfer([POLE, HEAD], head_lights(), [HEAD], progress=counting(value))

    class NoTruth:
        def __bool__(self):
            raise ZeroDivisionError("no truth here")

    with pytest.raises(ZeroDivisionError, match="no truth here"):
        transfer([POLE, HEAD], head_lights(), [HEAD], progress=counting(NoTruth()))


def test_examples_without_lights_and_broken_lights_are_value_errors():
    empty = lights_of(np.zeros((0, 3)))
    with pytest.raises(ValueError, match="transfer: the example has no lights"):
        transfer([HEAD], empty, [HEAD])
    nan = head_lights()
    nan.positions = nan.positions.copy()
    nan.positions[0, 0] = np.nan
    with pytest.raises(ValueError, match="transfer: non-finite light"):
        transfer([HEAD], nan, [HEAD])
    with pytest.raises(ValueError, match="transfer: light colors has 1 rows for 6 lights"):
        transfer([HEAD], lights_of(head_lights().positions, colors=[[1, 1, 1]]), [HEAD])


def test_the_readme_holds_the_ranges_table_of_the_core():
    import importlib.util

    from conftest import ROOT

    spec = importlib.util.spec_from_file_location("ranges_table", ROOT / "scripts" /
                                                  "ranges_table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    readme = (ROOT / "README.md").read_text()
    assert module.block() in readme, "README.md: run scripts/ranges_table.py --write"


@pytest.mark.parametrize("content, match", [
    (b'{"lights": [{"position": [1' + b"0" * 400 + b', 0, 0]}]}', "expected finite numbers"),
    (b'{"lights": [{"position": [0, 0, 0], "energy": 1' + b"0" * 400 + b"}]}",
     "expected a finite number"),
    (b'{"lights": [{"position": [1' + b"0" * 5000 + b', 0, 0]}]}', "not a usable JSON file"),
    (b"[" * 100000 + b"]" * 100000, "not a usable JSON file"),
    (b"\xff\xfe\x00garbage", "not UTF-8 text"),
    (b'{"lights": [{"position": [NaN, 0, 0]}]}', "expected finite numbers"),
    (b'{"lights": [{"position": [0, 0, 0], "color": [-1, 0, 0]}]}', "expected numbers >= 0"),
    (b'{"lights": []}', "the lights list is empty"),
    (b'{"lights": {"position": [0, 0, 0]}}', 'expected an object with a "lights" list'),
])
def test_broken_lights_json_is_one_line_naming_the_file(tmp_path, content, match):
    from light_transfer import lights_json

    path = tmp_path / "lights.json"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=match) as error:
        lights_json.read_lights(path)
    assert str(path) in str(error.value) and "\n" not in str(error.value)


@pytest.mark.parametrize("offset", [1e6, 1e9, 1e12])
def test_a_part_far_from_the_origin_has_the_descriptor_of_its_copy(offset):
    # The PCA moments were taken about the world origin: at 1e9 the extent ratios became 0 and
    # the part matched nothing ("no example part within max_match_distance").
    V0 = HEAD.vertices - HEAD.vertices.mean(axis=0)
    here = native().describe_part(V0, HEAD.faces)
    far = native().describe_part(V0 + [offset, 0, 0], HEAD.faces)
    assert native().descriptor_distance(here, far) < 0.01
    # At 1e12 the coordinates themselves are rounded to 1.2e-4 (a double's step there).
    np.testing.assert_allclose(far.pca, here.pca, atol=1e-3 if offset > 1e10 else 1e-6)


def test_a_stray_vertex_far_away_does_not_weld_the_part_into_a_point():
    V = np.vstack([HEAD.vertices, [[1e12, 0, 0]]])
    out = intake(V, HEAD.faces)
    assert len(out.F) == len(HEAD.faces) and out.dropped_degenerate == 0
    result = transfer([POLE, HEAD], head_lights(), [api.Mesh(V, HEAD.faces)])
    assert len(result.lights) > 0


# --- Scalar arguments of every native function (issue 9): a value of the wrong kind or past its
# C++ type is a ValueError naming the function, the parameter and its range, never pybind11's
# TypeError "incompatible function arguments" and never a wrapped value.

def _scalar_calls():
    """Per native function (or Class.method): a call with every argument valid but one scalar
    replaced, and the kind of each scalar parameter ('int', 'seed', 'real', 'bool')."""
    n = native()
    V, F = box((0, 0, 0), (1, 1, 1))
    shell = n.voxelize_shell(V, F, 0.25)
    frame = n.pca_frame(shell.centers)
    graph = n.ShellGraph(shell)
    lights = np.array([[0.5, 0.5, 1.1]])
    img = np.zeros((8, 8), np.float32)
    valid = np.ones((8, 8), np.uint8)
    label = np.full((8, 8), -1, np.int32)
    copies = n.find_target_copies([(V, F)], n.TransferParameters())
    plan = n.plan_transfer([(V, F)], lights, np.ones((1, 3)), np.ones(1), np.full(1, 0.1),
                           [(V, F)], copies, n.TransferParameters())
    placed = {"positions": lights, "source_a": np.zeros(1, np.int32),
              "source_b": np.zeros(1, np.int32), "blend": np.zeros(1)}
    example = {"positions": lights, "colors": np.ones((1, 3)), "energies": np.ones(1),
               "radii": np.full(1, 0.1)}
    desc = n.describe_part(V, F)
    p = n.TransferParameters()
    return {
        "segment_sdf": (lambda **k: n.segment_sdf(V, F, **k),
                        {"cone_angle": "real", "rays": "int", "clusters": "int",
                         "smoothing": "real", "min_part_area": "real"}),
        "shape_diameter": (lambda **k: n.shape_diameter(V, F, **k),
                           {"cone_angle": "real", "rays": "int"}),
        "segment_from_sdf": (lambda **k: n.segment_from_sdf(V, F, np.ones(len(F)), **k),
                             {"clusters": "int", "smoothing": "real", "min_part_area": "real"}),
        "sdf_ray_values": (lambda **k: n.sdf_ray_values(V, F, **k),
                           {"cone_angle": "real", "rays": "int"}),
        "cgal_sdf_values": (lambda **k: n.cgal_sdf_values(V, F, **k),
                            {"cone_angle": "real", "rays": "int"}),
        "intake_mesh": (lambda **k: n.intake_mesh(V, F, **k), {"weld_tolerance": "real"}),
        "find_congruent_meshes": (lambda **k: n.find_congruent_meshes([(V, F)], **k),
                                  {"tolerance": "real", "allow_reflection": "bool"}),
        "transfer_mst": (lambda **k: n.transfer_mst(shell, frame, lights, shell, frame, **k),
                         {"insertion_factor": "real", "merge_ratio": "real"}),
        "refine_lights": (lambda **k: n.refine_lights(V, F, placed, example, np.zeros(1), **k),
                          {"merge_distance": "real"}),
        "transfer_synthesis": (
            lambda **k: n.transfer_synthesis(shell, frame, lights, shell, frame, **k),
            {"block_size": "int", "overlap": "real", "tolerance": "real", "threshold": "real",
             "seed": "seed"}),
        "quilt_image": (lambda **k: n.quilt_image(img, valid, label, valid, **k),
                        {"block_size": "int", "overlap": "int", "tolerance": "real",
                         "seed": "seed", "align_weight": "real"}),
        "describe_part": (lambda **k: n.describe_part(V, F, **k),
                          {"d2_samples": "int", "d2_bins": "int", "sdf_bins": "int",
                           "seed": "seed"}),
        "match_parts": (lambda **k: n.match_parts([desc], [desc], **k), {"max_distance": "real"}),
        "voxelize_shell": (lambda **k: n.voxelize_shell(V, F, **{"voxel_size": 0.25, **k}),
                           {"voxel_size": "real", "voxel_budget": "int"}),
        "voxel_size_for": (lambda **k: n.voxel_size_for(V, **{"resolution": 16, **k}),
                           {"resolution": "int"}),
        "voxel_size_for_pair": (lambda **k: n.voxel_size_for_pair(V, V, **{"resolution": 16, **k}),
                                {"resolution": "int"}),
        "pca_frame": (lambda **k: n.pca_frame(shell.centers, **k), {"skew_tolerance": "real"}),
        "check_parameter": (lambda **k: n.check_parameter("s", "smoothing", **{"value": 0.1, **k}),
                            {"value": "real"}),
        "select_targets": (lambda **k: n.select_targets(plan, **{"targets": [0], **k}),
                           {"targets": "int list"}),
        "VoxelShell.find": (lambda **k: shell.find(**{"i": 0, "j": 0, "k": 0, **k}),
                            {"i": "int", "j": "int", "k": "int"}),
        "ShellGraph.distances": (lambda **k: graph.distances(**{"source": 0, **k}),
                                 {"source": "int"}),
        "ShellGraph.distances_multi": (lambda **k: graph.distances_multi(**{"sources": [0], **k}),
                                       {"sources": "int list"}),
        "ShellGraph.path": (lambda **k: graph.path(**{"a": 0, "b": 1, **k}),
                            {"a": "int", "b": "int"}),
        "TransferParameters": (lambda **k: [setattr(p, a, v) for a, v in k.items()],
                               {**{name: ("seed" if name == "seed" else spec["type"].replace(
                                   "float", "real")) for name, spec in PARAMETER_RANGES.items()
                                   if spec["stage"] == "transfer"},
                                "segment_example": "bool", "segment_targets": "bool",
                                "reuse_copies": "bool"}),
    }


BAD_SCALARS = {
    "int": [2**70, -2**70, float("nan"), 2.5, "3", None, True, 1j],
    "seed": [-1, 2**64, float("nan"), "7", None],
    "real": ["x", None, 1j, 2**2000, [1.0]],
    "bool": [1, 0, None, "yes", 1.0],
    "int list": [[2**70], [float("nan")], "12", 5, [None]],
}

# Native functions with no scalar parameter (their arrays, sequences and objects are checked by
# the other tests of this file and of each stage).
NO_SCALARS = {
    "align_frame", "align_frames", "chamfer_distance", "classify_layout", "descriptor_distance",
    "execute_plan", "expand_copies", "facade_turn", "find_target_copies", "from_unit_cube",
    "intake_transfer_meshes", "merge_results", "plan_transfer", "read_mesh_file",
    "shell_texel_grid", "signed_surface_offsets", "stage_defaults", "to_unit_cube",
    "transfer_lights",
}


def test_every_native_function_is_classified_for_scalar_arguments():
    n = native()
    functions = {k for k in dir(n) if not k.startswith("_") and callable(getattr(n, k))
                 and not isinstance(getattr(n, k), type)}
    assert functions == (set(_scalar_calls()) | NO_SCALARS) - {
        k for k in _scalar_calls() if "." in k or k == "TransferParameters"}


SCALAR_FUNCTIONS = sorted(_scalar_calls())


@pytest.mark.parametrize("function", SCALAR_FUNCTIONS)
def test_scalar_arguments_of_the_wrong_kind_or_size_are_value_errors(function):
    call, params = _scalar_calls()[function]
    stage = function
    tried = 0
    for name, kind in params.items():
        for bad in BAD_SCALARS[kind]:
            with pytest.raises(ValueError) as info:
                call(**{name: bad})
            message = str(info.value)
            assert message.startswith(f"{stage}: {name}"), message
            assert " must be " in message, message
            tried += 1
            if kind in ("int", "seed", "real") and name in PARAMETER_RANGES:
                assert PARAMETER_RANGES[name]["text"] in message, message
    assert tried >= len(params) * 4


# --- Array and object arguments of every native function (issue 9): a string, None, a dict, a
# ragged list, a 1-D or 3-D array, a wrong column count, an object array, a number or bytes where
# an array, a bound class or a sequence belongs is a ValueError naming the function (or the
# binding's stage) and the parameter, never pybind11's TypeError or a cast RuntimeError.

def _array_calls():
    """Per native function: a call taking every array / object parameter as a keyword (all valid
    by default), and those parameters' names."""
    n = native()
    V, F = box((0, 0, 0), (1, 1, 1))
    shell = n.voxelize_shell(V, F, 0.25)
    frame = n.pca_frame(shell.centers)
    pts = shell.centers
    lights = np.array([[0.5, 0.5, 1.1]])
    img = np.zeros((8, 8), np.float32)
    valid = np.ones((8, 8), np.uint8)
    label = np.full((8, 8), -1, np.int32)
    p = n.TransferParameters()
    copies = n.find_target_copies([(V, F)], p)
    ex = {"positions": lights, "colors": np.ones((1, 3)), "energies": np.ones(1),
          "radii": np.full(1, 0.1)}
    light_args = {"positions": lights, "colors": np.ones((1, 3)), "energies": np.ones(1),
                  "radii": np.full(1, 0.1)}
    plan = n.plan_transfer([(V, F)], *light_args.values(), [(V, F)], copies, p)
    placed = {"positions": lights, "source_a": np.zeros(1, np.int32),
              "source_b": np.zeros(1, np.int32), "blend": np.zeros(1)}
    desc = n.describe_part(V, F)
    solved = n.execute_plan(plan, p)
    sdf = np.ones(len(F))

    def call(f, **defaults):
        return lambda **k: f(**{**defaults, **k}), list(defaults)

    frames = {"example": frame, "example_points": pts, "target": frame, "target_points": pts}
    pair = {"example_shell": shell, "example_frame": frame, "example_lights": lights,
            "target_shell": shell, "target_frame": frame}
    return {
        "intake_mesh": call(n.intake_mesh, V=V, F=F),
        "segment_sdf": call(n.segment_sdf, V=V, F=F),
        "shape_diameter": call(n.shape_diameter, V=V, F=F),
        "sdf_ray_values": call(n.sdf_ray_values, V=V, F=F),
        "cgal_sdf_values": call(n.cgal_sdf_values, V=V, F=F),
        "segment_from_sdf": call(n.segment_from_sdf, V=V, F=F, sdf=sdf),
        "describe_part": call(n.describe_part, vertices=V, faces=F, sdf=sdf),
        "classify_layout": call(n.classify_layout, lights=lights),
        "chamfer_distance": call(n.chamfer_distance, a=lights, b=lights),
        "signed_surface_offsets": call(n.signed_surface_offsets, V=V, F=F, points=lights),
        "voxelize_shell": call(lambda **k: n.voxelize_shell(voxel_size=0.25, **k), V=V, F=F),
        "voxel_size_for": call(lambda **k: n.voxel_size_for(resolution=16, **k), V=V),
        "facade_turn": call(n.facade_turn, V=V, F=F),
        "voxel_size_for_pair": call(lambda **k: n.voxel_size_for_pair(resolution=16, **k),
                                    A=V, B=V),
        "pca_frame": call(n.pca_frame, points=pts),
        "to_unit_cube": call(n.to_unit_cube, frame=frame, world=lights),
        "from_unit_cube": call(n.from_unit_cube, frame=frame, unit=lights),
        "align_frame": call(n.align_frame, **frames),
        "align_frames": call(n.align_frames, **frames),
        "transfer_mst": call(n.transfer_mst, **pair),
        "transfer_synthesis": call(n.transfer_synthesis, **pair),
        "shell_texel_grid": call(n.shell_texel_grid, shell=shell, frame=frame, points=lights),
        "refine_lights": call(n.refine_lights, V=V, F=F, placements=placed, example_lights=ex,
                              example_offsets=np.zeros(1)),
        "quilt_image": call(n.quilt_image, value=img, valid=valid, label=label,
                            canvas_valid=valid),
        "match_parts": call(n.match_parts, examples=[desc], targets=[desc]),
        "descriptor_distance": call(n.descriptor_distance, a=desc, b=desc),
        "find_congruent_meshes": call(n.find_congruent_meshes, meshes=[(V, F)]),
        "find_target_copies": call(n.find_target_copies, targets=[(V, F)], params=p),
        "intake_transfer_meshes": call(n.intake_transfer_meshes, example_parts=[(V, F)],
                                       targets=[(V, F)], copies=copies),
        "plan_transfer": call(n.plan_transfer, examples=[(V, F)], **light_args,
                              targets=[(V, F)], copies=copies, params=p),
        "transfer_lights": call(n.transfer_lights, example_parts=[(V, F)], **light_args,
                                targets=[(V, F)], params=p),
        "execute_plan": call(n.execute_plan, plan=plan, params=p),
        "select_targets": call(lambda **k: n.select_targets(targets=[0], **k), plan=plan),
        "expand_copies": call(n.expand_copies, solved=solved, copies=copies),
        "merge_results": call(n.merge_results, results=[solved]),
        "read_mesh_file": call(n.read_mesh_file, path=str(HEAD_OFF)),
        "check_parameter": call(lambda **k: n.check_parameter(value=0.1, **k), stage="s",
                                name="smoothing"),
        "ShellGraph": call(n.ShellGraph, shell=shell),
        "TransferPlan.from_state": call(n.TransferPlan.from_state, state=plan.state()),
        "TargetCopies.from_state": call(n.TargetCopies.from_state, state=copies.state()),
    }


HEAD_OFF = __import__("pathlib").Path(__file__).parents[2] / "blend_samples/assets/fenceIron.obj"

BAD_ARRAYS = {
    "a string": "x", "None": None, "a dict": {"a": 1}, "a ragged list": [[1, 2], [3]],
    "a 1-D array": np.zeros(3), "a 3-D array": np.zeros((2, 3, 3)),
    "4 columns": np.zeros((2, 4)), "an object array": np.array([[1, "a", None]], dtype=object),
    "an int": 5, "a list of strings": ["a", "b"], "bytes": b"xy",
    "a complex array": np.zeros((2, 3), complex),
}
# What a parameter accepts that is on the list above (None for an optional argument, any
# string as a stage name or a path that is then refused as a file).
BAD_ACCEPTED = {("shell_texel_grid", "points", "None"),
                ("intake_transfer_meshes", "copies", "None"),
                ("check_parameter", "stage", "a string"), ("check_parameter", "stage", "bytes")}
# The stage prefix of bindings that check their own array arguments (convert.h).
BINDING_STAGES = {
    "intake_mesh": "mesh intake", "segment_sdf": "segmentation", "segment_from_sdf": "segmentation",
    "shape_diameter": "shape diameter", "sdf_ray_values": "sdf", "cgal_sdf_values": "sdf",
    "describe_part": "part descriptor", "chamfer_distance": "chamfer distance",
    "signed_surface_offsets": "refine", "voxelize_shell": "voxelize",
    "voxel_size_for": "voxel size", "voxel_size_for_pair": "voxel size", "pca_frame": "pca frame",
    "facade_turn": "facade turn",
    "to_unit_cube": "unit cube", "from_unit_cube": "unit cube", "align_frame": "align frame",
    "align_frames": "align frames", "transfer_mst": "mst transfer",
    "transfer_synthesis": "synthesis", "shell_texel_grid": "synthesis", "refine_lights": "refine",
    "quilt_image": "quilt", "find_congruent_meshes": "congruent meshes",
    "find_target_copies": "transfer", "intake_transfer_meshes": "transfer",
    "plan_transfer": "transfer", "transfer_lights": "transfer", "expand_copies": "stages",
    "TransferPlan.from_state": "stages", "TargetCopies.from_state": "stages",
    "read_mesh_file": "mesh file", "check_parameter": "parameter ranges",
    "merge_results": "stages",
}


def test_every_native_function_is_listed_for_array_arguments():
    n = native()
    functions = {k for k in dir(n) if not k.startswith("_") and callable(getattr(n, k))
                 and not isinstance(getattr(n, k), type)}
    assert functions - set(_array_calls()) == {"stage_defaults"}  # it takes no argument


@pytest.mark.parametrize("function", sorted(_array_calls()))
def test_array_arguments_of_the_wrong_type_are_value_errors(function):
    call, params = _array_calls()[function]
    call()  # valid as given
    prefixes = (f"{function}: ", f"{function.split('.')[0]}: ")
    stage = BINDING_STAGES.get(function)
    for name in params:
        for what, bad in BAD_ARRAYS.items():
            if (function, name, what) in BAD_ACCEPTED:
                continue
            try:
                call(**{name: bad})
            except ValueError as e:
                message = str(e)
            except Exception as e:  # noqa: BLE001 - the failure this test is about
                pytest.fail(f"{function}({name}={what}): {type(e).__name__}: {e}")
            else:
                if function in ("read_mesh_file", "check_parameter"):
                    continue
                pytest.fail(f"{function}({name}={what}) was accepted")
            assert "\n" not in message, message
            assert message.startswith(prefixes) or (stage and message.startswith(stage + ":")), \
                (function, name, what, message)


# --- The session-5 sweep's findings (issue 9).

@pytest.mark.parametrize("coordinate", [1e101, 1e308, -1e200])
def test_coordinates_past_1e100_are_refused_not_an_embree_abort(coordinate, tmp_path):
    """A vertex at 1e308 made Embree abort the process (ray.valid(): the face normals overflow)
    through segmentation, the API and the command line; now it is a ValueError everywhere."""
    n = native()
    V, F = box((0, 0, 0), (1, 1, 1))
    V = np.vstack([V, [coordinate, coordinate, coordinate]])
    F = np.vstack([F, [[0, 1, 8]]])
    for call in (n.sdf_ray_values, n.segment_sdf, n.shape_diameter, n.intake_mesh):
        with pytest.raises(ValueError, match="coordinate beyond"):
            call(V, F)
    with pytest.raises(ValueError, match="coordinate beyond"):
        transfer([api.Mesh(*box((0, 0, 0), (1, 1, 1)))], head_lights(), [api.Mesh(V, F)])
    obj = tmp_path / "huge.obj"
    obj.write_text(obj_text(V, F))
    cube = tmp_path / "cube.obj"
    Vc, Fc = box((0, 0, 0), (1, 1, 1))
    cube.write_text(obj_text(Vc, Fc))
    lights = tmp_path / "l.json"
    lights.write_text('{"lights": [{"position": [0.5, 0.5, 1.2], "color": [1, 1, 1], '
                      '"energy": 10, "radius": 0.1}]}')
    p = subprocess.run([sys.executable, "-m", "light_transfer", "transfer", "--example", str(cube),
                        "--lights", str(lights), "--target", str(obj), "--out",
                        str(tmp_path / "o.json")], capture_output=True, text=True, timeout=300)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "coordinate beyond" in p.stderr
    # 1e30 across is still a model, not an error (scale is not an error where geometry is fine).
    assert len(n.intake_mesh(V[:8] * 1e30, F[:12])["F"]) == 12
