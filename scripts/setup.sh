#!/usr/bin/env bash
# Idempotent installer used by both README commands:
#   1. Debian packages listed in scripts/apt-packages.txt (apt-get update only when something is missing),
#   2. the tools venv .venv (Debian's python3, kept apart from Debian's ROS numpy), with vins_py_tools installed,
#   3. colcon build of the catkin workspace (2 jobs, Release), skipped when no source file changed.
# A second run with nothing changed takes a few seconds and says "up to date".
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
STAMPS="$ROOT/.setup"
mkdir -p "$STAMPS"
log() { echo "[setup] $*"; }

# --- 1. Debian packages -------------------------------------------------------------------------
mapfile -t WANT < <(grep -v '^\s*#' "$ROOT/scripts/apt-packages.txt" | sed 's/\s.*//' | grep -v '^$')
MISSING=()
for p in "${WANT[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || MISSING+=("$p")
done
if ((${#MISSING[@]})); then
  log "installing ${#MISSING[@]} Debian packages: ${MISSING[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q "${MISSING[@]}"
else
  log "Debian packages: up to date (${#WANT[@]} listed)"
fi

# --- 2. tools venv -------------------------------------------------------------------------------
VENV="$ROOT/.venv"
PYHASH="$(sha1sum "$ROOT/src/vins_py_tools/pyproject.toml" | cut -c1-40)"
if [ ! -x "$VENV/bin/python" ] || [ "$(cat "$STAMPS/venv" 2>/dev/null)" != "$PYHASH" ]; then
  log "creating tools venv in .venv"
  /usr/bin/python3 -m venv "$VENV"
  "$VENV/bin/python" -m pip install -q --upgrade pip
  "$VENV/bin/python" -m pip install -q -e "$ROOT/src/vins_py_tools[test]"
  echo "$PYHASH" > "$STAMPS/venv"
else
  log "tools venv: up to date"
fi

# --- 3. colcon build -----------------------------------------------------------------------------
# VINS_ARCH (environment) sets -march of the C++ packages: unset = "native" (src/vins_core/cmake/vins_build.cmake),
# empty = the compiler's generic target, for binaries that must run on another CPU. It is part of the build's stamp.
ARCH="${VINS_ARCH-native}"
SRCHASH="$( (cd "$ROOT" && { find src config launch -type f ! -name '*.pyc' ! -path '*/__pycache__/*' -printf '%P %s %T@\n' | sort; echo "arch $ARCH"; } | sha1sum) | cut -c1-40)"
if [ -f "$ROOT/install/setup.bash" ] && [ "$(cat "$STAMPS/build" 2>/dev/null)" = "$SRCHASH" ]; then
  log "colcon build: up to date"
else
  log "colcon build (2 jobs, Release)"
  # ccache (scripts/apt-packages.txt) serves unchanged translation units from ~/.cache/ccache, also to another
  # clone: CCACHE_BASEDIR makes the paths under this checkout relative in its keys. A first build is a full one.
  LAUNCHER=()
  command -v ccache > /dev/null && LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
  (cd "$ROOT" && PATH=/usr/bin:$PATH MAKEFLAGS=-j2 CCACHE_BASEDIR="$ROOT" colcon build \
      --base-paths src --parallel-workers 2 --event-handlers console_cohesion- status- \
      --cmake-args -DCMAKE_BUILD_TYPE=Release -DCATKIN_ENABLE_TESTING=ON "${LAUNCHER[@]}" "-DVINS_ARCH=$ARCH")
  echo "$SRCHASH" > "$STAMPS/build"
fi
log "ready: source $ROOT/install/setup.bash; tools in $VENV/bin (vins-tools)"
