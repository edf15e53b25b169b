"""Shared fixtures.  The compiled module is imported without a skip: missing means failure.

Meshes come from the project's own `tests/data` (CC0 copies, see its SOURCES.md), so a fresh
clone tests itself.  Only the research-only Princeton benchmark, which the project may not
redistribute, is read from outside: `$LIGHT_TRANSFER_DATA/princeton_segbench`, or
`../shared/data/princeton_segbench` beside the clone.  Where it is absent the tests that need it
are skipped with the reason and the run ends with a line saying so; where `LIGHT_TRANSFER_DATA`
is set (as `.ci/run` does) its absence is a failure.
"""

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
TEST_DATA = ROOT / "tests" / "data"
RESEARCH_DATA = pathlib.Path(os.environ.get("LIGHT_TRANSFER_DATA")
                             or ROOT.parent / "shared" / "data")
_LEFT_OUT = []


@pytest.fixture(scope="session")
def shared_data():
    """The project's test meshes, `tests/data` (same relative paths as `../shared/data`)."""
    assert TEST_DATA.is_dir(), f"tests/data is missing from the checkout: {TEST_DATA}"
    return TEST_DATA


@pytest.fixture(scope="session")
def princeton_data():
    """`princeton_segbench/` of the research data (not in the project: no licence to copy it)."""
    folder = RESEARCH_DATA / "princeton_segbench"
    if (folder / "off").is_dir() and (folder / "seg").is_dir():
        return folder
    if os.environ.get("LIGHT_TRANSFER_DATA"):
        pytest.fail(f"LIGHT_TRANSFER_DATA={RESEARCH_DATA} holds no princeton_segbench/off and /seg")
    reason = (f"research-only Princeton benchmark not found at {folder} (set "
              "LIGHT_TRANSFER_DATA to the folder holding princeton_segbench/)")
    _LEFT_OUT.append(reason)
    pytest.skip(reason)


def pytest_terminal_summary(terminalreporter):
    if _LEFT_OUT:
        terminalreporter.write_line(
            f"LEFT OUT: {len(_LEFT_OUT)} test(s) that need the Princeton benchmark: {_LEFT_OUT[0]}",
            yellow=True, bold=True)


@pytest.fixture(scope="session")
def native():
    from light_transfer import native

    return native()
