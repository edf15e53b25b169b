"""The quick cases of hostile_sweep.py (session 6's sweep, issue 9), one test each: every input
ends in a result or a one-line error (exit 2, ValueError, Cancelled, or the callback's own
exception), within its time limit, never a traceback or a hang.  The slow cases (files of
hundreds of MB, runs of tens of seconds) run with ``python3 tests/python/hostile_sweep.py``."""

import hostile_sweep
import pytest

QUICK = [(name, fn) for name, fn, slow, _ in hostile_sweep.CASES if not slow]


@pytest.mark.parametrize("name,fn", QUICK, ids=[name for name, _ in QUICK])
def test_hostile_input(name, fn, tmp_path):
    ok, what = fn(tmp_path)
    assert ok, f"{name}: {what}"
