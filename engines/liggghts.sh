#!/usr/bin/env bash
# Build LIGGGHTS 3.8.0 (Debian source tarball, Open MPI) with our contact model, once per
# (version, flags, patches), into ~/.cache/crystal-dem/liggghts-3.8.0-<key>/.
# Prints the path of the lmp binary on stdout; progress goes to stderr.
#
# Our model headers (liggghts_models/*.h) are symlinked into the LIGGGHTS src/ directory and
# are NOT part of the key: changing one re-runs make, which (through LIGGGHTS' .d dependency
# files) recompiles only the objects that include it. A call with nothing changed returns at
# once (the stamp compares the content of liggghts_models/ and crystal_bond/).
#   CRYSTAL_DEM_NO_WAIT=1   do not wait for a YADE build that is running in the same cache
#   --no-build              only print the path of the existing binary (warns if it is stale)
LOG_TAG=liggghts
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

LIG_VERSION=3.8.0
LIG_TARBALL=liggghts_${LIG_VERSION}+repack1.orig.tar.xz
LIG_SHA256=c18721d9a870c5170f03b91e4f1ffe13335c66ed1f0ff2c64ebd3be91c37867a
LIG_DEPS=(g++ make xz-utils patch libopenmpi-dev openmpi-bin libeigen3-dev zlib1g-dev)
MODELS="$REPO_ROOT/liggghts_models"
PATCHES=("$REPO_ROOT"/engines/patches/liggghts/*.patch)

# VTK is optional in LIGGGHTS; without its headers the VTK-only sources are left out.
HAVE_VTK=0
compgen -G "/usr/include/vtk*/vtkVersion.h" >/dev/null && HAVE_VTK=1
CCFLAGS="-O2 -funroll-loops -fstrict-aliasing -Wall -Wno-unused-result -Wno-unused-variable -Wno-sign-compare -I.. -I/usr/include/eigen3"
LMP_INC="-DLAMMPS_GZIP"
# Contact-model combinations compiled as optimised templates. Others still run, through
# LIGGGHTS' generic (virtual-dispatch) path, with a warning. Keeping the list short keeps the
# one translation unit that instantiates them (lammps.cpp) small.
WHITELIST="GRAN_MODEL(NORMAL_OFF, TANGENTIAL_OFF, COHESION_ANISO_BOND, ROLLING_OFF, SURFACE_DEFAULT)
GRAN_MODEL(HOOKE, TANGENTIAL_HISTORY, COHESION_ANISO_BOND, ROLLING_OFF, SURFACE_DEFAULT)
GRAN_MODEL(HERTZ, TANGENTIAL_HISTORY, COHESION_ANISO_BOND, ROLLING_OFF, SURFACE_DEFAULT)
GRAN_MODEL(HOOKE, TANGENTIAL_HISTORY, COHESION_OFF, ROLLING_OFF, SURFACE_DEFAULT)
GRAN_MODEL(HOOKE, TANGENTIAL_NO_HISTORY, COHESION_OFF, ROLLING_OFF, SURFACE_DEFAULT)
GRAN_MODEL(HERTZ, TANGENTIAL_HISTORY, COHESION_OFF, ROLLING_OFF, SURFACE_DEFAULT)
GRAN_MODEL(HERTZ, TANGENTIAL_HISTORY, COHESION_SJKR, ROLLING_OFF, SURFACE_DEFAULT)
GRAN_MODEL(HERTZ, TANGENTIAL_HISTORY, COHESION_OFF, ROLLING_EPSD2, SURFACE_DEFAULT)"

KEY=$( { printf '%s\n' "$LIG_VERSION" "$CCFLAGS" "$LMP_INC" "vtk=$HAVE_VTK" "$WHITELIST"; cat "${PATCHES[@]}"; } | sha256sum | cut -c1-10)
ROOT="$CACHE_ROOT/liggghts-$LIG_VERSION-$KEY"
SRC="$ROOT/tree/src"
EXE="$SRC/lmp_crystal"
models_stamp() {
  { (cd "$MODELS" && ls -1 && cat -- *); cat "$REPO_ROOT"/crystal_bond/*.hpp; } 2>/dev/null | sha256sum | cut -c1-16
}
STAMP=$(models_stamp)
if [ -f "$ROOT/.complete" ] && [ -x "$EXE" ] && [ "$(cat "$ROOT/.models-stamp" 2>/dev/null)" = "$STAMP" ] \
   && [ "$(readlink "$SRC/crystal_bond")" = "$REPO_ROOT/crystal_bond" ]; then
  echo "$EXE"; exit 0
fi
# --no-build: print the binary of this configuration without building (warn when it is stale)
if [ "${1:-}" = "--no-build" ]; then
  [ -x "$EXE" ] || die "no LIGGGHTS build for this configuration ($EXE); run engines/liggghts.sh"
  log "warning: $EXE was built from other liggghts_models/ or crystal_bond/ sources (run engines/liggghts.sh to rebuild)"
  echo "$EXE"; exit 0
fi

apt_install "${LIG_DEPS[@]}"
ensure_deb_src bookworm sid
TARBALL=$(fetch_orig liggghts "$LIG_VERSION" "$LIG_TARBALL" "$LIG_SHA256")

mkdir -p "$ROOT"
FRESH=0
if [ ! -f "$ROOT/tree/.prepared" ]; then
  FRESH=1
  log "extracting $(basename "$TARBALL") into $ROOT/tree"
  rm -rf "$ROOT/tree"; mkdir -p "$ROOT/tree"
  tar -C "$ROOT/tree" --strip-components=1 -xf "$TARBALL"
  for p in "${PATCHES[@]}"; do
    log "patch $(basename "$p")"
    patch -d "$ROOT/tree" -p1 -s --no-backup-if-mismatch < "$p" || die "patch $p does not apply"
  done
  if [ "$HAVE_VTK" = 0 ]; then
    # Sources that include VTK headers outside an '#if LAMMPS_VTK' guard cannot compile
    # without VTK: drop them (and their headers, so no style_*.h lists them).
    ( cd "$SRC"
      for f in $(grep -l '^#include *[<"]vtk' -- *.cpp *.h); do
        grep -q 'LAMMPS_VTK' "$f" && continue
        stem=${f%.*}; log "no VTK: leaving out $stem.{h,cpp}"; rm -f "$stem.h" "$stem.cpp"
      done )
  fi
  printf '%s\n' "$WHITELIST" > "$SRC/style_contact_model.whitelist"
  cp "$SRC/Makefile.package.empty" "$SRC/Makefile.package"
  cp "$SRC/Makefile.package.settings.empty" "$SRC/Makefile.package.settings"
  # Our machine makefile: LIGGGHTS' Makefile.mpi with our flags, no VTK.
  CCPREFIX=""; command -v ccache >/dev/null && CCPREFIX="ccache "
  sed -e "s|^CC =.*|CC =\t\t${CCPREFIX}mpicxx|" \
      -e "s|^CCFLAGS =.*|CCFLAGS =\t$CCFLAGS|" \
      -e "s|^LINK =.*|LINK =\t\tmpicxx|" \
      -e "s|^LMP_INC =.*|LMP_INC =\t$LMP_INC|" \
      -e "s|^VTK_INC =.*|VTK_INC =|" -e "s|^VTK_PATH =.*|VTK_PATH =|" -e "s|^VTK_LIB =.*|VTK_LIB =|" \
      "$SRC/MAKE/Makefile.mpi" > "$SRC/MAKE/Makefile.crystal"
  sed -i '1s|.*|# crystal = mpicxx, Open MPI, no VTK (written by crystal-dem engines/liggghts.sh)|' "$SRC/MAKE/Makefile.crystal"
  touch "$ROOT/tree/.prepared"
fi

# Our sources: symlinks, so edits in the repo are seen by make's dependency tracking.
ln -sfn "$REPO_ROOT/crystal_bond" "$SRC/crystal_bond"
for l in "$SRC"/*; do   # drop links to model files that no longer exist
  [ -L "$l" ] && [[ "$(readlink "$l")" == */liggghts_models/* ]] && [ ! -e "$l" ] && rm -f "$l"
done
for f in "$MODELS"/*.h "$MODELS"/*.cpp; do
  [ -e "$f" ] || continue
  ln -sfn "$f" "$SRC/$(basename "$f")"
done

# Do not compete with a YADE build running on the same (2-core) machine: wait for it.
if [ "${CRYSTAL_DEM_NO_WAIT:-0}" != 1 ]; then
  waited=0
  while :; do
    running=0
    for d in "$CACHE_ROOT"/yade-*/; do
      [ -d "$d" ] || continue
      [ -f "$d/install/.complete" ] && continue
      # a configure/build log (or the tree) written in the last 10 minutes = a YADE build in progress
      [ -n "$(find "$d" "$d/build" -maxdepth 1 -mmin -10 2>/dev/null | head -n1)" ] && running=1
    done
    [ "$running" = 0 ] && break
    [ "$waited" -ge 2400 ] && { log "YADE build still running after 40 min; building anyway"; break; }
    [ "$waited" = 0 ] && log "a YADE build is running in $CACHE_ROOT; waiting for it (poll 30 s, max 40 min)"
    sleep 30; waited=$((waited + 30))
  done
fi

cd "$SRC"
# Style headers. Make.sh rewrites version_liggghts.h with the date on every call, which would
# recompile everything that includes it: keep the old one when only the date changed.
[ -f version_liggghts.h ] && cp -p version_liggghts.h "$ROOT/version_liggghts.h.keep"
sh Make.sh style > "$ROOT/style.log" 2>&1 || { cat "$ROOT/style.log" >&2; die "Make.sh style failed"; }
sh Make.sh models >> "$ROOT/style.log" 2>&1 || { cat "$ROOT/style.log" >&2; die "Make.sh models failed"; }
if [ -f "$ROOT/version_liggghts.h.keep" ]; then cp -p "$ROOT/version_liggghts.h.keep" version_liggghts.h; fi
grep -q "COHESION_ANISO_BOND" style_contact_model.h || die "our combination is not in style_contact_model.h"
grep -q "cohesion_model_aniso_bond.h" style_cohesion_model.h || die "cohesion model aniso_bond not registered"

mkdir -p Obj_crystal
cp MAKE/Makefile.crystal Obj_crystal/Makefile
cp Makefile.package Makefile.package.settings Obj_crystal/
OBJ=$(ls -1 *.cpp | sed 's/\.cpp$/.o/' | tr '\n' ' ')
INC=$(ls -1 *.h | tr '\n' ' ')
export CCACHE_DIR="${CCACHE_DIR:-$CACHE_ROOT/ccache}"
t0=$(date +%s)
log "building LIGGGHTS $LIG_VERSION (make -j${LIG_JOBS:-2}; log: $ROOT/build.log)"
( cd Obj_crystal && make -j"${LIG_JOBS:-2}" "OBJ = $OBJ" "INC = $INC" "SHFLAGS =" "EXE = ../lmp_crystal" ../lmp_crystal ) \
  > "$ROOT/build.log" 2>&1 || { grep -m8 -B2 -A6 'error' "$ROOT/build.log" >&2; die "LIGGGHTS build failed (log: $ROOT/build.log)"; }
secs=$(( $(date +%s) - t0 ))
if [ "$FRESH" = 1 ]; then echo "$secs" > "$ROOT/.build-seconds"; fi
echo "$(date -u +%FT%TZ) $( [ "$FRESH" = 1 ] && echo fresh || echo incremental ) $secs s" >> "$ROOT/build-times.log"
echo "$STAMP" > "$ROOT/.models-stamp"
touch "$ROOT/.complete"
log "LIGGGHTS built in $secs s ($( [ "$FRESH" = 1 ] && echo fresh || echo incremental )) -> $EXE"
echo "$EXE"
