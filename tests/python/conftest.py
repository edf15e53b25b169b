"""Shared fixtures.  The compiled module is imported without a skip: missing means failure."""

import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHARED_DATA = ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data():
    assert SHARED_DATA.is_dir(), f"../shared/data is missing beside the project: {SHARED_DATA}"
    return SHARED_DATA


@pytest.fixture(scope="session")
def native():
    from light_transfer import native

    return native()
