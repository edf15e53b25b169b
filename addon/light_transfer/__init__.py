"""Light Transfer: light one model, and every similar model in the scene is lit the same way.

``import light_transfer`` works without Blender: the Blender add-on lives in the ``blender``
subpackage, which only ``register()`` imports. It also works without the compiled core: the API
loads on first use (raising an ImportError that says why the core is missing), and in Blender
the add-on still registers and its panel shows that reason.
"""

bl_info = {
    "name": "Light Transfer",
    "author": "Light Transfer developers",
    "version": (0, 1, 0),
    # Legacy (pre-extension) installs: the core is built for Python 3.11, which Debian's and
    # Ubuntu's Blender 3.4+ and official Blender 4.1 embed (official 3.x and 4.0 embed 3.10;
    # the panel then says "wrong Python"). Blender 4.2+ should install the extension zips.
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > Light Transfer",
    "description": "Light every similar model the way you lit one example "
    "(this zip: Blender with Python 3.11 on Linux x86-64)",
    "category": "Lighting",
}

from ._native_loader import load_error, native  # noqa: E402

_API_NAMES = ("Cancelled", "Lights", "Mesh", "TransferOptions", "TransferResult", "transfer")


def __getattr__(name):
    """The core's API, imported on first use so that the add-on registers without the core."""
    if name in _API_NAMES:
        from . import api

        return getattr(api, name)
    if name == "__version__":
        return native().__version__
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "Cancelled",
    "Lights",
    "Mesh",
    "TransferOptions",
    "TransferResult",
    "__version__",
    "load_error",
    "native",
    "register",
    "transfer",
    "unregister",
]


def register():
    # Without the core, blender.register() shows a panel saying why instead of the tools.
    from . import blender

    blender.register()


def unregister():
    from . import blender

    blender.unregister()
