"""headless.py: argparse front end over the same operator; saves the lit scene and a report."""

import importlib.util
import json

import bpy
import pytest
from conftest import ROOT
from helpers import generated_lights


def _headless():
    spec = importlib.util.spec_from_file_location(
        "light_transfer_headless", ROOT / "addon" / "light_transfer" / "headless.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_headless_saves_the_lit_scene_and_a_report(open_sample, tmp_path, capsys):
    open_sample("bridge")
    out, report = tmp_path / "out.blend", tmp_path / "report.json"
    assert _headless().main(["--example", "Example", "--targets", "Targets", "--method", "mst",
                             "--resolution", "48", "--save", str(out),
                             "--report", str(report)]) == 0
    # Saving the file is a stage of its own (issue 8 item 5), printed before and after the save.
    printed = [line for line in capsys.readouterr().out.splitlines()
               if line.startswith("light_transfer:")]
    assert [line.split()[-1] for line in printed if "saving the file" in line] == ["0%", "100%"]
    assert printed[-1].endswith("saving the file 100%")
    data = json.loads(report.read_text())
    assert data["ok"] and data["lights_created"] == len(generated_lights()) > 0
    assert data["core"]["options"]["resolution"] == 48
    bpy.ops.wm.open_mainfile(filepath=str(out))
    assert len(generated_lights()) == data["lights_created"]
    assert sorted(data["lights_per_target"]) == sorted(
        o.name for o in bpy.data.collections["Targets"].all_objects)


def test_headless_fails_with_the_reason(open_sample, tmp_path):
    open_sample("bridge")
    with pytest.raises(RuntimeError, match="no collection named 'Nope'"):
        _headless().main(["--example", "Nope", "--report", str(tmp_path / "r.json")])
    with pytest.raises(SystemExit):
        _headless().main(["--resolution", "many"])


def test_help_lists_every_option(capsys):
    # A tooltip with a per cent sign once made --help itself fail (argparse's % formatting).
    from light_transfer.blender import properties

    with pytest.raises(SystemExit) as exit_:
        _headless().main(["--help"])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    for name, *_ in properties.OPTION_SPECS:
        flag = "--" + name.replace("_", "-")
        assert flag in text, flag
    assert "--save" in text and "--dask-scheduler" in text


def test_headless_opens_the_scene_itself_with_progress(empty_scene, tmp_path, capsys):
    # --open: the script loads the file, so loading a large file is covered by progress lines.
    out = tmp_path / "out.blend"
    assert _headless().main(["--open", str(ROOT / "blend_samples" / "bridge.blend"),
                             "--example", "Example", "--targets", "Targets", "--method", "mst",
                             "--resolution", "48", "--save", str(out)]) == 0
    printed = [line for line in capsys.readouterr().out.splitlines()
               if line.startswith("light_transfer:")]
    assert printed[0].endswith("opening the file   0%"), printed[:2]
    assert printed[1].endswith("opening the file 100%"), printed[:2]
    lit = len(generated_lights())
    assert lit > 0
    bpy.ops.wm.open_mainfile(filepath=str(out))
    assert len(generated_lights()) == lit
    with pytest.raises(SystemExit):
        _headless().main(["--open", str(tmp_path / "missing.blend")])
