#!/usr/bin/env bash
# Light Transfer developer entry point.
#   ./run.sh setup    install what is missing (Debian + PyPI packages, Python 3.13, static
#                     OpenVDB, bpy venvs) and build
#   ./run.sh demo     setup, then the demo
#   ./run.sh test     setup, package, then every test (C++, Python, Blender 3.4 / bpy 4.5 / 5.0
#                     / 5.3, install tests of the zips, lint)
#   ./run.sh build    rebuild only
#   ./run.sh check    only the ASan + UBSan tests and the fuzzers (build-asan)
#   ./run.sh package  setup, then the release zips in dist/ (one per Blender Python + legacy)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$root"
cache="${LIGHT_TRANSFER_CACHE:-$HOME/.cache/light_transfer}"
build="${LIGHT_TRANSFER_BUILD:-$root/build}"
export LIGHT_TRANSFER_VENVS="$cache/venvs"
# Worktrees and clones share ccache hits: paths are hashed relative to the checkout.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$root}"
BPY_VERSIONS=(4.5 5.0 5.3)
# Blender 5.1+ embeds Python 3.13 (Debian 12 has none: scripts/build_python313.sh builds it).
declare -A BPY_PYTHON=([4.5]=3.11 [5.0]=3.11 [5.3]=3.13)

APT_PACKAGES=(build-essential cmake ccache clang-format libcgal-dev libopenvdb-dev libeigen3-dev
  libtbb-dev libboost-iostreams-dev libboost-graph-dev libgmp-dev libmpfr-dev libgtest-dev
  blender python3-pytest python3-numpy python3-pip xvfb xdotool libembree-dev libnanoflann-dev
  zlib1g-dev xz-utils binutils util-linux
  libssl-dev libffi-dev libbz2-dev liblzma-dev libsqlite3-dev libreadline-dev libncurses-dev
  uuid-dev libexpat1-dev  # these two lines: to build Python 3.13
  clang)  # libFuzzer (tests/fuzz)

# The Python smoke run under ASan + UBSan (run_sanitized_tests): segmentation, voxelization,
# intake and small transfers through the module.
ASAN_PYTHON_TESTS=(tests/python/test_mesh_intake.py tests/python/test_voxels.py
  tests/python/test_segmentation.py::test_labels_follow_input_faces
  tests/python/test_segmentation.py::test_degenerate_faces_get_minus_one
  tests/python/test_segmentation.py::test_bad_input_raises_value_error
  tests/python/test_transfer.py::test_lit_parts_get_lights_and_unlit_parts_none
  tests/python/test_transfer.py::test_segmented_example_lights_only_the_matching_target_part
  tests/python/test_transfer.py::test_identity_and_rigid_motion
  tests/python/test_transfer.py::test_bad_input_raises_value_error
  tests/python/test_transfer.py::test_cancel_from_progress)

# Each line says how long the run has taken so far (CI time is budgeted: 30 minutes warm).
log() { printf '\033[1m[run.sh %4d s]\033[0m %s\n' "$SECONDS" "$*" >&2; }

install_debian_packages() {
  local missing=()
  for p in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return
  log "installing Debian packages: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q "${missing[@]}"
}

# Cached, idempotent builds (minutes once, then instant): CPython 3.13 from Debian trixie's
# source package, and a static OpenVDB core from bookworm's (no blosc, log4cplus, Imath).
python313() { scripts/build_python313.sh; }
openvdb_root() { scripts/build_openvdb.sh; }

