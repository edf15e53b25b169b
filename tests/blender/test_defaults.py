"""The panel's properties and the headless script start from the native stage structs."""

import importlib.util

import pytest
from conftest import ROOT


def _same(a, b):
    return a == pytest.approx(b, rel=1e-6) if isinstance(a, float) else a == b


def test_panel_properties_default_to_the_stage_structs(addon, empty_scene):
    from light_transfer._native_loader import native

    settings = empty_scene.light_transfer
    stages = native().stage_defaults()
    for name, value in stages.items():
        assert _same(getattr(settings, name), value), name
    assert settings.smoothing == pytest.approx(0.08)


def test_headless_options_not_given_keep_the_stage_defaults(addon, empty_scene):
    from light_transfer._native_loader import native
    from light_transfer.blender import properties

    spec = importlib.util.spec_from_file_location(
        "light_transfer_headless", ROOT / "addon" / "light_transfer" / "headless.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    args = module.build_parser(properties).parse_args([])
    for name, value in native().stage_defaults().items():
        assert getattr(args, name, None) is None, name  # not given: the scene's setting
        assert _same(getattr(properties._DEFAULTS, name), value), name
