"""One source of truth for defaults: the command line and the Python API start from the native
stage structs (SegmentationParameters, VoxelizationParameters, MstParameters,
SynthesisParameters), not from copies (tests/blender/test_defaults.py checks the panel and the
headless script)."""

import dataclasses

import pytest
from light_transfer import cli
from light_transfer.api import TransferOptions


def _same(a, b):
    return a == pytest.approx(b, rel=1e-12) if isinstance(a, float) else a == b


def test_api_options_start_from_the_stage_structs(native):
    stages = native.stage_defaults()
    options = TransferOptions()
    assert set(stages) <= {f.name for f in dataclasses.fields(TransferOptions)}
    for name, value in stages.items():
        assert _same(getattr(options, name), value), name
    # The tuned segmentation default (native/sdf_segmentation.h), not CGAL's 0.26.
    assert options.smoothing == pytest.approx(0.08)


def test_the_pipeline_parameters_are_the_stage_structs(native):
    params, stages = native.TransferParameters(), native.stage_defaults()
    for name, value in stages.items():
        assert _same(getattr(params, name), value), name
    params.smoothing = 0.3  # the flat name writes the stage struct it reads from
    assert params.smoothing == pytest.approx(0.3)


def test_command_line_defaults_are_the_stage_defaults(native):
    parser = cli.build_parser()
    args = parser.parse_args(["transfer", "--example", "e.obj", "--lights", "l.json",
                              "--target", "t.obj", "--out", "o.json"])
    options = TransferOptions()
    for field in dataclasses.fields(TransferOptions):
        if hasattr(args, field.name) and field.name != "method_overrides":
            assert _same(getattr(args, field.name), getattr(options, field.name)), field.name
    for name, value in native.stage_defaults().items():
        assert _same(getattr(args, name), value), name
