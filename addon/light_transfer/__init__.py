"""Light Transfer: light one model, and every similar model in the scene is lit the same way.

``import light_transfer`` works without Blender: the Blender add-on lives in the ``blender``
subpackage, which only ``register()`` imports.
"""

bl_info = {
    "name": "Light Transfer",
    "author": "Light Transfer developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > Light Transfer",
    "description": "Light every similar model the way you lit one example",
    "category": "Lighting",
}

from ._native_loader import native  # noqa: E402
from .api import Cancelled, Lights, Mesh, TransferOptions, TransferResult, transfer  # noqa: E402

__version__ = native().__version__

__all__ = [
    "Cancelled",
    "Lights",
    "Mesh",
    "TransferOptions",
    "TransferResult",
    "__version__",
    "native",
    "register",
    "transfer",
    "unregister",
]


def register():
    from . import blender

    blender.register()


def unregister():
    from . import blender

    blender.unregister()
