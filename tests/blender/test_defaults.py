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


# One value per option, each unlike its default and unlike every other option's value, inside
# the panel's and the core's ranges.
NON_DEFAULT = {
    "method": "synthesis", "segment_example": True, "segment_targets": False, "clusters": 7,
    "smoothing": 0.13, "min_part_area": 0.011, "resolution": 40, "voxel_budget": 12_345_678,
    "insertion_factor": 1.7, "merge_ratio": 0.37, "max_match_distance": 1.9, "block_size": 9,
    "overlap": 0.21, "tolerance": 0.17, "threshold": 0.43, "seed": 12345, "threads": 3,
    "reuse_copies": False,
}


def test_every_panel_value_reaches_the_core_in_its_own_field(addon, empty_scene):
    """Reading the defaults back proves little (a dropped or cross-wired option reads back its
    default too); a distinct non-default value per option, set in the panel, must come out of
    the core's TransferParameters under the same name, after the core's own validation."""
    from light_transfer import api
    from light_transfer._native_loader import native
    from light_transfer.blender import properties

    settings = empty_scene.light_transfer
    defaults = api.TransferOptions()
    assert set(NON_DEFAULT) == set(properties.OPTION_NAMES)
    assert set(native().stage_defaults()) <= set(NON_DEFAULT)
    for name, value in NON_DEFAULT.items():
        assert not _same(getattr(defaults, name), value), name
        setattr(settings, name, value)
        assert _same(getattr(settings, name), value), f"{name} clamped by the panel's range"
    params = api._parameters(properties.options_from(settings))  # validates like a run
    for name, value in NON_DEFAULT.items():
        assert _same(getattr(params, name), value), name
