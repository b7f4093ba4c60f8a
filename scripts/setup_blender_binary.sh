#!/usr/bin/env bash
# Set up a real Blender binary (>= 4.2) for tests/binary/.
#
# * If this machine already has a `blender` >= 4.2 on PATH (e.g. it runs Debian 13), use it.
# * Otherwise build a Debian 13 ("trixie") root with debootstrap and install Debian's `blender`
#   package (4.3) into it; tests call it through `chroot ROOT blender ...`.
#
# The Debian mirror is the one this machine's apt already uses (read at run time from apt's own
# configuration, never hard-coded), so the same proxy/mirror serves trixie.
#
# Idempotent: a finished root is marked with ROOT/.bsseg-ready and is not touched again.
# Output: the file $BSSEG_BLENDER_ENV (default .cache/blender.env) with BSSEG_BLENDER_MODE
# (native|chroot), BSSEG_BLENDER_ROOT and BSSEG_BLENDER_VERSION, read by tests/binary/.
#
# Exit status: 0 when a binary is ready. Otherwise non-zero under CI=true; a local run
# prints why and exits 0 unless --strict is given (so `make test-binary` can skip cleanly).
#
# Environment: BSSEG_BLENDER_ROOT (default /opt/bsseg-trixie: outside the repo, so no tool walks
# its 1.2 GB), BSSEG_BLENDER_ENV, BSSEG_DEBIAN_MIRROR (override the mirror), BSSEG_DEBIAN_SUITE
# (default trixie), CI. Options: --strict (fail like CI), --chroot (ignore a native blender).
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ROOT="${BSSEG_BLENDER_ROOT:-/opt/bsseg-trixie}"
ENV_FILE="${BSSEG_BLENDER_ENV:-$REPO/.cache/blender.env}"
SUITE="${BSSEG_DEBIAN_SUITE:-trixie}"
MIN_MAJOR=4
MIN_MINOR=2
STRICT=0
FORCE_CHROOT=0
for arg in "$@"; do
  case "$arg" in
    --strict) STRICT=1 ;;
    --chroot) FORCE_CHROOT=1 ;;   # ignore a native blender, always use the trixie root
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) echo "setup_blender_binary: unknown argument $arg" >&2; exit 2 ;;
  esac
done
if [ "${CI:-}" = "true" ]; then STRICT=1; fi

log() { echo "setup_blender_binary: $*" >&2; }
fail() {
  log "$*"
  if [ "$STRICT" = 1 ]; then
    log "cannot set up the Blender binary (CI=true or --strict): failing"
    exit 1
  fi
  log "no Blender binary: tests/binary will be skipped (set CI=true to make this an error)"
  exit 0
}

# "4.3.2" -> ok if >= MIN_MAJOR.MIN_MINOR
version_ok() {
  local major minor
  major="${1%%.*}"; minor="${1#*.}"; minor="${minor%%.*}"
  [[ "$major" =~ ^[0-9]+$ && "$minor" =~ ^[0-9]+$ ]] || return 1
  [ "$major" -gt "$MIN_MAJOR" ] || { [ "$major" -eq "$MIN_MAJOR" ] && [ "$minor" -ge "$MIN_MINOR" ]; }
}

# Ask a blender (command given as words) for its version, headless.
probe_version() {
  "$@" -b --factory-startup --python-expr \
    'import bpy; print("BSSEG_VERSION=" + bpy.app.version_string)' 2>/dev/null \
    | sed -n 's/^BSSEG_VERSION=\([0-9][0-9.]*\).*/\1/p' | head -n1
}

write_env() {  # mode root version
  mkdir -p "$(dirname "$ENV_FILE")"
  {
    echo "BSSEG_BLENDER_MODE=$1"
    echo "BSSEG_BLENDER_ROOT=$2"
    echo "BSSEG_BLENDER_VERSION=$3"
  } > "$ENV_FILE"
  log "ready: Blender $3 ($1${2:+, root $2}) after ${SECONDS}s; wrote $ENV_FILE"
}

