#!/usr/bin/env bash
# Build YADE 2026.1.0 from the Debian source tarball, once per (version, flags), into
# ~/.cache/crystal-dem/yade-<version>-<key>/. Prints the install prefix on stdout.
# Our plugins are NOT part of this build: they are compiled separately against it
# (see yade_plugins/CMakeLists.txt), so touching a plugin never rebuilds YADE.
LOG_TAG=yade
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

YADE_VERSION=2026.1.0
YADE_TARBALL=yade_${YADE_VERSION}.orig.tar.xz
YADE_SHA256=c687d008298d8359bdcb7d3623dee1ab72ac20eba6777658901e555fc1223e7b
YADE_FLAGS=(-DDISABLE_ALL=ON -DENABLE_OPENMP=ON -DENABLE_LOGGER=ON -DENABLE_GUI=OFF
            -DENABLE_MULTI_REAL_HP=OFF -DDISABLE_PKGS=polyhedra,openfoam,image
            -DCMAKE_UNITY_BUILD=ON -DCMAKE_BUILD_TYPE=Release)
# Build dependencies of that minimal configuration (Debian names). The python ones are
# imported by YADE's configure (IPython numpy matplotlib pygraphviz Xlib sphinx tkinter).
YADE_DEPS=(cmake g++ ccache xz-utils patch libboost-all-dev libeigen3-dev libbz2-dev zlib1g-dev
           python3-dev python3-numpy python3-ipython python3-matplotlib python3-pygraphviz
           python3-xlib python3-sphinx python3-tk python3-mpmath python3-pil python3-scipy
           python3-pytest)

# Small source patches (engines/patches/yade/NN-*.patch, each with a header saying why), applied
# after extraction. Their text is part of the KEY, so a patched YADE lives in its own cache
# directory; with no patch the KEY is the one of the unpatched build.
# Opt-in: only with CRYSTAL_DEM_LEAN=1 (the lean bond path, issue 11 item 2, needs patch 01);
# by default YADE is built unpatched (key af52f92b76) and the plugin leaves AnisoBondArray out
# (yade_plugins/CMakeLists.txt), so an install that does not use the lean path pays nothing
# (a patched build is a second YADE build: 19 min on a quiet machine, 60 min shared).
PATCHES=()
if [ "${CRYSTAL_DEM_LEAN:-0}" = 1 ]; then
  shopt -s nullglob
  PATCHES=("$REPO_ROOT"/engines/patches/yade/*.patch)
  shopt -u nullglob
fi
KEY=$( { printf '%s\n' "$YADE_VERSION" "${YADE_FLAGS[@]}"; [ ${#PATCHES[@]} -eq 0 ] || cat "${PATCHES[@]}"; } | sha256sum | cut -c1-10)
ROOT="$CACHE_ROOT/yade-$YADE_VERSION-$KEY"
# A symlinked ROOT (a private CRYSTAL_DEM_CACHE pointing at the shared cache) is resolved, so the
# prefix YADE bakes in is the real directory and survives the private cache.
if [ -L "$ROOT" ]; then ROOT=$(readlink -f "$ROOT"); fi
PREFIX="$ROOT/install"

if [ -f "$PREFIX/.complete" ]; then echo "$PREFIX"; exit 0; fi

apt_install "${YADE_DEPS[@]}"
ensure_deb_src bookworm sid
TARBALL=$(fetch_orig yade "$YADE_VERSION" "$YADE_TARBALL" "$YADE_SHA256")

mkdir -p "$ROOT"
if [ ! -f "$ROOT/src/.extracted" ]; then
  rm -rf "$ROOT/src"; mkdir -p "$ROOT/src"
  tar -C "$ROOT/src" --strip-components=1 -xf "$TARBALL"
  for p in "${PATCHES[@]}"; do
    log "patch $(basename "$p")"
    patch -d "$ROOT/src" -p1 -s --no-backup-if-mismatch < "$p" || die "patch $p does not apply"
  done
  touch "$ROOT/src/.extracted"
fi

t0=$(date +%s)
log "configuring YADE $YADE_VERSION (${YADE_FLAGS[*]})"
mkdir -p "$ROOT/build"
cmake -S "$ROOT/src" -B "$ROOT/build" -G "Unix Makefiles" "${YADE_FLAGS[@]}" \
  -DCMAKE_INSTALL_PREFIX="$PREFIX" -DPYTHON_EXECUTABLE="$SYS_PY" \
  -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_EXPORT_COMPILE_COMMANDS=ON \
  -DRUNTIME_PREFIX="$PREFIX" > "$ROOT/configure.log" 2>&1 \
  || { tail -40 "$ROOT/configure.log" >&2; die "YADE configure failed (log: $ROOT/configure.log)"; }
log "building YADE (about 15 min on 2 cores; log: $ROOT/build.log)"
export CCACHE_DIR="${CCACHE_DIR:-$CACHE_ROOT/ccache}"
cmake --build "$ROOT/build" -j"$(nproc)" > "$ROOT/build.log" 2>&1 \
  || { grep -m5 -B2 -A8 'error' "$ROOT/build.log" >&2; die "YADE build failed (log: $ROOT/build.log)"; }
cmake --install "$ROOT/build" > "$ROOT/install.log" 2>&1 || die "YADE install failed"

# Record how YADE compiled its plugins, so ours get the same ABI-relevant flags
# (Real type, OpenMP, logger, Eigen settings). Taken from a pkg/dem unity chunk.
"$SYS_PY" - "$ROOT/build/compile_commands.json" "$PREFIX/yade-plugin-flags.txt" "$ROOT/src" "$ROOT/build" <<'PY'
import json, shlex, sys
cmds = json.load(open(sys.argv[1]))
entry = next(c for c in cmds if "pkg_dem" in c["command"] or "/pkg/dem/" in c["file"])
keep = []
toks = shlex.split(entry["command"])
i = 0
while i < len(toks):
    t = toks[i]
    if t in ("-o", "-c"): i += 2; continue
    if t.startswith(("-D", "-I", "-f", "-std", "-m", "-W")) and not t.startswith("-fPIC"):
        keep.append(t)
    elif t == "-isystem": keep += [t, toks[i + 1]]; i += 1
    i += 1
open(sys.argv[2], "w").write("\n".join(keep) + "\n")
open(sys.argv[2].replace("flags", "src"), "w").write(sys.argv[3] + "\n" + sys.argv[4] + "\n")
PY
echo "$(( $(date +%s) - t0 ))" > "$PREFIX/.build-seconds"
touch "$PREFIX/.complete"
log "YADE built in $(cat "$PREFIX/.build-seconds") s -> $PREFIX"
echo "$PREFIX"
