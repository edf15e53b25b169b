"""Imports the compiled core once, and says in one sentence why when it cannot.

The core is looked for in two places, in this order:

1. ``light_transfer_native._native``: the wheel that the release zips carry (Blender installs an
   extension's wheels into its own site-packages);
2. ``<this package>._native``: the module a developer build (``./run.sh build``) or the legacy
   zip puts next to these sources.
"""

import functools
import glob
import importlib
import importlib.util
import os
import platform
import re
import sys

WHEEL_MODULE = "light_transfer_native._native"
SUPPORTED_PLATFORM = ("linux", "x86_64")


def _in_tree_module():
    return f"{__package__}._native"


def _candidate_dirs():
    """Folders that may hold a ``_native*.so``, whether or not it suits this interpreter."""
    dirs = [os.path.dirname(os.path.abspath(__file__))]
    try:
        spec = importlib.util.find_spec("light_transfer_native")
    except (ImportError, ValueError):
        spec = None
    if spec is not None and spec.submodule_search_locations:
        dirs.extend(spec.submodule_search_locations)
    return dirs


def _python_of(filename):
    """'3.11' for ``_native.cpython-311-x86_64-linux-gnu.so``, None when the name has no tag."""
    match = re.search(r"\.cpython-(\d)(\d+)", os.path.basename(filename))
    return f"{match.group(1)}.{match.group(2)}" if match else None


def _reason(errors):
    """One sentence that says why no candidate loaded; errors are (module, ImportError) pairs."""
    running = f"{sys.version_info.major}.{sys.version_info.minor}"
    system, machine = sys.platform, platform.machine().lower()
    if not system.startswith(SUPPORTED_PLATFORM[0]) or machine not in ("x86_64", "amd64"):
        return (
            f"the compiled core is built for Linux x86-64 only and this Blender runs on "
            f"{platform.system()} {platform.machine()}, so the add-on cannot run here"
        )
    for module, error in errors:
        text = str(error)
        missing = re.search(r"(lib[^\s:]+\.so[^\s:]*): cannot open shared object file", text)
        if missing:
            return (
                f"the compiled core needs the system library {missing.group(1)}, which is not "
                f"installed (install the release zip, which carries its libraries)"
            )
        if not isinstance(error, ModuleNotFoundError):
            return f"the compiled core ({module}) does not load: {text}"
    built = sorted(
        {
            _python_of(path)
            for d in _candidate_dirs()
            for path in glob.glob(os.path.join(d, "_native*.so"))
            if _python_of(path) not in (None, running)
        }
    )
    if built:
        return (
            f"the compiled core is built for Python {', '.join(built)} but this Blender runs "
            f"Python {running}: install the zip made for this Blender version"
        )
    return (
        f"the compiled core is not installed for Python {running} (no _native module): install "
        f"a release zip, or build it with `./run.sh build` from the project root"
    )


@functools.cache
def _load():
    """(module, None) when the core loads, else (None, ImportError naming the reason)."""
    errors = []
    for module in (WHEEL_MODULE, _in_tree_module()):
        try:
            return importlib.import_module(module), None
        except ImportError as error:
            errors.append((module, error))
    error = ImportError(f"light_transfer: {_reason(errors)}.", name=_in_tree_module())
    error.__cause__ = next((e for _, e in errors if not isinstance(e, ModuleNotFoundError)),
                           errors[-1][1])
    return None, error


def load_error():
    """None when the compiled core loads, else one sentence (no traceback) saying why not."""
    error = _load()[1]
    return None if error is None else str(error).removeprefix("light_transfer: ")


def native():
    """The compiled core module; raises ImportError (with ``name`` set) saying why it is absent."""
    module, error = _load()
    if error is not None:
        raise error
    return module
