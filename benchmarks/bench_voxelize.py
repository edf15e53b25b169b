"""Shell voxelization: needles and real meshes, this build against a baseline build.

Run from the project root after the build:

    python3 benchmarks/bench_voxelize.py --baseline /work/main/addon [--repeat 3]

Each build's add-on folder (``addon`` here, ``--baseline`` the other) runs the same cases in its
own process: needle triangles 1,000 to 4,000 voxels long (h = 1) in two directions, and CGAL and
Kenney meshes at resolutions 32, 96 and 192.  The table gives each case's voxels, the median
time of both builds, their ratio (baseline / this, above 1 means faster) and whether the two
shells are identical (voxels, closest faces and closest points, compared byte for byte).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]

WORKER = r"""
import hashlib, json, statistics, sys, time
import numpy as np
from light_transfer import meshes, voxels

root, repeat = sys.argv[1], int(sys.argv[2])

def needle(length, d, e):
    d = np.asarray(d, float) / np.linalg.norm(d)
    e = np.asarray(e, float) / np.linalg.norm(e)
    a = np.array([0.3, -0.2, 0.45])
    V = np.array([a, a + length * d, a + length * d + 0.4 * e])
    return V, np.array([[0, 1, 2]], dtype=np.int32), 1.0

cases = {}
for length in (1000, 2000, 4000):
    cases[f"needle {length}, general"] = needle(length, (1, 0.37, 0.21), (0.09, -0.26, 0.03))
    cases[f"needle {length}, in a slab"] = needle(length, (0, 1, 1), (0, 1, -1))
for name in ("cgal/cactus.off", "cgal/camel.off", "cgal/elephant.off",
             "kenney_castle_kit/obj/towerSquareArch.obj",
             "kenney_city_builder/obj/road-straight-lightposts.obj"):
    m = meshes.read_mesh_file(f"{root}/tests/data/{name}")
    for resolution in (32, 96, 192):
        cases[f"{name.split('/')[-1]} at {resolution}"] = (
            m.V, m.F, voxels.voxel_size_for(m.V, resolution))
out = {}
for name, (V, F, h) in cases.items():
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        s = voxels.voxelize_shell(V, F, h, voxel_budget=50_000_000)
        times.append(time.perf_counter() - t)
    digest = hashlib.sha256()
    for a in (s.ijk, s.closest_face, s.closest_point):
        digest.update(np.ascontiguousarray(a).tobytes())
    out[name] = {"time": statistics.median(times), "voxels": int(len(s.ijk)),
                 "digest": digest.hexdigest()}
print(json.dumps(out))
"""


def run(addon: pathlib.Path, repeat: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(addon))
    done = subprocess.run([sys.executable, "-c", WORKER, str(ROOT), str(repeat)], env=env,
                          check=True, capture_output=True, text=True)
    return json.loads(done.stdout)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline", type=pathlib.Path, required=True,
                        help="the baseline build's add-on folder (e.g. /work/main/addon)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per case (median)")
    args = parser.parse_args()
    base = run(args.baseline, args.repeat)
    ours = run(ROOT / "addon", args.repeat)
    print(f"load average {os.getloadavg()[0]:.1f}")
    print("| case | voxels | baseline s | this s | ratio | identical |")
    print("| --- | ---: | ---: | ---: | ---: | --- |")
    for name, o in ours.items():
        b = base[name]
        same = b["digest"] == o["digest"] and b["voxels"] == o["voxels"]
        print(f"| {name} | {o['voxels']:,} | {b['time']:.3f} | {o['time']:.3f} | "
              f"{b['time'] / o['time']:.2f} | {'yes' if same else 'NO'} |")


if __name__ == "__main__":
    main()
