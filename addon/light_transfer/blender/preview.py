"""Preview: where the lights would go, drawn as dots in the 3D View before any object is made.

The preview runs the core on the scene's settings exactly as Transfer Lights would (same inputs,
same options, so Apply makes the lights at the dots: the core is deterministic for a seed) but
writes nothing to the scene.  A change of a setting, or of a target or the example in the scene,
marks it stale; a timer restarts the run once nothing has changed for DEBOUNCE seconds, on a
worker thread (a stale run still working is cancelled).  The dots are drawn by a ``gpu`` draw
handler; in background mode no handler or timer is registered, but compute() and the state
machine (mark_dirty / tick) run the same code and are tested there.
"""

from __future__ import annotations

import dataclasses
import threading
import time

import bpy
import numpy as np
from bpy.app.handlers import persistent

from . import presets, properties, scene_io

DEBOUNCE = 0.4  # seconds without a change before the preview is recomputed
TICK = 0.1  # seconds between timer ticks
POINT_SIZE = 9.0  # pixels


@dataclasses.dataclass
class Preview:
    """What would be made: positions (n, 3) world space, colours (n, 3), target object name per
    light, and a one-line summary."""

    positions: np.ndarray
    colors: np.ndarray
    targets: list[str]
    message: str


def _job(context):
    """The same Job Transfer Lights would run with the scene's settings (read on this thread)."""
    from .operators import Job  # noqa: PLC0415 - operators imports the panels' helpers

    settings = context.scene.light_transfer
    example = settings.example
    targets = scene_io.target_candidates(context, settings.target_source,
                                         settings.target_collection, example)
    if not targets:
        raise ValueError("no targets: select mesh objects or set a target collection")
    inputs = scene_io.read_inputs(context, example, targets)
    # The per-object methods, as Transfer Lights passes them (with Split Example too).
    return Job(inputs, properties.options_from(settings, dict(inputs.method_overrides)))


def _result(job) -> Preview:
    if job.error is not None:
        raise job.error
    lights = job.result.lights
    names = [job.inputs.target_objects[int(t)].name for t in job.result.target]
    count = len(lights)
    lit = len(set(names))
    message = (f"{presets.plural(count, 'light')} on {presets.plural(lit, 'target')} "
               f"would be made")
    return Preview(np.asarray(lights.positions, np.float64).reshape(-1, 3),
                   np.asarray(lights.colors, np.float64).reshape(-1, 3), names, message)


def compute(context) -> Preview:
    """Runs the core on the scene's settings on this thread and returns what it would make,
    without changing the scene.  Raises ValueError (bad settings or scene) or the core's error."""
    job = _job(context)
    job.run()
    return _result(job)


class _State:
    def __init__(self):
        self.enabled = False
        self.dirty_at = None  # time of the last change not yet previewed
        self.job = None
        self.thread = None
        self.preview: Preview | None = None
        self.error = ""
        self.handle = None
        self.batch = None
        self.runs = 0  # runs started (for the tests)


STATE = _State()


def mark_dirty(now: float | None = None):
    """A setting or the scene changed: recompute after DEBOUNCE seconds without change."""
    if STATE.enabled:
        STATE.dirty_at = time.monotonic() if now is None else now
        if STATE.job is not None:
            STATE.job.cancel = True  # stale: stop it at its next progress report


def tick(context, now: float | None = None, wait: bool = False) -> bool:
    """One step of the preview's state machine (the timer calls it every TICK seconds).
    Takes a finished run's result, and starts a run when the settings have been still for
    DEBOUNCE seconds.  With wait=True the run is joined here (tests).  Returns True when the
    drawn preview changed."""
    if not STATE.enabled:
        return False
    now = time.monotonic() if now is None else now
    changed = False
    if STATE.thread is not None and not STATE.thread.is_alive():
        job, STATE.job, STATE.thread = STATE.job, None, None
        if not job.cancel:
            try:
                STATE.preview, STATE.error = _result(job), ""
            except Exception as error:  # noqa: BLE001 - shown in the panel, never raised
                STATE.preview, STATE.error = None, str(error)
            STATE.batch = None
            changed = True
    if STATE.thread is None and STATE.dirty_at is not None and now >= STATE.dirty_at + DEBOUNCE:
        STATE.dirty_at = None
        try:
            STATE.job = _job(context)
        except Exception as error:  # noqa: BLE001
            STATE.job, STATE.preview, STATE.error, STATE.batch = None, None, str(error), None
            return True
        STATE.runs += 1
        STATE.thread = threading.Thread(target=STATE.job.run, name="light_transfer_preview",
                                        daemon=True)
        STATE.thread.start()
        if wait:
            STATE.thread.join()
            return tick(context, now) or True
    return changed


def busy() -> bool:
    return STATE.enabled and (STATE.thread is not None or STATE.dirty_at is not None)


def _cancel_job():
    if STATE.job is not None:
        STATE.job.cancel = True
    if STATE.thread is not None:
        STATE.thread.join()
    STATE.job = STATE.thread = None


def set_enabled(enabled: bool):
    """Starts or stops the preview (the window manager's Preview switch calls this)."""
    if enabled == STATE.enabled:
        return
    if enabled:
        STATE.enabled = True
        STATE.preview, STATE.error, STATE.batch = None, "", None
        mark_dirty(now=-DEBOUNCE)  # the first run starts at the first tick
        if not bpy.app.background:
            _add_handlers()
    else:
        STATE.enabled = False
        _remove_handlers()
        _cancel_job()
        STATE.preview, STATE.error, STATE.batch, STATE.dirty_at = None, "", None, None
        _redraw()


