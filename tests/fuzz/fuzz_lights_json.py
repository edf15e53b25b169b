"""Atheris harness over LIGHTS.json reading (addon/light_transfer/lights_json.py is Python).

The input is the file's bytes.  read_lights must either return lights that survive a write and
a second read (up to the 9 significant digits the writer keeps), or raise the documented
ValueError: one line that starts with the file's path.  Any other exception (RecursionError,
OverflowError, UnicodeDecodeError without the path...) is a finding.

    python3 tests/fuzz/fuzz_lights_json.py tests/fuzz/corpus/lights_json -max_total_time=30
(PYTHONPATH is set by the script itself; libFuzzer's flags as for the C++ harnesses.)
"""

import os
import pathlib
import sys
import tempfile

import atheris

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "addon"))
with atheris.instrument_imports(include=["light_transfer.lights_json", "json"]):
    import numpy as np
    from light_transfer import lights_json

FOLDER = tempfile.mkdtemp(prefix="light_transfer_fuzz_json_")
PATH = os.path.join(FOLDER, "LIGHTS.json")
OUT = os.path.join(FOLDER, "OUT.json")


def test_one_input(data: bytes) -> None:
    with open(PATH, "wb") as stream:
        stream.write(data)
    try:
        lights = lights_json.read_lights(PATH)
    except ValueError as error:
        message = str(error)
        if type(error) is not ValueError or not message.startswith(PATH + ": ") or "\n" in message:
            raise AssertionError(
                f"not the documented error: {type(error).__name__}: {message!r}"
            ) from error
        return
    count = len(lights)
    assert count >= 1
    for array, columns in ((lights.positions, 3), (lights.colors, 3), (lights.energies, None),
                           (lights.radii, None)):
        assert array.shape == ((count, columns) if columns else (count,)), array.shape
        assert array.dtype == np.float64 and np.isfinite(array).all()
    assert (lights.colors >= 0).all() and (lights.energies >= 0).all() and (lights.radii >= 0).all()
    lights_json.write_lights(OUT, lights)
    again = lights_json.read_lights(OUT)
    for a, b in ((lights.positions, again.positions), (lights.colors, again.colors),
                 (lights.energies, again.energies), (lights.radii, again.radii)):
        np.testing.assert_allclose(b, a, rtol=1e-8, atol=0)


def main():
    atheris.Setup(sys.argv, test_one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
