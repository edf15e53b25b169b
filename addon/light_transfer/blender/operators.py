"""Operators: Transfer Lights (modal with a worker thread from the UI, synchronous from scripts)
and Clear Transferred Lights.  The core runs on plain data; every bpy write is on the main
thread after it returns."""

from __future__ import annotations

import re
import sys
import threading
import time
import traceback

import bpy

from .. import api
from .._native_loader import native
from . import output_modes, presets, properties, scene_io

# The last run's full report (the core's report plus the add-on's summary), for headless.py.
LAST_REPORT: dict = {}

# Callables (fraction, stage) told of every stage of a run: reading the scene, the core's
# stages (from the worker thread in the modal path) and writing the lights.  headless.py prints.
PROGRESS_LISTENERS: list = []

# Option values that a property cannot hold (headless.py: a seed past 2^31 - 1), applied over
# the run's options; the caller clears it.
OPTION_OVERRIDES: dict = {}
UNCHANGED = "; the scene is unchanged"  # ends the message of a run that changed nothing
# Why a modal run stopped when a script removed (or renamed a target), between two writing steps,
# a collection, target, light or light datablock that the writer holds (the run's own changes
# are undone).
REMOVED_WHILE_WRITING = ("a collection, target or light that the lights were being written into "
                         "was removed (or a target renamed) while they were written")
# A callable () -> bool, or None: whether the caller wants the synchronous run (execute:
# scripts, headless.py's Ctrl-C) to stop.  The run asks it after every object read, at every
# progress call of the core (any thread) and between two writing steps of SYNC_STEP_SECONDS;
# True stops the run there, undoes what it wrote (see DISCARD_ON_CANCEL) and reports "cancelled;
# the scene is unchanged" as a cancel (a warning, LAST_REPORT["cancelled"]).  The modal run's
# cancel is Esc.
CANCEL_REQUESTED = None
SYNC_STEP_SECONDS = 0.25  # a writing step of the synchronous run: the longest wait for a cancel
# True when the caller throws the scene away after a cancel (headless.py run as a script quits
# without saving): a cancelled write is then left half done instead of undone, since the undo
# is the one part of a cancel that can take long (18k lights: 12.7 s in Blender 3.4.1, whose
# batch_remove is quadratic).  The caller resets it.
DISCARD_ON_CANCEL = False
HALF_WRITTEN = "; the lights written so far are left for the caller to discard"
# What Job.run calls in place of api.transfer when set (same arguments and result), e.g.
# light_transfer.distributed.transfer bound to a Dask client by headless.py --dask-scheduler.
TRANSFER = None

ABORT_WAIT_SECONDS = 10.0  # a file load or an undo waits this long at most for the worker

# Runs of the modal operator still going (ModalRun: plain Python objects, so that a file load or
# an undo can stop them and undo what they wrote even when Blender has already freed the
# operator).
RUNNING: list = []


def _notify(fraction, stage):
    for listener in PROGRESS_LISTENERS:
        listener(float(fraction), str(stage))


def cancel_requested() -> bool:
    """Whether CANCEL_REQUESTED asks the synchronous run to stop."""
    return CANCEL_REQUESTED is not None and bool(CANCEL_REQUESTED())


def _stop_if_requested():
    """Raises the core's Cancelled when CANCEL_REQUESTED asks to stop (reported as a cancel)."""
    if cancel_requested():
        raise native().Cancelled("cancelled")


class Job:
    """One run of the core on inputs read from the scene; run() may be called from a thread."""

    def __init__(self, inputs: scene_io.Inputs, options: api.TransferOptions):
        self.inputs = inputs
        self.options = options
        self.fraction = 0.0
        self.stage = "starting"
        self.cancel = False
        self.result = None
        self.error = None
        self.seconds = 0.0

    def _progress(self, fraction, stage):
        self.fraction = float(fraction)
        self.stage = str(stage)
        _notify(fraction, stage)
        if cancel_requested():
            self.cancel = True
        return not self.cancel

    def run(self):
        start = time.perf_counter()
        try:
            self.result = (TRANSFER or api.transfer)(
                self.inputs.example_parts, self.inputs.lights, self.inputs.targets, self.options,
                self._progress)
        except BaseException as error:  # handed to the main thread, which reports it
            self.error = error
        self.seconds = time.perf_counter() - start


