#!/usr/bin/env bash
# Build a static, position-independent OpenVDB core from Debian bookworm's source package
# (10.0.x) into the cache (idempotent). Prints the prefix.
# Only the core library, without explicit template instantiations (the module instantiates the
# few templates it uses, which is much quicker to build): no blosc, log4cplus, Imath (OpenVDB embeds half), delayed loading
# (hence no Boost.Iostreams), tools, tests or Python; symbols hidden so that nothing of it
# is exported from the add-on's module. Needs: cmake, a C++17 compiler, libtbb-dev, zlib1g-dev,
# Boost headers (boost::uuid in io/Archive).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cache="${LIGHT_TRANSFER_CACHE:-$HOME/.cache/light_transfer}"
prefix="$cache/openvdb-static"
if [ -f "$prefix/lib/libopenvdb.a" ] && [ -f "$prefix/.complete" ]; then
  echo "$prefix"; exit 0
fi
. "$here/apt_source.sh"
work="$cache/src/openvdb"
rm -rf "$work"; mkdir -p "$work"; cd "$work"
apt_private_source "$cache/apt-bookworm-src" \
  "deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] http://deb.debian.org/debian bookworm main" \
  openvdb
src="$(find . -maxdepth 1 -type d -name 'openvdb-*' | head -1)"
start=$(date +%s)
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$src" -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$prefix" \
  "${launcher[@]}" \
  -DOPENVDB_BUILD_CORE=ON -DOPENVDB_CORE_SHARED=OFF -DOPENVDB_CORE_STATIC=ON \
  -DOPENVDB_BUILD_BINARIES=OFF -DOPENVDB_BUILD_PYTHON_MODULE=OFF -DOPENVDB_BUILD_UNITTESTS=OFF \
  -DOPENVDB_BUILD_DOCS=OFF -DOPENVDB_BUILD_HOUDINI_PLUGIN=OFF -DOPENVDB_BUILD_MAYA_PLUGIN=OFF \
  -DOPENVDB_BUILD_NANOVDB=OFF -DOPENVDB_BUILD_AX=OFF \
  -DUSE_BLOSC=OFF -DUSE_LOG4CPLUS=OFF -DUSE_IMATH_HALF=OFF -DUSE_EXR=OFF -DUSE_PNG=OFF \
  -DUSE_ZLIB=ON -DOPENVDB_USE_DELAYED_LOADING=OFF -DUSE_PKGCONFIG=OFF -DUSE_EXPLICIT_INSTANTIATION=OFF \
  -DCMAKE_POSITION_INDEPENDENT_CODE=ON -DCMAKE_CXX_VISIBILITY_PRESET=hidden \
  -DCMAKE_VISIBILITY_INLINES_HIDDEN=ON -DOPENVDB_ENABLE_RPATH=OFF >configure.log 2>&1 \
  || { tail -30 configure.log >&2; exit 1; }
nice -n 10 cmake --build build -j2 >build.log 2>&1 || { tail -30 build.log >&2; exit 1; }
cmake --install build >install.log 2>&1
touch "$prefix/.complete"
echo "openvdb built in $(( $(date +%s) - start )) s" >&2
echo "$prefix"
