"""Renders a scene with Cycles on the CPU, denoised with OpenImageDenoise, to a PNG.

    python scripts/render_demo.py --scene out/demo.blend --out out/demo.png      # a PyPI bpy venv
    blender -b SCENE.blend --python-exit-code 1 --python scripts/render_demo.py -- --out OUT.png

Options: --samples 16 --width 800 --height 450; --before hides the lights that Light Transfer
made (objects tagged `light_transfer_run`), so the same file gives the before/after pair.
Point lights are made visible to the camera (small glowing spheres of their radius), so the
picture shows where each light is, not only what it lights.
The PyPI `bpy` builds carry OpenImageDenoise; Debian's Blender has none: there the script stops
with the reason unless --no-denoise accepts a noisy render.
"""

import argparse
import os
import sys
import time

import bpy

RUN_KEY = "light_transfer_run"


def has_oidn():
    try:
        import _cycles

        return bool(getattr(_cycles, "with_openimagedenoise", False))
    except ImportError:
        return False


def configure_cycles(scene, samples, denoise):
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.samples = samples
    cycles.use_adaptive_sampling = True
    cycles.use_denoising = denoise
    if denoise:
        cycles.denoiser = "OPENIMAGEDENOISE"
    for name in ("max_bounces", "diffuse_bounces", "glossy_bounces", "transmission_bounces"):
        if hasattr(cycles, name):
            setattr(cycles, name, min(getattr(cycles, name), 3))
    if hasattr(cycles, "light_sampling_threshold"):
        cycles.light_sampling_threshold = 0.01
    if hasattr(cycles, "use_light_tree"):
        cycles.use_light_tree = True  # many point lights: sample the ones that matter


def main(argv):
    parser = argparse.ArgumentParser(prog="render_demo.py")
    parser.add_argument("--scene", help="the .blend to open (default: the file Blender opened)")
    parser.add_argument("--out", required=True)
    parser.add_argument("--samples", type=int, default=16)
    parser.add_argument("--width", type=int, default=800)
    parser.add_argument("--height", type=int, default=450)
    parser.add_argument("--before", action="store_true",
                        help="hide the transferred lights (the 'before' picture)")
    parser.add_argument("--no-denoise", dest="denoise", action="store_false",
                        help="render without a denoiser (for builds without OpenImageDenoise)")
    args = parser.parse_args(argv)
    if args.scene:
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.scene))
    if args.denoise and not has_oidn():
        raise SystemExit(f"render_demo.py: Blender {bpy.app.version_string} here has no "
                         "OpenImageDenoise; use a PyPI bpy venv or pass --no-denoise")
    scene = bpy.context.scene
    configure_cycles(scene, args.samples, args.denoise)
    hidden = 0
    for obj in scene.objects:
        if obj.type == "LIGHT" and obj.data.type == "POINT":
            obj.visible_camera = True  # the bulbs show where the lights are
        if obj.type == "LIGHT" and RUN_KEY in obj.keys():
            obj.hide_render = args.before
            hidden += args.before
    scene.render.resolution_x = args.width
    scene.render.resolution_y = args.height
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = os.path.abspath(args.out)
    start = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    lights = sum(1 for o in scene.objects if o.type == "LIGHT" and not o.hide_render)
    print(f"render_demo: wrote {scene.render.filepath} in {time.perf_counter() - start:.1f} s "
          f"(Blender {bpy.app.version_string}, {args.width}x{args.height}, {args.samples} "
          f"samples, {lights} lights, {hidden} transferred lights hidden, denoising "
          f"{'OpenImageDenoise' if args.denoise else 'off'})")


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:])
