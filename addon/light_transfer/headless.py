"""Light Transfer without a window: the same operator as the Transfer Lights button.

    blender -b SCENE.blend --python-exit-code 1 --python addon/light_transfer/headless.py -- \
        --example COLLECTION --targets COLLECTION [--method mst] [--resolution 64] ... \
        --save OUT.blend [--report REPORT.json]

(or `blender -b --python ... -- --open SCENE.blend ...`, so that loading prints progress too).

Options not given keep the scene's Light Transfer settings (which default to the core's
defaults).  Every number is checked against the core's table of ranges before anything runs
(--seed takes [0, 2^64 - 1], beyond the panel's 2^31 - 1).  The package is imported from beside
this script, so no install step is needed.  A refused option or a failed transfer is one line
on stderr and exit code 2.

Ctrl-C (SIGINT) or SIGTERM cancels the run (see CancelOnSignal): the run stops within about a
second wherever it is, the scene file on disk is left as it was (nothing is saved, an earlier
OUT.blend is untouched), one line on stderr, exit code 130 (143 for SIGTERM); a second signal
kills Blender at once.
"""

import argparse
import contextlib
import json
import os
import signal
import sys
import threading
import time


def _import_package():
    here = os.path.dirname(os.path.abspath(__file__))
    parent = os.path.dirname(here)
    if parent not in sys.path:
        sys.path.insert(0, parent)
    import light_transfer

    return light_transfer


class ProgressPrinter:
    """Prints "light_transfer: <seconds> s <stage> <percent>%" lines: on a new stage (at most
    twice a second, except the Blender-side stages in BLOCKING, always printed, as is their
    reaching 100 %: each comes right before one long Blender call that cannot report) and every
    `every` seconds within a stage.

    While `running()` is entered, a heartbeat thread also repeats the last stage's line whenever
    `every` seconds passed without one, so that a long call that reports nothing (Blender's
    view-layer update of 100k new lights, saving the file, a core stage between two progress
    calls) still prints a line every `every` seconds.  The thread only runs while the main thread
    has released the GIL, which Blender does inside its own long calls (the depsgraph update,
    operators, saving: tested in Blender 3.4.1 and bpy 4.5-5.3, tests/blender/test_progress.py);
    it never touches bpy."""

    BLOCKING = frozenset({"reading the scene", "writing lights", "committing the lights",
                          "updating the view layer", "saving the file", "opening the file"})

    def __init__(self, every=2.0, stream=None):
        self.every, self.stream = every, stream
        self.start = time.perf_counter()
        self.stage, self.fraction, self.printed = None, 0.0, -1e9
        self.heartbeats = 0  # lines the heartbeat printed
        self._lock = threading.Lock()
        self._stop = None

    def _print(self, now):
        percent = 100 * self.fraction
        print(f"light_transfer: {now - self.start:7.1f} s  {self.stage} {percent:3.0f}%",
              file=self.stream or sys.stdout, flush=True)
        self.printed = now

    def __call__(self, fraction, stage):
        with self._lock:
            now = time.perf_counter()
            new_stage = stage != self.stage
            # A Blender-side stage also prints its end (the line after a long save).
            ended = stage in self.BLOCKING and fraction >= 1.0 > self.fraction
            self.stage, self.fraction = stage, fraction
            if ((new_stage and (now - self.printed >= 0.5 or stage in self.BLOCKING))
                    or (ended and not new_stage) or now - self.printed >= self.every):
                self._print(now)

    def _beat(self, stop):
        while not stop.wait(min(0.25, self.every / 4)):
            with self._lock:
                now = time.perf_counter()
                if self.stage is not None and now - self.printed >= self.every:
                    self._print(now)
                    self.heartbeats += 1

    @contextlib.contextmanager
    def running(self):
        """A heartbeat thread for the duration of the block (see the class)."""
        stop = threading.Event()
        thread = threading.Thread(target=self._beat, args=(stop,), daemon=True,
                                  name="light_transfer progress")
        thread.start()
        try:
            yield self
        finally:
            stop.set()
            thread.join()


class Cancelled(Exception):
    """A signal stopped the run; str(error) is the stage it stopped in."""