def forget(run):
    """The run is no longer going (finished, failed or aborted)."""
    if run in RUNNING:
        RUNNING.remove(run)


def _abort_all(why):
    for run in list(RUNNING):
        run.abort(why)
    if hasattr(bpy.types.WindowManager, "light_transfer_last"):
        for wm in bpy.data.window_managers:
            wm.light_transfer_last.running = False


@bpy.app.handlers.persistent
def _on_load_pre(*_args):
    """Another file is opened while a run goes on: stop it (Blender then calls cancel())."""
    _abort_all("cancelled: another file was opened" + UNCHANGED)


@bpy.app.handlers.persistent
def _on_undo_pre(*_args):
    """Undo or redo while a run goes on: stop it first and put back what it wrote, so that the
    undo step works on the scene the run started from."""
    _abort_all("cancelled by undo" + UNCHANGED)


@bpy.app.handlers.persistent
def _on_scene_replaced(*_args):
    """After an undo, a redo or a file load the scene's data is another's: the last attempt's
    failure no longer describes it, so the panel shows the scene's own Last Run."""
    if not hasattr(bpy.types.WindowManager, "light_transfer_last"):
        return
    for wm in bpy.data.window_managers:
        last = wm.light_transfer_last
        if not last.running:
            last.valid = False


_HANDLERS = (("load_pre", _on_load_pre), ("undo_pre", _on_undo_pre), ("redo_pre", _on_undo_pre),
             ("load_post", _on_scene_replaced), ("undo_post", _on_scene_replaced),
             ("redo_post", _on_scene_replaced))


def _settings(context):
    return context.scene.light_transfer


def _resolve(op, context):
    """(example collection, target objects, options) from the operator's properties where the
    caller set them, else from the scene's settings."""
    settings = _settings(context)
    props = op.properties
    if props.is_property_set("example") and op.example:
        example = bpy.data.collections.get(op.example)
        if example is None:
            raise ValueError(f"no collection named '{op.example}'")
    else:
        example = settings.example
    if props.is_property_set("targets") and op.targets:
        collection = bpy.data.collections.get(op.targets)
        if collection is None:
            raise ValueError(f"no collection named '{op.targets}'")
        source = "COLLECTION"
    elif props.is_property_set("use_selected") and op.use_selected:
        collection, source = None, "SELECTED"
    else:
        collection, source = settings.target_collection, settings.target_source
    _notify(0.0, "reading the scene")
    targets = scene_io.target_candidates(context, source, collection, example)
    values = {}
    for name in properties.OPTION_NAMES:
        values[name] = properties.option_value(op if props.is_property_set(name) else settings,
                                               name)
    _fill_properties(op, example, source, collection, values)
    return example, targets, values


def _fill_properties(op, example, source, collection, values):
    """Writes what this run uses into the operator's properties, so that Adjust Last Operation
    shows it and a redo (which calls execute with every property set) re-runs exactly it."""
    op.example = example.name if example is not None else ""
    if source == "COLLECTION":
        op.targets = collection.name if collection is not None else ""
        op.use_selected = False
    else:
        op.targets = ""
        op.use_selected = True
    for name, value in values.items():
        setattr(op, name, value)


def _prepare(op, context):
    """(example, targets, values) of a run, checked: the cheap part before reading the scene."""
    example, targets, values = _resolve(op, context)
    if not targets:
        raise ValueError("no targets: select mesh objects or set a target collection")
    return example, targets, values


def _job(inputs, values):
    # Overrides are per example object (the core's example mesh; with segment_example each of
    # its segments takes it).
    options = api.TransferOptions(**{**values, **OPTION_OVERRIDES},
                                  method_overrides=dict(inputs.method_overrides))
    return Job(inputs, options)


def _read(context, example, targets, values):
    """Reads the scene in one go (execute path), telling the listeners as it goes."""
    def progress(fraction):
        _notify(fraction, "reading the scene")
        _stop_if_requested()

    _stop_if_requested()
    inputs = scene_io.read_inputs(context, example, targets, progress)
    _stop_if_requested()
    return _job(inputs, values)


