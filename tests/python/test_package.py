"""The package outside Blender: its version, its command line, and that only the Blender
subpackage (and the headless script's Blender half) touches bpy.  These run in plain Python,
where bpy is absent; the import checks poison bpy rather than rely on its absence, so an
`import bpy` (even one wrapped in try/except) outside `light_transfer.blender` fails them."""

import ast
import pathlib
import subprocess
import sys
import textwrap

import light_transfer

PACKAGE = pathlib.Path(light_transfer.__file__).resolve().parent
BLENDER_MODULES = ("bpy", "mathutils", "bmesh", "gpu", "bpy_extras", "blf")


def test_version_matches_native_and_bl_info(native):
    assert light_transfer.__version__ == native.__version__
    assert tuple(int(x) for x in light_transfer.__version__.split(".")) == light_transfer.bl_info[
        "version"
    ]


def _module_names():
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts[0] == "blender":
            continue
        names.append(".".join(("light_transfer", *parts)).removesuffix(".__init__"))
    return names


def test_no_module_outside_blender_imports_bpy_at_import_time(tmp_path):
    """Every module but light_transfer.blender.* is imported with poisoned Blender modules on
    the path: each records that it was imported, then raises."""
    marker = tmp_path / "imported.txt"
    poison = tmp_path / "poison"
    poison.mkdir()
    for name in BLENDER_MODULES:
        (poison / f"{name}.py").write_text(
            f"open({str(marker)!r}, 'a').write({name!r} + '\\n')\n"
            f"raise ImportError('{name} imported outside Blender')\n")
    modules = [n for n in _module_names() if n != "light_transfer.__main__"]
    assert "light_transfer.api" in modules and "light_transfer.headless" in modules
    script = textwrap.dedent(f"""
        import importlib, sys
        sys.path.insert(0, {str(poison)!r})
        sys.path.insert(1, {str(PACKAGE.parent)!r})
        for name in {modules!r}:
            importlib.import_module(name)
        import light_transfer
        light_transfer.native()  # the core loads without Blender too
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert not marker.exists(), marker.read_text()


def test_bpy_is_imported_only_in_the_blender_package():
    """Statically: an import of a Blender module outside light_transfer/blender/ is allowed
    only inside a function of headless.py (its half that runs in Blender)."""
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        relative = path.relative_to(PACKAGE)
        if relative.parts[0] == "blender":
            continue
        tree = ast.parse(path.read_text(), str(path))
        top_level = set(map(id, tree.body))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module.split(".")[0]]
            else:
                continue
            if any(n in BLENDER_MODULES for n in names):
                if relative.name == "headless.py" and id(node) not in top_level:
                    continue
                found.append(f"{relative}:{node.lineno}")
    assert found == [], found


def test_cli_help_lists_commands():
    out = subprocess.run(
        [sys.executable, "-m", "light_transfer", "--help"], capture_output=True, text=True
    )
    assert out.returncode == 0
    for command in ("segment", "voxelize", "transfer"):
        assert command in out.stdout


def test_cli_unknown_option_exits_2():
    out = subprocess.run(
        [sys.executable, "-m", "light_transfer", "segment", "--no-such-option"],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2
