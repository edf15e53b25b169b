"""The "Light Transfer" tab of the 3D View sidebar, and the layout of the Adjust Last Operation
panel of Transfer Lights (draw_operator).

Labels fit Blender's default sidebar width: choices are drawn with short labels beside them,
numbers as sliders carrying their name, part names on their own line.  Only the fields of the
methods in use are shown; the splitting fields are greyed while splitting is off.
"""

import bpy

from .. import run_summary
from . import presets, scene_io

# Fields by sub-panel; the method-specific ones are drawn only when that method may run.
LAYOUT_FIELDS = ("resolution", "max_match_distance")
MST_FIELDS = ("insertion_factor",)
SYNTHESIS_FIELDS = ("threshold",)
PARTS_TOGGLES = ("segment_example", "segment_targets")
PARTS_FIELDS = ("clusters", "smoothing", "min_part_area")
ADVANCED_MST = ("merge_ratio",)
ADVANCED_SYNTHESIS = ("block_size", "overlap", "tolerance")
ADVANCED_FIELDS = ("voxel_budget", "reuse_copies", "seed", "threads")
# Last Run draws this many reasons per kind (unlit, warned), then a count of the rest: the
# whole list is in LAST_REPORT and the headless --report.
MAX_REASONS_DRAWN = 8


def methods_in_use(method, example=None):
    """The layout methods a run may use: the chosen one, or both for Auto, plus the per-part
    overrides of the example's objects."""
    used = {"mst", "synthesis"} if method == "auto" else {method}
    if example is not None:
        parts, _lights = scene_io.example_objects(example)
        for obj in parts:
            value = getattr(obj, "light_transfer_method", "default")
            if value == "auto":
                used |= {"mst", "synthesis"}
            elif value != "default":
                used.add(value)
    return used


def _fields(layout, data, names):
    col = layout.column(align=True)
    for name in names:
        col.prop(data, name)
    return col


def _method_fields(layout, data, used, mst_fields, synthesis_fields):
    """Draws the fields of the methods in use; one greyed line says which are hidden."""
    hidden = []
    for method, names, title in (("mst", mst_fields, "Light Strings"),
                                 ("synthesis", synthesis_fields, "Patterns")):
        if not names:
            continue
        if method in used:
            col = layout.column(align=True)
            if len(used) > 1:
                col.label(text=f"{title}:")
            _fields(col, data, names)
        else:
            hidden.append(title)
    for title in hidden:
        row = layout.row()
        row.active = False
        row.label(text=f"{title}: not in use", icon="INFO")


def _parts(layout, data):
    col = layout.column(align=True)
    for name in PARTS_TOGGLES:
        col.prop(data, name)
    col = layout.column(align=True)
    splitting = data.segment_example or data.segment_targets
    col.active = splitting
    _fields(col, data, PARTS_FIELDS)
    if not splitting:
        row = layout.row()
        row.active = False
        row.label(text="Used when splitting", icon="INFO")


def draw_operator(layout, op):
    """Adjust Last Operation of Transfer Lights: what the run used (filled in by the operator),
    grouped as in the sidebar; changing a value re-runs with it."""
    layout.use_property_split = False
    col = layout.column(align=True)
    col.prop(op, "example", icon="OUTLINER_COLLECTION")
    if op.use_selected:
        col.prop(op, "use_selected")
    else:
        col.prop(op, "targets", icon="OUTLINER_COLLECTION")
    layout.prop(op, "method")
    example = bpy.data.collections.get(op.example) if op.example else None
    used = methods_in_use(op.method, example)
    _fields(layout, op, LAYOUT_FIELDS)
    _method_fields(layout, op, used, MST_FIELDS + ADVANCED_MST,
                   SYNTHESIS_FIELDS + ADVANCED_SYNTHESIS)
    layout.label(text="Splitting:")
    _parts(layout, op)
    layout.label(text="Advanced:")
    _fields(layout, op, ADVANCED_FIELDS)


class _Sidebar:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Light Transfer"


def _summary(layout, context):
    """One line under the button: the running stage, the last failure or the last run."""
    wm_last = context.window_manager.light_transfer_last
    run = context.scene.light_transfer.last_run
    if wm_last.running:
        text = f"{presets.stage_label(wm_last.stage)} {100 * wm_last.progress:.0f}%"
        if hasattr(layout, "progress"):  # Blender 4.0+
            layout.progress(factor=wm_last.progress, type="BAR", text=text)
        else:
            layout.label(text=text, icon="TIME")
        row = layout.row()
        row.active = False
        row.label(text="Esc cancels")
    elif wm_last.valid and not wm_last.ok:
        col = layout.column(align=True)
        col.label(text="Last run failed:", icon="ERROR")
        _wrapped(col, wm_last.message)
    elif run.valid:
        layout.label(text=f"{presets.plural(run.lights_created, 'light')} on "
                     f"{presets.plural(run.targets_lit, 'target')}", icon="CHECKMARK")


def _wrapped(layout, text, width=30):
    """Long messages on several lines rather than cut off."""
    line = ""
    for word in str(text).split():
        if line and len(line) + 1 + len(word) > width:
            layout.label(text=line)
            line = word
        else:
            line = f"{line} {word}".strip()
    if line:
        layout.label(text=line)


