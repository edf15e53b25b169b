"""GUI smoke test: run inside Blender with a real window (tests/gui/run_gui.sh starts it under
Xvfb).  Steps, driven by a bpy.app.timers generator so that the window's event loop runs between
them:

1. open the sidebar on the Light Transfer tab (Ctrl+wheel over the sidebar through xdotool, until
   the panel has been drawn) and screenshot it;
2. Transfer Lights through its invoke path (the modal operator with its worker thread), wait;
   check every target is lit and the redo properties are the scene's settings;
3. change the scene's settings and Repeat Last: the same lights (the redo re-runs that run);
4. undo: no lights and no Last Run; redo: both back;
5. Preview on: the draw handler draws the dots; screenshot; off;
6. Clear through its invoke path: a dialog, nothing removed until Return is pressed (xdotool);
   then every transferred light is gone.

Writes out/gui/result.json ({"ok": bool, "checks": [...], "error": ...}) and the screenshots,
then exits Blender (exit code 0 when every check passed).
"""

import json
import os
import pathlib
import subprocess
import sys
import time
import traceback

import bpy

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUT = ROOT / "out" / "gui"
sys.path.insert(0, str(ROOT / "addon"))

import light_transfer  # noqa: E402
from light_transfer.blender import panels, preview  # noqa: E402

RESULT = {"ok": False, "checks": [], "blender": bpy.app.version_string}
DRAWS = {"main": 0, "preview": 0, "redo": 0}


def check(name, condition, detail=""):
    RESULT["checks"].append({"check": name, "ok": bool(condition), "detail": str(detail)})
    print(f"gui_smoke: {'PASS' if condition else 'FAIL'} {name} {detail}", flush=True)
    if not condition:
        raise AssertionError(f"{name}: {detail}")


def window_area():
    window = bpy.context.window_manager.windows[0]
    areas = [a for a in window.screen.areas if a.type == "VIEW_3D"]
    area = max(areas, key=lambda a: a.width * a.height)
    regions = {r.type: r for r in area.regions}
    return window, area, regions


def override(region_type="WINDOW"):
    window, area, regions = window_area()
    return bpy.context.temp_override(window=window, screen=window.screen, area=area,
                                     region=regions[region_type])


def xdotool(*args):
    subprocess.run(["xdotool", *map(str, args)], check=True, timeout=20)


def x_window():
    out = subprocess.run(["xdotool", "search", "--onlyvisible", "--class", "blender"],
                         capture_output=True, text=True, timeout=20).stdout.split()
    if not out:
        out = subprocess.run(["xdotool", "search", "--name", "Blender"], capture_output=True,
                             text=True, timeout=20).stdout.split()
    return out[-1]


def to_screen(window, x, y):
    """Blender window coordinates (origin bottom left) to X window coordinates (top left)."""
    return int(x), int(window.height - y)


def screenshot(name):
    path = OUT / name
    with override():
        bpy.ops.screen.screenshot(filepath=str(path))
    check(f"screenshot {name}", path.exists() and path.stat().st_size > 10_000, path)


def generated():
    return [o for o in bpy.data.objects if o.type == "LIGHT" and "light_transfer_run" in o.keys()]


def positions():
    return sorted((o.parent.name, tuple(round(x, 4) for x in o.matrix_world.translation))
                  for o in generated())


def wait_for(condition, timeout, what):
    start = time.monotonic()
    while not condition():
        if time.monotonic() - start > timeout:
            check(what, False, f"not within {timeout} s")
        yield 0.2


# Operators are called with undo=True, as a click calls them: Blender then pushes their undo
# steps and registers them for Adjust Last Operation (from a script it does neither).


