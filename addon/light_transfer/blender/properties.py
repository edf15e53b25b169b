"""Blender properties: the scene's settings (one field per TransferOptions field, same names, a
preset read from and written to them, the last successful run's summary), the per-object method
override and the window manager's progress, last attempt and preview switch."""

import bpy
import numpy as np

from ..api import METHODS, PARAMETER_RANGES, TransferOptions
from . import output_modes, presets

_DEFAULTS = TransferOptions()

METHOD_ITEMS = (
    ("auto", "Auto", "Choose per example part from how its lights are laid out: chains become "
     "light strings, grids become patterns"),
    ("mst", "Light Strings", "Follow chains of lights (cables, outlines, railings): the spacing "
     "along each chain is kept and stretched to the target (MST method)"),
    ("synthesis", "Patterns", "Copy a repeated 2-D pattern (lit windows, panels) over the "
     "target's surface (texture synthesis)"),
)
assert tuple(item[0] for item in METHOD_ITEMS) == METHODS

OVERRIDE_ITEMS = (("default", "Default", "Use the method chosen in the panel"),) + METHOD_ITEMS

# (TransferOptions field, label, tooltip, extra keyword arguments for the bpy property).
# Labels fit the default sidebar width (about 20 characters beside a value); tooltips say what
# the value means, its unit and what raising or lowering it does.  The limits (min, max,
# soft_min, soft_max) are not here: they come from the core's table (option_limits).
OPTION_SPECS = (
    ("method", "Method", "How lights are laid out on the targets, for every example part "
     "without its own method (Example Parts)", {}),
    ("segment_example", "Split Example",
     "Split each example object into parts by shape, so that each part brings only its own "
     "lights. Off: each example object is one part", {}),
    ("segment_targets", "Split Targets",
     "Split each target into parts by shape, so that only the parts like a lit example part "
     "get lights (e.g. only lamp heads). Off: each target is lit as a whole", {}),
    ("clusters", "Part Kinds",
     "How many kinds of thickness the splitting tells apart. Raise for more, smaller parts; "
     "lower for fewer, larger ones",
     {}),
    ("smoothing", "Smoothness",
     "How strongly the part borders are smoothed. Raise for fewer, cleaner parts; lower to "
     "follow small details",
     {}),
    ("min_part_area", "Smallest Part",
     "Parts smaller than this share of the object's surface (0.005 = 0.5 %) join their "
     "neighbour. Raise to get rid of slivers; lower to keep small parts such as lamp heads",
     {"subtype": "FACTOR"}),
    ("resolution", "Resolution",
     "Detail of the surface grid the lights are laid out on: cells along the longest side of "
     "each example/target pair. Raise for thin parts and dense lights (slower, more memory); "
     "lower for speed",
     {}),
    ("insertion_factor", "Density",
     "Light strings: how many lights per example spacing when a target's chain is longer. "
     "1 keeps the example's spacing; 2 puts a light halfway between; lower spreads them out",
     {}),
    ("merge_ratio", "Merge Short",
     "Light strings: a target's chain shorter than this share of the example's (0.5 = half) "
     "gets one light instead of two. Raise to thin out lights on short pieces",
     {"subtype": "FACTOR"}),
    ("max_match_distance", "Match Limit",
     "How different a target part may be from every example part and still get lights (shape "
     "difference: exact copies are below 0.02, parts stretched 2x mostly below 1.2). Raise to "
     "light less similar parts; lower to light only close copies",
     {}),
    ("block_size", "Block Size",
     "Patterns: side of the copied pieces of the pattern, in grid cells. 0 = four light "
     "spacings (recommended). Raise to keep larger pieces of the example's pattern intact",
     {}),
    ("overlap", "Overlap",
     "Patterns: how much neighbouring pieces overlap, as a share of a piece (0.17 = a sixth). "
     "Raise for smoother joins between pieces (slower)",
     {"subtype": "FACTOR"}),
    ("tolerance", "Variety",
     "Patterns: pieces whose fit is within this share of the best one may be chosen (0.1 = "
     "10 % worse). Raise for more variety; 0 always takes the best fit",
     {}),
    ("threshold", "Threshold",
     "Patterns: how bright a spot of the copied pattern must be to become a light (0-1). Raise "
     "for fewer lights; lower for more",
     {"subtype": "FACTOR"}),
    ("voxel_budget", "Memory Limit",
     "Most grid cells per part. A run that needs more stops with a "
     "message instead of filling the memory; lower the Resolution or raise this",
     {}),
    ("seed", "Seed", "Changes the random choices (which pattern pieces are copied). The same "
     "scene and seed always give the same lights",
     {}),
    ("threads", "Threads", "Processor cores to use; 0 = all. The lights do not depend on it",
     {}),
    ("reuse_copies", "Reuse Copies",
     "Solve a target that is a copy of another (linked duplicate, copied, mirrored or scaled "
     "object) once and map its lights", {}),
)
OPTION_NAMES = tuple(spec[0] for spec in OPTION_SPECS)

