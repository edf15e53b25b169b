"""Runs the Blender tests inside a Blender binary's own Python:

    blender -b --factory-startup --python-exit-code 1 --python tests/blender/run_in_blender.py \
        -- [pytest arguments]
"""

import pathlib
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
code = pytest.main([str(HERE), "-p", "no:cacheprovider", *args])
sys.exit(int(code))
