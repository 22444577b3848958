#!/usr/bin/env bash
# Build everything of ours (core tests, YADE plugin) against the cached engines.
# Prints nothing on stdout; progress on stderr. Installs what it needs.
LOG_TAG=build
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
apt_install cmake g++ make ccache libeigen3-dev libgtest-dev python3-distributed
YADE_PREFIX=$(bash "$REPO_ROOT/engines/yade.sh")
# LIGGGHTS after YADE (one engine build at a time on 2 cores)
bash "$REPO_ROOT/engines/liggghts.sh" >/dev/null
BUILD="$REPO_ROOT/build"
mkdir -p "$BUILD"
if [ ! -f "$BUILD/CMakeCache.txt" ] || ! grep -q "^YADE_PREFIX:PATH=$YADE_PREFIX\$" "$BUILD/CMakeCache.txt"; then
  cmake -S "$REPO_ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DYADE_PREFIX="$YADE_PREFIX" -DCMAKE_CXX_COMPILER_LAUNCHER=ccache >"$BUILD/configure.log" 2>&1 \
    || { cat "$BUILD/configure.log" >&2; die "configure failed"; }
fi
export CCACHE_DIR="${CCACHE_DIR:-$CACHE_ROOT/ccache}"
# precompiled headers with ccache (see yade_plugins/CMakeLists.txt)
export CCACHE_SLOPPINESS="${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime}"
cmake --build "$BUILD" -j"$(nproc)" >"$BUILD/build.log" 2>&1 || { grep -A5 -m10 "error" "$BUILD/build.log" >&2; die "build failed (log: $BUILD/build.log)"; }