class LIGHTTRANSFER_PT_main(_Sidebar, bpy.types.Panel):
    bl_label = "Light Transfer"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        settings = context.scene.light_transfer
        wm_last = context.window_manager.light_transfer_last
        layout.prop(settings, "preset")
        col = layout.column()
        col.prop(settings, "example")
        col.prop(settings, "target_source")
        if settings.target_source == "COLLECTION":
            col.prop(settings, "target_collection")
        layout.prop(settings, "method")

        col = layout.column(align=True)
        col.scale_y = 1.4
        col.enabled = not wm_last.running
        col.operator("light_transfer.transfer", icon="LIGHT_POINT")
        row = layout.row(align=True)
        row.use_property_split = False
        row.prop(wm_last, "preview", toggle=True, icon="HIDE_OFF")
        if wm_last.preview:
            row.operator("light_transfer.apply_preview", icon="CHECKMARK")
        _summary(layout, context)

        layout.separator()
        count = scene_io.light_count(scene_io.generated_objects())
        row = layout.row()
        row.enabled = count > 0 and not wm_last.running
        row.operator("light_transfer.clear", icon="TRASH",
                     text=f"Clear {presets.plural(count, 'Light')}" if count else
                     "No Lights to Clear")


class LIGHTTRANSFER_PT_preview(_Sidebar, bpy.types.Panel):
    bl_label = "Preview"
    bl_parent_id = "LIGHTTRANSFER_PT_main"

    @classmethod
    def poll(cls, context):
        return context.window_manager.light_transfer_last.preview

    def draw(self, context):
        from . import preview  # noqa: PLC0415

        layout = self.layout
        state = preview.STATE
        if state.error:
            col = layout.column(align=True)
            col.label(text="Cannot preview:", icon="ERROR")
            _wrapped(col, state.error)
        elif preview.busy():
            layout.label(text="Updating...", icon="TIME")
        elif state.preview is not None:
            _wrapped(layout, state.preview.message)


class LIGHTTRANSFER_PT_last_run(_Sidebar, bpy.types.Panel):
    bl_label = "Last Run"
    bl_parent_id = "LIGHTTRANSFER_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        run = context.scene.light_transfer.last_run
        if not run.valid:
            layout.label(text="No run yet")
            return
        col = layout.column(align=True)
        col.label(text=f"{presets.plural(run.lights_created, 'light')} created")
        col.label(text=f"{run.targets_lit} of {presets.plural(run.targets, 'target')} lit")
        col.label(text=f"{run.seconds:.1f} s, {run.preset}")
        for text, state, icon in ((run.skipped, "unlit", "INFO"),
                                  (run.warnings, "lit, with a warning", "ERROR")):
            # One "name: why" per line; objects sharing a reason (a city's empties) drawn as one.
            reasons = dict(line.partition(": ")[::2] for line in filter(None, text.split("\n")))
            groups = run_summary.by_reason(reasons)
            for why, names in groups[:MAX_REASONS_DRAWN]:
                if len(names) == 1:
                    col.label(text=f"{names[0]}: {state}", icon=icon)
                else:
                    col.label(text=f"{len(names)} targets {state}", icon=icon)
                row = col.row()
                row.active = False
                sub = row.column(align=True)
                if len(names) > 1:
                    _wrapped(sub, run_summary.names_line(names))
                _wrapped(sub, why)
            if len(groups) > MAX_REASONS_DRAWN:
                more = sum(len(names) for _why, names in groups[MAX_REASONS_DRAWN:])
                col.label(text=f"and {more} more {state}", icon=icon)


class LIGHTTRANSFER_PT_parts(_Sidebar, bpy.types.Panel):
    bl_label = "Example Parts"
    bl_parent_id = "LIGHTTRANSFER_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        example = context.scene.light_transfer.example
        if example is None:
            layout.label(text="Set an example collection")
            return
        parts, lights = scene_io.example_objects(example)
        layout.label(text=f"{presets.plural(len(parts), 'part')}, "
                     f"{presets.plural(len(lights), 'light')}")
        for obj in parts:
            col = layout.column(align=True)
            col.label(text=obj.name, icon="MESH_DATA")
            col.prop(obj, "light_transfer_method", text="")


class LIGHTTRANSFER_PT_layout(_Sidebar, bpy.types.Panel):
    bl_label = "Layout"
    bl_parent_id = "LIGHTTRANSFER_PT_main"

    def draw(self, context):
        settings = context.scene.light_transfer
        layout = self.layout
        _fields(layout, settings, LAYOUT_FIELDS)
        _method_fields(layout, settings, methods_in_use(settings.method, settings.example),
                       MST_FIELDS, SYNTHESIS_FIELDS)
        layout.prop(settings, "output")


class LIGHTTRANSFER_PT_segmentation(_Sidebar, bpy.types.Panel):
    bl_label = "Splitting"
    bl_parent_id = "LIGHTTRANSFER_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        _parts(self.layout, context.scene.light_transfer)


class LIGHTTRANSFER_PT_advanced(_Sidebar, bpy.types.Panel):
    bl_label = "Advanced"
    bl_parent_id = "LIGHTTRANSFER_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        settings = context.scene.light_transfer
        layout = self.layout
        _method_fields(layout, settings, methods_in_use(settings.method, settings.example),
                       ADVANCED_MST, ADVANCED_SYNTHESIS)
        _fields(layout, settings, ADVANCED_FIELDS)


classes = (
    LIGHTTRANSFER_PT_main,
    LIGHTTRANSFER_PT_preview,
    LIGHTTRANSFER_PT_last_run,
    LIGHTTRANSFER_PT_layout,
    LIGHTTRANSFER_PT_parts,
    LIGHTTRANSFER_PT_segmentation,
    LIGHTTRANSFER_PT_advanced,
)


# Registers in order and unregisters in reverse.
register, unregister = bpy.utils.register_classes_factory(classes)
