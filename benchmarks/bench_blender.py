"""Writing and removing lights in Blender, each beside its baseline in the same run.

    blender -b --factory-startup --python benchmarks/bench_blender.py -- [--counts 1000,10000]
    ~/.cache/light_transfer/venvs/bpy-5.0/bin/python benchmarks/bench_blender.py [--counts N,...]

--addon PATH times another tree's add-on (e.g. /work/main/addon, the baseline of a change): run
it and then this tree's one after the other in the same Blender, and compare the lines.

Cases (seconds of process CPU time, so that other load on the machine counts less; the wall
time and the load average are printed beside):
- 1k lights: the add-on's LightWriter vs bpy.ops.object.light_add (the operator an artist's
  script would call) and vs the previous writer (objects.new + link into a collection already in
  the scene + parent, per light);
- per count N (--counts), N lights on N/100 targets: first write and re-run (same names, objects
  reused; the ratio re-run / first), each with the view-layer update that follows; removal of all
  N by clear_all (one batch_remove) after saving and reloading the file (as the next headless run
  or the interface removes them), with its view-layer update;
- --removal-lights: clear_all in the script that wrote them (Blender's notifier queue);
- removal baseline: bpy.data.objects.remove per object on a smaller count (it is quadratic);
- with --output-modes N: N lights of two colours on one target written in each output mode
  (point lights the baseline) with the view-layer update, then clear_all;
- with --cancel N,... (alone): undoing a cancelled write of N point lights, one batch_remove
  (the previous undo) against LightWriter.undo_step over 0.2 s modal steps (wall seconds: the
  total and the longest step, the longest freeze of the window).
Prints one line per case and the ratios; --markdown prints the README table row.
"""

import argparse
import os
import pathlib
import sys
import tempfile
import time

import bpy
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
_ARGV = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
ADDON = (pathlib.Path(_ARGV[_ARGV.index("--addon") + 1]) if "--addon" in _ARGV
         else ROOT / "addon")
sys.path.insert(0, str(ADDON))

from light_transfer import api  # noqa: E402
from light_transfer.blender import output_modes, scene_io  # noqa: E402


def clock():
    return time.process_time()


def load():
    return os.getloadavg()[0]


