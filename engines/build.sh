#!/usr/bin/env bash
# Build everything of ours (core tests, YADE plugin) against the cached engines.
# Prints nothing on stdout; progress on stderr. Installs what it needs.
LOG_TAG=build
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
apt_install cmake g++ make libeigen3-dev libgtest-dev
YADE_PREFIX=$(bash "$REPO_ROOT/engines/yade.sh")
BUILD="$REPO_ROOT/build"
mkdir -p "$BUILD"
if [ ! -f "$BUILD/CMakeCache.txt" ] || ! grep -q "^YADE_PREFIX:PATH=$YADE_PREFIX\$" "$BUILD/CMakeCache.txt"; then
  cmake -S "$REPO_ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DYADE_PREFIX="$YADE_PREFIX" >"$BUILD/configure.log" 2>&1 \
    || { cat "$BUILD/configure.log" >&2; die "configure failed"; }
fi
cmake --build "$BUILD" -j"$(nproc)" >"$BUILD/build.log" 2>&1 || { grep -A5 -m10 "error" "$BUILD/build.log" >&2; die "build failed (log: $BUILD/build.log)"; }
