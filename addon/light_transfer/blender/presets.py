"""Presets of the panel: one per kind of lighting, each setting the method and the parameters
that matter for it, and the artist's names of the core's progress stages.

The values come from the three sample scenes (``blend_samples/make_samples.py``), which the
Blender tests light and check (every target lit, near its surface, only lamp heads lit):

* *Lit windows* is the street: synthesis (windows are a 2-D lattice); targets are not split,
  because the SDF splits a box building into arbitrary slabs while the whole facade is the
  pattern's support; 48 voxels along the tallest building resolve a 2.5 m window spacing on a
  30 m facade (a light every ~4 voxels, the quilting block is 4 spacings); match limit 2.0:
  the street's buildings (7 to 14 m wide, 9 to 30 m tall beside the 10 x 15 m example) lie
  0.29 to 1.0 from it, close to the core's 1.2, and facades of other proportions should still
  be lit in a lit-windows scene (nothing but buildings is lit there).
* *Light strings and outlines* is the bridge: the MST method follows chains of lights;
  targets are not split (cables, deck and towers are one outline); 64 voxels keep the 0.12 m
  cables in the shell (coarser grids merge the two cables of a deck); the core's match limit.
* *Lamp heads and fixtures* is the lamp posts: only some parts carry lights, so targets are split
  into parts (SDF segmentation) and each part is matched on its own; the method stays automatic
  per part (a ring of lamps is a chain, a lit panel a lattice); 48 voxels.

Every preset sets every field in PRESET_FIELDS (the values not listed are the core's defaults),
so a preset always means the same run.  Seed, threads and the voxel budget are never set.

No bpy here: the functions work on any object with the option attributes.
"""

from __future__ import annotations

import math

from ..api import TransferOptions

_DEFAULTS = TransferOptions()

# The fields a preset sets (the rest -- seed, threads, voxel budget -- are never touched).
PRESET_FIELDS = (
    "method", "segment_example", "segment_targets", "clusters", "smoothing", "min_part_area",
    "resolution", "insertion_factor", "merge_ratio", "max_match_distance", "block_size",
    "overlap", "tolerance", "threshold",
)

# (identifier, name, description, values that differ from the core's defaults)
PRESETS = (
    ("WINDOWS", "Lit Windows",
     "Buildings with lit windows or other repeated 2-D patterns: copies the pattern over each "
     "whole facade (synthesis, 48 voxels, targets not split)",
     {"method": "synthesis", "segment_targets": False, "resolution": 48,
      "max_match_distance": 2.0}),
    ("STRINGS", "Light Strings",
     "Light strings and outlines along cables, edges and railings: follows the chains of lights "
     "(MST, 64 voxels, targets not split)",
     {"method": "mst", "segment_targets": False, "resolution": 64}),
    ("FIXTURES", "Lamp Fixtures",
     "Lamp heads and fixtures: only the parts like the example's lit part get lights "
     "(targets split into parts, method chosen per part, 48 voxels)",
     {"method": "auto", "segment_targets": True, "resolution": 48}),
    ("CUSTOM", "Custom",
     "Your own values: shown as soon as a field differs from every preset (choosing it "
     "changes nothing)",
     None),
)
PRESET_IDS = tuple(p[0] for p in PRESETS)


def preset_values(identifier: str) -> dict:
    """Every PRESET_FIELDS value of a preset ({} for CUSTOM); ValueError for an unknown name."""
    for ident, _name, _desc, values in PRESETS:
        if ident == identifier:
            if values is None:
                return {}
            unknown = set(values) - set(PRESET_FIELDS)
            assert not unknown, unknown
            return {name: values.get(name, getattr(_DEFAULTS, name)) for name in PRESET_FIELDS}
    raise ValueError(f"presets: unknown preset '{identifier}' (one of {', '.join(PRESET_IDS)})")


def apply_preset(target, identifier: str) -> None:
    """Sets the preset's fields on target (settings or operator); CUSTOM sets nothing."""
    for name, value in preset_values(identifier).items():
        setattr(target, name, value)


def _same(a, b) -> bool:
    if isinstance(b, float):
        # Blender keeps floats in single precision.
        return math.isclose(float(a), b, rel_tol=1e-6, abs_tol=1e-9)
    return a == b


def matching_preset(source) -> str:
    """The preset whose every field equals source's, else CUSTOM."""
    for ident, _name, _desc, values in PRESETS:
        if values is None:
            continue
        if all(_same(getattr(source, n), v) for n, v in preset_values(ident).items()):
            return ident
    return "CUSTOM"


# ---------------------------------------------------------------------------------------------
# Progress stages: the core reports technical stage names; the panel and the status bar show
# these.  Keys are matched as prefixes, longest first.

STAGE_LABELS = {
    "starting": "Reading the scene",
    "finding copies of the example": "Finding copies of the example",
    "finding copies": "Finding repeated targets",
    "mesh intake": "Repairing the meshes",
    "segmentation": "Finding the parts",
    "assigning example lights to parts": "Reading the example's lights",
    "describing parts": "Comparing shapes",
    "orienting open parts": "Turning open surfaces to face the example",
    "classifying light layouts": "Reading the light layout",
    "preparing example parts": "Studying the example",
    "transferring lights": "Placing lights",
    "transferred target": "Placing lights",
    "voxelize": "Measuring the surfaces",
    "mst transfer": "Following the light strings",
    "synthesis: parameterisation": "Unfolding the surfaces",
    "synthesis: light texture": "Reading the light pattern",
    "synthesis: quilting": "Repeating the pattern",
    "synthesis: peaks": "Picking the light spots",
    "synthesis: facades": "Laying windows wall by wall",
    "refine": "Settling the lights on the surfaces",
    "done": "Finishing",
    "cancelling": "Cancelling",
}
_STAGE_KEYS = sorted(STAGE_LABELS, key=len, reverse=True)


def stage_label(stage: str, target_names=None) -> str:
    """The artist's name of a core stage ("transferred target 2 part 0" -> "Placing lights on
    Building 3" when target_names is given); an unknown stage is shown capitalised."""
    stage = str(stage or "")
    for key in _STAGE_KEYS:
        if stage.startswith(key):
            label = STAGE_LABELS[key]
            if key == "transferred target" and target_names:
                words = stage.split()
                try:
                    index = int(words[2])
                except (IndexError, ValueError):
                    return label
                if 0 <= index < len(target_names):
                    return f"{label} on {target_names[index]}"
            return label
    return stage[:1].upper() + stage[1:]


def plural(count: int, word: str, words: str | None = None) -> str:
    """'1 part', '2 parts'."""
    return f"{count} {word if count == 1 else (words or word + 's')}"