def steps():
    scene = bpy.context.scene
    settings = scene.light_transfer
    wm = bpy.context.window_manager
    # 1. Sidebar on the Light Transfer tab at its default width; every target in view.
    window, area, regions = window_area()
    area.spaces.active.show_region_ui = True
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj.name in settings.target_collection.all_objects)
    with override():
        bpy.ops.view3d.view_selected()
    yield 0.5
    window, area, regions = window_area()
    ui = regions["UI"]
    wid = x_window()
    # The category tabs run down the sidebar's right edge: click down the strip until the
    # Light Transfer panel has been drawn (tabs before it switch to other categories).
    tab_x = ui.x + ui.width - 12 * bpy.context.preferences.system.ui_scale
    top = ui.y + ui.height
    for step in range(40):
        if DRAWS["main"]:
            break
        x, y = to_screen(window, tab_x, top - 15 - 12 * step)
        xdotool("mousemove", "--window", wid, x, y)
        xdotool("click", "1")
        yield 0.4
    if not DRAWS["main"]:
        with override():
            bpy.ops.screen.screenshot(filepath=str(OUT / "no_panel.png"))
    check("the Light Transfer panel is drawn in the sidebar", DRAWS["main"] > 0, DRAWS)
    check("sidebar at the default width", ui.width <= 300 * bpy.context.preferences.system
          .ui_scale + 30, ui.width)
    RESULT["sidebar_width_px"] = ui.width
    screenshot("panel.png")

    # 2. Transfer Lights through its invoke path (modal, worker thread).
    with override():
        result = bpy.ops.light_transfer.transfer("INVOKE_DEFAULT", True)
    check("invoke starts the modal run", result == {"RUNNING_MODAL"}, result)
    yield from wait_for(lambda: not wm.light_transfer_last.running, 300, "the run finishes")
    yield 0.5
    made = generated()
    targets = {o.name for o in settings.target_collection.all_objects if o.type == "MESH"}
    check("every target is lit", {o.parent.name for o in made} == targets,
          sorted({o.parent.name for o in made}))
    check("Last Run is on the scene", settings.last_run.valid and
          settings.last_run.lights_created == len(made), settings.last_run.lights_created)
    op = wm.operators[-1]
    check("the last operator is Transfer Lights", op.bl_idname == "LIGHT_TRANSFER_OT_transfer",
          op.bl_idname)
    from light_transfer.blender import properties  # noqa: PLC0415

    ran = {n: properties.option_value(op, n) for n in properties.OPTION_NAMES}
    scene_values = {n: properties.option_value(settings, n) for n in properties.OPTION_NAMES}
    check("redo values are the settings it ran with", ran == scene_values,
          {k: (ran[k], scene_values[k]) for k in ran if ran[k] != scene_values[k]})
    check("redo names the example and targets", (op.example, op.targets) ==
          (settings.example.name, settings.target_collection.name), (op.example, op.targets))
    first = positions()
    screenshot("after_run.png")
    # Adjust Last Operation: open the HUD panel by clicking its header; it draws the run's values.
    window, area, regions = window_area()
    hud = regions.get("HUD")
    check("the redo panel is offered", hud is not None and hud.height > 1,
          hud and (hud.width, hud.height))
    x, y = to_screen(window, hud.x + 40, hud.y + hud.height - 10)
    xdotool("mousemove", "--window", wid, x, y)
    xdotool("click", "1")
    yield from wait_for(lambda: DRAWS["redo"] > 0, 10, "the redo panel draws")
    yield 0.5
    screenshot("redo_panel.png")
    xdotool("mousemove", "--window", wid, *to_screen(window, area.x + 300, area.y + 300))

    # 3. The scene's settings change; Repeat Last re-runs the recorded run.
    settings.resolution, settings.method = 24, "mst"
    with override():
        bpy.ops.screen.repeat_last("EXEC_DEFAULT", True)
    yield 0.5
    check("repeat re-runs exactly the recorded run", positions() == first,
          (len(positions()), len(first)))

    # 4. Undo and redo carry Last Run with the lights.
    wm.print_undo_steps()
    with override():
        bpy.ops.ed.undo()  # the repeat
        bpy.ops.ed.undo()  # the settings edits are not undo steps; this is the run
    yield 0.5
    run = bpy.context.scene.light_transfer.last_run
    check("undo removes the lights and Last Run", not generated() and not run.valid,
          (len(generated()), run.valid))
    with override():
        bpy.ops.ed.redo()
    yield 0.5
    run = bpy.context.scene.light_transfer.last_run
    check("redo brings both back", len(generated()) == len(first) and run.valid and
          run.lights_created == len(first), (len(generated()), run.lights_created))

    # 5. Preview.
    with override():
        bpy.ops.light_transfer.clear("EXEC_DEFAULT", True)  # no dialog
    wm.light_transfer_last.preview = True
    check("the preview registers a draw handler", preview.STATE.handle is not None)
    yield from wait_for(lambda: preview.STATE.preview is not None or preview.STATE.error, 300,
                        "the preview is computed")
    check("the preview has no error", not preview.STATE.error, preview.STATE.error)
    check("the preview makes no object", not generated())
    for _ in range(20):
        if DRAWS["preview"]:
            break
        area.tag_redraw()
        yield 0.2
    check("the preview draws its dots", DRAWS["preview"] > 0, DRAWS)
    check("the preview shows as many dots as a run makes",
          len(preview.STATE.preview.positions) == len(first), len(preview.STATE.preview.positions))
    screenshot("preview.png")
    with override():
        bpy.ops.light_transfer.apply_preview("EXEC_DEFAULT", True)
    yield from wait_for(lambda: not wm.light_transfer_last.running and generated(), 300,
                        "Apply makes the lights")
    yield 0.5
    check("Apply makes the previewed lights", positions() == first, len(positions()))
    check("Apply ends the preview", preview.STATE.handle is None and not preview.STATE.enabled)

    # 6. Clear asks first.
    window, area, regions = window_area()
    x, y = to_screen(window, area.x + area.width / 2, area.y + area.height / 2)
    xdotool("mousemove", "--window", wid, x, y)
    with override():
        result = bpy.ops.light_transfer.clear("INVOKE_DEFAULT", True)
    check("Clear opens a dialog", result == {"RUNNING_MODAL"}, result)
    yield 0.8
    check("nothing is removed before the confirmation", len(generated()) == len(first))
    screenshot("clear_dialog.png")
    xdotool("key", "Return")  # XTEST to the window under the pointer (no window manager)
    yield from wait_for(lambda: not generated(), 20, "Return confirms Clear")
    check("Clear removed every transferred light", not generated())
    RESULT["lights"] = len(first)


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    # Every sub-panel open, so that the screenshots show every label at the default width.
    for cls in panels.classes:
        cls.bl_options = set(getattr(cls, "bl_options", set())) - {"DEFAULT_CLOSED"}
    light_transfer.register()
    original_main, original_draw = panels.LIGHTTRANSFER_PT_main.draw, preview._draw

    def counted_main(self, context):
        DRAWS["main"] += 1
        return original_main(self, context)

    def counted_draw():
        if preview.STATE.preview is not None:
            DRAWS["preview"] += 1
        return original_draw()

    original_redo = panels.draw_operator

    def counted_redo(layout, op):
        DRAWS["redo"] += 1
        return original_redo(layout, op)

    panels.LIGHTTRANSFER_PT_main.draw = counted_main
    panels.draw_operator = counted_redo
    preview._draw = counted_draw  # the handler is added after this, with the counting function
    runner = steps()

    def tick():
        try:
            return next(runner)
        except StopIteration:
            RESULT["ok"] = all(c["ok"] for c in RESULT["checks"])
        except Exception as error:  # noqa: BLE001 - reported in result.json
            RESULT["error"] = f"{type(error).__name__}: {error}"
            traceback.print_exc()
        (OUT / "result.json").write_text(json.dumps(RESULT, indent=1))
        print(f"gui_smoke: {'OK' if RESULT['ok'] else 'FAILED'}", flush=True)
        os._exit(0 if RESULT["ok"] else 1)

    bpy.app.timers.register(tick, first_interval=2.0)


main()