install_python_packages() {
  # Dask's distributed at the pinned version (light_transfer.distributed, its tests), also in
  # every Blender's Python for headless.py --dask-scheduler.
  local dask_req dask_check
  dask_req="$(grep -E '^distributed==' requirements-dev.txt)"
  dask_check="import distributed, sys; sys.exit(distributed.__version__ != '${dask_req#*==}')"
  if ! python3 -c "import numpy, pytest, xdist, pybind11, ruff, scikit_build_core, tomli_w, auditwheel, wheel, atheris" \
    2>/dev/null || ! python3 -c "$dask_check" 2>/dev/null || ! command -v patchelf >/dev/null; then
    log "installing PyPI packages for $(python3 --version)"
    python3 -m pip install -q -r requirements-dev.txt
  fi
  # Debian's Blender runs the system Python 3.11 (externally managed): a --target folder, which
  # tests/blender/test_distributed_headless.py puts on sys.path (users: Blender's
  # scripts/addons/modules, see the README).
  if ! PYTHONPATH="$cache/blender-site-3.11" /usr/bin/python3 -c "$dask_check" 2>/dev/null; then
    log "installing $dask_req for Debian Blender's Python into $cache/blender-site-3.11"
    /usr/bin/python3 -m pip install -q --upgrade --target "$cache/blender-site-3.11" "$dask_req"
  fi
  for v in "${BPY_VERSIONS[@]}"; do
    local venv="$LIGHT_TRANSFER_VENVS/bpy-$v" base=python3 extra=("numpy<2") check=""
    if [ "${BPY_PYTHON[$v]}" = 3.13 ]; then
      # The cp313 wheel of the core is built with this interpreter: it needs the build tools.
      base="$(python313)/bin/python3.13"
      extra=(numpy scikit-build-core "pybind11>=2.12")
      check=", scikit_build_core, pybind11"
    fi
    if ! "$venv/bin/python" -c "import bpy, pytest$check" 2>/dev/null; then
      log "creating $venv with bpy $v (a few hundred MB)"
      "$base" -m venv "$venv"
      "$venv/bin/pip" install -q "bpy==$v.*" "${extra[@]}" pytest
    fi
    "$venv/bin/python" -c "$dask_check" 2>/dev/null || "$venv/bin/pip" install -q "$dask_req"
  done
}

build_native() {
  local launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  # The same static OpenVDB and flags as the wheels, so that ccache shares their objects.
  # -U: a build folder configured before (e.g. with Debian's shared OpenVDB) finds the static one again.
  cmake -S . -B "$build" -U "OpenVDB_*" -DCMAKE_BUILD_TYPE=Release -DOpenVDB_ROOT="$(openvdb_root)" \
    -Dpybind11_DIR="$(python3 -m pybind11 --cmakedir)" -DPython_EXECUTABLE="$(command -v python3)" \
    "${launcher[@]}" >/dev/null
  cmake --build "$build" -j"$(nproc)"
}

# The checking build (build-asan): everything, with clang, AddressSanitizer + UBSan and
# libFuzzer's coverage (the GoogleTest binary, the module, the tests/fuzz harnesses: one build of
# the core for all three), with ccache; the normal build's flags, which the wheels share, stay.
build_checking() {  # CMake targets to build (default: all)
  local launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  log "ASan + UBSan + fuzzer build (build-asan)"
  # -O1 and line tables only: a third quicker to compile than -O2 -g, stacks still name lines.
  cmake -S . -B "$build-asan" -U "OpenVDB_*" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_CXX_COMPILER=clang++ \
    -DLIGHT_TRANSFER_SANITIZE=ON -DLIGHT_TRANSFER_FUZZ=ON -DOpenVDB_ROOT="$(openvdb_root)" \
    -Dpybind11_DIR="$(python3 -m pybind11 --cmakedir)" -DPython_EXECUTABLE="$(command -v python3)" \
    -DLIGHT_TRANSFER_PACKAGE_DIR="$build-asan/python/light_transfer_native" "${launcher[@]}" >/dev/null
  # The sanitized module, importable as the wheel's package (the add-on's loader tries it first).
  mkdir -p "$build-asan/python/light_transfer_native"
  echo '"""The core built with ASan + UBSan (./run.sh check)."""' \
    >"$build-asan/python/light_transfer_native/__init__.py"
  # Debug info names the build folder: without hashing it, clones and worktrees share hits.
  CCACHE_NOHASHDIR=1 cmake --build "$build-asan" -j"$(nproc)" ${1:+--target "$@"}
}

