"""Registered instead of the tools when the compiled core cannot load: one panel saying why.

Imports nothing that needs the core (panels.py does, through scene_io and api).
"""

import textwrap

import bpy

from .._native_loader import load_error


class LIGHTTRANSFER_PT_unavailable(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Light Transfer"
    bl_label = "Light Transfer"

    def draw(self, context):
        layout = self.layout
        layout.label(text="Light Transfer cannot run here:", icon="ERROR")
        col = layout.column(align=True)
        for line in textwrap.wrap(load_error() or "", 40):
            col.label(text=line)


classes = (LIGHTTRANSFER_PT_unavailable,)

register, unregister = bpy.utils.register_classes_factory(classes)
