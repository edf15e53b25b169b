"""Session 8's hostile and careless inputs (issue 9): kinds not in the earlier sweeps, through
the Python API, the native bindings and the command line.  Each was a traceback, a crash, a
memory blow-up or a silently wrong answer on main; now each is a one-line ValueError naming the
stage and the parameter (exit 2 and one line on the command line) or the right result.  Every
case runs in this process and in milliseconds."""

import json
import os
import resource

import numpy as np
import pytest
from light_transfer import api, cli, lights_json
from light_transfer._native_loader import native
from light_transfer.meshes import intake, read_mesh_file
from shapes import box

V, F = box((0, 0, 0), (1, 1, 1))
EXAMPLE = api.Mesh(V, F, "example")
TARGET = api.Mesh(V * 1.3, F, "target")
LIGHTS = api.Lights(np.array([[0.5, 0.5, 1.2]]), np.ones((1, 3)), np.full(1, 10.0),
                    np.full(1, 0.1))


def _obj(V, F):
    return ("".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in np.asarray(V, float).tolist())
            + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F))


def test_meshes_given_as_any_iterable_are_lit_and_a_lone_mesh_is_refused():
    # A generator was consumed by the run, then the report's names raised TypeError.
    base = api.transfer([EXAMPLE], LIGHTS, [TARGET])
    assert len(base.lights) == 1
    lazy = api.transfer((m for m in [EXAMPLE]), LIGHTS, iter([TARGET]))
    np.testing.assert_array_equal(lazy.lights.positions, base.lights.positions)
    assert lazy.report["target_parts"][0]["target_name"] == "target"
    for what, examples, targets in (("example_parts", EXAMPLE, [TARGET]),
                                    ("targets", [EXAMPLE], TARGET),
                                    ("targets", [EXAMPLE], {"t": TARGET}),
                                    ("targets", [EXAMPLE], None),
                                    ("targets", [EXAMPLE], "target.obj"),
                                    ("example_parts", 0, [TARGET])):
        with pytest.raises(ValueError, match=f"transfer: {what} must be a list of Mesh"):
            api.transfer(examples, LIGHTS, targets)


def test_a_progress_callback_of_the_wrong_arity_is_refused_before_the_run():
    for progress in (lambda: True, lambda fraction: True, lambda a, b, c: True):
        with pytest.raises(ValueError, match="transfer: progress must take two arguments"):
            api.transfer([EXAMPLE], LIGHTS, [TARGET], progress=progress)
    calls = []
    api.transfer([EXAMPLE], LIGHTS, [TARGET], progress=lambda *a: calls.append(a) or True)
    api.transfer([EXAMPLE], LIGHTS, [TARGET], progress=lambda f, s, extra=1: True)
    assert calls


@pytest.mark.parametrize("key, match", [(0.5, "key 0.5 is not an integer"),
                                        (True, "key True is a bool"),
                                        ("x", "key 'x' is not an integer")])
def test_method_override_keys_are_whole_part_numbers(key, match):
    # 0.5 was part 0 and True part 1, silently.
    with pytest.raises(ValueError, match=f"transfer: method_overrides .*{match}"):
        api.transfer([EXAMPLE], LIGHTS, [TARGET],
                     api.TransferOptions(method_overrides={key: "mst"}))
    result = api.transfer([EXAMPLE], LIGHTS, [TARGET],
                          api.TransferOptions(method_overrides={np.int64(0): "mst"}))
    assert result.method == ["mst"]


def test_the_meshes_module_names_the_stage_for_every_bad_array_or_path(tmp_path):
    cases = [
        (lambda: intake(V.astype(complex), F), "mesh intake: vertices must hold real numbers"),
        (lambda: intake(np.array([["a", "b", "c"]] * 8), F), "vertices must hold real numbers"),
        (lambda: intake(V, F.astype(bool)), "mesh intake: faces must hold integer indices"),
        (lambda: intake(V, F.astype(object)), "mesh intake: faces must hold integer indices"),
        (lambda: intake(V, F, weld_tolerance="x"), "mesh intake: weld_tolerance must be a number"),
        (lambda: read_mesh_file(None), "mesh file: the path must be a str"),
        (lambda: read_mesh_file(str(tmp_path / "t\udcff.obj")), "file name is not UTF-8"),
    ]
    for call, match in cases:
        with pytest.raises(ValueError, match=match):
            call()
    path = tmp_path / "cube.obj"
    path.write_text(_obj(V, F))
    assert len(read_mesh_file(os.fsencode(path)).F) == 12  # a bytes path reads like its str