_INT32_MAX = 2**31 - 1  # Blender's IntProperty holds a signed 32-bit integer
_FLOAT32_MAX = float(np.finfo(np.float32).max)  # and its FloatProperty a float32


def option_limits(name):
    """min, max, soft_min, soft_max of an option's property, from the core's table of ranges
    (api.PARAMETER_RANGES, native/parameter_ranges.h).  min and max are the table's, except
    where Blender cannot hold them: the seed stops at 2^31 - 1 (the headless script takes the
    table's whole [0, 2^64 - 1]) and an infinite max is float32's largest.  An excluded end
    ("(0, 10]") and block_size's 1 to 3 (0 or [4, 256]) are refused at run time, with the core's
    message."""
    spec = PARAMETER_RANGES[name]
    if spec["type"] == "int":
        low = 0 if spec["zero_allowed"] else spec["min"]
        limits = {"min": low, "max": min(spec["max"], _INT32_MAX)}
        limits["soft_min"] = max(limits["min"], min(spec["soft_min"], limits["max"]))
        limits["soft_max"] = max(limits["soft_min"], min(spec["soft_max"], limits["max"]))
        return limits
    limits = {"min": float(spec["min"]), "max": min(float(spec["max"]), _FLOAT32_MAX)}
    limits["soft_min"] = float(spec["soft_min"])
    limits["soft_max"] = min(float(spec["soft_max"]), _FLOAT32_MAX)
    return limits


def option_annotations(update=None, options=None):
    """bpy property definitions for every option, for the settings group (with an update
    callback) and the operator (options={"SKIP_SAVE"}: a run's values are never remembered for
    the next click, which starts from the scene's settings).  The settings (the panel) get the
    table's min and max; the operator only its slider bounds, because Blender clamps a value
    given to bpy.ops silently: resolution=3 from a script must reach the core and be refused."""
    annotations = {}
    common = {}
    if update is not None:
        common["update"] = update
    if options is not None:
        common["options"] = set(options)
    for name, label, tooltip, extra in OPTION_SPECS:
        default = getattr(_DEFAULTS, name)
        if name == "method":
            prop = bpy.props.EnumProperty(name=label, description=tooltip, items=METHOD_ITEMS,
                                          default=default, **common)
        elif isinstance(default, bool):
            prop = bpy.props.BoolProperty(name=label, description=tooltip, default=default,
                                          **common)
        elif isinstance(default, int):
            prop = bpy.props.IntProperty(name=label, description=tooltip, default=default,
                                         **_limits_for(name, options), **extra, **common)
        else:
            prop = bpy.props.FloatProperty(name=label, description=tooltip, default=default,
                                           precision=3, **_limits_for(name, options), **extra,
                                           **common)
        annotations[name] = prop
    return annotations


def _limits_for(name, options):
    """The panel's limits (the table's); for the operator (options given) only the sliders'."""
    limits = option_limits(name)
    if options is None:
        return limits
    return {"soft_min": limits["min"], "soft_max": limits["max"]}


def option_value(source, name):
    """The option's value as the core should see it.  Blender keeps float properties in single
    precision: a value equal to the default in float32 is the default exactly (0.26, not
    0.2599999904), any other is rounded to the 7 digits float32 holds."""
    value = getattr(source, name)
    default = getattr(_DEFAULTS, name)
    if isinstance(default, float) and not isinstance(default, bool):
        if np.float32(value) == np.float32(default):
            return default
        return float(f"{value:.7g}")
    return value


def options_from(source, method_overrides=None):
    """TransferOptions from any object carrying the option fields (settings or operator)."""
    values = {name: option_value(source, name) for name in OPTION_NAMES}
    return TransferOptions(**values, method_overrides=dict(method_overrides or {}))


TARGET_SOURCE_ITEMS = (
    ("SELECTED", "Selected Objects", "The selected mesh objects outside the example collection"),
    ("COLLECTION", "Collection", "Every mesh object of a collection (and its children)"),
)

PRESET_ITEMS = tuple((ident, name, desc, number)
                     for number, (ident, name, desc, _values) in enumerate(presets.PRESETS))


def _on_option_changed(settings, context):
    """Any option edited in the panel: the preview (if shown) is recomputed after a pause."""
    from . import preview  # noqa: PLC0415 - preview imports this module

    preview.mark_dirty()


def _on_preview_toggled(last, context):
    from . import preview  # noqa: PLC0415

    preview.set_enabled(last.preview)


def _get_preset(settings):
    return presets.PRESET_IDS.index(presets.matching_preset(settings))


def _set_preset(settings, number):
    presets.apply_preset(settings, presets.PRESET_IDS[number])  # Custom sets nothing