# ---------------------------------------------------------------------------------------------
# Blender hooks (not in background mode)


def _on_timer():
    if not STATE.enabled:
        return None
    try:
        if tick(bpy.context):
            _redraw()
    except Exception as error:  # noqa: BLE001 - a timer must not raise
        STATE.error = str(error)
    return TICK


def _on_depsgraph(scene, depsgraph):
    """Marks the preview stale when a mesh or the example's lights move or change (not for the
    add-on's own lights)."""
    if not STATE.enabled:
        return
    for update in depsgraph.updates:
        obj = update.id
        if isinstance(obj, bpy.types.Object) and not scene_io.is_generated(obj) and (
                update.is_updated_geometry or update.is_updated_transform):
            mark_dirty()
            return


def _on_load(*_args):
    """A file was opened: the preview's objects belong to the old file; the preview goes on as
    the (possibly new) window manager's switch says."""
    wm = getattr(bpy.context, "window_manager", None)
    wanted = bool(wm is not None and wm.light_transfer_last.preview)
    if STATE.enabled and wanted:
        _cancel_job()
        STATE.preview, STATE.batch = None, None
        mark_dirty(now=-DEBOUNCE)
    else:
        set_enabled(wanted)


_on_depsgraph = persistent(_on_depsgraph)
_on_load = persistent(_on_load)


def _shader():
    """The first built-in shader drawing per-vertex coloured points that this Blender has
    (4.x/5.x: POINT_FLAT_COLOR draws round sized points; 3.4: 3D_FLAT_COLOR)."""
    import gpu  # noqa: PLC0415 - not available without a GPU context in every build

    for name in ("POINT_FLAT_COLOR", "FLAT_COLOR", "3D_FLAT_COLOR"):
        try:
            return gpu.shader.from_builtin(name)
        except (ValueError, TypeError, SystemError):
            continue
    raise RuntimeError("light_transfer preview: no flat-colour shader in this Blender")


def _draw():
    preview = STATE.preview
    if preview is None or not len(preview.positions):
        return
    import gpu  # noqa: PLC0415
    from gpu_extras.batch import batch_for_shader  # noqa: PLC0415

    if STATE.batch is None:
        shader = _shader()
        rgb = np.clip(preview.colors, 0.0, 1.0)
        rgb = 0.35 + 0.65 * rgb / np.maximum(rgb.max(axis=1, keepdims=True), 1e-6)
        rgba = np.hstack([rgb, np.ones((len(rgb), 1))]).astype(np.float32)
        batch = batch_for_shader(shader, "POINTS", {
            "pos": preview.positions.astype(np.float32).tolist(), "color": rgba.tolist()})
        STATE.batch = (shader, batch)
    shader, batch = STATE.batch
    if hasattr(gpu, "state"):
        gpu.state.point_size_set(POINT_SIZE)
        gpu.state.depth_test_set("LESS_EQUAL")
        gpu.state.blend_set("ALPHA")
    shader.bind()
    batch.draw(shader)
    if hasattr(gpu, "state"):
        gpu.state.point_size_set(1.0)
        gpu.state.depth_test_set("NONE")
        gpu.state.blend_set("NONE")


def _add_handlers():
    if STATE.handle is None:
        STATE.handle = bpy.types.SpaceView3D.draw_handler_add(_draw, (), "WINDOW", "POST_VIEW")
    if not bpy.app.timers.is_registered(_on_timer):
        bpy.app.timers.register(_on_timer, first_interval=TICK, persistent=True)
    if _on_depsgraph not in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.append(_on_depsgraph)
    if _on_load not in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.append(_on_load)


def _remove_handlers():
    if STATE.handle is not None:
        bpy.types.SpaceView3D.draw_handler_remove(STATE.handle, "WINDOW")
        STATE.handle = None
    if bpy.app.timers.is_registered(_on_timer):
        bpy.app.timers.unregister(_on_timer)
    for handlers, fn in ((bpy.app.handlers.depsgraph_update_post, _on_depsgraph),
                         (bpy.app.handlers.load_post, _on_load)):
        while fn in handlers:
            handlers.remove(fn)


def _redraw():
    wm = getattr(bpy.context, "window_manager", None)
    for window in wm.windows if wm else ():
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


class LIGHTTRANSFER_OT_apply_preview(bpy.types.Operator):
    """Make the previewed lights (runs Transfer Lights with the same settings) and end the
    preview"""

    bl_idname = "light_transfer.apply_preview"
    bl_label = "Apply"

    @classmethod
    def poll(cls, context):
        last = context.window_manager.light_transfer_last
        return last.preview and not last.running

    def execute(self, context):
        context.window_manager.light_transfer_last.preview = False
        mode = "EXEC_DEFAULT" if bpy.app.background or context.window is None else \
            "INVOKE_DEFAULT"
        result = bpy.ops.light_transfer.transfer(mode)
        return {"FINISHED"} if result & {"FINISHED", "RUNNING_MODAL"} else {"CANCELLED"}


classes = (LIGHTTRANSFER_OT_apply_preview,)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)


def unregister():
    set_enabled(False)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
