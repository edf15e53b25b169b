#!/usr/bin/env bash
# Install tests of the release zips in dist/ (./run.sh package makes them; ./run.sh test runs
# this). Nothing skips: a missing zip, bpy venv, Blender or tool is a failure.
#   1. check_zips.py: layout, manifests, nm -D / readelf of the compiled module;
#   2. each extension zip installed by Blender's own installer into fresh user folders of
#      bpy 4.5 and 5.0 (cp311 zip) and bpy 5.3 (cp313 zip), the legacy zip into a fresh
#      configuration of Debian's Blender 3.4.1, each run with the libraries a stock Blender
#      machine lacks hidden (sandbox.py), then the same calls recomputed in plain Python;
#   3. the legacy (cp311) zip in bpy 5.3 (Python 3.13): the add-on registers anyway and says why.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
here="$root/tests/install"
venvs="${LIGHT_TRANSFER_VENVS:-$HOME/.cache/light_transfer/venvs}"
dist="${LIGHT_TRANSFER_DIST:-$root/dist}"
sample="$root/blend_samples/lampposts.blend"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/lt-install-XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
status=0
summary=()
results=()

run() {  # name, command...
  local name="$1"
  shift
  printf '\033[1m[install tests]\033[0m %s\n' "$name" >&2
  if "$@"; then summary+=("PASS $name"); else summary+=("FAIL $name"); status=1; fi
}

fresh() {  # the user folders of one fresh Blender configuration
  local d="$tmp/$1"
  mkdir -p "$d/config" "$d/scripts" "$d/extensions"
  echo "BLENDER_USER_CONFIG=$d/config BLENDER_USER_SCRIPTS=$d/scripts BLENDER_USER_EXTENSIONS=$d/extensions"
}

zip_for() { ls "$dist"/light_transfer-*-"$1"-linux_x64.zip 2>/dev/null | head -1; }

run "loader: one-sentence reasons (plain Python)" \
  python3 -m pytest -q -p no:cacheprovider "$here/test_loader.py"
run "zips: layout, manifests, nm -D, readelf" python3 "$here/check_zips.py" "$dist"

# An official Blender 4.2+ executable links libembree4 into the global scope: the module's
# grafted Embree 3 must not bind to it (scripts/package.py renames its symbols).
embree4="$(ls "$venvs"/bpy-5.0/lib/python3.11/site-packages/bpy/lib/libembree4.so.4 2>/dev/null | head -1)"
if [ -n "$embree4" ] && [ -n "$(zip_for blender4.2-5.0)" ]; then
  run "SDF rays right with Blender's Embree 4 loaded first (cp311 wheel)" \
    env LD_PRELOAD="$embree4" python3 "$here/embree_clash.py" "$(zip_for blender4.2-5.0)" \
    "$root/tests/data/cgal/cactus.off"
else
  summary+=("FAIL Embree clash check: no libembree4 in the bpy 5.0 venv or no cp311 zip"); status=1
fi

declare -A zip_of=([4.5]=blender4.2-5.0 [5.0]=blender4.2-5.0 [5.3]=blender5.1-5.3)
for v in 4.5 5.0 5.3; do
  py="$venvs/bpy-$v/bin/python"
  zip="$(zip_for "${zip_of[$v]}")"
  if [ ! -x "$py" ] || [ -z "$zip" ]; then
    summary+=("FAIL bpy $v: no venv ($py) or no zip ${zip_of[$v]} (./run.sh setup, ./run.sh package)")
    status=1; continue
  fi
  out="$tmp/bpy-$v.npz"
  # env -i: no PYTHONPATH, no developer build, no user configuration leaks in.
  run "bpy $v: $(basename "$zip") installed, enabled and run, system libraries hidden" \
    python3 "$here/sandbox.py" --python "$py" -- env -i HOME="$tmp" PATH=/usr/bin:/bin \
    $(fresh "bpy-$v") "$py" "$here/in_host.py" --zip "$zip" --kind extension \
    --sample "$sample" --out "$out" --forbid "$root"
  results+=("$out")
done

legacy="$(zip_for legacy-blender3.4-4.1)"
if command -v blender >/dev/null && [ -n "$legacy" ]; then
  out="$tmp/blender-3.4.npz"
  run "Debian $(blender --version 2>/dev/null | head -1): $(basename "$legacy") installed, enabled and run, system libraries hidden" \
    python3 "$here/sandbox.py" --host "$(command -v blender)" --python /usr/bin/python3 -- \
    env -i HOME="$tmp" PATH=/usr/bin:/bin $(fresh blender-3.4) \
    blender -b --factory-startup --python-exit-code 1 --python "$here/in_host.py" -- \
    --zip "$legacy" --kind legacy --sample "$sample" --out "$out" --forbid "$root"
  results+=("$out")
else
  summary+=("FAIL Debian Blender: not installed, or no legacy zip"); status=1
fi

existing=()
for r in "${results[@]}"; do [ -f "$r" ] && existing+=("$r"); done
if [ ${#existing[@]} -gt 0 ]; then
  run "results identical to plain Python (${#existing[@]} hosts)" \
    env PYTHONPATH="$root/addon" python3 "$here/compare.py" "${existing[@]}"
fi
[ ${#existing[@]} -eq ${#results[@]} ] || { summary+=("FAIL some hosts wrote no results"); status=1; }

py="$venvs/bpy-5.3/bin/python"
if [ -x "$py" ] && [ -n "$legacy" ]; then
  run "bpy 5.3 (Python 3.13) with the cp311 legacy zip: registers and says why it cannot run" \
    env -i HOME="$tmp" PATH=/usr/bin:/bin $(fresh wrong-python) "$py" "$here/in_host_unavailable.py" \
    --zip "$legacy" --expect "built for Python 3.11 but this Blender runs Python 3.13"
fi

printf '%s\n' "${summary[@]}" >&2
exit $status
