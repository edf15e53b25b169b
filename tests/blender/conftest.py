"""Fixtures of the Blender tests: they run in real Blender (Debian `blender -b` through
run_in_blender.py, or the PyPI bpy module under plain pytest).  No test skips: a missing bpy or
compiled module is a failure."""

import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "blend_samples"

if str(ROOT / "addon") not in sys.path:
    sys.path.insert(0, str(ROOT / "addon"))

import bpy  # noqa: E402
import light_transfer  # noqa: E402


@pytest.fixture(scope="session", autouse=True)
def addon():
    """The add-on, registered once for the session (test_unregister re-registers it)."""
    if not hasattr(bpy.types.Scene, "light_transfer"):
        light_transfer.register()
    yield light_transfer
    if hasattr(bpy.types.Scene, "light_transfer"):
        light_transfer.unregister()


@pytest.fixture
def open_sample():
    """Opens a sample scene afresh (read from disk, so every test starts from the same state)."""

    def _open(name):
        bpy.ops.wm.open_mainfile(filepath=str(SAMPLES / f"{name}.blend"))
        return bpy.context.scene

    return _open


@pytest.fixture
def empty_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene
