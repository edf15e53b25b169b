"""Reads what the release zips in dist/ carry, without installing them.

    python3 tests/install/check_zips.py dist

Fails unless: there is one extension zip per Blender Python (cp311, cp313) and a legacy zip;
each extension zip has blender_manifest.toml at its root with the fields Blender needs, a
version range true to its wheel's Python, and every listed wheel present; no zip carries
__pycache__, .pyc, tests, build files or a developer module; the compiled module exports only
PyInit__native (``nm -D --defined-only``), has no openvdb::/tbb:: symbol of its own, and every
library it needs is either in the zip (private, found through its RUNPATH) or in the base
manylinux set. Prints the sizes, the wheel tags, and what readelf/nm found.
"""

import io
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import tomllib
import zipfile

# What auditwheel's manylinux policies allow a wheel to take from the system (libz included).
MANYLINUX_BASE = {
    "libc.so.6",
    "libm.so.6",
    "libdl.so.2",
    "librt.so.1",
    "libpthread.so.0",
    "libstdc++.so.6",
    "libgcc_s.so.1",
    "ld-linux-x86-64.so.2",
    "libutil.so.1",
    "libresolv.so.2",
    "libnsl.so.1",
    "libz.so.1",
}
PYTHON_OF_RANGE = {("4.2.0", "5.1.0"): "cp311", ("5.1.0", "5.4.0"): "cp313"}
FORBIDDEN = re.compile(r"(^|/)(__pycache__|tests?|build|CMakeFiles)(/|$)|\.pyc$|CMakeCache|\.o$")


def fail(message):
    print(f"FAIL {message}", file=sys.stderr)
    return 1


def readelf_needed(path):
    text = subprocess.run(
        ["readelf", "-d", path], check=True, capture_output=True, text=True
    ).stdout
    needed = re.findall(r"\(NEEDED\)\s+Shared library: \[(.+?)\]", text)
    runpath = re.findall(r"\((?:RUNPATH|RPATH)\)\s+Library (?:runpath|rpath): \[(.+?)\]", text)
    return needed, runpath


def check_module(path, libs_present, label):
    """nm/readelf checks of one compiled module; returns the number of failures."""
    failures = 0
    defined = subprocess.run(
        ["nm", "-D", "--defined-only", path], check=True, capture_output=True, text=True
    ).stdout.split("\n")
    symbols = sorted({line.split()[-1] for line in defined if line.strip()})
    if symbols != ["PyInit__native"]:
        failures += fail(
            f"{label}: module exports {symbols[:8]} ({len(symbols)}), not only PyInit__native"
        )
    demangled = subprocess.run(
        ["nm", "-DC", "--defined-only", path], check=True, capture_output=True, text=True
    ).stdout
    if "openvdb::" in demangled or "tbb::" in demangled:
        failures += fail(f"{label}: defines openvdb:: or tbb:: symbols")
    needed, runpath = readelf_needed(path)
    outside = [n for n in needed if n not in libs_present and n not in MANYLINUX_BASE]
    if outside:
        failures += fail(f"{label}: needs {outside}, neither in the zip nor in manylinux")
    print(f"{label}: nm -D exports {symbols}; NEEDED {needed}; RUNPATH {runpath}", file=sys.stderr)
    return failures


def check_libs(libs, label):
    failures = 0
    for path in libs:
        needed, _ = readelf_needed(path)
        names = {os.path.basename(p) for p in libs}
        outside = [n for n in needed if n not in names and n not in MANYLINUX_BASE]
        if outside:
            failures += fail(f"{label}: {os.path.basename(path)} needs {outside}")
    print(
        f"{label}: private libraries {sorted(os.path.basename(p) for p in libs)}", file=sys.stderr
    )
    return failures