class LIGHTTRANSFER_PG_run(bpy.types.PropertyGroup):
    """Summary of the last successful run, kept on the scene so that undo restores the one that
    matches the lights in the scene."""

    valid: bpy.props.BoolProperty(default=False)
    run_id: bpy.props.StringProperty()
    message: bpy.props.StringProperty()
    lights_created: bpy.props.IntProperty()
    targets_lit: bpy.props.IntProperty()
    targets: bpy.props.IntProperty(description="Targets the run was given")
    skipped: bpy.props.StringProperty(description="One 'name: reason' per line")
    warnings: bpy.props.StringProperty(description="One 'name: warning' per line, for lit targets")
    seconds: bpy.props.FloatProperty()
    method: bpy.props.StringProperty()
    preset: bpy.props.StringProperty()


# No poll= on the collection pointers: a PointerProperty with a poll function makes the PyPI
# bpy module (4.5) hang at interpreter exit while the add-on is registered.
LIGHTTRANSFER_PG_settings = type(
    "LIGHTTRANSFER_PG_settings",
    (bpy.types.PropertyGroup,),
    {
        "__doc__": "Light Transfer settings of a scene",
        "__annotations__": {
            "example": bpy.props.PointerProperty(
                name="Example", type=bpy.types.Collection, update=_on_option_changed,
                description="Collection holding the lit example: its mesh objects are the example "
                "parts, its point lights the lights to copy"),
            "target_source": bpy.props.EnumProperty(
                name="Targets", items=TARGET_SOURCE_ITEMS, default="SELECTED",
                update=_on_option_changed, description="Which objects receive lights"),
            "target_collection": bpy.props.PointerProperty(
                name="Collection", type=bpy.types.Collection, update=_on_option_changed,
                description="Collection whose mesh objects receive lights"),
            "preset": bpy.props.EnumProperty(
                name="Preset", items=PRESET_ITEMS, get=_get_preset, set=_set_preset,
                description="What you are lighting: sets the method and its values"),
            "run_count": bpy.props.IntProperty(
                name="Runs", default=0, min=0, description="Transfers run in this scene"),
            "show_advanced": bpy.props.BoolProperty(name="Advanced", default=False),
            "output": bpy.props.EnumProperty(
                name="Make", items=output_modes.OUTPUT_ITEMS, default="POINT_LIGHTS",
                description="What a run puts in the scene. Point Lights: editable one by one, "
                "slow and EEVEE-limited in big scenes. Instanced Lights: one shared light per "
                "colour, light on memory. Glowing Points: fast previews, no real lights"),
            "last_run": bpy.props.PointerProperty(type=LIGHTTRANSFER_PG_run),
            **option_annotations(update=_on_option_changed),
        },
    },
)


class LIGHTTRANSFER_PG_last_run(bpy.types.PropertyGroup):
    """The last attempt and the progress of a running one (on the window manager, not the scene,
    so that a failed run leaves the scene untouched; a successful run's summary is also kept on
    the scene, see LIGHTTRANSFER_PG_run)."""

    valid: bpy.props.BoolProperty(default=False)
    ok: bpy.props.BoolProperty(default=False)
    message: bpy.props.StringProperty()
    lights_created: bpy.props.IntProperty()
    targets_lit: bpy.props.IntProperty()
    skipped: bpy.props.StringProperty(description="One 'name: reason' per line")
    warnings: bpy.props.StringProperty(description="One 'name: warning' per line, for lit targets")
    seconds: bpy.props.FloatProperty()
    progress: bpy.props.FloatProperty(min=0.0, max=1.0)
    stage: bpy.props.StringProperty()
    running: bpy.props.BoolProperty(default=False)
    preview: bpy.props.BoolProperty(
        name="Preview", default=False,
        update=lambda self, context: _on_preview_toggled(self, context),
        description="Show where the lights would go (dots in the viewport) without making any "
        "object; updated when a setting changes. Apply makes the lights")


def record_run(scene, summary: dict) -> None:
    """Writes a successful run's summary on the scene (undo restores it with the lights)."""
    run = scene.light_transfer.last_run
    run.valid = True
    for key, value in summary.items():
        setattr(run, key, value)


classes = (LIGHTTRANSFER_PG_run, LIGHTTRANSFER_PG_settings, LIGHTTRANSFER_PG_last_run)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.light_transfer = bpy.props.PointerProperty(type=LIGHTTRANSFER_PG_settings)
    bpy.types.WindowManager.light_transfer_last = bpy.props.PointerProperty(
        type=LIGHTTRANSFER_PG_last_run)
    bpy.types.Object.light_transfer_method = bpy.props.EnumProperty(
        name="Method", items=OVERRIDE_ITEMS, default="default", update=_on_option_changed,
        description="Light Transfer: how lights are laid out for this example part")


def unregister():
    del bpy.types.Object.light_transfer_method
    del bpy.types.WindowManager.light_transfer_last
    del bpy.types.Scene.light_transfer
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