# Share of the progress bar per stage of a modal run: reading, the core, writing.
STAGE_SHARES = {"reading": 0.1, "core": 0.8, "writing": 0.1}


class ModalRun:
    """The main-thread steps of a run from the interface: reading the scene (SceneReader), the
    core on a worker thread (Job), writing (the output mode's writer).  step() does at most about
    STEP_SECONDS of work, so the modal operator calls it on every timer event and Blender never
    freezes for long; cancel() takes effect at the next step (reading and writing stop there;
    the core at its next progress call) and leaves the scene as it was.  abort() stops it at
    once (a file load, an undo: the handlers call it on every run in RUNNING)."""

    STEP_SECONDS = 0.2

    def __init__(self, context, example, targets, values):
        self.values = values
        self.reader = scene_io.SceneReader(context, example, targets)
        self.target_names = [o.name for o in targets]
        self.job = None
        self.thread = None
        self.writer = None  # the output mode's writer while it writes (uncommitted)
        self.cancelled = False
        self.error = None  # what stopped the reading (or building the core's options)
        self.aborted = ""  # why abort() stopped the run (a file load, an undo), once it has

    @property
    def phase(self):
        if self.reader is not None:
            return "reading"
        if self.writer is None:
            return "core"
        return "undoing" if self.cancelled else "writing"

    @property
    def stage(self):
        if self.reader is not None:
            return "reading the scene"
        if self.writer is None:
            return self.job.stage
        return "undoing the lights" if self.cancelled else "writing lights"

    @property
    def stage_fraction(self):
        if self.reader is not None:
            return self.reader.fraction
        if self.writer is None:
            return self.job.fraction
        return self.writer.undo_fraction if self.cancelled else self.writer.fraction

    @property
    def fraction(self):
        """The whole run's progress: the stages' shares of the bar."""
        done = 0.0
        if self.phase == "undoing":  # the writing's share of the bar empties as it is undone
            written = STAGE_SHARES["writing"] * min(max(self.writer.fraction, 0.0), 1.0)
            return 1.0 - STAGE_SHARES["writing"] + written * (1.0 - self.writer.undo_fraction)
        for phase, share in STAGE_SHARES.items():
            if phase == self.phase:
                return done + share * min(max(self.stage_fraction, 0.0), 1.0)
            done += share
        return done

    @property
    def seconds(self):
        return self.job.seconds if self.job is not None else 0.0

    def start(self):
        """The run is under way: a file load or an undo stops it (RUNNING) until forget()."""
        RUNNING.append(self)

    def cancel(self):
        self.cancelled = True
        if self.job is not None:
            self.job.cancel = True

    def step(self, context):
        """One timer event's work.  Returns "running", "cancelled" (the scene is as it was),
        "failed" (self.error, nothing written) or "finished" (self.job has its result or error;
        self.writer, if any, has placed every light and waits for commit)."""
        if self.reader is not None:
            if self.cancelled:
                return "cancelled"
            try:
                if not self.reader.step(self.STEP_SECONDS, context):
                    return "running"
                job = _job(self.reader.inputs, self.values)
            except Exception as error:  # noqa: BLE001 - reported in one sentence; nothing written
                self.error = error
                return "failed"
            self.job, self.reader = job, None
            self.thread = threading.Thread(target=job.run, name="light_transfer", daemon=True)
            self.thread.start()
            return "running"
        if self.writer is None:
            if self.thread.is_alive():
                return "running"
            if self.job.error is not None:
                return "finished"
            if self.cancelled:
                return "cancelled"
            if _any_removed(self.job.inputs.target_objects):  # deleted while the core ran
                self.error = ReferenceError("a target was deleted while the lights were computed")
                return "failed"
            self.writer = _writer(context, self.job)
            return "running"
        if self.cancelled:  # undone over timer events: nothing is placed after the Esc
            if not self.writer.undo_step(self.STEP_SECONDS):
                return "running"
            self.writer = None
            return "cancelled"
        try:
            self.writer.check_held()
            done = self.writer.step(self.STEP_SECONDS)
        except ReferenceError:  # a script removed what the writer holds, between two steps
            self.writer.rollback()
            self.writer = None
            self.error = ReferenceError(REMOVED_WHILE_WRITING)
            return "failed"
        return "finished" if done else "running"

    def abort(self, why=""):
        """Stops the run, waits for the worker and undoes what the writer placed, so that the
        scene is as before the run; idempotent.  `why` is the message the operator then reports
        (a file load, an undo; empty for an internal error)."""
        self.cancel()
        if self.thread is not None:
            # The core stops at its next progress check; past the timeout the thread, which
            # holds no Blender data, ends on its own and its result is dropped.
            self.thread.join(ABORT_WAIT_SECONDS)
        if self.writer is not None:
            self.writer.rollback()
            self.writer = None
        forget(self)
        self.aborted = self.aborted or why