def check_extension(zip_path, tmp):
    failures = 0
    label = zip_path.name
    with zipfile.ZipFile(zip_path) as zf:
        names = zf.namelist()
        module = re.compile(r"_native.*\.so")
        bad = [n for n in names if FORBIDDEN.search(n) or module.fullmatch(os.path.basename(n))]
        if bad:
            failures += fail(f"{label}: carries {bad[:5]}")
        if "blender_manifest.toml" not in names or "__init__.py" not in names:
            return fail(f"{label}: no blender_manifest.toml / __init__.py at the zip root")
        manifest = tomllib.loads(zf.read("blender_manifest.toml").decode())
        for key in (
            "id",
            "version",
            "name",
            "tagline",
            "maintainer",
            "type",
            "license",
            "blender_version_min",
            "blender_version_max",
            "platforms",
            "wheels",
            "copyright",
            "permissions",
        ):
            if key not in manifest:
                failures += fail(f"{label}: manifest lacks {key}")
        if manifest.get("license") != ["SPDX:GPL-3.0-or-later"]:
            failures += fail(f"{label}: license {manifest.get('license')}")
        generated = manifest.get("build", {}).get("generated", {})
        if generated.get("platforms") != ["linux-x64"]:
            failures += fail(f"{label}: not split for linux-x64 ({generated})")
        span = (manifest.get("blender_version_min"), manifest.get("blender_version_max"))
        tag = PYTHON_OF_RANGE.get(span)
        wheels = manifest.get("wheels", [])
        if not wheels or tag is None:
            return failures + fail(f"{label}: wheels {wheels}, Blender range {span}")
        for wheel in wheels:
            name = wheel.removeprefix("./")
            if name not in names:
                failures += fail(f"{label}: lists {wheel}, absent")
                continue
            if f"-{tag}-{tag}-" not in name or "manylinux" not in name:
                failures += fail(f"{label}: {name} is not a {tag} manylinux wheel for {span}")
            print(
                f"{label}: {os.path.getsize(zip_path) / 1e6:.1f} MB, Blender {span[0]} to "
                f"before {span[1]}, wheel {name}",
                file=sys.stderr,
            )
            with zipfile.ZipFile(io.BytesIO(zf.read(name))) as wf:
                out = pathlib.Path(tmp) / label
                wf.extractall(out)
            modules = list(out.glob("light_transfer_native/_native*.so"))
            libs = [str(p) for p in out.glob("light_transfer_native.libs/*.so*")]
            if len(modules) != 1:
                failures += fail(f"{label}: {name} holds {len(modules)} modules")
                continue
            failures += check_module(str(modules[0]), {os.path.basename(p) for p in libs}, label)
            failures += check_libs(libs, label)
    return failures


def check_legacy(zip_path, tmp):
    failures = 0
    label = zip_path.name
    with zipfile.ZipFile(zip_path) as zf:
        names = zf.namelist()
        bad = [n for n in names if FORBIDDEN.search(n)]
        if bad:
            failures += fail(f"{label}: carries {bad[:5]}")
        if "light_transfer/__init__.py" not in names or any(
            not n.startswith("light_transfer/") for n in names
        ):
            failures += fail(f"{label}: not one light_transfer/ folder")
        if "bl_info" not in zf.read("light_transfer/__init__.py").decode():
            failures += fail(f"{label}: no bl_info")
        zf.extractall(pathlib.Path(tmp) / label)
    root = pathlib.Path(tmp) / label / "light_transfer"
    modules = list(root.glob("_native.cpython-311-*.so"))
    libs = [str(p) for p in root.glob("light_transfer_native.libs/*.so*")]
    if len(modules) != 1:
        return failures + fail(f"{label}: {len(modules)} cp311 modules")
    print(f"{label}: {os.path.getsize(zip_path) / 1e6:.1f} MB", file=sys.stderr)
    failures += check_module(str(modules[0]), {os.path.basename(p) for p in libs}, label)
    return failures + check_libs(libs, label)


def main(dist):
    dist = pathlib.Path(dist)
    zips = sorted(dist.glob("light_transfer-*.zip"))
    extensions = [z for z in zips if "legacy" not in z.name]
    legacy = [z for z in zips if "legacy" in z.name]
    failures = 0
    if len(extensions) != 2 or len(legacy) != 1:
        return fail(
            f"{dist}: expected 2 extension zips and 1 legacy zip, found "
            f"{[z.name for z in zips]} (run ./run.sh package)"
        )
    with tempfile.TemporaryDirectory() as tmp:
        for z in extensions:
            failures += check_extension(z, tmp)
        failures += check_legacy(legacy[0], tmp)
    print(
        f"zips: {'all checks passed' if not failures else f'{failures} failures'}", file=sys.stderr
    )
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "dist"))
