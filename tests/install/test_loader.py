"""The loader's one-sentence reasons, on real failing imports (plain Python, no Blender).

Each case builds a throwaway package holding only _native_loader.py and what the case needs: a
module built for another Python, a real compiled module whose library is missing, nothing.
"""

import importlib
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
LOADER = ROOT / "addon" / "light_transfer" / "_native_loader.py"


def load(tmp_path, name, files=()):
    package = tmp_path / name
    package.mkdir()
    (package / "__init__.py").write_text("")
    shutil.copy(LOADER, package / "_native_loader.py")
    for filename, source in files:
        shutil.copy(source, package / filename) if source else (package / filename).write_bytes(b"")
    sys.path.insert(0, str(tmp_path))
    try:
        return importlib.import_module(f"{name}._native_loader")
    finally:
        sys.path.remove(str(tmp_path))


def test_no_module_says_not_installed_and_names_the_module(tmp_path):
    loader = load(tmp_path, "lt_none")
    reason = loader.load_error()
    assert "not installed" in reason and "Python 3." in reason, reason
    with pytest.raises(ImportError) as info:
        loader.native()
    assert info.value.name == "lt_none._native"
    assert "\n" not in reason and ". " not in reason


def test_module_for_another_python_says_wrong_python(tmp_path):
    other = "cpython-313" if sys.version_info[:2] != (3, 13) else "cpython-311"
    loader = load(tmp_path, "lt_other", [(f"_native.{other}-x86_64-linux-gnu.so", None)])
    reason = loader.load_error()
    want = f"{other[8]}.{other[9:]}"
    assert f"built for Python {want} but this Blender runs Python" in reason, reason


def test_missing_shared_library_is_named(tmp_path):
    # A real extension module that needs a library which does not exist.
    c = tmp_path / "m.c"
    c.write_text(
        "#include <Python.h>\nvoid lt_missing_symbol(void);\n"
        "PyMODINIT_FUNC PyInit__native(void) { lt_missing_symbol(); return 0; }\n"
    )
    lib = tmp_path / "liblt_missing_dependency.so"
    subprocess.run(
        ["cc", "-shared", "-fPIC", "-o", lib, "-x", "c", "-"],
        input=b"void lt_missing_symbol(void){}",
        check=True,
    )
    import sysconfig

    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    module = tmp_path / f"_native{suffix}"
    subprocess.run(
        [
            "cc",
            "-shared",
            "-fPIC",
            f"-I{sysconfig.get_paths()['include']}",
            "-o",
            module,
            c,
            f"-L{tmp_path}",
            "-llt_missing_dependency",
        ],
        check=True,
    )
    lib.unlink()
    loader = load(tmp_path, "lt_lib", [(module.name, module)])
    reason = loader.load_error()
    assert "needs the system library liblt_missing_dependency.so" in reason, reason
