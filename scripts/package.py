"""Builds the release zips into dist/ (called by ``./run.sh package``).

For each Blender Python (cp311: Blender 4.2-5.0, cp313: 5.1-5.3):

1. the compiled core as a wheel (pyproject.toml, scikit-build-core), against the static OpenVDB
   of scripts/build_openvdb.sh;
2. ``auditwheel repair``: the shared libraries a base manylinux system lacks (TBB, zlib...) are
   copied into the wheel under private names;
3. an extension folder (the add-on's sources, a manifest true to that Python, the wheel in
   ``wheels/``), zipped by Blender's own extension CLI (``blender_ext.py build --split-platforms``,
   shipped inside the bpy package) and checked by its ``validate``.

Then a legacy zip (a ``light_transfer/`` folder with bl_info) for Blender 3.4-4.1 on Python 3.11,
carrying the repaired cp311 module and its libraries next to the sources.
"""

from __future__ import annotations

import argparse
import dataclasses
import fnmatch
import glob
import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
import zipfile

import tomli_w

ROOT = pathlib.Path(__file__).resolve().parent.parent
ADDON = ROOT / "addon" / "light_transfer"
WORK = ROOT / "build" / "package"


@dataclasses.dataclass(frozen=True)
class Target:
    tag: str  # cp311
    blender_min: str  # first Blender version embedding that Python
    blender_max: str  # first Blender version *not* supported (the manifest's max is exclusive)
    label: str  # in the zip's name


TARGETS = {
    "3.11": Target("cp311", "4.2.0", "5.1.0", "blender4.2-5.0"),
    "3.13": Target("cp313", "5.1.0", "5.4.0", "blender5.1-5.3"),
}
LEGACY_LABEL = "legacy-blender3.4-4.1"

# Never shipped, whatever the manifest's own exclude list says.
ALWAYS_EXCLUDED = ("__pycache__", "*.pyc", "_native*.so", ".*", "*.blend1")


def run(cmd, **kwargs):
    print("+", " ".join(map(str, cmd)), file=sys.stderr, flush=True)
    return subprocess.run([str(c) for c in cmd], check=True, **kwargs)


def build_wheel(python: str, openvdb_root: pathlib.Path, out: pathlib.Path) -> pathlib.Path:
    """The raw (unrepaired) wheel of the core for the given interpreter."""
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.whl"):
        old.unlink()
    cmd = [
        python,
        "-m",
        "pip",
        "wheel",
        "--no-deps",
        "--no-build-isolation",
        "-w",
        out,
        "-C",
        f"cmake.define.OpenVDB_ROOT={openvdb_root}",
    ]
    if shutil.which("ccache"):
        cmd += ["-C", "cmake.define.CMAKE_CXX_COMPILER_LAUNCHER=ccache"]
    # The generator and compiler name of ./run.sh build, so that ccache hits its objects.
    env = {"CMAKE_BUILD_PARALLEL_LEVEL": "2", "CMAKE_GENERATOR": "Unix Makefiles", "CXX": "c++"}
    run(cmd + [ROOT], env={**env, **os.environ})
    (wheel,) = out.glob("*.whl")
    return wheel


def repair_wheel(wheel: pathlib.Path, out: pathlib.Path) -> pathlib.Path:
    """auditwheel repair: grafts non-manylinux libraries in, tags the lowest policy reached."""
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.whl"):
        old.unlink()
    run([sys.executable, "-m", "auditwheel", "repair", "-w", out, wheel])
    (repaired,) = out.glob("*.whl")
    privatise_embree(repaired)
    return repaired


# Embree's C API has the same unversioned names in Embree 3 (ours) and Embree 4 (official
# Blender 4.2+ links libembree4 into its executable): the dynamic linker searches the global
# scope first, so our module's rtc* calls would reach Blender's Embree 4 and return wrong SDF
# values (measured: LD_PRELOAD of bpy's libembree4 gave errors up to 1.2 on the cactus). The
# grafted copy's rtc* symbols, and the module's references to them, get a private prefix.
EMBREE_PREFIX = "light_transfer_"


def privatise_embree(wheel: pathlib.Path) -> None:
    """Renames the rtc* dynamic symbols of the grafted Embree and of the module (patchelf
    --rename-dynamic-symbols), then repacks the wheel with a fresh RECORD."""
    with tempfile.TemporaryDirectory() as tmp:
        run([sys.executable, "-m", "wheel", "unpack", "-d", tmp, wheel])
        (root,) = pathlib.Path(tmp).iterdir()
        embree = sorted(root.glob("light_transfer_native.libs/libembree3*.so*"))
        if not embree:
            return
        text = subprocess.run(["nm", "-D", "--defined-only", embree[0]], check=True,
                              capture_output=True, text=True).stdout
        names = sorted({line.split()[-1] for line in text.splitlines()
                        if line.split() and line.split()[-1].startswith("rtc")})
        mapping = pathlib.Path(tmp) / "embree_symbols.map"
        mapping.write_text("".join(f"{n} {EMBREE_PREFIX}{n}\n" for n in names))
        for lib in embree + sorted(root.glob("light_transfer_native/_native*.so")):
            run(["patchelf", "--rename-dynamic-symbols", mapping, lib])
        wheel.unlink()
        run([sys.executable, "-m", "wheel", "pack", "-d", wheel.parent, root])


def exclude_patterns() -> list[str]:
    with open(ADDON / "blender_manifest.toml", "rb") as fh:
        manifest = tomllib.load(fh)
    return list(manifest.get("build", {}).get("paths_exclude_pattern", [])) + list(ALWAYS_EXCLUDED)


