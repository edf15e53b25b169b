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