# The real-window test and the screenshots (tests/binary/test_real_window.py, scripts/screenshots.py)
# need an X server without a screen (Debian's xvfb), Mesa's software OpenGL and ImageMagick's
# `import` in the root. Installed once (ROOT/.bsseg-gui-ready); a failure fails under CI / --strict,
# otherwise those tests skip and say why.
GUI_PACKAGES="xvfb xauth imagemagick libgl1-mesa-dri"
ensure_gui_tools() {  # root
  [ -f "$1/.bsseg-gui-ready" ] && return 0
  log "apt-get install $GUI_PACKAGES in the root (real-window test, screenshots)"
  if chroot "$1" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin DEBIAN_FRONTEND=noninteractive \
      sh -c "apt-get update -q && apt-get install -y -q --no-install-recommends $GUI_PACKAGES && apt-get clean" \
      > "$1.gui-apt.log" 2>&1; then
    touch "$1/.bsseg-gui-ready"
  else
    tail -n 20 "$1.gui-apt.log" >&2
    if [ "$STRICT" = 1 ]; then fail "cannot install $GUI_PACKAGES in $1 (log: $1.gui-apt.log)"; fi
    log "no xvfb/imagemagick in $1: the real-window test will skip (log: $1.gui-apt.log)"
  fi
}

# No /proc, /sys or /dev mounts are made: Blender runs headless in the root without them (it
# only warns "could not get a list of mounted file-systems"), and a root that holds a bind
# mount of the host's /dev is a trap for any later `rm -rf` of the root.

# --- 1. A native blender >= 4.2? ---------------------------------------------------------
if [ "$FORCE_CHROOT" = 0 ] && command -v blender >/dev/null 2>&1; then
  v="$(probe_version blender || true)"
  if [ -n "$v" ] && version_ok "$v"; then
    write_env native "" "$v"
    exit 0
  fi
  log "native blender is ${v:-unusable}; need >= $MIN_MAJOR.$MIN_MINOR, using a Debian $SUITE root"
fi

# --- 1b. This machine runs Debian 13 or newer: its own package is recent enough. --------------
host_id="$(. /etc/os-release && echo "${ID:-}")"
host_codename="$(. /etc/os-release && echo "${VERSION_CODENAME:-}")"
if [ "$FORCE_CHROOT" = 0 ] && [ "$host_id" = debian ] && [ "$(id -u)" = 0 ] \
   && ! command -v blender >/dev/null 2>&1; then
  case "$host_codename" in
    trixie|forky|duke|sid)
      log "Debian $host_codename: apt-get install blender python3-numpy (no recommends)"
      { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
          blender python3-numpy; } >/dev/null || fail "apt-get install blender failed"
      v="$(probe_version blender || true)"
      if [ -n "$v" ] && version_ok "$v"; then
        write_env native "" "$v"
        exit 0
      fi
      log "the installed blender is ${v:-unusable}; falling back to a Debian $SUITE root" ;;
  esac
fi

# --- 2. An already finished root? ---------------------------------------------------------
# One setup at a time per root (parallel CI jobs / make -j): the others wait, then reuse it.
if [ "$(id -u)" = 0 ] && command -v flock >/dev/null 2>&1; then
  mkdir -p "$(dirname "$ROOT")"
  exec 9>"$ROOT.lock"
  flock -w 3600 9 || fail "another setup holds $ROOT.lock"
fi
if [ -f "$ROOT/.bsseg-ready" ]; then
  [ "$(id -u)" = 0 ] || fail "the $SUITE root needs root (chroot); run as root"
  v="$(probe_version chroot "$ROOT" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root LANG=C.UTF-8 blender || true)"
  if [ -n "$v" ] && version_ok "$v"; then
    ensure_gui_tools "$ROOT"
    write_env chroot "$ROOT" "$v"
    exit 0
  fi
  log "existing root $ROOT does not run blender (got '${v}'); rebuilding"
  rm -f "$ROOT/.bsseg-ready"
fi

# --- 3. Build the root ---------------------------------------------------------------------
[ "$(id -u)" = 0 ] || fail "building a Debian $SUITE root needs root (debootstrap, chroot)"
command -v apt-get >/dev/null 2>&1 || fail "no apt-get: this is not a Debian-like machine"

# The mirror this machine's apt uses for its own Debian release (not -security/-updates).
mirror="${BSSEG_DEBIAN_MIRROR:-}"
if [ -z "$mirror" ]; then
  [ "$host_id" = debian ] || fail "this machine runs '$host_id', not Debian: set BSSEG_DEBIAN_MIRROR to a Debian mirror URL"
  codename="$host_codename"
  mirror="$(apt-get indextargets --format '$(SITE) $(RELEASE)' 2>/dev/null \
            | awk -v c="$codename" '$2 == c {print $1; exit}')"
  if [ -z "$mirror" ]; then  # no lists downloaded yet: refresh once and ask again
    apt-get update -q >/dev/null 2>&1 || true
    mirror="$(apt-get indextargets --format '$(SITE) $(RELEASE)' 2>/dev/null \
              | awk -v c="$codename" '$2 == c {print $1; exit}')"
  fi
