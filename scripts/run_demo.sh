#!/usr/bin/env bash
# The main job (README's first command): install/build what is missing (scripts/setup.sh, idempotent), then
# `vins-tools demo`: generate the embedded default (simulator built-in hover_then_fly, fixed seed, cached in
# results/demo_input), run VINS-Stereo through launch/vins_stereo_bag.launch, evaluate, write results/demo/report.md
# with plots, print a one-screen summary. Options go to `vins-tools demo` (--bag FILE | --asl DIR [--gt FILE],
# --offline, --rate R, --out DIR; `vins-tools demo --help`).
#
# No process outlives this script: the demo runs every child in its own session and ends each process of their
# trees by pid on exit, Ctrl-C, SIGTERM or SIGHUP; the trap below forwards those signals to the demo and waits.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

# VINS_DEMO_SKIP_SETUP=1: tests of this script's signal handling, which must not build the workspace
[ "${VINS_DEMO_SKIP_SETUP:-0}" = 1 ] || "$ROOT/scripts/setup.sh"

export VINS_SHARED_DATA="${VINS_SHARED_DATA:-$ROOT/../shared/data}"
export MPLBACKEND=Agg
# the demo in the background of this shell so that the trap runs while it works; it ignores no signal itself
"$ROOT/.venv/bin/vins-tools" demo "$@" &
DEMO=$!
forward() { kill -"$1" "$DEMO" 2>/dev/null || true; }
trap 'forward INT' INT
trap 'forward TERM' TERM
trap 'forward HUP' HUP
set +e
while :; do
  wait "$DEMO"; rc=$?
  # wait returns early (>128) when a trapped signal arrives; go on waiting until the demo has cleaned up
  kill -0 "$DEMO" 2>/dev/null || break
done
exit "$rc"
