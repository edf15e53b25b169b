"""Preview: the dots are where Transfer Lights puts the lights, computing them changes nothing in
the scene, a change of a setting recomputes after the debounce, and errors are shown rather than
raised.  (Background mode: no draw handler or timer; tests/gui draws it in a real window.)"""

import bpy
import numpy as np
import pytest
from helpers import generated_lights, snapshot
from light_transfer.blender import preview


@pytest.fixture
def previewing(open_sample):
    """Opens a sample and switches the preview on as the panel's toggle does (off afterwards)."""

    def _start(sample):
        scene = open_sample(sample)  # opening a file may replace the window manager
        bpy.context.window_manager.light_transfer_last.preview = True
        assert preview.STATE.enabled and preview.STATE.handle is None  # none in background
        return scene, preview.STATE

    yield _start
    bpy.context.window_manager.light_transfer_last.preview = False
    assert not preview.STATE.enabled and preview.STATE.preview is None


def sorted_rows(points):
    return np.array(sorted(tuple(np.round(p, 4)) for p in points))


@pytest.mark.parametrize("sample", ["street", "lampposts"])
def test_preview_is_where_the_lights_go_and_changes_nothing(open_sample, sample):
    open_sample(sample)
    before = snapshot()
    shown = preview.compute(bpy.context)
    assert snapshot() == before, "the preview wrote to the scene"
    assert len(shown.positions) > 0 and shown.colors.shape == shown.positions.shape
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    made = generated_lights()
    assert len(made) == len(shown.positions)
    made_positions = [tuple(o.matrix_world.translation) for o in made]
    assert np.allclose(sorted_rows(made_positions), sorted_rows(shown.positions), atol=2e-3)
    assert sorted(o.parent.name for o in made) == sorted(shown.targets)


def test_settings_change_recomputes_after_the_debounce(previewing):
    scene, state = previewing("lampposts")
    t = 1000.0
    preview.mark_dirty(now=t)
    runs = state.runs
    assert not preview.tick(bpy.context, now=t + preview.DEBOUNCE / 2)
    assert state.runs == runs, "started before the debounce"
    assert preview.tick(bpy.context, now=t + preview.DEBOUNCE + 0.01, wait=True)
    assert state.runs == runs + 1 and state.preview is not None and not state.error
    first = len(state.preview.positions)
    # A setting edited in the panel marks the preview stale (property update callback).
    state.dirty_at = None
    scene.light_transfer.resolution = 24
    assert state.dirty_at is not None
    assert preview.tick(bpy.context, now=state.dirty_at + preview.DEBOUNCE, wait=True)
    assert state.runs == runs + 2 and state.preview is not None
    assert first > 0 and len(state.preview.positions) > 0
    assert not generated_lights()


def test_preview_error_is_shown_not_raised(previewing):
    scene, state = previewing("lampposts")
    scene.light_transfer.example = None
    assert preview.tick(bpy.context, now=state.dirty_at + preview.DEBOUNCE, wait=True)
    assert state.preview is None and "no example" in state.error


def test_apply_makes_the_previewed_lights_and_ends_the_preview(previewing):
    _scene, state = previewing("bridge")
    preview.tick(bpy.context, now=state.dirty_at + preview.DEBOUNCE, wait=True)
    shown = state.preview.positions
    assert bpy.ops.light_transfer.apply_preview() == {"FINISHED"}
    assert not bpy.context.window_manager.light_transfer_last.preview
    made = [tuple(o.matrix_world.translation) for o in generated_lights()]
    assert np.allclose(sorted_rows(made), sorted_rows(shown), atol=2e-3)
    bpy.context.window_manager.light_transfer_last.preview = True  # for the fixture's teardown
