import subprocess
import sys

import light_transfer


def test_version_matches_native_and_bl_info(native):
    assert light_transfer.__version__ == native.__version__
    assert tuple(int(x) for x in light_transfer.__version__.split(".")) == light_transfer.bl_info[
        "version"
    ]


def test_import_does_not_need_bpy():
    assert "bpy" not in sys.modules


def test_cli_help_lists_commands():
    out = subprocess.run(
        [sys.executable, "-m", "light_transfer", "--help"], capture_output=True, text=True
    )
    assert out.returncode == 0
    for command in ("segment", "voxelize", "transfer"):
        assert command in out.stdout


def test_cli_unknown_option_exits_2():
    out = subprocess.run(
        [sys.executable, "-m", "light_transfer", "segment", "--no-such-option"],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2
