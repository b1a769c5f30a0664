#!/usr/bin/env bash
# The whole test suite: gtest of the C++ packages, pytest of tests/, rostest of tests/rostest.
# Installs and builds what is missing first (scripts/setup.sh). Ends with one line "N passed, N failed"
# and exits non-zero on any failure, including a suite that crashed before writing its results.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" || { echo "setup failed"; echo "0 passed, 1 failed"; exit 1; }
export VINS_SHARED_DATA="${VINS_SHARED_DATA:-$ROOT/../shared/data}"
RESULTS="$ROOT/results/tests"
rm -rf "$RESULTS"; mkdir -p "$RESULTS/gtest" "$RESULTS/rostest" "$RESULTS/fixtures"
EXPECTED=()   # result files that must exist afterwards

# colcon's setup scripts read unset variables (COLCON_TRACE, ...): source them without -u.
set +u
# shellcheck disable=SC1091
source "$ROOT/install/setup.bash"
set -u

echo "=== gtest"
for bin in $(find "$ROOT/build/vins_core/gtest" "$ROOT/build/feature_tracker/gtest" "$ROOT/build/vins_estimator/gtest" -maxdepth 1 -type f -perm -u+x -name '*_gtest' 2>/dev/null | sort); do
  name="$(basename "$bin")"
  echo "--- $name"
  (cd "$ROOT" && "$bin" --gtest_output="xml:$RESULTS/gtest/$name.xml") > "$RESULTS/gtest/$name.log" 2>&1
  tail -n 3 "$RESULTS/gtest/$name.log"
  EXPECTED+=("$RESULTS/gtest/$name.xml")
done

echo "=== fixtures"
# Fixtures of the rostests and of tests/test_offline_checksum.py (rendered before pytest so that it finds them):
# the real EuRoC excerpt converted to a bag.
if [ -d "$VINS_SHARED_DATA/euroc_micro" ]; then
  "$ROOT/.venv/bin/vins-tools" euroc2bag "$VINS_SHARED_DATA/euroc_micro" "$RESULTS/fixtures/micro.bag" --quiet \
    > "$RESULTS/fixtures/micro.log" 2>&1 || echo "euroc2bag of the excerpt failed (see $RESULTS/fixtures/micro.log)"
fi
# Synthetic sequences of the pipeline rostests (vins-tools simulate: OUT/sim.bag + OUT/sim.gt.tum). Rendering takes
# minutes, so they are cached in results/fixture_cache under a key of the simulator's sources, the config and the
# arguments: an unchanged simulator reuses them, any change renders again.
sim_fixture() {  # NAME SIMULATE-ARGS...
  local name="$1"; shift
  local key cache
  key="$( (cat "$ROOT"/src/vins_py_tools/vins_py_tools/sim/*.py "$ROOT"/src/vins_py_tools/vins_py_tools/dataset/*.py \
           "$ROOT/config/euroc/euroc_stereo_imu.yaml"; echo "$*") | sha1sum | cut -c1-12)"
  cache="$ROOT/results/fixture_cache/$name-$key"
  if [ ! -f "$cache/manifest.json" ]; then  # written last (a --no-bag fixture has no sim.bag)
    rm -rf "$ROOT/results/fixture_cache/$name-"*
    mkdir -p "$ROOT/results/fixture_cache"
    if "$ROOT/.venv/bin/vins-tools" simulate "$cache.tmp" "$@" --overwrite --quiet > "$RESULTS/fixtures/$name.log" 2>&1; then
      mv "$cache.tmp" "$cache"
    else
      echo "simulate $name failed (see $RESULTS/fixtures/$name.log)"; rm -rf "$cache.tmp"; return 0
    fi
  fi
  ln -sfn "$cache" "$RESULTS/fixtures/$name"
}
# Renders are single-threaded: two at a time on the 2 cores (each fixture has its own cache folder and log).
wait_for_slot() { while [ "$(jobs -rp | wc -l)" -ge 2 ]; do wait -n; done; }
sim_fixture_bg() {
  wait_for_slot
  sim_fixture "$@" &
}
# The renders in results/sim_cache that several tests share, made here beside the fixtures rather than by the first
# test that needs one: the embedded default with its bag (demo, checksum, hover, offline-runner and real-data tests)
# and soak_loop (tests/test_soak.py, the soak's seed 1). Started first: they are the longest renders.
sim_cache_bg() {  # NAME PYTHON-STATEMENT
  wait_for_slot
  ( "$ROOT/.venv/bin/python" -c "from vins_py_tools import demo; from vins_py_tools.bench import accuracy; $2" \
      > "$RESULTS/fixtures/sim_cache_$1.log" 2>&1 \
    || echo "rendering $1 into results/sim_cache failed (see $RESULTS/fixtures/sim_cache_$1.log)" ) &
}
sim_cache_bg embedded_default \
    "demo.simulate_default(accuracy.SIM_CACHE, demo.DEFAULT_SEED, None, need_bag=True)"
