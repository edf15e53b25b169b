"""Installs a release zip into a fresh Blender configuration and runs the add-on from it.

Run inside a Blender host (the bpy module's venv python, or `blender -b --python`), with
BLENDER_USER_CONFIG / _SCRIPTS / _EXTENSIONS pointing at empty folders; the caller
(tests/install/run.sh) hides the libraries a stock Blender machine lacks. Steps:

1. import bpy (first, as Blender does), then install the zip with Blender's own installer
   (extensions: bpy.ops.extensions.package_install_files; legacy: preferences.addon_install) and
   enable it;
2. check that every module of the add-on and its core comes from the fresh user folders;
3. on a sample scene: run the operator (lights appear), then segmentation, voxelization and a
   transfer through the installed package; inputs and outputs go to an .npz that
   tests/install/compare.py recomputes in plain Python with the developer build.

Any failure raises (the host exits non-zero); nothing is skipped.
"""

import bpy  # noqa: I001  (first: the add-on must load into a process that already has Blender)

import argparse
import os
import sys

import numpy as np


def arguments():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:]
    parser = argparse.ArgumentParser()
    parser.add_argument("--zip", required=True)
    parser.add_argument("--kind", choices=("extension", "legacy"), required=True)
    parser.add_argument("--sample", required=True, help="a .blend with Light Transfer settings")
    parser.add_argument("--out", required=True, help=".npz of inputs and results")
    parser.add_argument("--forbid", required=True, help="no module may load from this folder")
    return parser.parse_args(argv)


def install(args):
    """Installs and enables the zip; returns the add-on's module."""
    for var in ("BLENDER_USER_CONFIG", "BLENDER_USER_SCRIPTS", "BLENDER_USER_EXTENSIONS"):
        folder = os.environ.get(var)
        assert folder and os.path.isdir(folder), f"{var} must name a fresh folder"
    if args.kind == "extension":
        result = bpy.ops.extensions.package_install_files(
            filepath=args.zip, repo="user_default", enable_on_install=True
        )
        name = "bl_ext.user_default.light_transfer"
    else:
        result = bpy.ops.preferences.addon_install(filepath=args.zip)
        assert result == {"FINISHED"}, result
        result = bpy.ops.preferences.addon_enable(module="light_transfer")
        name = "light_transfer"
    assert result == {"FINISHED"}, f"install/enable returned {result}"
    assert name in bpy.context.preferences.addons, f"{name} not enabled"
    package = sys.modules[name]
    error = package._native_loader.load_error()
    assert error is None, f"the installed add-on cannot load its core: {error}"
    return package


def check_origins(package, forbid):
    """Every module of the add-on and its core lies in the fresh user folders."""
    user = [
        os.path.realpath(os.environ[v]) for v in ("BLENDER_USER_SCRIPTS", "BLENDER_USER_EXTENSIONS")
    ]
    core = package._native_loader.native()
    loaded = {
        n: m
        for n, m in sys.modules.items()
        if n.startswith(package.__name__) or n.startswith("light_transfer")
    }
    for name, module in list(loaded.items()) + [("core", core)]:
        path = getattr(module, "__file__", None)
        if path is None:
            continue
        real = os.path.realpath(path)
        assert not real.startswith(os.path.realpath(forbid) + os.sep), f"{name} from {real}"
        assert any(real.startswith(u + os.sep) for u in user), f"{name} from {real}"
    print(f"core: {core.__name__} from {core.__file__}", file=sys.stderr)
    return core


def world_mesh(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    mesh.calc_loop_triangles()
    matrix = np.array(evaluated.matrix_world, np.float64)
    co = np.array([v.co[:] for v in mesh.vertices], np.float64).reshape(-1, 3)
    tris = np.array([t.vertices[:] for t in mesh.loop_triangles], np.int32).reshape(-1, 3)
    evaluated.to_mesh_clear()
    return co @ matrix[:3, :3].T + matrix[:3, 3], tris


def run_operator(sample):
    bpy.ops.wm.open_mainfile(filepath=sample)
    before = {o.name for o in bpy.data.objects}
    result = bpy.ops.light_transfer.transfer()
    assert result == {"FINISHED"}, f"light_transfer.transfer returned {result}"
    new_lights = [o for o in bpy.data.objects if o.name not in before and o.type == "LIGHT"]
    assert new_lights, "the operator made no lights"
    print(f"operator: {len(new_lights)} lights on the sample", file=sys.stderr)
    bpy.ops.wm.open_mainfile(filepath=sample)  # the scene as saved, for the API calls


def main():
    args = arguments()
    package = install(args)
    check_origins(package, args.forbid)
    run_operator(args.sample)
    settings = bpy.context.scene.light_transfer
    example = [o for o in settings.example.all_objects if o.type == "MESH"]
    lights = [
        o for o in settings.example.all_objects if o.type == "LIGHT" and o.data.type == "POINT"
    ]
    targets = sorted(
        (o for o in settings.target_collection.all_objects if o.type == "MESH"),
        key=lambda o: o.name,
    )
    data = {}
    for prefix, objects in (
        ("example", sorted(example, key=lambda o: o.name)),
        ("target", targets),
    ):
        for i, obj in enumerate(objects):
            data[f"{prefix}{i}_V"], data[f"{prefix}{i}_F"] = world_mesh(obj)
    data["light_positions"] = np.array([o.matrix_world.translation[:] for o in lights])
    data["light_colors"] = np.array([o.data.color[:] for o in lights])
    data["light_energies"] = np.array([o.data.energy for o in lights])
    data["light_radii"] = np.array([o.data.shadow_soft_size for o in lights])

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import calls  # the same calls compare.py makes in plain Python

    results = calls.run(package, data)
    np.savez(args.out, **data, **{f"result_{k}": v for k, v in results.items()})
    print(
        f"results: {', '.join(f'{k} {np.shape(v)}' for k, v in results.items())}", file=sys.stderr
    )


main()
