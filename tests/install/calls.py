"""The calls whose results must be identical in Blender (the installed zip) and in plain Python
(the developer build): segmentation, voxelization and a transfer on the sample's meshes.

run(package, data) takes the add-on's package (however it was imported) and the inputs read
from the scene; it returns a dict of arrays.
"""

import importlib

import numpy as np


def meshes(data, prefix):
    out, i = [], 0
    while f"{prefix}{i}_V" in data:
        out.append((np.asarray(data[f"{prefix}{i}_V"]), np.asarray(data[f"{prefix}{i}_F"])))
        i += 1
    return out


def run(package, data):
    name = package.__name__
    segmentation = importlib.import_module(f"{name}.segmentation")
    voxels = importlib.import_module(f"{name}.voxels")
    api = importlib.import_module(f"{name}.api")
    examples, targets = meshes(data, "example"), meshes(data, "target")
    assert examples and targets, "the sample has no example or no target meshes"
    V, F = targets[0]
    seg = segmentation.segment(V, F)
    shell = voxels.voxelize(V, F, resolution=48)
    lights = api.Lights(
        np.asarray(data["light_positions"], float),
        np.asarray(data["light_colors"], float),
        np.asarray(data["light_energies"], float),
        np.asarray(data["light_radii"], float),
    )
    result = api.transfer(
        [api.Mesh(v, f) for v, f in examples],
        lights,
        [api.Mesh(v, f) for v, f in targets],
        api.TransferOptions(seed=0),
    )
    assert len(result.lights) > 0, "the transfer placed no light"
    return {
        "segment_labels": seg.labels,
        "segment_sdf": seg.sdf,
        "segment_parts": np.array(seg.part_count),
        "shell_ijk": np.asarray(shell.ijk),
        "shell_closest_point": np.asarray(shell.closest_point),
        "shell_voxel_size": np.array(shell.voxel_size),
        "transfer_positions": result.lights.positions,
        "transfer_energies": result.lights.energies,
        "transfer_target": result.target,
        "transfer_example_part": result.example_part,
    }