sim_cache_bg soak_loop \
    "accuracy.ensure_sequence(accuracy.Sequence('soak_loop', 'soak_loop', 'builtin'), 1, None, accuracy.SIM_CACHE, quiet=True, bag=False)"
if [ -d "$VINS_SHARED_DATA/euroc_groundtruth" ]; then
  sim_fixture_bg v1_02_synth --trajectory "$VINS_SHARED_DATA/euroc_groundtruth/V1_02_medium.txt" --duration 40 \
      --seed 2 --imu synthetic
  sim_fixture_bg v1_01_real_imu --trajectory "$VINS_SHARED_DATA/euroc_groundtruth/V1_01_easy.csv" --duration 60 \
      --seed 3 --imu real --real-imu "$VINS_SHARED_DATA/euroc_micro/mav0/imu0/data.csv"
fi
# Issue 12: the built-in hover (take-off, 30 s of hover, the start of the flight), tests/test_hover_standstill.py.
sim_fixture_bg hover --builtin hover --duration 40 --seed 4 --imu synthetic
# tests/test_time_offset.py: 14 s of the built-in fast flight with the camera stamps shifted by td (issue 12).
# Six seeds (the ATE is compared as a mean over seeds: a single render's ATE moves by 20-40 %).
for seed in 4 5 6 7 8 9; do
  for td in 0 -0.010 0.005 0.015; do
    sim_fixture_bg "td_fast_${td}_s$seed" --builtin fast --start 2 --duration 14 --seed "$seed" --no-bag \
        --time-offset "$td"
  done
done
wait
export VINS_TEST_FIXTURES="$RESULTS/fixtures"

echo "=== pytest"
"$ROOT/.venv/bin/python" -m pytest -q "$ROOT/tests" --junitxml="$RESULTS/pytest.xml" -p no:cacheprovider
EXPECTED+=("$RESULTS/pytest.xml")

echo "=== rostest"
for t in $(find "$ROOT/tests/rostest" -name '*.test' | sort); do
  name="$(basename "$t" .test)"
  out="$RESULTS/rostest/$name"
  mkdir -p "$out"
  echo "--- $name"
  # tests/rostest is in no package: name vins_py_tools as the owner so rostest resolves it.
  PATH=/usr/bin:$PATH rostest --package vins_py_tools --pkgdir "$ROOT/src/vins_py_tools" \
      --results-base-dir "$out" "$t" fixtures:="$RESULTS/fixtures" > "$out/rostest.log" 2>&1
  rc=$?
  tail -n 4 "$out/rostest.log"
  # Per-case results are in rosunit-*.xml; a non-zero exit (e.g. a required node died) is one more failure.
  found=$(find "$out" -name 'rosunit-*.xml' | sort)
  if [ -z "$found" ]; then EXPECTED+=("$out/rosunit-$name.xml"); else for f in $found; do EXPECTED+=("$f"); done; fi
  if [ "$rc" -ne 0 ]; then
    printf '<testsuite name="%s"><testcase classname="rostest" name="%s_exit_code"><failure message="rostest exited %s"/></testcase></testsuite>\n' \
      "$name" "$name" "$rc" > "$out/exit-code.xml"
    EXPECTED+=("$out/exit-code.xml")
  fi
done

/usr/bin/python3 "$ROOT/scripts/junit_summary.py" "${EXPECTED[@]}"
