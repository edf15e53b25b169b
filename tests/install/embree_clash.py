"""The wheel's SDF rays are right when another Embree is already in the process's global scope,
as in an official Blender 4.2+ executable, which links libembree4 (run with that library in
LD_PRELOAD; the bpy wheels carry it).  Without the private symbol prefix that
scripts/package.py gives the grafted Embree 3, the module's rtc* calls reach Embree 4 and the
SDF comes out wrong.

    LD_PRELOAD=.../bpy/lib/libembree4.so.4 python3 tests/install/embree_clash.py ZIP MESH
"""

import os
import pathlib
import sys
import tempfile
import zipfile

import numpy as np


def main(extension_zip, mesh_path):
    preloaded = os.environ.get("LD_PRELOAD", "")
    assert "libembree4" in preloaded, f"run with libembree4 in LD_PRELOAD (got {preloaded!r})"
    with tempfile.TemporaryDirectory() as tmp:
        with zipfile.ZipFile(extension_zip) as outer:
            (name,) = [n for n in outer.namelist() if n.startswith("wheels/")]
            outer.extract(name, tmp)
        with zipfile.ZipFile(pathlib.Path(tmp) / name) as wheel:
            wheel.extractall(tmp)
        sys.path.insert(0, tmp)
        from light_transfer_native import _native as native  # noqa: PLC0415

        maps = pathlib.Path("/proc/self/maps").read_text()
        assert "libembree4" in maps and "libembree3" in maps, "both Embrees must be loaded"
        V, F = native.read_mesh_file(str(mesh_path))[:2]  # CGAL reader of the module
        ours = np.asarray(native.sdf_ray_values(V, F))
        cgal = np.asarray(native.cgal_sdf_values(V, F))
        error = float(np.max(np.abs(ours - cgal)))
        print(f"SDF rays with Embree 4 in the global scope: max |ours - CGAL| = {error:.3g}")
        assert error < 1e-6 * float(np.max(np.abs(cgal))), error


if __name__ == "__main__":
    main(*sys.argv[1:])