def _any_removed(objects):
    """Whether any of the objects was deleted (the interface is free while the core runs: a
    deleted target made the writer fail with "StructRNA of type Object has been removed" and a
    traceback on the console)."""
    for obj in objects:
        try:
            obj.name  # noqa: B018 - the access is the test
        except ReferenceError:
            return True
    return False


def _skipped_by_core(report, inputs, counts):
    """Reasons for targets that got no light, from the core's per-part report where it has one
    (report["target_parts"][i]["target"] and ["skipped"])."""
    parts = report.get("target_parts", []) if isinstance(report, dict) else []
    reasons = {}
    for index, obj in enumerate(inputs.target_objects):
        if counts.get(obj.name, 0):
            continue
        why = sorted({str(p["skipped"]) for p in parts
                      if isinstance(p, dict) and p.get("target") == index and p.get("skipped")})
        reasons[obj.name] = "; ".join(why) or "no part matched a lit example part"
    return reasons


def _warnings_by_core(report, inputs):
    """The core's per-part warnings (report["target_parts"][i]["warning"], e.g. a voxel the run's
    budget kept coarser than the example's light spacing needs) by target name: such a target
    is lit, but perhaps with fewer lights than the example's density."""
    parts = report.get("target_parts", []) if isinstance(report, dict) else []
    warnings = {}
    for index, obj in enumerate(inputs.target_objects):
        why = sorted({str(p["warning"]) for p in parts
                      if isinstance(p, dict) and p.get("target") == index and p.get("warning")})
        if why:
            warnings[obj.name] = "; ".join(why)
    return warnings


def error_message(error, stage="") -> str:
    """One readable sentence for an error of a run: the core's ValueError as it words it (it
    names the stage and the parameter), a cancel, or the stage that failed and why; never a
    traceback.  Errors the add-on does not expect also go to the console with their traceback."""
    if isinstance(error, native().Cancelled):
        return "cancelled" + UNCHANGED
    text = " ".join(str(error).split())  # one line
    if len(text) > 240:
        text = text[:237] + "..."
    if isinstance(error, ValueError) and text:
        return text
    label = presets.stage_label(stage) if stage else "The run"
    label = label[:1].lower() + label[1:]
    if isinstance(error, MemoryError):
        return f"{label} ran out of memory" + UNCHANGED
    print(f"Light Transfer: unexpected error ({label}):", file=sys.stderr)
    traceback.print_exception(type(error), error, error.__traceback__, file=sys.stderr)
    return f"{label} failed: {text or type(error).__name__}" + UNCHANGED


def _with_names(message, inputs):
    """The core numbers the meshes it was given ("target 2", "example mesh 0"); the artist knows
    them by their object names."""
    def name(match):
        kind, index = match.group(1), int(match.group(2))
        names = ([o.name for o in inputs.target_objects] if kind == "target"
                 else inputs.part_names)
        word = "target" if kind == "target" else "example part"
        return f"{word} '{names[index]}'" if 0 <= index < len(names) else match.group(0)

    return re.sub(r"\b(target|example mesh) (\d+)\b", name, message)


def _saved_run(settings):
    """The scene's run count and Last Run, for _restore_run() when a run fails after setting
    them."""
    run = settings.last_run
    return settings.run_count, {p.identifier: getattr(run, p.identifier)
                                for p in run.bl_rna.properties if p.identifier != "rna_type"}


def _restore_run(settings, saved):
    count, values = saved
    if settings.run_count != count:
        settings.run_count = count
    run = settings.last_run
    for name, value in values.items():
        if getattr(run, name) != value:
            setattr(run, name, value)


