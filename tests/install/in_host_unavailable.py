"""The add-on installed where its core cannot load still registers and says why, in one sentence.

    python in_host_unavailable.py --zip LEGACY.zip --expect "TEXT"

Run in a bpy host whose Python the zip's core was not built for (tests/install/run.sh: the cp311
legacy zip in bpy 5.3, Python 3.13), with fresh BLENDER_USER_* folders. Blender's installer and
enabling must succeed, the panel that replaces the tools must be registered, and the reason
(load_error()) must contain TEXT and be one sentence.
"""

import bpy  # noqa: I001

import argparse
import sys

parser = argparse.ArgumentParser()
parser.add_argument("--zip", required=True)
parser.add_argument("--expect", required=True)
args = parser.parse_args()

assert bpy.ops.preferences.addon_install(filepath=args.zip) == {"FINISHED"}
assert bpy.ops.preferences.addon_enable(module="light_transfer") == {"FINISHED"}
assert "light_transfer" in bpy.context.preferences.addons, "not enabled"
package = sys.modules["light_transfer"]
reason = package.load_error()
print(f"reason shown in the panel: {reason}", file=sys.stderr)
assert reason and args.expect in reason, reason
assert reason.count(". ") == 0 and "\n" not in reason and "Traceback" not in reason, reason
assert hasattr(bpy.types, "LIGHTTRANSFER_PT_unavailable"), "no panel says why"
assert not hasattr(bpy.types.Scene, "light_transfer"), "the tools registered without a core"
try:
    package.transfer  # noqa: B018
except ImportError as error:
    assert error.name == "light_transfer._native", error.name
    assert args.expect in str(error), error
else:
    raise AssertionError("the API loaded without a core")
bpy.ops.preferences.addon_disable(module="light_transfer")
assert not hasattr(bpy.types, "LIGHTTRANSFER_PT_unavailable"), "panel left after disabling"
print("unavailable: registers, says why, unregisters", file=sys.stderr)
