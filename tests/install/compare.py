"""Recomputes the calls of an in_host.py run in plain Python (the developer build on
PYTHONPATH) and fails unless every result is identical, bit for bit.

    PYTHONPATH=addon python3 tests/install/compare.py RUN.npz [RUN.npz...]
"""

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import calls  # noqa: E402
import light_transfer  # noqa: E402


def main(paths):
    failures = 0
    for path in paths:
        with np.load(path) as npz:
            saved = dict(npz)
        inputs = {k: v for k, v in saved.items() if not k.startswith("result_")}
        mine = calls.run(light_transfer, inputs)
        for key, value in mine.items():
            theirs = saved[f"result_{key}"]
            same = np.shape(theirs) == np.shape(value) and np.array_equal(
                np.asarray(theirs), np.asarray(value), equal_nan=np.asarray(value).dtype.kind == "f"
            )
            if not same:
                failures += 1
                print(f"{path}: {key} differs from plain Python", file=sys.stderr)
        print(
            f"{os.path.basename(path)}: {len(mine)} results "
            f"{'identical' if not failures else 'DIFFER'} to plain Python",
            file=sys.stderr,
        )
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