def _fail(op, context, message, cancelled=False, seconds=0.0):
    """Records and reports a run that changed nothing."""
    last = context.window_manager.light_transfer_last
    last.running, last.valid, last.ok = False, True, False
    last.message, last.seconds = message, seconds
    LAST_REPORT.clear()
    LAST_REPORT.update({"ok": False, "cancelled": cancelled, "error": message,
                        "seconds": seconds})
    op.report({"WARNING"} if cancelled else {"ERROR"}, f"Light Transfer: {message}")
    return {"CANCELLED"}


def _writer(context, job: Job):
    """The LightWriter of a finished job (main thread)."""
    settings = _settings(context)
    run_id = f"run-{settings.run_count + 1}"
    return output_modes.make_writer(settings.output, context.scene, job.inputs, job.result,
                                    run_id)


def _finish(op, context, job: Job, writer=None):
    """Main thread: writes the lights (or commits what writer has placed) or reports why not;
    returns the operator's result."""
    if job.error is not None:
        cancelled = isinstance(job.error, native().Cancelled)
        message = _with_names(error_message(job.error, job.stage), job.inputs)
        return _fail(op, context, message, cancelled, job.seconds)
    settings = _settings(context)
    saved = _saved_run(settings)
    try:
        if writer is None:
            _stop_if_requested()  # the core finished as the cancel came
            writer = _writer(context, job)
            _notify(0.0, "writing lights")
            while not writer.step(SYNC_STEP_SECONDS):
                _notify(writer.fraction, "writing lights")
                _stop_if_requested()
        # Every scene change of the run is made before the commit, whose removal is the last
        # step: an error anywhere before leaves the scene as it was.
        counts = dict(writer.counts)
        skipped = dict(job.inputs.skipped)
        skipped.update(_skipped_by_core(job.result.report, job.inputs, counts))
        created = sum(counts.values())
        lit = sum(1 for n in counts.values() if n)
        message = f"{created} lights on {lit} targets in {job.seconds:.1f} s"
        skipped_text = "\n".join(f"{name}: {why}" for name, why in sorted(skipped.items()))
        warnings = _warnings_by_core(job.result.report, job.inputs)
        warnings_text = "\n".join(f"{name}: {why}" for name, why in sorted(warnings.items()))
        settings.run_count += 1
        properties.record_run(context.scene, {
            "run_id": writer.run_id, "message": message, "lights_created": created,
            "targets_lit": lit, "targets": len(counts) + len(job.inputs.skipped),
            "skipped": skipped_text, "warnings": warnings_text, "seconds": job.seconds,
            "method": job.options.method,
            "preset": presets.PRESETS[presets.PRESET_IDS.index(
                presets.matching_preset(job.options))][1]})
        _stop_if_requested()  # the last moment a cancel undoes the run
        _notify(1.0, "committing the lights")
        writer.commit()
    except Exception as error:
        cancelled = isinstance(error, native().Cancelled)
        if cancelled and writer is not None and DISCARD_ON_CANCEL:
            _restore_run(settings, saved)
            return _fail(op, context, "cancelled" + HALF_WRITTEN, True, job.seconds)
        try:
            if writer is not None:
                writer.rollback()
            _restore_run(settings, saved)
        except Exception as second:  # noqa: BLE001 - reported with the first
            first = error_message(error, "writing the lights").removesuffix(UNCHANGED)
            return _fail(op, context, f"{first}; undoing it failed too: {second}", False,
                         job.seconds)
        return _fail(op, context, error_message(error, "writing the lights"), cancelled,
                     job.seconds)
    _notify(1.0, "writing lights")
    run_id = writer.run_id
    last = context.window_manager.light_transfer_last
    last.running, last.valid, last.seconds = False, True, job.seconds
    # A caller that cancels now throws the scene away (headless.py saves nothing): Blender's
    # update of many new lights is one long call that no cancel can stop.
    if context.view_layer is not None and not cancel_requested():
        _notify(1.0, "updating the view layer")
        context.view_layer.update()  # world matrices of the new lights, for scripts reading them
    last.ok = True
    last.lights_created = created
    last.targets_lit = lit
    last.skipped = skipped_text
    last.warnings = warnings_text
    last.message = message
    LAST_REPORT.clear()
    LAST_REPORT.update({
        "ok": True, "run": run_id, "lights_created": created, "lights_per_target": counts,
        "skipped": skipped, "warnings": warnings, "seconds": job.seconds,
        "core": job.result.report,
    })
    op.report({"INFO"}, f"Light Transfer: {last.message}")
    for name, why in sorted(warnings.items()):
        op.report({"WARNING"}, f"Light Transfer: {name}: {why}")
    return {"FINISHED"}


