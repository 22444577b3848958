#!/usr/bin/env bash
# Shared helpers for fetching and building the two DEM engines from Debian source.
# Sourced by engines/yade.sh and engines/liggghts.sh; never run on its own.
set -euo pipefail

PROJECT=crystal-dem
REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CACHE_ROOT="${CRYSTAL_DEM_CACHE:-$HOME/.cache/$PROJECT}"
mkdir -p "$CACHE_ROOT"

log() { printf '[%s %s] %s\n' "$(date +%H:%M:%S)" "${LOG_TAG:-setup}" "$*" >&2; }
die() { printf 'ERROR: %s\n' "$*" >&2; exit 1; }

# Run a command as root: directly when we are root, through sudo otherwise.
as_root() {
  if [ "$(id -u)" = 0 ]; then "$@"
  elif command -v sudo >/dev/null 2>&1; then sudo "$@"
  else die "need root (or sudo) to run: $*"; fi
}

APT_UPDATED_STAMP="$CACHE_ROOT/.apt-updated"
apt_update_once() {
  # One 'apt-get update' per machine boot-ish (stamp older than 12 h is refreshed).
  if [ ! -f "$APT_UPDATED_STAMP" ] || [ -n "$(find "$APT_UPDATED_STAMP" -mmin +720)" ]; then
    log "apt-get update"
    as_root apt-get update -qq || die "apt-get update failed"
    touch "$APT_UPDATED_STAMP"
  fi
}

# Install Debian packages that are not installed yet (quiet when all present).
apt_install() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  apt_update_once
  log "apt-get install ${missing[*]}"
  # dpkg is chatty even with -qq: keep its output in a log, show the tail on failure
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" \
    > "$CACHE_ROOT/apt.log" 2>&1 || { tail -20 "$CACHE_ROOT/apt.log" >&2; die "could not install: ${missing[*]} (log: $CACHE_ROOT/apt.log)"; }
}

# Add a deb-src entry for SUITES, derived from the machine's own Debian entry
# (same mirror, same key): copy the first stanza of debian.sources, change the
# type and the suite. No host name is written by this repository.
SRC_LIST=/etc/apt/sources.list.d/$PROJECT-src.sources
ensure_deb_src() {
  local suites="$*"
  if [ -f "$SRC_LIST" ] && grep -q "^Suites: $suites\$" "$SRC_LIST"; then return 0; fi
  local base=/etc/apt/sources.list.d/debian.sources
  local stanza
  if [ -f "$base" ]; then
    stanza=$(awk 'BEGIN{RS="";ORS="\n"} /(^|\n)Types:[^\n]*deb/ {print; exit}' "$base")
  elif [ -f /etc/apt/sources.list ]; then
    local uri
    uri=$(awk '$1=="deb" && $0 !~ /security/ {print ($2 ~ /^\[/ ? $3 : $2); exit}' /etc/apt/sources.list)
    stanza=$(printf 'Types: deb\nURIs: %s\nSuites: x\nComponents: main\n' "$uri")
  else
    die "no Debian apt sources found to derive a deb-src entry from"
  fi
  [ -n "$stanza" ] || die "could not read a Debian stanza from $base"
  printf '%s\n' "$stanza" | sed -e 's/^Types:.*/Types: deb-src/' -e "s/^Suites:.*/Suites: $suites/" \
    | grep -v '^#' > /tmp/$PROJECT-src.sources
  as_root install -m 644 /tmp/$PROJECT-src.sources "$SRC_LIST"
  rm -f "$APT_UPDATED_STAMP"
  log "added deb-src ($suites) in $SRC_LIST"
}

# fetch_orig NAME UPSTREAM_VERSION TARBALL SHA256 -> prints path of verified tarball
# Only the .orig tarball is served, so apt-get exits non-zero after fetching it:
# we judge success by the tarball's presence and checksum, not by apt's exit code.
fetch_orig() {
  local name=$1 upver=$2 tarball=$3 sha=$4
  local dir="$CACHE_ROOT/src"
  mkdir -p "$dir"
  if [ -f "$dir/$tarball" ] && echo "$sha  $dir/$tarball" | sha256sum -c --quiet - 2>/dev/null; then
    echo "$dir/$tarball"; return 0
  fi
  apt_install dpkg-dev
  apt_update_once
  local ver
  ver=$(apt-cache showsrc "$name" 2>/dev/null | awk -v u="$upver" '$1=="Version:" && index($2,u)==1 {print $2}' | sort -V | tail -n1)
  [ -n "$ver" ] || die "apt-cache showsrc $name has no version $upver* (is the deb-src entry present? see $SRC_LIST)"
  # The archive's own checksum must match the one pinned in this repo.
  if ! apt-cache showsrc "$name" | awk -v v="$ver" 'BEGIN{RS=""} index($0,"\nVersion: " v "\n")' | grep -q " $sha .* $tarball"; then
    die "sha256 of $tarball listed by 'apt-cache showsrc $name=$ver' is not the pinned $sha"
  fi
  log "fetching $name=$ver source (.orig only; apt's missing-.dsc error is expected)"
  ( cd "$dir" && apt-get source --download-only "$name=$ver" >/dev/null 2>&1 || true )
  [ -f "$dir/$tarball" ] || die "$tarball was not downloaded by apt-get source $name=$ver"
  echo "$sha  $dir/$tarball" | sha256sum -c --quiet - || die "sha256 mismatch for $dir/$tarball (expected $sha)"
  echo "$dir/$tarball"
}

# Path to a python3 that YADE's boost-python links against (never the pyenv shim).
SYS_PY=/usr/bin/python3