def fresh_scene(targets):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    objects = []
    for t in range(targets):
        mesh = bpy.data.meshes.new(f"Tower {t:04d}")
        mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
        obj = bpy.data.objects.new(f"Tower {t:04d}", mesh)
        obj.location = (3.0 * (t % 40), 3.0 * (t // 40), 0.0)
        scene.collection.objects.link(obj)
        objects.append(obj)
    bpy.context.view_layer.update()
    return scene, objects


def synthetic(objects, count, seed=0):
    rng = np.random.default_rng(seed)
    target = np.sort(rng.integers(0, len(objects), count))
    positions = np.array([objects[t].location[:] for t in target]) + rng.random((count, 3))
    colors = np.tile([1.0, 0.8, 0.5], (count, 1))
    colors[::3] = [0.5, 0.7, 1.0]
    lights = api.Lights(positions, colors, np.full(count, 10.0), np.full(count, 0.05))
    result = api.TransferResult(lights, target, np.zeros(count, np.int64), ["mst"] * count, {})
    inputs = scene_io.Inputs([], [], lights, [], list(objects), {}, {}, ["Example"])
    return inputs, result


PHASES = {}  # case -> (writing, commit, view-layer update) seconds of the last ours()


def ours(scene, inputs, result, run, case=None):
    start = clock()
    writer = scene_io.LightWriter(scene, inputs, result, run)
    writer.step()
    placed = clock()
    writer.commit()
    committed = clock()
    bpy.context.view_layer.update()
    end = clock()
    if case is not None:
        PHASES[case] = (placed - start, committed - placed, end - committed)
    return end - start


def phases(case):
    write, commit, update = PHASES[case]
    return f"      (writing {write:.2f} s, commit {commit:.2f} s, view-layer update {update:.2f} s)"


def previous_writer(scene, objects, result):
    """The add-on's writer before this change: link into a scene collection, per light."""
    start = clock()
    coll = bpy.data.collections.new("Previous")
    scene.collection.children.link(coll)
    data = bpy.data.lights.new("Previous", "POINT")
    for k in range(len(result.lights)):
        target = objects[int(result.target[k])]
        obj = bpy.data.objects.new(f"{target.name} light {k + 1}", data)
        coll.objects.link(obj)
        obj.parent = target
        obj.matrix_parent_inverse = target.matrix_world.inverted()
        obj.location = tuple(float(x) for x in result.lights.positions[k])
        obj["light_transfer_run"] = "previous"
    bpy.context.view_layer.update()
    return clock() - start, coll


def light_add(result):
    start = clock()
    for k in range(len(result.lights)):
        bpy.ops.object.light_add(type="POINT", location=tuple(result.lights.positions[k]))
    bpy.context.view_layer.update()
    return clock() - start


def output_mode_cases(n):
    """Each output mode against point lights: writing N lights on one target, then Clear."""
    base = {}
    for mode in output_modes.OUTPUT_IDS:  # point lights first: the baseline
        scene, objects = fresh_scene(1)
        inputs, result = synthetic(objects, n)
        start = clock()
        writer = output_modes.make_writer(mode, scene, inputs, result, "run-1")
        writer.step()
        writer.commit()
        bpy.context.view_layer.update()
        write = clock() - start
        start = clock()
        scene_io.clear_all()
        bpy.context.view_layer.update()
        clear = clock() - start
        base = base or {"write": write, "clear": clear}
        line(f"{n} lights, output {mode}: write", write, base["write"])
        line(f"{n} lights, output {mode}: clear_all", clear, base["clear"])


def written_in_steps(n, seconds=0.2):
    """A LightWriter that placed N lights in steps of `seconds` (as the modal loop does), never
    committed: what a cancel during writing has to undo."""
    scene, objects = fresh_scene(max(1, n // 100))
    inputs, result = synthetic(objects, n)
    writer = scene_io.LightWriter(scene, inputs, result, "run-1")
    while not writer.step(seconds):
        pass
    return writer


def cancel_cases(counts, step=0.2):
    """Undoing a cancelled write of N point lights (all placed, none committed; background
    Blender, so the notifier queue of the writing script is still full): the previous path, one
    batch_remove of everything made (the window frozen for all of it), against undo_step over
    modal steps of `step` seconds (the longest step is the longest freeze).  Wall seconds."""
    for n in counts:
        writer = written_in_steps(n, step)
        start = time.perf_counter()
        scene_io.remove_ids(writer._created + writer._created_data + writer._created_colls)
        old = time.perf_counter() - start
        line(f"{n} lights cancelled: one batch_remove (previous undo)", old)
        writer = written_in_steps(n, step)
        times, start = [], time.perf_counter()
        while True:
            begin, undone = time.perf_counter(), writer.undone
            done = writer.undo_step(step)
            times.append((time.perf_counter() - begin, undone, writer.undone))
            if done:
                break
        total = time.perf_counter() - start
        assert not scene_io.generated_objects()
        line(f"{n} lights cancelled: undo_step, total", total, old)
        line(f"{n} lights cancelled: undo_step, longest of {len(times)} steps", max(times)[0], old)
        print("      (longest steps: " + ", ".join(
            f"{t:.2f} s removing {b - a} from {a}" for t, a, b in sorted(times)[-3:]) + ")",
            flush=True)


def line(label, seconds, baseline=None):
    ratio = f"   ours / baseline = {seconds / baseline:.3f}" if baseline else ""
    print(f"{label:58s} {seconds:8.2f} s  (load {load():.1f}){ratio}", flush=True)


def main(argv):
    parser = argparse.ArgumentParser()
    parser.add_argument("--counts", default="1000,10000,100000",
                        type=lambda text: [int(x) for x in text.split(",")],
                        help="light counts of the write / re-run / clear cases")
    parser.add_argument("--markdown", action="store_true", help="print the README table row")
    parser.add_argument("--addon", type=pathlib.Path, default=ROOT / "addon",
                        help="the add-on tree to time (read before the imports)")
    parser.add_argument("--clear-up-to", type=int, default=None, metavar="N",
                        help="time clear_all only for counts up to N (Blender 3.4's is quadratic)")
    parser.add_argument("--removal-lights", type=int, default=10_000,
                        help="lights removed by clear_all in the script that wrote them "
                        "(superlinear in Blender: its notifier queue)")
    parser.add_argument("--remove-all", action="store_true", help="also remove all --lights")
    parser.add_argument("--naive-removal", type=int, default=2000,
                        help="lights for the per-object removal baseline")
    parser.add_argument("--no-light-add", dest="light_add", action="store_false",
                        help="skip the 1k-light baseline against bpy.ops.object.light_add")
    parser.add_argument("--output-modes", type=int, default=0, metavar="N",
                        help="also time every output mode on N lights (0: skip)")
    parser.add_argument("--cancel", default=None, metavar="N,...",
                        type=lambda text: [int(x) for x in text.split(",")],
                        help="only the undo of a cancelled write of N point lights, the previous "
                        "one-batch undo against undo_step over modal steps")
    args = parser.parse_args(argv)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    print(f"Blender {bpy.app.version_string}, add-on {ADDON}", flush=True)
    if args.cancel:
        return cancel_cases(args.cancel)

    if args.light_add:
        scene, objects = fresh_scene(10)
        inputs, result = synthetic(objects, 1000)
        base = light_add(result)
        line("1k lights: bpy.ops.object.light_add", base)
        scene, objects = fresh_scene(10)
        prev, _ = previous_writer(scene, objects, result)
        line("1k lights: previous writer", prev)
        scene, objects = fresh_scene(10)
        inputs, result = synthetic(objects, 1000)
        line("1k lights: LightWriter vs light_add", ours(scene, inputs, result, "run-1"), base)

    rows = []
    for n in args.counts:
        scene, objects = fresh_scene(max(1, n // 100))
        inputs, result = synthetic(objects, n)
        first = ours(scene, inputs, result, "run-1", "first")
        line(f"{n} lights on {len(objects)} targets: first write", first)
        print(phases("first"), flush=True)
        again = ours(scene, inputs, result, "run-2", "again")
        line(f"{n} lights: re-run vs first write", again, first)
        print(phases("again"), flush=True)
        names = sorted(o.name for o in scene_io.generated_lights())
        assert len(names) == n and not [x for x in names if "." in x], "re-run names kept"
        # Removal as it happens in use: after a file load (the next headless run, or the
        # interface, where Blender empties its notifier queue between events).
        if args.clear_up_to is not None and n > args.clear_up_to:
            rows.append((n, first, again, float("nan"), load()))
            continue
        with tempfile.TemporaryDirectory() as folder:
            path = str(pathlib.Path(folder) / "lit.blend")
            bpy.ops.wm.save_mainfile(filepath=path)
            bpy.ops.wm.open_mainfile(filepath=path)
            start = clock()
            removed = scene_io.clear_all()
            cleared = clock()
            bpy.context.view_layer.update()
            clear = clock() - start
            assert removed == n and not scene_io.generated_objects()
            line(f"{n} lights: clear_all after a file load", clear)
            print(f"      (clear_all {cleared - start:.2f} s, view-layer update "
                  f"{clear - (cleared - start):.2f} s)", flush=True)
        rows.append((n, first, again, clear, load()))
    if args.markdown:
        print(f"| Blender {bpy.app.version_string} | " + " | ".join(
            f"{n // 1000}k: {first:.2f} / {again / first:.2f}x / {clear:.2f}"
            for n, first, again, clear, _ in rows) + f" | {rows[-1][4]:.1f} |", flush=True)
    # Removal in the same script that wrote the lights: Blender keeps a notifier per object a
    # script changed until its event loop runs, and scans them for every datablock removed.
    n = max(args.counts)
    for r in sorted({min(n, args.removal_lights), n} if args.remove_all else
                    {min(n, args.removal_lights)} - {0}):
        scene, objects = fresh_scene(max(1, r // 100))
        inputs, result = synthetic(objects, r)
        ours(scene, inputs, result, "run-1")
        start = clock()
        removed = scene_io.clear_all()
        bpy.context.view_layer.update()
        assert removed == r
        line(f"{r} lights: clear_all in the script that wrote them", clock() - start)

    m = args.naive_removal
    if not m:
        return output_mode_cases(args.output_modes) if args.output_modes else None
    scene, objects = fresh_scene(max(1, m // 100))
    inputs, result = synthetic(objects, m)
    ours(scene, inputs, result, "run-1")
    lights = scene_io.generated_lights()
    start = clock()
    for obj in lights:
        bpy.data.objects.remove(obj, do_unlink=True)
    naive = clock() - start
    line(f"{m} lights: objects.remove per light (baseline)", naive)
    scene, objects = fresh_scene(max(1, m // 100))
    inputs, result = synthetic(objects, m)
    ours(scene, inputs, result, "run-1")
    start = clock()
    scene_io.clear_all()
    line(f"{m} lights: clear_all vs objects.remove per light", clock() - start, naive)
    if args.output_modes:
        output_mode_cases(args.output_modes)


if __name__ == "__main__":
    main(_ARGV)