@pytest.mark.parametrize("bad_face", ["f 1 2 2147483648", "f 1 2 18446744073709551617",
                                      "f 1 2 x", "f 1 2", "f 1"])
def test_an_obj_face_the_reader_drops_is_refused_not_a_hole(tmp_path, bad_face):
    # CGAL's OBJ reader skipped such a face: a model with a hole, or "the mesh has no faces".
    path = tmp_path / "holed.obj"
    path.write_text(_obj(V, F) + bad_face + "\n")
    # Session 9: the OBJ guard names the line of a corner that is no vertex index.
    with pytest.raises(ValueError, match=r"mesh file: (1 of its 13 faces could not be read|"
                                         r"cannot read \(line 21: a face corner )"):
        read_mesh_file(path)
    alone = tmp_path / "alone.obj"
    alone.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n" + bad_face + "\n")
    with pytest.raises(ValueError, match="mesh file: "):
        read_mesh_file(alone)


GOOD = '{"lights": [{"position": [0.5, 0.5, 1.2]}]}'


@pytest.mark.parametrize("content, match", [
    (b'{"lights": [{"position": [0.5, 0.5, 1.2], "position": [50, 50, 50]}]}',
     'the key "position" appears twice'),
    (GOOD[:-1].encode() + b', "lights": []}', 'the key "lights" appears twice'),
    (b'{"lights": [{"position": [0.5, 0.5, 1.2], "colour": [1, 0, 0]}]}',
     'light 0: unknown field "colour"'),
    (b'{"lights": [{"position": [0.5, 0.5, 1.2], "power": 1000}]}',
     'light 0: unknown field "power"'),
    (GOOD.encode("utf-16"), r"not UTF-8 text \(it starts with a UTF-16 byte-order mark\)"),
    (GOOD.encode("utf-32"), r"not UTF-8 text \(it starts with a UTF-32 byte-order mark\)"),
], ids=["duplicate position", "duplicate lights", "colour", "power", "utf-16", "utf-32"])
def test_lights_json_that_was_read_silently_wrong_is_refused(tmp_path, content, match):
    path = tmp_path / "lights.json"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=match) as error:
        lights_json.read_lights(path)
    assert str(path) in str(error.value) and "\n" not in str(error.value)


def test_lights_json_with_a_byte_order_mark_or_read_back_from_out_json_is_read(tmp_path):
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + GOOD.encode())  # Windows editors' UTF-8
    assert lights_json.read_lights(path).positions.tolist() == [[0.5, 0.5, 1.2]]
    result = api.transfer([EXAMPLE], LIGHTS, [TARGET])
    lights_json.write_result(tmp_path / "out.json", result)
    again = lights_json.read_lights(tmp_path / "out.json")
    np.testing.assert_allclose(again.positions, result.lights.positions, rtol=1e-8)


def _cli(capsys, *argv):
    try:
        code = cli.main(list(argv))
    except SystemExit as exit_info:
        code = exit_info.code
    err = capsys.readouterr().err
    return code, err