def _operator_annotations():
    # SKIP_SAVE: a click starts from the scene's settings, never from the previous run's values.
    skip = {"SKIP_SAVE"}
    return {
        "example": bpy.props.StringProperty(
            name="Example", options=skip,
            description="Example collection name (default: the scene's setting)"),
        "targets": bpy.props.StringProperty(
            name="Targets", options=skip,
            description="Target collection name (default: the scene's setting)"),
        "use_selected": bpy.props.BoolProperty(
            name="Selected Objects", options=skip,
            description="Light the selected objects instead of a collection"),
        **properties.option_annotations(options=skip),
    }


class LIGHTTRANSFER_OT_transfer(bpy.types.Operator):
    """Light every target the way the example collection is lit"""

    bl_idname = "light_transfer.transfer"
    bl_label = "Transfer Lights"
    bl_options = {"REGISTER", "UNDO"}
    __annotations__ = _operator_annotations()

    _run = None  # the ModalRun (modal path)
    _timer = None

    @classmethod
    def poll(cls, context):
        running = context.window_manager.light_transfer_last.running
        if running and hasattr(cls, "poll_message_set"):  # says why a second run cannot start
            cls.poll_message_set("a Light Transfer run is going on; wait or press Esc")
        return context.scene is not None and not running

    def draw(self, context):
        from . import panels  # noqa: PLC0415 - UI layout, also importable in background mode

        panels.draw_operator(self.layout, self)

    def execute(self, context):
        try:
            job = _read(context, *_prepare(self, context))
        except Exception as error:  # noqa: BLE001 - reported in one sentence, scene untouched
            return _fail(self, context, error_message(error, "reading the scene"),
                         isinstance(error, native().Cancelled))
        job.run()
        return _finish(self, context, job)

    def invoke(self, context, event):
        if bpy.app.background or context.window is None:
            return self.execute(context)
        try:
            self._run = ModalRun(context, *_prepare(self, context))
        except Exception as error:  # noqa: BLE001 - reported in one sentence, scene untouched
            return _fail(self, context, error_message(error, "reading the scene"))
        wm = context.window_manager
        last = wm.light_transfer_last
        last.running, last.progress, last.stage = True, 0.0, "reading the scene"
        self._run.start()
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(self)
        wm.progress_begin(0, 100)
        return {"RUNNING_MODAL"}

    def _status(self, context, text):
        if hasattr(context.workspace, "status_text_set"):
            context.workspace.status_text_set(text)

    def modal(self, context, event):
        try:
            return self._modal(context, event)
        except Exception as error:  # never leave the panel locked in "running"
            run = self._run
            stage = run.stage
            run.abort()
            self._end(context)
            return _fail(self, context, error_message(error, stage))

    def cancel(self, context):
        """Blender ends the modal operator (a file is opened, the window closes): stop the run
        and undo what it wrote; nothing is left running or half written."""
        run = self._run
        if run is None:
            return
        run.abort("cancelled: the run was interrupted" + UNCHANGED)
        self._end(context)
        _fail(self, context, run.aborted, True, run.seconds)

    def _end(self, context):
        forget(self._run)
        self._run.writer = None  # committed or rolled back: abort() must not touch it again
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        self._status(context, None)

    def _modal(self, context, event):
        run = self._run
        if run.aborted:  # a file load or an undo stopped the run and undid its writing
            self._end(context)
            return _fail(self, context, run.aborted, True, run.seconds)
        if event.type == "ESC" and event.value == "PRESS":
            run.cancel()
        if event.type != "TIMER":
            # While the lights are written the scene is half made: no other operator (save,
            # undo, open, delete) may run in between; while the scene is read and the core
            # runs, the interface is free.
            blocked = event.type == "ESC" or run.writer is not None
            return {"RUNNING_MODAL"} if blocked else {"PASS_THROUGH"}
        state = run.step(context)  # at most about ModalRun.STEP_SECONDS of work
        if state == "running":
            self._show(context, run)
            return {"RUNNING_MODAL"}
        writer = run.writer  # _end() forgets it; _finish() commits it
        self._end(context)
        if state == "cancelled":
            return _fail(self, context, "cancelled" + UNCHANGED, True, run.seconds)
        if state == "failed":
            if isinstance(run.error, ReferenceError):
                message = ("an object was deleted while the scene was read" if run.job is None
                           else str(run.error)) + UNCHANGED
            else:
                message = error_message(run.error, "reading the scene")
            return _fail(self, context, message)
        return _finish(self, context, run.job, writer)

    def _show(self, context, run):
        wm = context.window_manager
        last = wm.light_transfer_last
        last.progress, last.stage = run.stage_fraction, run.stage
        wm.progress_update(int(100 * run.fraction))
        percent = f"{100 * run.stage_fraction:.0f}%"
        if run.phase == "undoing":
            state = f"Cancelling: undoing the lights {percent}"
        else:
            state = "Cancelling" if run.cancelled else \
                f"{presets.stage_label(run.stage, run.target_names)} {percent}"
        self._status(context, f"Light Transfer: {state} (Esc to cancel)")
        for area in context.screen.areas if context.screen else ():
            if area.type == "VIEW_3D":
                area.tag_redraw()


