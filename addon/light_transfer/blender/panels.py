"""The "Light Transfer" tab of the 3D View sidebar."""

import bpy

from . import scene_io


class _Sidebar:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Light Transfer"


class LIGHTTRANSFER_PT_main(_Sidebar, bpy.types.Panel):
    bl_label = "Light Transfer"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        settings = context.scene.light_transfer
        layout.prop(settings, "example")
        layout.prop(settings, "target_source")
        if settings.target_source == "COLLECTION":
            layout.prop(settings, "target_collection")
        layout.prop(settings, "method")
        last = context.window_manager.light_transfer_last
        col = layout.column(align=True)
        col.scale_y = 1.4
        if last.running:
            col.label(text=f"{last.stage} {100 * last.progress:.0f}% (Esc cancels)", icon="TIME")
        else:
            col.operator("light_transfer.transfer", icon="LIGHT_POINT")
        layout.operator("light_transfer.clear", icon="TRASH")


class LIGHTTRANSFER_PT_parts(_Sidebar, bpy.types.Panel):
    bl_label = "Example Parts"
    bl_parent_id = "LIGHTTRANSFER_PT_main"

    def draw(self, context):
        layout = self.layout
        example = context.scene.light_transfer.example
        if example is None:
            layout.label(text="Set an example collection")
            return
        parts, lights = scene_io.example_objects(example)
        layout.label(text=f"{len(parts)} parts, {len(lights)} point lights")
        for obj in parts:
            row = layout.row()
            row.label(text=obj.name, icon="MESH_DATA")
            row.prop(obj, "light_transfer_method", text="")


class LIGHTTRANSFER_PT_segmentation(_Sidebar, bpy.types.Panel):
    bl_label = "Segmentation"
    bl_parent_id = "LIGHTTRANSFER_PT_main"
    bl_options = {"DEFAULT_CLOSED"}
    fields = ("segment_example", "segment_targets", "clusters", "smoothing", "min_part_area",
              "max_match_distance")

    def draw(self, context):
        _draw_fields(self.layout, context.scene.light_transfer, self.fields)


class LIGHTTRANSFER_PT_layout(_Sidebar, bpy.types.Panel):
    bl_label = "Layout"
    bl_parent_id = "LIGHTTRANSFER_PT_main"
    bl_options = {"DEFAULT_CLOSED"}
    fields = ("resolution", "insertion_factor", "merge_ratio", "block_size", "overlap",
              "tolerance", "threshold", "voxel_budget", "seed", "threads", "reuse_copies")

    def draw(self, context):
        _draw_fields(self.layout, context.scene.light_transfer, self.fields)


class LIGHTTRANSFER_PT_last_run(_Sidebar, bpy.types.Panel):
    bl_label = "Last Run"
    bl_parent_id = "LIGHTTRANSFER_PT_main"

    def draw(self, context):
        layout = self.layout
        last = context.window_manager.light_transfer_last
        if not last.valid:
            layout.label(text="No run yet")
            return
        layout.label(text=last.message, icon="CHECKMARK" if last.ok else "ERROR")
        if last.ok:
            layout.label(text=f"Lights created: {last.lights_created}")
            layout.label(text=f"Targets lit: {last.targets_lit}")
            layout.label(text=f"Seconds: {last.seconds:.2f}")
            for line in filter(None, last.skipped.split("\n")):
                layout.label(text=f"Skipped {line}", icon="INFO")


def _draw_fields(layout, settings, fields):
    layout.use_property_split = True
    layout.use_property_decorate = False
    for name in fields:
        layout.prop(settings, name)


classes = (
    LIGHTTRANSFER_PT_main,
    LIGHTTRANSFER_PT_parts,
    LIGHTTRANSFER_PT_segmentation,
    LIGHTTRANSFER_PT_layout,
    LIGHTTRANSFER_PT_last_run,
)


# Registers in order and unregisters in reverse.
register, unregister = bpy.utils.register_classes_factory(classes)
