#!/usr/bin/env bash
# The whole test suite: gtest of both C++ packages, pytest of tests/, rostest of tests/rostest.
# Installs and builds what is missing first (scripts/setup.sh). Ends with one line "N passed, N failed"
# and exits non-zero on any failure, including a suite that crashed before writing its results.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" || { echo "setup failed"; echo "0 passed, 1 failed"; exit 1; }
export VINS_SHARED_DATA="${VINS_SHARED_DATA:-$ROOT/../shared/data}"
RESULTS="$ROOT/results/tests"
rm -rf "$RESULTS"; mkdir -p "$RESULTS/gtest" "$RESULTS/rostest" "$RESULTS/fixtures"
EXPECTED=()   # result files that must exist afterwards

# shellcheck disable=SC1091
source "$ROOT/install/setup.bash"

echo "=== gtest"
for bin in $(find "$ROOT/build/feature_tracker/gtest" "$ROOT/build/vins_estimator/gtest" -maxdepth 1 -type f -perm -u+x -name '*_gtest' 2>/dev/null | sort); do
  name="$(basename "$bin")"
  echo "--- $name"
  (cd "$ROOT" && "$bin" --gtest_output="xml:$RESULTS/gtest/$name.xml") > "$RESULTS/gtest/$name.log" 2>&1
  tail -n 3 "$RESULTS/gtest/$name.log"
  EXPECTED+=("$RESULTS/gtest/$name.xml")
done

echo "=== pytest"
"$ROOT/.venv/bin/python" -m pytest -q "$ROOT/tests" --junitxml="$RESULTS/pytest.xml" -p no:cacheprovider
EXPECTED+=("$RESULTS/pytest.xml")

echo "=== rostest"
# Fixtures the rostests read: the real EuRoC excerpt converted to a bag.
if [ -d "$VINS_SHARED_DATA/euroc_micro" ]; then
  "$ROOT/.venv/bin/vins-tools" euroc2bag "$VINS_SHARED_DATA/euroc_micro" "$RESULTS/fixtures/micro.bag" --quiet \
    > "$RESULTS/fixtures/micro.log" 2>&1 || echo "euroc2bag of the excerpt failed (see $RESULTS/fixtures/micro.log)"
fi
export VINS_TEST_FIXTURES="$RESULTS/fixtures"
for t in $(find "$ROOT/tests/rostest" -name '*.test' | sort); do
  name="$(basename "$t" .test)"
  echo "--- $name"
  PATH=/usr/bin:$PATH rostest --results-filename "$name.xml" --results-base-dir "$RESULTS/rostest" "$t" \
      fixtures:="$RESULTS/fixtures" > "$RESULTS/rostest/$name.log" 2>&1
  tail -n 4 "$RESULTS/rostest/$name.log"
  EXPECTED+=("$RESULTS/rostest/$name.xml")
done

/usr/bin/python3 "$ROOT/scripts/junit_summary.py" "${EXPECTED[@]}"