def _libc_signal():
    """libc's signal() through ctypes, or None (no ctypes or no C library, e.g. Windows): the
    one way to read and put back a handler that Python did not install (Blender's own) and to
    set one from a thread other than the main one."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        function = libc.signal
    except (ImportError, OSError, AttributeError, TypeError):
        return None
    function.restype = ctypes.c_void_p
    function.argtypes = [ctypes.c_int, ctypes.c_void_p]
    return function


class CancelOnSignal:
    """For the run only (a context manager): SIGINT and SIGTERM ask the run to stop.

    Python runs a signal handler only on the main thread between two bytecodes, which never
    happens while the main thread waits in the core (GIL released) or in one of Blender's long
    calls; so the signal also reaches a watcher thread through signal.set_wakeup_fd's pipe,
    whose C-level write needs no GIL.  The first of the two to run (the watcher, or the main
    thread's handler as soon as a Blender call such as the save returns) sets the flag that
    requested() reads (operators.CANCEL_REQUESTED: the operator stops after the object being
    read, at the core's next progress call or after the writing step), prints one line, and
    puts the C default back for both signals, so that a second one kills the process at once
    (the shell's code 130 for SIGINT) even while the main thread holds the GIL.

    Blender's background SIGINT handler (first Ctrl-C: "Sent an internal break event", second:
    exit code 2) is a C function that Python does not know (signal.getsignal() returns None in
    Blender 3.4.1), so it is saved and put back with libc's signal() through ctypes (Python's
    entry for it then reads SIG_DFL, as no public call can make it None again); a handler
    Python installed (the bpy module's KeyboardInterrupt) is put back with signal.signal().
    Without ctypes a handler unknown to Python becomes the default (Ctrl-C kills).

    As a progress listener it remembers the stage, which the cancel line names."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, stream=None):
        self.stream = stream
        self.signum = None  # the first signal received
        self.stage = "starting"
        self._event = threading.Event()
        self._lock = threading.RLock()  # the main thread's handler may run inside request()
        self._received = 0  # signals the watcher read from the pipe
        self._saved = {}  # signum -> (Python's handler, the C handler Python did not know)
        self._wakeup = None  # (read fd, write fd, the wakeup fd before)
        self._thread = None
        self._libc_signal = _libc_signal()

    def __call__(self, fraction, stage):
        self.stage = stage

    def requested(self) -> bool:
        return self._event.is_set()

    def check(self, stage=None):
        """Raises Cancelled (naming the stage) when a signal asked to stop."""
        if self.requested():
            raise Cancelled(stage or self.stage)

    @property
    def exit_code(self):
        return 128 + int(self.signum or signal.SIGINT)

    def request(self, signum):
        """Asks the run to stop (the first signal; idempotent): one line, and a second signal
        gets the kernel's default (death)."""
        with self._lock:
            if self._event.is_set():
                return
            self.signum = signum
            self._event.set()
            if self._libc_signal is not None:
                for other in self.SIGNALS:
                    self._libc_signal(other, int(signal.SIG_DFL))
        name = signal.Signals(signum).name
        print(f"light_transfer: {name}: cancelling...; Ctrl-C again to kill Blender",
              file=self.stream or sys.stderr, flush=True)

    def _watch(self, read_fd):
        while True:
            try:
                data = os.read(read_fd, 64)
            except InterruptedError:
                continue
            except OSError:
                return
            if not data:
                return
            for signum in data:
                if signum == 0:  # __exit__'s stop byte
                    return
                if signum not in self.SIGNALS:  # another handler Python runs
                    continue
                self._received += 1
                if self._received > 1:  # the second, with no libc to set the default: die
                    os._exit(128 + signum)
                self.request(signum)

    def __enter__(self):
        if threading.current_thread() is not threading.main_thread():
            return self  # signals are the main thread's: no cancel then
        read_fd, write_fd = os.pipe()
        try:
            os.set_blocking(write_fd, False)  # set_wakeup_fd needs it; a signal never waits
            previous_fd = signal.set_wakeup_fd(write_fd)
        except (ValueError, OSError):  # Windows takes a socket only: the main thread's handler
            os.close(read_fd)
            os.close(write_fd)
        else:
            self._wakeup = (read_fd, write_fd, previous_fd)
            self._thread = threading.Thread(target=self._watch, args=(read_fd,), daemon=True,
                                            name="light_transfer signals")
        for signum in self.SIGNALS:
            c_handler = None
            if self._libc_signal is not None:
                # Read by swapping in "ignore" until Python's is set below.
                c_handler = self._libc_signal(signum, int(signal.SIG_IGN))
            self._saved[signum] = (signal.getsignal(signum), c_handler)
            signal.signal(signum, self._on_main_thread)
        if self._thread is not None:
            self._thread.start()
        return self

    def _on_main_thread(self, signum, frame):
        """Python's handler, run on the main thread at its next bytecode: it sees a signal
        that came during a Blender call (the save) as soon as the call returns, before the
        watcher thread may have had the GIL."""
        self.request(signum)

    def __exit__(self, *exc):
        for signum, (python_handler, c_handler) in self._saved.items():
            signal.signal(signum, signal.SIG_DFL if python_handler is None else python_handler)
            if not callable(python_handler) and self._libc_signal is not None:
                # Python's entry said "not mine" (None), or default/ignore over a C handler
                # set behind its back (Blender's, after an earlier run): that C handler.
                self._libc_signal(signum, c_handler)
        self._saved = {}
        if self._wakeup is not None:
            read_fd, write_fd, previous_fd = self._wakeup
            signal.set_wakeup_fd(previous_fd)
            os.write(write_fd, b"\0")
            self._thread.join()
            os.close(read_fd)
            os.close(write_fd)
        self._wakeup = self._thread = None
        return False


def build_parser(properties):
    from light_transfer.cli import OneLineParser, ranged

    parser = OneLineParser(
        prog="blender -b SCENE.blend --python headless.py --",
        description="Transfer the example collection's lights onto the targets and save.")
    parser.add_argument("--example", help="example collection (default: the scene's setting)")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--targets", help="target collection (default: the scene's setting)")
    group.add_argument("--selected", action="store_true", help="light the selected objects")
    for name, _label, tooltip, _extra in properties.OPTION_SPECS:
        default = getattr(properties._DEFAULTS, name)
        flag = "--" + name.replace("_", "-")
        tooltip = tooltip.replace("%", "%%")  # argparse formats help texts with %
        if name == "method":
            parser.add_argument(flag, choices=[m[0] for m in properties.METHOD_ITEMS],
                                help=tooltip)
        elif isinstance(default, bool):
            parser.add_argument(flag, dest=name, action=argparse.BooleanOptionalAction,
                                default=None, help=tooltip)
        else:
            spec = properties.PARAMETER_RANGES[name]
            parser.add_argument(flag, dest=name, type=ranged(name),
                                help=f"{tooltip} {spec['text'].replace('%', '%%')}")
    parser.add_argument(
        "--output", choices=[item[0].lower() for item in properties.output_modes.OUTPUT_ITEMS],
        help="what to make: point_lights (one light object each), instanced (one shared light "
        "per colour, instanced on points) or emissive (glowing points, for previews); default: "
        "the scene's setting")
    parser.add_argument("--open", metavar="SCENE.blend",
                        help="open this scene first (instead of `blender -b SCENE.blend`: the "
                        "progress lines then cover loading a large file too)")
    parser.add_argument("--save", metavar="OUT.blend", help="write the lit scene here")
    parser.add_argument("--report", metavar="REPORT.json", help="write the run's report here")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    from light_transfer import distributed

    distributed.add_arguments(parser)  # --dask-scheduler ADDRESS: the core runs on a cluster
    return parser


def _dask_client(args):
    """The Client of --dask-scheduler (None without it): the run's transfer goes to the cluster.
    Exits with the reason before any work when the scheduler (or Dask itself) is missing."""
    import functools

    import bpy

    from light_transfer import distributed
    from light_transfer.blender import operators

    try:
        client = distributed.client_from_args(args)
    except (OSError, ValueError) as error:
        where = bpy.utils.user_resource("SCRIPTS", path=os.path.join("addons", "modules"))
        print("light_transfer: error: " + " ".join(str(error).replace(
            "BLENDER_USER_SCRIPTS/addons/modules", where).split()), file=sys.stderr)
        raise SystemExit(2) from None  # a message to SystemExit was exit code 1
    if client is not None:
        operators.TRANSFER = functools.partial(distributed.transfer, client=client,
                                               shards=args.dask_shards)
    return client


def main(argv=None, discard_on_cancel=False):
    """The run; returns the exit code.  discard_on_cancel: the process quits right after (the
    script), so a cancel while lights are written leaves them instead of undoing them (see
    operators.DISCARD_ON_CANCEL); the file on disk is untouched either way."""
    import bpy

    light_transfer = _import_package()
    if not hasattr(bpy.types.Scene, "light_transfer"):
        light_transfer.register()
    from light_transfer.blender import operators, properties

    if argv is None:
        argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = build_parser(properties)
    args = parser.parse_args(argv)
    for flag, name in (("--example", args.example), ("--targets", args.targets)):
        if name == "":  # "" fell back to the scene's setting
            parser.error(f"{flag}: give a collection name (got {name!r})")
    for flag, path in (("--save", args.save), ("--report", args.report)):
        problem = _output_problem(path, ".blend" if flag == "--save" else None)
        if problem:
            parser.error(f"{flag} {path}: {problem}")
    if args.open is not None and not os.path.isfile(args.open):
        parser.error(f"--open {args.open}: no such file")
    if args.report is not None:  # JSON written over the scene file, or the save over the report
        for what, path in (("--save", args.save), ("--open", args.open),
                           ("the open scene", bpy.data.filepath)):
            if path and os.path.abspath(path) == os.path.abspath(args.report):
                parser.error(f"--report {args.report} is also {what}: it would be overwritten")
    printer = None if args.quiet else ProgressPrinter()
    cancel = CancelOnSignal()
    operators.LAST_REPORT.clear()  # an earlier run's, in this process
    try:
        with contextlib.ExitStack() as stack:
            if printer is not None:
                stack.enter_context(printer.running())
            stack.enter_context(cancel)
            stack.enter_context(_cancellable(operators, cancel, discard_on_cancel))
            if args.open is not None:
                _open(bpy, args.open, printer)
                cancel.check("opening the file")
            _run_on_scene(bpy, operators, properties, args, printer, cancel)
    except Cancelled as stopped:
        return _cancelled(operators, args, str(stopped), cancel.exit_code)
    return 0


@contextlib.contextmanager
def _cancellable(operators, cancel, discard_on_cancel):
    """The operator's run asks `cancel` whether to stop and tells it the stage."""
    operators.CANCEL_REQUESTED = cancel.requested
    operators.DISCARD_ON_CANCEL = discard_on_cancel
    operators.PROGRESS_LISTENERS.append(cancel)
    try:
        yield
    finally:
        operators.CANCEL_REQUESTED = None
        operators.DISCARD_ON_CANCEL = False
        operators.PROGRESS_LISTENERS.remove(cancel)


def _cancelled(operators, args, stage, code):
    """A cancelled run: the report says so, one line on stderr, the exit code."""
    text = f"cancelled while {stage}; nothing was saved"
    if args.report:
        _write_report(args.report, {**operators.LAST_REPORT, "ok": False, "cancelled": True,
                                    "saved": False, "stage": stage, "error": text})
    print(f"light_transfer: {text}", file=sys.stderr, flush=True)
    return code


def _write_report(path, report):
    with open(path, "w") as f:
        json.dump(report, f, indent=1, sort_keys=True, default=str)


def _open(bpy, path, printer):
    """Opens the scene file (Blender's own long call, covered by the heartbeat; a cancel takes
    effect when it returns)."""
    if printer is not None:
        printer(0.0, "opening the file")
    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(path), load_ui=False)
    if printer is not None:
        printer(1.0, "opening the file")


def _run_on_scene(bpy, operators, properties, args, printer, cancel):
    client = _dask_client(args)
    kwargs = {name: getattr(args, name) for name in properties.OPTION_NAMES
              if getattr(args, name) is not None}
    # Blender's IntProperty holds 32 bits: a larger seed reaches the run beside the operator.
    seed = kwargs.get("seed")
    if seed is not None and seed > properties.option_limits("seed")["max"]:
        operators.OPTION_OVERRIDES["seed"] = kwargs.pop("seed")
    if args.example:
        kwargs["example"] = args.example
    if args.targets:
        kwargs["targets"] = args.targets
    if args.selected:
        kwargs["use_selected"] = True
    if args.output:
        bpy.context.scene.light_transfer.output = args.output.upper()
    if printer is not None:
        operators.PROGRESS_LISTENERS.append(printer)
    _transfer_and_save(bpy, operators, args, kwargs, printer, client, cancel)


def _transfer_and_save(bpy, operators, args, kwargs, printer, client, cancel):
    from light_transfer import run_summary

    try:
        bpy.ops.light_transfer.transfer(**kwargs)
    finally:
        operators.OPTION_OVERRIDES.clear()
        if printer is not None:
            operators.PROGRESS_LISTENERS.remove(printer)
        if client is not None:
            operators.TRANSFER = None
            client.close()
        if args.report:
            _write_report(args.report, operators.LAST_REPORT)
    # The operator reports a cancel without raising; a cancel after its commit (the scene in
    # memory is lit, but nothing is saved) stops here.
    cancel.check()
    report = operators.LAST_REPORT
    if not report.get("ok"):
        raise RuntimeError(report.get("error") or "the run did not finish")
    skipped = report.get("skipped") or {}
    print(f"light_transfer: {report.get('lights_created', 0)} lights in "
          f"{report.get('seconds', 0.0):.2f} s; {len(skipped) or 'no'} objects unlit")
    # One line per reason (a city's hundred empties are one line); --report lists every name.
    for line in run_summary.summary_lines(skipped):
        print(f"light_transfer: unlit: {line}")
    for line in run_summary.summary_lines(report.get("warnings") or {}):
        print(f"light_transfer: warning: {line}")
    if args.save:
        _save(bpy, os.path.abspath(args.save), printer, cancel)


def _save(bpy, path, printer, cancel):
    """Saves the scene as `path`.  Blender's save is one call that nothing interrupts, so it
    writes a temporary file beside `path`, moved into place only when no cancel came during
    the call; a cancel (or a failure) removes it: neither a half-written nor a new file is
    left, and an earlier `path` is untouched.  Blender's backup of the file it replaces
    (OUT.blend1, up to the Save Versions preference) is kept as its own save keeps it."""
    partial = f"{path}.partial-{os.getpid()}"
    _remove(partial)
    if printer is not None:
        printer(0.0, "saving the file")
    try:
        bpy.ops.wm.save_as_mainfile(filepath=partial, copy=True)
        cancel.check("saving the file")
        _keep_backups(bpy, path)
        os.replace(partial, path)
    except BaseException:
        _remove(partial)
        _remove(partial + "@")  # Blender's own temporary name, if its save stopped half-way
        raise
    if printer is not None:
        printer(1.0, "saving the file")


def _remove(path):
    with contextlib.suppress(FileNotFoundError):
        os.remove(path)


def _keep_backups(bpy, path):
    """As Blender's save does before it moves its file into place: path -> path1, and with the
    Save Versions preference N > 1 the older backups shifted up to pathN."""
    try:
        versions = int(bpy.context.preferences.filepaths.save_version)
    except (AttributeError, TypeError):
        versions = 1
    if versions <= 0 or not os.path.exists(path):
        return
    for number in range(versions, 1, -1):
        if os.path.exists(f"{path}{number - 1}"):
            os.replace(f"{path}{number - 1}", f"{path}{number}")
    os.replace(path, f"{path}1")


def _output_problem(path, suffix):
    """Why `path` cannot be written as an output file ("" when it can): never a folder (Blender
    would move the folder aside and write a file in its place), its folder must exist."""
    if path is None:
        return ""
    if path.endswith(("/", os.sep)) or os.path.isdir(path):
        return "is a folder; give a file name"
    if suffix and not path.lower().endswith(suffix):
        return f"must end with {suffix}"
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        return f"no such folder {folder}"
    if not os.access(path if os.path.exists(path) else folder, os.W_OK):  # failed after the run
        return "permission denied"
    return ""


def run(argv=None, discard_on_cancel=False):
    """main() with a failure as one line on stderr and exit code 2 (what __main__ returns)."""
    try:
        return main(argv, discard_on_cancel)
    except (RuntimeError, ValueError, OSError) as error:
        text = " ".join(str(error).split())
        # The operator's report as bpy.ops raises it: "Error: Light Transfer: ..." once is enough.
        for prefix in ("Error: ", "Light Transfer: "):
            text = text.removeprefix(prefix)
        print(f"light_transfer: error: {text}", file=sys.stderr)
        return 2


def _quit_at_once(code):
    """Ends the process now, after a cancel: Blender's own quitting frees the whole scene
    first (1.5 s for 30k lights in bpy 4.5 at load 13), for nothing, since none of it is kept.
    Its session's temporary folder goes if empty, as its quitting removes it."""
    import bpy

    sys.stdout.flush()
    sys.stderr.flush()
    with contextlib.suppress(OSError):
        os.rmdir(bpy.app.tempdir)
    os._exit(code)


if __name__ == "__main__":
    # Blender quits next: a cancel leaves nothing to undo, and quits at once.
    exit_code = run(discard_on_cancel=True)
    if exit_code in {128 + int(s) for s in CancelOnSignal.SIGNALS}:
        _quit_at_once(exit_code)
    sys.exit(exit_code)
