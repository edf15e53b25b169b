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
"""

import argparse
import contextlib
import json
import os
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


def main(argv=None):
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
    with contextlib.ExitStack() as stack:
        if printer is not None:
            stack.enter_context(printer.running())
        if args.open is not None:
            _open(bpy, args.open, printer)
        _run_on_scene(bpy, operators, properties, args, printer)
    return 0


def _open(bpy, path, printer):
    """Opens the scene file (Blender's own long call, covered by the heartbeat)."""
    if printer is not None:
        printer(0.0, "opening the file")
    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(path), load_ui=False)
    if printer is not None:
        printer(1.0, "opening the file")


def _run_on_scene(bpy, operators, properties, args, printer):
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
    _transfer_and_save(bpy, operators, args, kwargs, printer, client)


def _transfer_and_save(bpy, operators, args, kwargs, printer, client):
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
            with open(args.report, "w") as f:
                json.dump(operators.LAST_REPORT, f, indent=1, sort_keys=True, default=str)
    report = operators.LAST_REPORT
    skipped = report.get("skipped") or {}
    print(f"light_transfer: {report.get('lights_created', 0)} lights in "
          f"{report.get('seconds', 0.0):.2f} s; {len(skipped) or 'no'} objects unlit")
    # One line per reason (a city's hundred empties are one line); --report lists every name.
    for line in run_summary.summary_lines(skipped):
        print(f"light_transfer: unlit: {line}")
    for line in run_summary.summary_lines(report.get("warnings") or {}):
        print(f"light_transfer: warning: {line}")
    if args.save:
        if printer is not None:
            printer(0.0, "saving the file")
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.save), copy=True)
        if printer is not None:
            printer(1.0, "saving the file")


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


def run(argv=None):
    """main() with a failure as one line on stderr and exit code 2 (what __main__ returns)."""
    try:
        return main(argv)
    except (RuntimeError, ValueError, OSError) as error:
        text = " ".join(str(error).split())
        # The operator's report as bpy.ops raises it: "Error: Light Transfer: ..." once is enough.
        for prefix in ("Error: ", "Light Transfer: "):
            text = text.removeprefix(prefix)
        print(f"light_transfer: error: {text}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(run())
