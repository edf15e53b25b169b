"""headless.py's progress lines (issue 8 item 5): new stages at most twice a second, except the
Blender-side stages that precede one long call, which always print."""

import importlib.util
import io
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]


def load_headless():
    spec = importlib.util.spec_from_file_location(
        "light_transfer_headless_printer", ROOT / "addon" / "light_transfer" / "headless.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_blocking_stages_print_even_right_after_another_line(monkeypatch):
    headless = load_headless()
    clock = [100.0]
    monkeypatch.setattr(headless.time, "perf_counter", lambda: clock[0])
    stream = io.StringIO()
    printer = headless.ProgressPrinter(every=2.0, stream=stream)
    steps = [(0.0, "segmentation"), (0.1, "mst transfer"), (0.2, "voxelize"),
             (0.3, "writing lights"), (0.4, "committing the lights"),
             (0.45, "updating the view layer"), (0.5, "updating the view layer"),
             (2.6, "updating the view layer")]
    for t, stage in steps:
        clock[0] = 100.0 + t
        printer(0.5, stage)
    lines = stream.getvalue().splitlines()
    stages = [" ".join(line.split()[3:-1]) for line in lines]
    # mst transfer and voxelize came within half a second of a line: held back; the Blender-side
    # stages print at once; a stage repeated prints again only after `every` seconds.
    assert stages == ["segmentation", "writing lights", "committing the lights",
                      "updating the view layer", "updating the view layer"]
    assert lines[-1].startswith("light_transfer:     2.6 s")


def test_heartbeat_repeats_the_stage_while_the_main_thread_is_blocked():
    # Issue 8 item 5: a call that reports nothing (the main thread blocked in Blender's C code,
    # here in a wait that releases the GIL as Blender's long calls do) still prints lines.
    import threading

    headless = load_headless()
    stream = io.StringIO()
    printer = headless.ProgressPrinter(every=0.02, stream=stream)
    with printer.running():
        printer(0.25, "updating the view layer")
        blocked = threading.Event()
        for _ in range(3000):  # at most 30 s; ends after three heartbeats
            if printer.heartbeats >= 3:
                break
            blocked.wait(0.01)
    after = printer.heartbeats
    lines = stream.getvalue().splitlines()
    assert after >= 3, lines
    assert len(lines) == 1 + after
    assert all(line.endswith("updating the view layer  25%") for line in lines), lines
    blocked.wait(0.1)  # the thread has stopped: nothing more is printed
    assert printer.heartbeats == after and len(stream.getvalue().splitlines()) == len(lines)


def test_heartbeat_waits_for_a_stage_and_a_silence():
    headless = load_headless()
    stream = io.StringIO()
    printer = headless.ProgressPrinter(every=3600.0, stream=stream)
    with printer.running():
        printer(0.0, "mesh intake")
        printer(0.1, "mesh intake")
    # Within `every` of the last line nothing is repeated.
    assert printer.heartbeats == 0
    assert stream.getvalue().count("\n") == 1
