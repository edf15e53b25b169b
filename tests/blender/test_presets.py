"""Presets: each sets the method and its values, the panel reads the preset back from the values
(Custom once one differs), the samples open on theirs, and the artist's words for the core's
progress stages and the options."""

import re

import bpy
import pytest
from light_transfer import api
from light_transfer.blender import operators, presets, properties, scene_io

SAMPLE_PRESETS = {"street": "WINDOWS", "bridge": "STRINGS", "lampposts": "FIXTURES"}
EXPECTED_METHOD = {"WINDOWS": "synthesis", "STRINGS": "mst", "FIXTURES": "auto"}


@pytest.mark.parametrize("sample, preset", sorted(SAMPLE_PRESETS.items()))
def test_each_sample_opens_on_its_preset(open_sample, sample, preset):
    settings = open_sample(sample).light_transfer
    assert settings.preset == preset
    assert settings.method == EXPECTED_METHOD[preset]


@pytest.mark.parametrize("preset", ["WINDOWS", "STRINGS", "FIXTURES"])
def test_choosing_a_preset_sets_its_values_and_leaves_seed_and_threads(empty_scene, preset):
    settings = empty_scene.light_transfer
    settings.seed, settings.threads, settings.voxel_budget = 7, 1, 123_456
    settings.resolution, settings.insertion_factor = 200, 3.0  # not any preset's
    assert settings.preset == "CUSTOM"
    settings.preset = preset
    assert settings.preset == preset
    for name, value in presets.preset_values(preset).items():
        expected = pytest.approx(value, rel=1e-6) if isinstance(value, float) else value
        assert getattr(settings, name) == expected, name
    assert (settings.seed, settings.threads, settings.voxel_budget) == (7, 1, 123_456)
    # Editing a field the preset sets turns it into Custom; putting it back restores the name.
    settings.resolution += 1
    assert settings.preset == "CUSTOM"
    settings.resolution -= 1
    assert settings.preset == preset
    settings.seed = 8  # not a preset field
    assert settings.preset == preset


def test_choosing_custom_changes_nothing(open_sample):
    settings = open_sample("street").light_transfer
    before = {n: getattr(settings, n) for n in properties.OPTION_NAMES}
    settings.preset = "CUSTOM"
    assert {n: getattr(settings, n) for n in properties.OPTION_NAMES} == before
    assert settings.preset == "WINDOWS"  # the values still are the street's preset


def test_presets_are_distinct_and_set_every_preset_field():
    values = [presets.preset_values(p) for p in presets.PRESET_IDS if p != "CUSTOM"]
    for v in values:
        assert set(v) == set(presets.PRESET_FIELDS)
    assert len({tuple(sorted(v.items())) for v in values}) == len(values)
    assert presets.preset_values("CUSTOM") == {}
    with pytest.raises(ValueError, match="unknown preset"):
        presets.preset_values("NEON")


def test_a_preset_applied_to_another_sample_runs_there(open_sample):
    """Lamp Fixtures on the street (split targets, auto): a valid run that lights buildings."""
    scene = open_sample("street")
    scene.light_transfer.preset = "FIXTURES"
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    assert scene.light_transfer.last_run.preset == "Lamp Fixtures"


def test_every_stage_the_core_reports_has_an_artists_name(open_sample):
    """The stages of real runs of both methods (with splitting) all map to a known label."""
    stages = set()

    class Recording(operators.Job):
        def _progress(self, fraction, stage):
            stages.add(stage)
            return super()._progress(fraction, stage)

    for sample in ("street", "bridge", "lampposts"):
        scene = open_sample(sample)
        settings = scene.light_transfer
        settings.resolution = 24
        targets = scene_io.target_candidates(bpy.context, "COLLECTION",
                                             settings.target_collection, settings.example)
        inputs = scene_io.read_inputs(bpy.context, settings.example, targets[:1])
        job = Recording(inputs, properties.options_from(settings))
        job.run()
        assert job.error is None, job.error
    assert {"segmentation", "voxelize", "mst transfer", "synthesis: facades"} <= stages
    for stage in stages:
        label = presets.stage_label(stage, ["Building 1"])
        assert any(stage.startswith(key) for key in presets.STAGE_LABELS), stage
        assert not re.search(r"mst|voxel|synthesis|sdf|quilting", label, re.I), (stage, label)
    assert presets.stage_label("transferred target 0 part 2", ["Lamp Post 1"]) == \
        "Placing lights on Lamp Post 1"
    assert presets.stage_label("something new") == "Something new"


RESEARCH_WORDS = r"\b(lambda|alpha|descriptor|sdf|texel|mst|graph-cut|quilting|voxels?)\b"


def test_tooltips_speak_the_artists_language():
    rna = bpy.types.Scene.bl_rna.properties["light_transfer"].fixed_type.properties
    for name in properties.OPTION_NAMES:
        prop = rna[name]
        assert len(prop.name) <= 14, prop.name
        text = prop.description
        assert not re.search(RESEARCH_WORDS, text, re.I), (name, text)
        if prop.type in {"INT", "FLOAT"} and name not in {"seed", "threads"}:
            # what raising or lowering does
            assert re.search(r"\b(raise|lower)\b", text, re.I), (name, text)
    assert {f.name for f in __import__("dataclasses").fields(api.TransferOptions)} - set(
        properties.OPTION_NAMES) == {"method_overrides"}
