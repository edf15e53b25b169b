"""The operator, the Python API and the command line give the same lights for the same inputs;
a moved, rotated, scaled linked duplicate (with a modifier) gets correspondingly moved lights."""

import json
import math
import os
import pathlib
import subprocess
import sys

import bpy
import numpy as np
import pytest
from helpers import (
    bbox_longest_side,
    example_lights,
    example_parts,
    generated_lights,
    world_mesh,
)
from light_transfer import api
from mathutils import Matrix

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _python():
    """A Python interpreter for the command line (Blender's sys.executable may be Blender)."""
    exe = pathlib.Path(sys.executable)
    return str(exe) if "python" in exe.name else "python3"


def _write_obj(path, vertices, faces):
    with open(path, "w") as f:
        for v in vertices:
            f.write("v {!r} {!r} {!r}\n".format(*map(float, v)))
        for t in faces:
            f.write("f {} {} {}\n".format(*(int(i) + 1 for i in t)))


def _api_inputs(scene):
    settings = scene.light_transfer
    parts = sorted(example_parts(settings.example), key=lambda o: o.name)
    lights = sorted(example_lights(settings.example), key=lambda o: o.name)
    targets = sorted((o for o in settings.target_collection.all_objects if o.type == "MESH"),
                     key=lambda o: o.name)
    meshes = [api.Mesh(*world_mesh(o), o.name) for o in parts]
    target_meshes = [api.Mesh(*world_mesh(o), o.name) for o in targets]
    light_data = api.Lights(
        np.array([tuple(o.matrix_world.translation) for o in lights]),
        np.array([tuple(o.data.color) for o in lights]),
        np.array([o.data.energy for o in lights]),
        np.array([o.data.shadow_soft_size for o in lights]),
    )
    return meshes, light_data, target_meshes, targets


def _sorted_rows(target, positions):
    rows = np.column_stack([np.asarray(target, float), np.asarray(positions, float)])
    return rows[np.lexsort(rows.T[::-1])]


def _pairing_error(a, b):
    """Largest distance between the lights of two runs when each light of `a` is paired with the
    nearest light of `b` on the same target; infinity unless that pairing is one-to-one.  (A sort
    by coordinates would misalign symmetric lights whose x differs only by float noise.)"""
    assert a.shape == b.shape
    same_target = a[:, :1] == b[:, :1].T
    d = np.linalg.norm(a[:, None, 1:] - b[None, :, 1:], axis=2)
    d[~same_target] = np.inf
    nearest = d.argmin(axis=1)
    if len(set(nearest.tolist())) != len(a):
        return np.inf
    return float(d[np.arange(len(a)), nearest].max())


def test_operator_api_and_command_line_agree(open_sample, tmp_path):
    scene = open_sample("lampposts")
    settings = scene.light_transfer
    meshes, lights, target_meshes, targets = _api_inputs(scene)
    options = api.TransferOptions(method=settings.method, segment_targets=settings.segment_targets,
                                  resolution=settings.resolution, seed=settings.seed)
    result = api.transfer(meshes, lights, target_meshes, options)
    from_api = _sorted_rows(result.target, result.lights.positions)
    assert len(from_api) > 0

    # Command line on the same meshes written as OBJ files.
    argv = [_python(), "-m", "light_transfer", "transfer"]
    for k, mesh in enumerate(meshes):
        path = tmp_path / f"part{k}.obj"
        _write_obj(path, mesh.vertices, mesh.faces)
        argv += ["--example", str(path)]
    for k, mesh in enumerate(target_meshes):
        path = tmp_path / f"target{k}.obj"
        _write_obj(path, mesh.vertices, mesh.faces)
        argv += ["--target", str(path)]
    (tmp_path / "lights.json").write_text(json.dumps({"lights": [
        {"position": list(map(float, lights.positions[k])),
         "color": list(map(float, lights.colors[k])),
         "energy": float(lights.energies[k]), "radius": float(lights.radii[k])}
        for k in range(len(lights))]}))
    argv += ["--lights", str(tmp_path / "lights.json"), "--method", settings.method,
             "--resolution", str(settings.resolution), "--seed", str(settings.seed),
             "--out", str(tmp_path / "out.json")]
    if not settings.segment_targets:
        argv.append("--no-segment-targets")
    path = [str(ROOT / "addon"), os.environ.get("PYTHONPATH", "")]  # bpy 5.3: the cp313 core
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(path))
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    out = json.loads((tmp_path / "out.json").read_text())["lights"]
    from_cli = _sorted_rows([d["target"] for d in out], [d["position"] for d in out])
    assert _pairing_error(from_cli, from_api) <= 1e-6  # JSON and OBJ round-trips: float noise

    # The operator (its own reading of the same scene).
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    index = {t.name: i for i, t in enumerate(targets)}
    made = generated_lights()
    from_op = _sorted_rows([index[o.parent.name] for o in made],
                           [tuple(o.matrix_world.translation) for o in made])
    assert _pairing_error(from_op, from_api) <= 1e-4  # Blender stores locations as float32


@pytest.mark.parametrize("degrees", [90, 35])
def test_transformed_linked_duplicate_with_modifier_gets_moved_lights(open_sample, degrees):
    """A linked duplicate of the example, rotated and moved, with a modifier that does not change
    its shape, is lit like the example moved the same way: at 90 degrees the voxel grid maps onto
    itself, at 35 degrees the core re-measures the MST on another grid (issue 3's rigid-motion
    bar: at least 95 % within 1.5 voxels, at most 5 % extra)."""
    scene = open_sample("bridge")
    settings = scene.light_transfer
    (part,) = example_parts(settings.example)
    duplicate = bpy.data.objects.new("Moved Bridge", part.data)  # linked: shares the mesh
    scene.collection.objects.link(duplicate)
    motion = Matrix.Translation((20.0, -40.0, 3.0)) @ Matrix.Rotation(math.radians(degrees), 4, "Z")
    duplicate.matrix_world = motion @ part.matrix_world
    duplicate.modifiers.new("Triangulate", "TRIANGULATE")
    bpy.context.view_layer.update()
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == duplicate)
    assert bpy.ops.light_transfer.transfer(use_selected=True) == {"FINISHED"}
    made = [o for o in generated_lights() if o.parent == duplicate]
    expected = np.array([tuple(motion @ o.matrix_world.translation)
                         for o in example_lights(settings.example)])
    got = np.array([tuple(o.matrix_world.translation) for o in made])
    voxel = bbox_longest_side(duplicate) / settings.resolution
    nearest = np.linalg.norm(expected[:, None, :] - got[None, :, :], axis=2).min(axis=1)
    found = (nearest <= 1.5 * voxel).mean()
    print(f"\n{degrees} degrees: {found:.1%} found, {len(got)} lights for {len(expected)}")
    assert found >= 0.95, f"{found:.0%} of the moved example lights were reproduced"
    assert 0.95 * len(expected) <= len(got) <= 1.05 * len(expected)
