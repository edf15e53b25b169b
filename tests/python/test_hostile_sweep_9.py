"""The cases of hostile_sweep_9.py marked ci (session 9's sweep, issue 9), one test each: every
input ends as the case says (read with the right counts, or refused with one line naming the
problem, or a result), never a traceback, a crash or a hang.  The command-line cases left out
here run with ``python3 tests/python/hostile_sweep_9.py``."""

import hostile_sweep_9
import pytest

CI = [(name, fn) for name, fn, ci in hostile_sweep_9.CASES if ci]


@pytest.mark.parametrize("name,fn", CI, ids=[name for name, _ in CI])
def test_hostile_input(name, fn, tmp_path):
    ok, what = fn(tmp_path)
    assert ok, f"{name}: {what}"
