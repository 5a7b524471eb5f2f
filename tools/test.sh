#!/usr/bin/env bash
# Every test, from a fresh Debian 12 machine: set-up, static checks, pytest (tier 1, no roscore),
# then gtests and rostests (tiers 1-3) through catkin. Exits non-zero on any failure or skip.
set -uo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/tools/setup.sh" || exit 1
# shellcheck disable=SC1091
source "$REPO/tools/env.sh"
cd "$REPO"
RESULTS="$OBS_WS/test_results_all"
rm -rf "$RESULTS" "$OBS_WS/build/test_results"
mkdir -p "$RESULTS"
status=0

echo "== static checks"
ruff check --quiet . || status=1
ruff format --check --quiet . || { echo "ruff format: run 'ruff format .'"; status=1; }
mapfile -t cxx < <(git ls-files '*.cpp' '*.h' '*.hpp')
if [ "${#cxx[@]}" -gt 0 ]; then
  clang-format --dry-run -Werror "${cxx[@]}" || { echo "clang-format: run tools/format.sh"; status=1; }
fi
python tools/generate_urdf.py --check || status=1

echo "== pytest (tier 1: pure cores, no roscore)"
python -m pytest -q -p no:cacheprovider --junitxml="$RESULTS/pytest.xml" test/unit
rc=$?
[ $rc -eq 0 ] || status=1

echo "== catkin run_tests (gtest, rostest)"
# Build in parallel, run one test at a time: several rostests time 500 Hz streams, and two of them
# sharing 2 cores made those timings flaky.
(cd "$OBS_WS" && catkin_make tests -j"$(nproc)" >"$OBS_WS/run_tests.log" 2>&1 &&
  catkin_make run_tests -j1 >>"$OBS_WS/run_tests.log" 2>&1) || {
  tail -60 "$OBS_WS/run_tests.log"; status=1; }
if [ -d "$OBS_WS/build/test_results" ]; then
  catkin_test_results --verbose "$OBS_WS/build/test_results" >"$OBS_WS/catkin_test_results.log" 2>&1 || status=1
  grep -v '^$' "$OBS_WS/catkin_test_results.log" | tail -25
  cp -r "$OBS_WS/build/test_results" "$RESULTS/catkin"
fi

python tools/junit_summary.py "$RESULTS" || status=1
exit $status
