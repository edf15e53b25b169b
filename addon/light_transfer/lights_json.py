"""LIGHTS.json / OUT.json / REPORT.json: reading and writing the command line's light files.

LIGHTS.json is ``{"lights": [{"position": [x, y, z], "color": [r, g, b], "energy": W,
"radius": r}, ...]}`` in the meshes' coordinates ("color" defaults to white, "energy" to 10 W and
"radius" to 0.25, Blender's point-light defaults).  OUT.json is the same with, per light,
``"target"`` (index of the target), ``"example_part"`` and ``"method"``.  Output is byte-stable:
keys sorted, floats rounded to 9 significant digits and printed by Python's shortest repr.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np

from .api import Lights, TransferResult

__all__ = ["read_lights", "write_lights", "write_result", "write_report", "DEFAULTS"]

#: Values used where a light in LIGHTS.json leaves a field out.
DEFAULTS = {"color": [1.0, 1.0, 1.0], "energy": 10.0, "radius": 0.25}


def read_lights(path) -> Lights:
    """Reads LIGHTS.json.  Raises OSError for a missing or unreadable file and ValueError (one
    line, naming the file and the light) for bad JSON or bad fields."""
    path = os.fspath(path)
    with open(path, "rb") as stream:
        raw = stream.read()
    for bom, name in _OTHER_BOMS:
        if raw.startswith(bom):
            raise ValueError(f"{path}: not UTF-8 text (it starts with a {name} byte-order mark); "
                             "save the file as UTF-8")
    try:
        text = raw.decode("utf-8-sig")  # a UTF-8 byte-order mark (Windows editors) is dropped
    except UnicodeDecodeError as error:
        raise ValueError(f"{path}: not UTF-8 text (byte {error.start})") from None
    try:
        data = json.loads(text, object_pairs_hook=_no_duplicate_keys)
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not valid JSON ({error.msg} at line {error.lineno})") from None
    except _DuplicateKey as error:
        raise ValueError(f"{path}: {error}") from None
    except RecursionError:
        raise ValueError(f"{path}: not a usable JSON file (nested too deeply)") from None
    except ValueError:  # an integer of more digits than Python converts (4300)
        raise ValueError(
            f"{path}: not a usable JSON file (a number with too many digits)") from None
    if not isinstance(data, dict) or not isinstance(data.get("lights"), list):
        raise ValueError(f'{path}: expected an object with a "lights" list')
    items = data["lights"]
    if not items:
        raise ValueError(f"{path}: the lights list is empty")
    positions, colors, energies, radii = [], [], [], []
    for i, light in enumerate(items):
        where = f"{path}: light {i}"
        if not isinstance(light, dict):
            raise ValueError(f"{where}: expected an object")
        if "position" not in light:
            raise ValueError(f'{where}: "position" is missing')
        unknown = sorted(set(light) - _LIGHT_KEYS)
        if unknown:  # "colour" or "power" was a white 10 W light
            raise ValueError(f"{where}: unknown field {_short(unknown[0])} (a light has "
                             f"{', '.join(sorted(_LIGHT_KEYS))})")
        positions.append(_vector(light["position"], f'{where}: "position"'))
        colors.append(_vector(light.get("color", DEFAULTS["color"]), f'{where}: "color"', lo=0.0))
        energies.append(_number(light.get("energy", DEFAULTS["energy"]), f'{where}: "energy"'))
        radii.append(_number(light.get("radius", DEFAULTS["radius"]), f'{where}: "radius"'))
    return Lights(
        positions=np.array(positions, dtype=np.float64),
        colors=np.array(colors, dtype=np.float64),
        energies=np.array(energies, dtype=np.float64),
        radii=np.array(radii, dtype=np.float64),
    )


#: The fields of a light: LIGHTS.json's and those OUT.json adds (so an OUT.json reads back).
_LIGHT_KEYS = frozenset({"position", "color", "energy", "radius", "target", "example_part",
                         "method"})
#: Byte-order marks of the encodings that are not UTF-8 (UTF-32 first: its LE mark starts with
#: UTF-16's).
_OTHER_BOMS = ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"),
               (b"\xff\xfe", "UTF-16"), (b"\xfe\xff", "UTF-16"))


class _DuplicateKey(ValueError):
    pass


def _no_duplicate_keys(pairs):
    """A JSON object as a dict, refusing a key given twice (json keeps the last silently)."""
    out = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(f"the key {_short(key)} appears twice in one object")
        out[key] = value
    return out


def write_lights(path, lights: Lights, extra: dict | None = None) -> None:
    """Writes lights as LIGHTS.json; extra maps a key to a per-light sequence added to each."""
    items = []
    for i in range(len(lights)):
        item = {
            "position": [_float(x) for x in lights.positions[i]],
            "color": [_float(x) for x in lights.colors[i]],
            "energy": _float(lights.energies[i]),
            "radius": _float(lights.radii[i]),
        }
        for key, values in (extra or {}).items():
            value = values[i]
            item[key] = int(value) if isinstance(value, (int, np.integer)) else value
        items.append(item)
    # One light per line: small, diff-friendly and byte-stable.
    lines = [json.dumps(item, sort_keys=True, allow_nan=False) for item in items]
    text = '{"lights": [\n' + ",\n".join(lines) + "\n]}\n"
    with open(os.fspath(path), "w", encoding="utf-8", newline="\n") as stream:
        stream.write(text)


def write_result(path, result: TransferResult) -> None:
    """Writes OUT.json: the lights with "target", "example_part" and "method" per light."""
    write_lights(
        path,
        result.lights,
        {"target": result.target, "example_part": result.example_part, "method": result.method},
    )


def write_report(path, report: dict) -> None:
    """Writes REPORT.json (the run's report dict, keys sorted)."""
    _write_json(path, _plain(report))


def _write_json(path, data) -> None:
    text = json.dumps(data, sort_keys=True, indent=1, allow_nan=False) + "\n"
    with open(os.fspath(path), "w", encoding="utf-8", newline="\n") as stream:
        stream.write(text)


def _float(x) -> float:
    return float(f"{float(x):.9g}")


def _plain(value):
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _float(value) if math.isfinite(value) else None
    return value


def _finite(x) -> bool:
    """Whether a JSON number is a finite double (an integer past 1.8e308 is not)."""
    try:
        return math.isfinite(x)
    except OverflowError:
        return False


def _number(value, where) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where}: expected a number, got {_short(value)}")
    if not _finite(value) or value < 0:
        raise ValueError(f"{where}: expected a finite number >= 0, got {_short(value)}")
    return float(value)


def _finite(x) -> bool:
    """math.isfinite, False (not OverflowError) for an integer beyond the float range."""
    try:
        return math.isfinite(x)
    except OverflowError:
        return False


def _short(value) -> str:
    """The value as JSON, cut to 40 characters (a message stays one short line)."""
    try:
        text = json.dumps(value)
    except (RecursionError, ValueError):
        text = type(value).__name__
    return text if len(text) <= 40 else text[:37] + "..."


def _vector(value, where, lo=None) -> list[float]:
    if not isinstance(value, list) or len(value) != 3:
        raise ValueError(f"{where}: expected a list of 3 numbers, got {_short(value)}")
    out = []
    for x in value:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not _finite(x):
            raise ValueError(f"{where}: expected finite numbers, got {_short(value)}")
        if lo is not None and x < lo:
            raise ValueError(f"{where}: expected numbers >= {lo}, got {_short(value)}")
        out.append(float(x))
    return out