class LIGHTTRANSFER_OT_clear(bpy.types.Operator):
    """Remove every light that Light Transfer made (and their light data and collections); your
    own lights stay. Asks first"""

    bl_idname = "light_transfer.clear"
    bl_label = "Clear Transferred Lights"
    bl_options = {"UNDO"}  # no Adjust Last Operation panel: there is nothing to adjust

    count: bpy.props.IntProperty(options={"HIDDEN", "SKIP_SAVE"})  # shown in the dialog

    @classmethod
    def poll(cls, context):
        # Clearing while a run writes removed the writer's objects: its undo then raised
        # ReferenceError (a traceback and a half-written scene).
        if context.window_manager.light_transfer_last.running:
            if hasattr(cls, "poll_message_set"):  # Blender 3.0+
                cls.poll_message_set("a Light Transfer run is going on; wait or press Esc")
            return False
        return True

    def invoke(self, context, event):
        """From the panel: a dialog naming how many lights go; OK runs execute()."""
        self.count = scene_io.light_count(scene_io.generated_objects())
        if self.count == 0:
            self.report({"INFO"}, "Light Transfer: no transferred lights to clear")
            return {"CANCELLED"}
        return confirm_dialog(context.window_manager, self)

    def draw(self, context):
        self.layout.label(text=f"Remove {presets.plural(self.count, 'transferred light')}?",
                          icon="TRASH")
        self.layout.label(text="Your own lights stay. Undo brings them back.")

    def execute(self, context):
        count = scene_io.clear_all()
        self.report({"INFO"}, f"Light Transfer: removed {presets.plural(count, 'light')}")
        return {"FINISHED"}


def confirm_dialog(wm, op):
    """A confirmation dialog drawn by op.draw(), with an OK button labelled Remove where the
    Blender version allows (4.1+ take confirm_text)."""
    try:
        return wm.invoke_props_dialog(op, width=320, title="Clear Transferred Lights",
                                      confirm_text="Remove")
    except TypeError:  # Blender 3.4 to 4.0
        return wm.invoke_props_dialog(op, width=320)


classes = (LIGHTTRANSFER_OT_transfer, LIGHTTRANSFER_OT_clear)


_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    """Registers in order (the classes, then the file load and undo handlers)."""
    _register_classes()
    for name, handler in _HANDLERS:
        getattr(bpy.app.handlers, name).append(handler)


def unregister():
    """Unregisters in reverse (a run still going is stopped first)."""
    _abort_all("cancelled: the add-on was disabled" + UNCHANGED)
    for name, handler in reversed(_HANDLERS):
        handlers = getattr(bpy.app.handlers, name)
        if handler in handlers:
            handlers.remove(handler)
    _unregister_classes()
