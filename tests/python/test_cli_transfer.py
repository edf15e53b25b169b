"""The transfer command line: files in, OUT.json / REPORT.json out, one-line errors."""

import json
import subprocess
import sys

import numpy as np
import pytest
from light_transfer import lights_json
from test_transfer import HEAD, POLE, combine, facade, head_lights, window_lights


def write_obj(path, mesh):
    with open(path, "w") as f:
        for v in mesh.vertices:
            f.write(f"v {float(v[0])!r} {float(v[1])!r} {float(v[2])!r}\n")
        for t in mesh.faces:
            f.write(f"f {t[0] + 1} {t[1] + 1} {t[2] + 1}\n")
    return str(path)


def write_lights(path, lights):
    lights_json.write_lights(path, lights)
    return str(path)


def cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "light_transfer", "transfer", *map(str, args)],
        capture_output=True,
        text=True,
    )


@pytest.fixture
def lamp(tmp_path):
    """A lamp post as two example parts, its lights, and a lamp post target (one mesh)."""
    target = combine(
        POLE.__class__(POLE.vertices * [1.5, 1.5, 1.3], POLE.faces),
        HEAD.__class__(HEAD.vertices * [1.4, 1.4, 1.3], HEAD.faces),
    )
    return {
        "pole": write_obj(tmp_path / "pole.obj", POLE),
        "head": write_obj(tmp_path / "head.obj", HEAD),
        "example": write_obj(tmp_path / "lamp.obj", combine(POLE, HEAD)),
        "lights": write_lights(tmp_path / "lights.json", head_lights()),
        "target": write_obj(tmp_path / "target.obj", target),
    }


def test_out_json_lights_the_heads_and_is_byte_identical(lamp, tmp_path):
    outs = []
    for i in range(2):
        out, report = tmp_path / f"out{i}.json", tmp_path / f"report{i}.json"
        r = cli("--example", lamp["pole"], "--example", lamp["head"], "--lights", lamp["lights"],
                "--target", lamp["target"], "--target", lamp["head"], "--seed", 4,
                "--out", out, "--report", report)  # fmt: skip
        assert r.returncode == 0, r.stderr
        outs.append(out.read_bytes())
        data = json.loads(out.read_text())
        rep = json.loads(report.read_text())
    assert outs[0] == outs[1]
    lights = data["lights"]
    assert len(lights) >= 8
    for light in lights:
        assert set(light) == {"position", "color", "energy", "radius", "target", "example_part",
                              "method"}  # fmt: skip
        assert light["example_part"] == 1 and light["method"] == "mst"
        assert light["position"][2] > 4.0  # at the heads, never along the pole
    assert {light["target"] for light in lights} == {0, 1}
    assert rep["timings"] and rep["target_parts"]
    assert any(p["skipped"] for p in rep["target_parts"])  # the target's pole gets none
    assert rep["inputs"]["lights"] == lamp["lights"]


def test_segment_example_and_method_option(lamp, tmp_path):
    out = tmp_path / "out.json"
    r = cli("--example", lamp["example"], "--segment-example", "--lights", lamp["lights"],
            "--target", lamp["target"], "--method", "synthesis", "--out", out)  # fmt: skip
    assert r.returncode == 0, r.stderr
    lights = json.loads(out.read_text())["lights"]
    assert lights and {x["method"] for x in lights} == {"synthesis"}
    assert all(x["position"][2] > 4.0 for x in lights)


def test_no_segment_targets_and_options_reach_the_run(tmp_path):
    ex = write_obj(tmp_path / "facade.obj", facade())
    tg = write_obj(tmp_path / "wide.obj", facade(width=16.0))
    li = write_lights(tmp_path / "l.json", window_lights())
    out, rep = tmp_path / "o.json", tmp_path / "r.json"
    r = cli("--example", ex, "--lights", li, "--target", tg, "--no-segment-targets",
            "--resolution", 48, "--threshold", 0.4, "--method-override", "0=synthesis",
            "--out", out, "--report", rep)  # fmt: skip
    assert r.returncode == 0, r.stderr
    report = json.loads(rep.read_text())
    assert report["options"]["resolution"] == 48
    assert report["options"]["threshold"] == 0.4
    assert report["options"]["segment_targets"] is False
    assert len(report["target_parts"]) == 1
    part = report["target_parts"][0]
    assert part["method"] == "synthesis"
    # The target is the larger part: h = its longest side / resolution (METHOD.md 3), rounded up
    # to the next of 8 steps per octave above the example's h (native/example_preparation.h).
    assert 16.0 / 48 * (1 - 1e-9) <= part["voxel_size"] <= 16.0 / 48 * 2 ** (1 / 8) * (1 + 1e-9)


def _error_line(r):
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    return lines[0]