def test_command_line_outputs_are_checked_before_any_work(tmp_path, capsys):
    """--out onto the target wrote JSON over the user's mesh (exit 0); --report onto --out lost
    the lights; an empty or folder --out failed only after the whole run."""
    example, target, lights = tmp_path / "e.obj", tmp_path / "t.obj", tmp_path / "l.json"
    example.write_text(_obj(V, F))
    target.write_text(_obj(V * 1.3, F))
    lights.write_text(GOOD)
    os.mkfifo(tmp_path / "fifo.json")

    def run(out, *extra, lights_path=lights):
        return _cli(capsys, "transfer", "--example", str(example), "--lights", str(lights_path),
                    "--target", str(target), "--out", str(out), "--quiet", *extra)

    kept = target.read_bytes()
    for args, words in (((target,), "is also --target: it would be overwritten"),
                        ((lights,), "is also --lights"),
                        ((tmp_path / "o.json", "--report", str(tmp_path / "o.json")),
                         "is also --report"),
                        (("",), "give a file name, not a folder"),
                        ((tmp_path,), "give a file name, not a folder"),
                        ((tmp_path / "missing" / "o.json",), "no such folder"),
                        ((tmp_path / "o.json", "--report", str(tmp_path) + "/"), "--report"),
                        ((tmp_path / "o.json",), "not a regular file")):
        lights_path = tmp_path / "fifo.json" if words == "not a regular file" else lights
        code, err = run(*args, lights_path=lights_path)
        assert code == 2 and err.count("\n") == 1 and words in err, (args, err)
    assert target.read_bytes() == kept
    code, err = _cli(capsys, "segment", str(target), "--out", str(target))  # labels over it
    assert code == 2 and err.count("\n") == 1 and "is also the mesh" in err, err
    assert target.read_bytes() == kept
    real_access = os.access
    with pytest.MonkeyPatch.context() as patch:  # a folder the user cannot write (CI is root)
        patch.setattr(cli.os, "access", lambda p, mode: mode != os.W_OK and real_access(p, mode))
        code, err = run(tmp_path / "o.json")
    assert code == 2 and "--out" in err and "permission denied" in err, err
    code, err = run(tmp_path / "o.json")
    assert code == 0 and not err
    assert len(json.loads((tmp_path / "o.json").read_text())["lights"]) == 1


def test_the_stage_and_voxel_wrappers_check_their_arguments():
    from light_transfer import stages, voxels

    for call in (lambda: stages.find_copies(TARGET), lambda: stages.intake(EXAMPLE, [TARGET])):
        with pytest.raises(ValueError, match="must be a list of Mesh"):
            call()
    for resolution in (True, 32.5):  # int() took them as 1 and 32
        with pytest.raises(ValueError, match="resolution must be an integer"):
            voxels.voxelize(V, F, resolution=resolution)
    # The count of a resolution of 1e9 was cast past int64: "about -9223372036854775808 voxels".
    with pytest.raises(ValueError, match=r"voxelize: about \d[\d.e+]* voxels exceed the budget"):
        voxels.voxelize(V, F, resolution=10**9)


def test_native_inputs_that_crashed_or_took_gigabytes():
    n = native()
    # Squared distances past 1e308 were infinite: the classifier's MST wrote out of bounds
    # ("double free or corruption", the process aborted).
    for scale in (1e160, 1e308):
        with pytest.raises(ValueError, match="layout classifier: light positions beyond"):
            n.classify_layout(np.array([[scale, 0, 0], [0, 0, 0], [0, 1, 0]]))
    assert n.classify_layout(np.array([[1e99, 0, 0], [0, 0, 0], [0, 1, 0]]))["method"] == "mst"
    # A face with a repeated vertex was a RuntimeError (an internal error), not a ValueError.
    with pytest.raises(ValueError, match="segmentation: the faces do not form a manifold mesh"):
        n.segment_sdf(V, np.c_[F[:, 0], F[:, 0], F[:, 1]])
    # select_targets sized its table by the largest index asked for: [2^31 - 1] took 2 GB.
    p = n.TransferParameters()
    plan = n.plan_transfer([(V, F)], LIGHTS.positions, LIGHTS.colors, LIGHTS.energies,
                           LIGHTS.radii, [(V, F)], n.find_target_copies([(V, F)], p), p)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert len(n.execute_plan(n.select_targets(plan, [2**31 - 1]), p)["positions"]) == 0
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 200_000  # KiB
    assert len(n.execute_plan(n.select_targets(plan, [0, 0, 7]), p)["positions"]) == 1


@pytest.mark.parametrize("flag,value", [("--tolerance", "-1e-06"), ("--smoothing", "-1E+2"),
                                        ("--max-match-distance", "-inf"), ("--threads", "-0x1")])
def test_a_negative_number_in_exponent_form_is_a_value_not_an_option(flag, value, capsys):
    """Session 9's sweep: argparse took "-1e-06" and "-inf" for options and said "expected one
    argument" (the CLI and the headless script)."""
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["transfer", "--example", "e.obj", "--lights", "l.json", "--target", "t.obj",
                  "--out", "o.json", flag, value])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{flag}: " in err and value in err, err
    assert "expected one argument" not in err, err
