"""The Blender layer of Light Transfer: the only subpackage that imports bpy.

register() registers the property groups, the operators, the preview's Apply operator and
(outside background mode) the sidebar panels, in that order;
unregister() removes them in reverse and leaves nothing behind.
"""

import atexit

import bpy

from .._native_loader import load_error

if load_error() is None:
    from . import operators, panels, preview, properties

    _modules = (properties, operators, preview, panels)
    _ui_modules = (panels,)  # UI only: skipped in background mode
else:  # without the compiled core, one panel says why (registered in background mode too)
    from . import unavailable

    _modules, _ui_modules = (unavailable,), ()
_registered = []


def register():
    for module in _modules:
        if bpy.app.background and module in _ui_modules:
            continue
        module.register()
        _registered.append(module)
    if getattr(bpy.app, "module", False):
        # The PyPI bpy module (4.5) hangs at interpreter exit while classes stay registered.
        atexit.register(unregister)


def unregister():
    atexit.unregister(unregister)
    while _registered:
        _registered.pop().unregister()
