"""Renders the open scene with Cycles on the CPU, small and fast, to a PNG.

    blender -b SCENE.blend --python-exit-code 1 --python scripts/render_demo.py -- \
        --out out/demo.png [--samples 32] [--width 800] [--height 450]

Denoising is used only where the build has a denoiser (feature-detected, not version-checked).
"""

import argparse
import os
import sys
import time

import bpy


def configure_cycles(scene, samples):
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    if hasattr(cycles, "device"):
        cycles.device = "CPU"
    cycles.samples = samples
    if hasattr(cycles, "use_adaptive_sampling"):
        cycles.use_adaptive_sampling = True
    denoised = False
    if hasattr(cycles, "use_denoising"):
        try:
            cycles.denoiser = "OPENIMAGEDENOISE"
            cycles.use_denoising = True
            denoised = True
        except (TypeError, AttributeError):
            cycles.use_denoising = False
    for name in ("max_bounces", "diffuse_bounces", "glossy_bounces", "transmission_bounces"):
        if hasattr(cycles, name):
            setattr(cycles, name, min(getattr(cycles, name), 4))
    return denoised


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="render_demo.py")
    parser.add_argument("--out", required=True)
    parser.add_argument("--samples", type=int, default=32)
    parser.add_argument("--width", type=int, default=800)
    parser.add_argument("--height", type=int, default=450)
    args = parser.parse_args(argv)
    scene = bpy.context.scene
    denoised = configure_cycles(scene, args.samples)
    scene.render.resolution_x = args.width
    scene.render.resolution_y = args.height
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = os.path.abspath(args.out)
    start = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    print(f"render_demo: wrote {scene.render.filepath} in {time.perf_counter() - start:.1f} s "
          f"({args.samples} samples, denoising {'on' if denoised else 'off: not in this build'})")


main()