def excluded(rel: pathlib.PurePosixPath, patterns) -> bool:
    for pattern in patterns:
        directory = pattern.endswith("/")
        pattern = pattern.rstrip("/").lstrip("/")
        parts = rel.parts[:-1] if directory else rel.parts
        if any(fnmatch.fnmatch(part, pattern) for part in parts) or fnmatch.fnmatch(
            str(rel), pattern
        ):
            return True
    return False


def copy_sources(dest: pathlib.Path) -> None:
    """The add-on's Python sources, without build output, caches or the developer's module."""
    patterns = exclude_patterns()
    for path in sorted(ADDON.rglob("*")):
        rel = pathlib.PurePosixPath(path.relative_to(ADDON).as_posix())
        if path.is_dir() or excluded(rel, patterns) or rel.name == "blender_manifest.toml":
            continue
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, target)


def write_manifest(dest: pathlib.Path, target: Target, wheel: pathlib.Path) -> None:
    with open(ADDON / "blender_manifest.toml", "rb") as fh:
        manifest = tomllib.load(fh)
    manifest["blender_version_min"] = target.blender_min
    manifest["blender_version_max"] = target.blender_max
    manifest["wheels"] = [f"./wheels/{wheel.name}"]
    with open(dest / "blender_manifest.toml", "wb") as fh:
        tomli_w.dump(manifest, fh)


def blender_ext(bpy_python: str) -> list[str]:
    """Blender's extension CLI as shipped inside the bpy package of that interpreter."""
    out = subprocess.run(
        [
            bpy_python,
            "-c",
            "import importlib.util as u; print(u.find_spec('bpy').submodule_search_locations[0])",
        ],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    found = sorted(
        glob.glob(
            os.path.join(out, "*", "scripts", "addons_core", "bl_pkg", "cli", "blender_ext.py")
        )
    )
    if not found:
        sys.exit(f"package: no blender_ext.py inside the bpy package at {out}")
    return [bpy_python, found[-1]]


def build_extension(
    target: Target, wheel: pathlib.Path, cli: list[str], dist: pathlib.Path
) -> pathlib.Path:
    stage = WORK / f"extension-{target.tag}"
    shutil.rmtree(stage, ignore_errors=True)
    copy_sources(stage)
    (stage / "wheels").mkdir()
    shutil.copy2(wheel, stage / "wheels" / wheel.name)
    write_manifest(stage, target, wheel)
    version = tomllib.loads((stage / "blender_manifest.toml").read_text())["version"]
    out = dist / f"light_transfer-{version}-{target.label}.zip"
    run(cli + ["build", "--source-dir", stage, "--output-filepath", out, "--split-platforms"])
    (built,) = dist.glob(f"light_transfer-{version}-{target.label}-*.zip")
    run(cli + ["validate", built])
    return built


def build_legacy(wheel: pathlib.Path, dist: pathlib.Path) -> pathlib.Path:
    """light_transfer/ with the repaired cp311 module next to the sources (bl_info install)."""
    stage = WORK / "legacy"
    shutil.rmtree(stage, ignore_errors=True)
    package = stage / "light_transfer"
    copy_sources(package)
    libs = []
    with zipfile.ZipFile(wheel) as zf:
        for name in zf.namelist():
            if re.fullmatch(r"light_transfer_native/_native\..*\.so", name):
                module = package / pathlib.PurePosixPath(name).name
                module.write_bytes(zf.read(name))
            elif name.startswith("light_transfer_native.libs/") and not name.endswith("/"):
                lib = package / "light_transfer_native.libs" / pathlib.PurePosixPath(name).name
                lib.parent.mkdir(exist_ok=True)
                lib.write_bytes(zf.read(name))
                libs.append(lib)
    # auditwheel points the module at $ORIGIN/../light_transfer_native.libs; here they sit beside.
    run(["patchelf", "--set-rpath", "$ORIGIN/light_transfer_native.libs", module])
    version = tomllib.loads((ADDON / "blender_manifest.toml").read_text())["version"]
    out = dist / f"light_transfer-{version}-{LEGACY_LABEL}-linux_x64.zip"
    out.unlink(missing_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as zf:
        for path in sorted(stage.rglob("*")):
            if path.is_file():
                zf.write(path, path.relative_to(stage).as_posix())
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--python",
        action="append",
        required=True,
        metavar="X.Y=EXE:BPY_EXE",
        help="an interpreter to build the wheel with, and a bpy venv's python",
    )
    parser.add_argument("--openvdb-root", required=True, type=pathlib.Path)
    parser.add_argument("--dist", type=pathlib.Path, default=ROOT / "dist")
    args = parser.parse_args()
    args.dist.mkdir(exist_ok=True)
    for old in args.dist.glob("light_transfer-*.zip"):
        old.unlink()
    built = {}
    for spec in args.python:
        version, exes = spec.split("=", 1)
        python, bpy_python = exes.split(":", 1)
        target = TARGETS[version]
        raw = build_wheel(python, args.openvdb_root, WORK / f"wheel-{target.tag}")
        repaired = repair_wheel(raw, WORK / f"repaired-{target.tag}")
        built[target.tag] = {
            "wheel": repaired.name,
            "zip": str(build_extension(target, repaired, blender_ext(bpy_python), args.dist)),
        }
        if target.tag == "cp311":
            built["legacy"] = {"zip": str(build_legacy(repaired, args.dist))}
    (args.dist / "packages.json").write_text(json.dumps(built, indent=2) + "\n")
    for item in built.values():
        size = os.path.getsize(item["zip"])
        print(f"{item['zip']}: {size / 1e6:.1f} MB", file=sys.stderr)


if __name__ == "__main__":
    main()