def test_errors_exit_2_with_one_line(lamp, tmp_path):
    base = ["--lights", lamp["lights"], "--target", lamp["target"], "--out", tmp_path / "o.json"]
    assert "missing.obj" in _error_line(cli("--example", tmp_path / "missing.obj", *base))
    garbage = tmp_path / "garbage.obj"
    garbage.write_text("this is not a mesh\n")
    assert "garbage.obj" in _error_line(cli("--example", garbage, *base))
    bad_json = tmp_path / "bad.json"
    bad_json.write_text("{lights: [")
    line = _error_line(cli("--example", lamp["head"], "--lights", bad_json, "--target",
                           lamp["target"], "--out", tmp_path / "o.json"))  # fmt: skip
    assert "bad.json" in line
    no_pos = tmp_path / "nopos.json"
    no_pos.write_text(json.dumps({"lights": [{"color": [1, 1, 1]}]}))
    line = _error_line(cli("--example", lamp["head"], "--lights", no_pos, "--target",
                           lamp["target"], "--out", tmp_path / "o.json"))  # fmt: skip
    assert "position" in line
    assert "resolution" in _error_line(cli("--example", lamp["head"], *base, "--resolution", 0))
    assert "method-override" in _error_line(
        cli("--example", lamp["head"], *base, "--method-override", "zero=mst")
    )
    r = cli("--example", lamp["head"], *base, "--no-such-option")
    assert r.returncode == 2


# Found by tests/fuzz/fuzz_lights_json.py (corpus/lights_json/crash-*): each was a
# UnicodeDecodeError without the path, a RecursionError or an OverflowError (a traceback on
# the command line) before read_lights caught it.
@pytest.mark.parametrize(
    "content, message",
    [
        (b'{"l\x97\xd8": []}', "not UTF-8 text"),
        (b'{"lights": ' + b"[" * 20000 + b"]" * 20000 + b"}", "nested too deeply"),
        (b'{"lights": [{"position": [0, 0, 0], "energy": ' + b"9" * 400 + b"}]}",
         'light 0: "energy": expected a finite number'),
        (b'{"lights": [{"position": [1, ' + b"9" * 400 + b", 0]}]}",
         'light 0: "position": expected finite numbers'),
        (b'{"lights": [{"position": [' + b"7" * 4400 + b", 0, 0]}]}", "too many digits"),
    ],
    ids=["not-utf8", "deep-nesting", "huge-int-energy", "huge-int-position", "int-digits"],
)
def test_lights_json_hostile_files_raise_one_line_value_errors(tmp_path, content, message):
    path = tmp_path / "l.json"
    path.write_bytes(content)
    with pytest.raises(ValueError) as error:
        lights_json.read_lights(path)
    assert type(error.value) is ValueError
    text = str(error.value)
    assert text.startswith(f"{path}: ") and message in text and "\n" not in text
    assert len(text) < 200


def test_lights_json_defaults_and_round_trip(tmp_path):
    path = tmp_path / "l.json"
    path.write_text(json.dumps({"lights": [{"position": [1, 2, 3]}]}))
    lights = lights_json.read_lights(path)
    np.testing.assert_array_equal(lights.positions, [[1, 2, 3]])
    np.testing.assert_array_equal(lights.colors, [lights_json.DEFAULTS["color"]])
    assert lights.energies[0] == lights_json.DEFAULTS["energy"]
    lights_json.write_lights(tmp_path / "again.json", lights)
    again = lights_json.read_lights(tmp_path / "again.json")
    np.testing.assert_array_equal(again.positions, lights.positions)
    path.write_text(json.dumps({"lights": [{"position": [1, 2, "x"]}]}))
    with pytest.raises(ValueError, match="light 0"):
        lights_json.read_lights(path)
    path.write_text(json.dumps({"lights": [{"position": [1, 2, 3], "energy": -1}]}))
    with pytest.raises(ValueError, match="energy"):
        lights_json.read_lights(path)



def test_up_y_lights_y_up_files_as_the_same_buildings_standing_on_z(tmp_path):
    """--up y (Kenney's kits, most OBJ exports): a 16 x 12 x 6 block with windows and a lit flat
    roof (tests/python/buildings.py's rule) onto a 10 x 10 x 30 tower, both written y-up, gets
    the lights the same pair standing on +Z gets (the rule's 305), turned into the files' axes.
    Read with the default --up z the tower lies on its side, its roof a wall: 265 lights."""
    from buildings import Rule, light_building
    from light_transfer.api import Lights, Mesh
    from light_transfer.commands.transfer import UP_TURNS
    from scipy.spatial import cKDTree
    from shapes import box

    turn = UP_TURNS["y"]
    example, target = box((0, 0, 0), (16, 12, 6)), box((0, 0, 0), (10, 10, 30))
    points = light_building(*example, Rule(roof=2.0))
    k = len(points)

    def files(tag, to_file):
        lit = Lights(points @ to_file, np.ones((k, 3)), np.full(k, 20.0), np.full(k, 0.05))
        return ["--example", write_obj(tmp_path / f"ex_{tag}.obj", Mesh(example[0] @ to_file,
                                                                         example[1])),
                "--lights", write_lights(tmp_path / f"lights_{tag}.json", lit),
                "--target", write_obj(tmp_path / f"t_{tag}.obj", Mesh(target[0] @ to_file,
                                                                      target[1]))]  # fmt: skip

    def positions(*args):
        out = tmp_path / f"out{len(list(tmp_path.iterdir()))}.json"
        r = cli(*args, "--out", out)
        assert r.returncode == 0, r.stderr
        return np.array([p["position"] for p in json.loads(out.read_text())["lights"]])

    want = positions(*files("z", np.eye(3)))
    got = positions(*files("y", turn), "--up", "y") @ turn.T  # back to z-up to compare
    assert len(want) >= 290 and len(got) == len(want)
    assert cKDTree(want).query(got)[0].max() < 1e-9
    read_as_z = positions(*files("y", turn))
    assert abs(len(read_as_z) - len(want)) >= 10, len(read_as_z)
