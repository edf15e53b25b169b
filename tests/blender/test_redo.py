"""Truthful redo: the operator's properties hold the run it made (so Adjust Last Operation shows
and re-runs exactly that), a click starts from the scene's settings and not from the previous
run's, Last Run lives on the scene and follows undo, and Clear asks first and says how many."""

import types

import bpy
import pytest
from helpers import generated_lights
from light_transfer.blender import operators, properties


def transfer(**values):
    """Transfer Lights as the interface calls it (undo=True: Blender registers the operator in
    window_manager.operators, which Adjust Last Operation reads; from scripts it does not)."""
    return bpy.ops.light_transfer.transfer("EXEC_DEFAULT", True, **values)


def positions():
    return sorted((o.parent.name, tuple(round(x, 4) for x in o.matrix_world.translation))
                  for o in generated_lights())


def last_operator():
    ops = bpy.context.window_manager.operators
    assert len(ops) and ops[-1].bl_idname == "LIGHT_TRANSFER_OT_transfer", [o.bl_idname
                                                                          for o in ops]
    return ops[-1]


def scene_values(settings):
    return {n: properties.option_value(settings, n) for n in properties.OPTION_NAMES}


def op_values(op):
    return {n: properties.option_value(op, n) for n in properties.OPTION_NAMES}


@pytest.mark.parametrize("sample", ["street", "bridge"])
def test_operator_properties_are_the_settings_it_ran_with(open_sample, sample):
    settings = open_sample(sample).light_transfer
    assert transfer() == {"FINISHED"}
    op = last_operator()
    assert op_values(op) == scene_values(settings)
    assert op.example == settings.example.name
    assert op.targets == settings.target_collection.name and not op.use_selected


def test_redo_reruns_exactly_that_run_whatever_the_scene_now_says(open_sample):
    scene = open_sample("bridge")
    settings = scene.light_transfer
    assert transfer() == {"FINISHED"}
    first = positions()
    values = {n: getattr(last_operator(), n) for n in ("example", "targets", "use_selected",
                                                       *properties.OPTION_NAMES)}
    # The scene's settings change afterwards; the redo (every property set, as Blender's redo
    # panel calls execute) still makes the first run's lights.
    settings.resolution, settings.insertion_factor, settings.method = 24, 2.5, "synthesis"
    assert transfer(**values) == {"FINISHED"}
    assert positions() == first
    # And one value changed in the redo panel changes only that.
    values["insertion_factor"] = 2.0
    assert transfer(**values) == {"FINISHED"}
    assert len(positions()) > len(first)
    assert last_operator().insertion_factor == pytest.approx(2.0)
    assert last_operator().resolution == 64  # the bridge's, not the scene's 24


def test_a_click_starts_from_the_scene_not_from_the_previous_run(open_sample):
    settings = open_sample("lampposts").light_transfer
    assert transfer(resolution=32, threshold=0.7) == {"FINISHED"}
    assert last_operator().resolution == 32
    assert transfer() == {"FINISHED"}
    assert op_values(last_operator()) == scene_values(settings)
    assert settings.resolution == 48


def test_selected_targets_are_recorded_as_such(open_sample):
    scene = open_sample("street")
    one = bpy.data.objects["Building 2"]
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == one)
    scene.light_transfer.target_source = "SELECTED"
    assert transfer() == {"FINISHED"}
    op = last_operator()
    assert op.use_selected and op.targets == ""
    assert {o.parent.name for o in generated_lights()} == {"Building 2"}


def test_last_run_follows_undo_and_redo(open_sample):
    """Last Run is stored on the scene, so undo (memfile undo: background Blender keeps an undo
    stack once a step is pushed) restores the one that matches the lights, and redo the next."""
    scene = open_sample("bridge")
    assert not scene.light_transfer.last_run.valid
    bpy.ops.ed.undo_push(message="opened")
    assert transfer(insertion_factor=0.5) == {"FINISHED"}
    first = len(generated_lights())
    assert transfer() == {"FINISHED"}
    second = len(generated_lights())
    assert second != first
    run = bpy.context.scene.light_transfer.last_run
    assert (run.valid, run.lights_created, run.run_id) == (True, second, "run-2")
    bpy.ops.ed.undo()
    run = bpy.context.scene.light_transfer.last_run
    assert len(generated_lights()) == first
    assert (run.valid, run.lights_created, run.run_id, run.targets) == (True, first, "run-1", 3)
    assert run.preset == "Custom"  # density 0.5 is no preset's
    bpy.ops.ed.undo()
    assert not bpy.context.scene.light_transfer.last_run.valid and not generated_lights()
    bpy.ops.ed.redo()
    bpy.ops.ed.redo()
    run = bpy.context.scene.light_transfer.last_run
    assert (run.run_id, run.lights_created, len(generated_lights())) == ("run-2", second, second)


class FakeWindowManager:
    def __init__(self):
        self.calls = []

    def invoke_props_dialog(self, op, **kw):
        self.calls.append((op, kw))
        return {"RUNNING_MODAL"}


class RecordingLayout:
    def __init__(self):
        self.labels = []

    def label(self, text="", **_kw):
        self.labels.append(text)


def test_clear_asks_first_and_names_the_count(open_sample):
    """invoke (the panel's button; in background Blender calls execute, tests/gui presses the
    real dialog) opens a dialog naming the count and removes nothing; OK runs execute."""
    open_sample("lampposts")
    wm = FakeWindowManager()
    op = types.SimpleNamespace(count=0, report=lambda *a: None, layout=RecordingLayout())
    context = types.SimpleNamespace(window_manager=wm)
    assert operators.LIGHTTRANSFER_OT_clear.invoke(op, context, None) == {"CANCELLED"}
    assert not wm.calls, "a dialog for nothing to clear"
    assert transfer() == {"FINISHED"}
    count = len(generated_lights())
    result = operators.LIGHTTRANSFER_OT_clear.invoke(op, context, None)
    assert result == {"RUNNING_MODAL"} and len(wm.calls) == 1 and wm.calls[0][0] is op
    assert len(generated_lights()) == count
    operators.LIGHTTRANSFER_OT_clear.draw(op, None)
    assert op.layout.labels[0] == f"Remove {count} transferred lights?"
    # OK in the dialog runs execute.
    assert bpy.ops.light_transfer.clear() == {"FINISHED"}
    assert not generated_lights()
