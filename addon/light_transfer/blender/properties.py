"""Blender properties: the scene's settings (one field per TransferOptions field, same names),
the per-object method override and the window manager's summary of the last run."""

import bpy
import numpy as np

from ..api import METHODS, TransferOptions

_DEFAULTS = TransferOptions()

METHOD_ITEMS = (
    ("auto", "Auto", "Choose MST or synthesis per example part from its lights' layout"),
    ("mst", "MST", "Light strings and outlines: re-measure the example's minimum spanning tree"),
    ("synthesis", "Synthesis", "Repeated 2-D patterns such as lit windows: image quilting"),
)
assert tuple(item[0] for item in METHOD_ITEMS) == METHODS

OVERRIDE_ITEMS = (("default", "Default", "Use the run's method"),) + METHOD_ITEMS

# (TransferOptions field, label, tooltip, extra keyword arguments for the bpy property).
# Hard limits are wide (the core rejects absurd values with a clear error); soft limits
# bound the sliders.
OPTION_SPECS = (
    ("method", "Method", "Layout method for every example part without an override", {}),
    ("segment_example", "Segment Example",
     "Split each example object into parts by SDF segmentation (else each object is one part)", {}),
    ("segment_targets", "Segment Targets",
     "Split each target into parts by SDF segmentation so that only matching parts get lights",
     {}),
    ("clusters", "Clusters", "SDF segmentation: number of soft clusters k",
     {"min": 1, "max": 64, "soft_min": 2, "soft_max": 12}),
    ("smoothing", "Smoothing", "SDF segmentation: graph-cut smoothing lambda",
     {"min": 0.0, "max": 10.0, "soft_max": 1.0}),
    ("min_part_area", "Min Part Area",
     "Parts smaller than this share of the mesh area merge into a neighbour",
     {"min": 0.0, "max": 1.0, "soft_max": 0.2}),
    ("resolution", "Resolution",
     "Voxels along the longest side of the larger part of each example/target pair",
     {"min": 1, "max": 1_000_000, "soft_min": 8, "soft_max": 256}),
    ("insertion_factor", "Insertion Factor",
     "MST: light segments per example spacing along re-measured edges (alpha)",
     {"min": 0.0, "max": 100.0, "soft_min": 0.1, "soft_max": 4.0}),
    ("merge_ratio", "Merge Ratio",
     "MST: target edges shorter than this share of the example edge collapse into one light",
     {"min": 0.0, "max": 10.0, "soft_max": 1.0}),
    ("max_match_distance", "Max Match Distance",
     "Target parts farther than this descriptor distance from every example part stay unlit",
     {"min": 0.0, "max": 1000.0, "soft_max": 4.0}),
    ("block_size", "Block Size",
     "Synthesis: quilting block side in texels (0 = derived from the light spacing)",
     {"min": 0, "max": 100_000, "soft_max": 64}),
    ("overlap", "Overlap", "Synthesis: block overlap as a share of the block side",
     {"min": 0.0, "max": 1.0, "soft_max": 0.5}),
    ("tolerance", "Tolerance",
     "Synthesis: blocks within (1 + tolerance) x the best overlap error are candidates",
     {"min": 0.0, "max": 100.0, "soft_max": 1.0}),
    ("threshold", "Threshold", "Synthesis: light-texture threshold that becomes a light",
     {"min": 0.0, "max": 1.0}),
    ("voxel_budget", "Voxel Budget",
     "Most shell voxels per part; a larger run stops with a clear error instead of filling memory",
     {"min": 1, "max": 2**31 - 1, "soft_min": 10_000}),
    ("seed", "Seed", "Seed of every random choice (same inputs and seed give the same lights)",
     {"min": 0, "max": 2**31 - 1}),
    ("threads", "Threads", "Worker threads of the core (0 = all cores)",
     {"min": 0, "max": 1024, "soft_max": 64}),
    ("reuse_copies", "Reuse Copies",
     "Solve a target that is a rigid copy of another (linked duplicate, copied object) once and "
     "move its lights", {}),
)
OPTION_NAMES = tuple(spec[0] for spec in OPTION_SPECS)


def option_annotations():
    """bpy property definitions for every option, for the settings group and the operator."""
    annotations = {}
    for name, label, tooltip, extra in OPTION_SPECS:
        default = getattr(_DEFAULTS, name)
        if name == "method":
            prop = bpy.props.EnumProperty(name=label, description=tooltip, items=METHOD_ITEMS,
                                          default=default)
        elif isinstance(default, bool):
            prop = bpy.props.BoolProperty(name=label, description=tooltip, default=default)
        elif isinstance(default, int):
            prop = bpy.props.IntProperty(name=label, description=tooltip, default=default, **extra)
        else:
            prop = bpy.props.FloatProperty(name=label, description=tooltip, default=default,
                                           precision=3, **extra)
        annotations[name] = prop
    return annotations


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


# No poll= on the collection pointers: a PointerProperty with a poll function makes the PyPI
# bpy module (4.5) hang at interpreter exit while the add-on is registered.
LIGHTTRANSFER_PG_settings = type(
    "LIGHTTRANSFER_PG_settings",
    (bpy.types.PropertyGroup,),
    {
        "__doc__": "Light Transfer settings of a scene",
        "__annotations__": {
            "example": bpy.props.PointerProperty(
                name="Example", type=bpy.types.Collection,
                description="Collection holding the lit example: its mesh objects are the example "
                "parts, its point lights the example lights"),
            "target_source": bpy.props.EnumProperty(
                name="Targets", items=TARGET_SOURCE_ITEMS, default="SELECTED",
                description="Which objects receive lights"),
            "target_collection": bpy.props.PointerProperty(
                name="Target Collection", type=bpy.types.Collection,
                description="Collection whose mesh objects receive lights"),
            "run_count": bpy.props.IntProperty(
                name="Runs", default=0, min=0, description="Transfers run in this scene"),
            "show_advanced": bpy.props.BoolProperty(name="Advanced", default=False),
            **option_annotations(),
        },
    },
)


class LIGHTTRANSFER_PG_last_run(bpy.types.PropertyGroup):
    """Summary of the last run, shown in the panel (kept on the window manager, not the scene,
    so that a failed run leaves the scene untouched)."""

    valid: bpy.props.BoolProperty(default=False)
    ok: bpy.props.BoolProperty(default=False)
    message: bpy.props.StringProperty()
    lights_created: bpy.props.IntProperty()
    targets_lit: bpy.props.IntProperty()
    skipped: bpy.props.StringProperty(description="One 'name: reason' per line")
    seconds: bpy.props.FloatProperty()
    progress: bpy.props.FloatProperty(min=0.0, max=1.0)
    stage: bpy.props.StringProperty()
    running: bpy.props.BoolProperty(default=False)


classes = (LIGHTTRANSFER_PG_settings, LIGHTTRANSFER_PG_last_run)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.light_transfer = bpy.props.PointerProperty(type=LIGHTTRANSFER_PG_settings)
    bpy.types.WindowManager.light_transfer_last = bpy.props.PointerProperty(
        type=LIGHTTRANSFER_PG_last_run)
    bpy.types.Object.light_transfer_method = bpy.props.EnumProperty(
        name="Method Override", items=OVERRIDE_ITEMS, default="default",
        description="Light Transfer: layout method for this example part")


def unregister():
    del bpy.types.Object.light_transfer_method
    del bpy.types.WindowManager.light_transfer_last
    del bpy.types.Scene.light_transfer
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
