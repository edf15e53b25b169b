"""Imports the compiled core once, with a message that says how to build it when it is missing."""

import functools
import importlib


@functools.cache
def native():
    try:
        return importlib.import_module(f"{__package__}._native")
    except ImportError as error:
        raise ImportError(
            "light_transfer: the compiled module _native is missing or does not load "
            f"({error}). Build it with `./run.sh setup` from the project root."
        ) from error