# Left out of the sanitized C++ run (they run in the release build, run_tests): the cancellation
# latency bounds, and six tests that repeat on real meshes what smaller sanitized tests of the
# same code already run (the congruence search, the SDF rays, the classifier's Delaunay tree, the
# copies in the pipeline): 522 of the sanitized run's 720 thread-seconds (20-40x their release
# time under ASan at -O1 with the fuzzer's coverage).
ASAN_SKIPPED_TESTS='^Cancellation\.|^SurfaceCongruence\.FourFoldSymmetricCastleTowerCopiesMapTheRightFace$'
ASAN_SKIPPED_TESTS+='|^SdfSegmentation\.RaysAgreeWithCgalOnRealMeshes$'
ASAN_SKIPPED_TESTS+='|^LargeInputs\.TwoHundredThousandLightsAreClassifiedAndMeasured$'
ASAN_SKIPPED_TESTS+='|^TransferLights\.MirroredAndScaledCopiesOfTheExampleGetItsLights$'
ASAN_SKIPPED_TESTS+='|^SurfaceCongruence\.FindsRetriangulatedScaledAndMirroredCopiesOfRealMeshes$'
ASAN_SKIPPED_TESTS+='|^TransferLights\.ScaledCopyReuseEqualsSolvingIt$'

run_sanitized_cpp_tests() {
  log "C++ tests under ASan + UBSan (build-asan; leak detection on)"
  ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir "$build-asan" --output-on-failure -j"$(nproc)" -E "$ASAN_SKIPPED_TESTS"
  # Cancellation latency is a timing bound of the release build (the sanitized one runs ~3x
  # slower, inside CGAL's uninterruptible steps too); it runs there, in run_tests.
}

run_sanitized_tests() {
  local status=0
  run_sanitized_cpp_tests || status=1
  log "Python smoke run under ASan + UBSan (the sanitized module; CPython's own leaks ignored)"
  LD_PRELOAD="$(clang++ -print-file-name=libclang_rt.asan-x86_64.so)" ASAN_OPTIONS=detect_leaks=0 \
    UBSAN_OPTIONS=print_stacktrace=1 PYTHONPATH="$build-asan/python:$root/addon" \
    "$(python3 -c 'import sys; print(sys.executable)')" -m pytest -q -p no:cacheprovider \
    "${ASAN_PYTHON_TESTS[@]}" || status=1
  return $status
}

run_fuzzers() {
  log "fuzzing, ${LIGHT_TRANSFER_FUZZ_SECONDS:-15} s per target (tests/fuzz/run.sh)"
  LIGHT_TRANSFER_BUILD="$build" tests/fuzz/run.sh "${LIGHT_TRANSFER_FUZZ_SECONDS:-15}"
}

setup() {
  install_debian_packages
  install_python_packages
  build_native
}

package() {
  log "release zips into dist/ (scripts/package.py)"
  local cli="$LIGHT_TRANSFER_VENVS/bpy-5.3/bin/python"  # the newest Blender's extension CLI
  python3 scripts/package.py --openvdb-root "$(openvdb_root)" \
    --python "3.11=$(command -v python3):$cli" --python "3.13=$cli:$cli"
}

run_tests() {
  local status=0
  log "C++ tests (GoogleTest via CTest)"
  # Two at a time, but the cancellation latency bounds alone (they time one run on an otherwise
  # quiet machine).
  ctest --test-dir "$build" --output-on-failure -j"$(nproc)" -E '^Cancellation\.' || status=1
  ctest --test-dir "$build" --output-on-failure -R '^Cancellation\.' || status=1
  log "Python tests (pytest)"
  PYTHONPATH="$root/addon" python3 -m pytest -q -n "$(nproc)" tests/python || status=1
  log "Blender tests"
  tests/blender/run_all.sh || status=1
  log "install tests of the release zips (dist/)"
  tests/install/run.sh || status=1
  run_sanitized_tests || status=1
  run_fuzzers || status=1
  log "lint (ruff, clang-format)"
  python3 -m ruff check addon tests benchmarks blend_samples scripts || status=1
  clang-format --dry-run --Werror native/*.h native/*.cpp native/*/*.h native/*/*.cpp \
    tests/cpp/*.cpp tests/fuzz/*.cpp tests/fuzz/*.h 2>/dev/null ||
    { log "clang-format: files need formatting"; status=1; }
  [ $status -eq 0 ] && log "all tests passed" || log "SOME TESTS FAILED"
  return $status
}

case "${1:-}" in
  setup) setup ;;
  build) build_native ;;
  test) setup; package; build_checking; run_tests ;;
  check) build_native; build_checking; s=0; run_sanitized_tests || s=1; run_fuzzers || s=1; exit $s ;;
  package) setup; package ;;
  demo) setup; scripts/demo.sh ;;
  *) sed -n '2,8p' "$0"; exit 2 ;;
esac