fi
[ -n "$mirror" ] || fail "cannot find this machine's Debian mirror in its apt configuration"
mirror="${mirror%/}"

# apt's own proxy settings (if any) must reach debootstrap's wget/apt too.
eval "$(apt-config shell HTTP_PROXY_CONF Acquire::http::Proxy HTTPS_PROXY_CONF Acquire::https::Proxy)"
if [ -n "${HTTP_PROXY_CONF:-}" ]; then export http_proxy="$HTTP_PROXY_CONF"; fi
if [ -n "${HTTPS_PROXY_CONF:-}" ]; then export https_proxy="$HTTPS_PROXY_CONF"; fi

if ! command -v debootstrap >/dev/null 2>&1 || [ ! -e "/usr/share/debootstrap/scripts/$SUITE" ]; then
  log "installing debootstrap"
  { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends debootstrap; } \
    >/dev/null || fail "cannot install debootstrap"
fi

log "debootstrap $SUITE (minbase) into $ROOT from $mirror"
# A half-made root from an interrupted run: start over (never crossing into a mount).
if [ -e "$ROOT" ]; then
  for m in proc sys dev/pts dev/shm dev; do
    if mountpoint -q "$ROOT/$m" 2>/dev/null; then fail "$ROOT/$m is a mount point; unmount it first"; fi
  done
  rm -rf --one-file-system "$ROOT"
fi
mkdir -p "$ROOT"
t0=$(date +%s)
debootstrap --variant=minbase "$SUITE" "$ROOT" "$mirror" > "$ROOT.debootstrap.log" 2>&1 \
  || { tail -n 20 "$ROOT.debootstrap.log" >&2; fail "debootstrap failed (log: $ROOT.debootstrap.log)"; }
log "debootstrap took $(( $(date +%s) - t0 ))s"

# apt inside the root: same mirror, same proxy, no recommends, no docs/locales, no lists of DEP-11.
cat > "$ROOT/etc/apt/apt.conf.d/90bsseg" <<EOF
APT::Install-Recommends "false";
APT::Install-Suggests "false";
Acquire::Languages "none";
Acquire::Check-Valid-Until "false";
EOF
if [ -n "${HTTP_PROXY_CONF:-}" ]; then echo "Acquire::http::Proxy \"$HTTP_PROXY_CONF\";" >> "$ROOT/etc/apt/apt.conf.d/90bsseg"; fi
if [ -n "${HTTPS_PROXY_CONF:-}" ]; then echo "Acquire::https::Proxy \"$HTTPS_PROXY_CONF\";" >> "$ROOT/etc/apt/apt.conf.d/90bsseg"; fi
# A throwaway root: dpkg need not fsync every file (as Debian's own container images do).
echo force-unsafe-io > "$ROOT/etc/dpkg/dpkg.cfg.d/90bsseg-unsafe-io"
cat > "$ROOT/etc/dpkg/dpkg.cfg.d/90bsseg-nodoc" <<'EOF'
path-exclude=/usr/share/doc/*
path-exclude=/usr/share/man/*
path-exclude=/usr/share/info/*
path-exclude=/usr/share/locale/*
path-include=/usr/share/locale/locale.alias
EOF
echo "deb $mirror $SUITE main" > "$ROOT/etc/apt/sources.list"
cp /etc/resolv.conf "$ROOT/etc/resolv.conf" 2>/dev/null || true
cp /etc/hosts "$ROOT/etc/hosts" 2>/dev/null || true

t0=$(date +%s)
log "apt-get install blender python3-numpy (no recommends) in the root"
chroot "$ROOT" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin DEBIAN_FRONTEND=noninteractive \
  sh -c 'apt-get update -q && apt-get install -y -q --no-install-recommends blender python3-numpy && apt-get clean' \
  > "$ROOT.apt.log" 2>&1 \
  || { tail -n 20 "$ROOT.apt.log" >&2; fail "apt-get install blender failed in $ROOT (log: $ROOT.apt.log)"; }
log "apt-get install took $(( $(date +%s) - t0 ))s"

v="$(probe_version chroot "$ROOT" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root LANG=C.UTF-8 blender || true)"
if [ -z "$v" ] || ! version_ok "$v"; then
  chroot "$ROOT" /usr/bin/env -i PATH=/usr/bin:/bin HOME=/root blender -b --factory-startup --python-expr 'import bpy' 2>&1 | tail -n 20 >&2 || true
  fail "blender in $ROOT does not run headless (version '${v}')"
fi
touch "$ROOT/.bsseg-ready"
ensure_gui_tools "$ROOT"
write_env chroot "$ROOT" "$v"
