#!/usr/bin/env bash
# Builds, runs every gtest and rostest, gates on catkin_test_results, and ends with "N passed, N failed".
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="$ROOT/build/ws"
export PATH="/usr/bin:$PATH"
export ROS_HOME="${ROS_HOME:-$ROOT/build/ros_home}"
export ROS_LOG_DIR="${ROS_LOG_DIR:-$ROS_HOME/log}"

if ! "$ROOT/scripts/build.sh" all tests; then
  echo "build failed"
  echo "0 passed, 1 failed"
  exit 1
fi
# Drop results of earlier runs so a test that no longer runs cannot pass on an old file.
rm -rf "$WS/build/test_results"
JOBS="${JOBS:-$(nproc)}"
(cd "$WS" && catkin_make run_tests -j1) > "$ROOT/build/run_tests.log" 2>&1
run_rc=$?
grep -E "^\[ *(RUN|  *OK|  FAILED|  SKIPPED|  PASSED) *\]|^\[(ROSTEST|ROSUNIT)\]|FAILURE|Error|error:" \
  "$ROOT/build/run_tests.log" | grep -vE "^\[ RUN" | tail -n 400 || true

results="$WS/build/test_results"
summary=$(catkin_test_results --all "$results" 2>&1 | tail -n 1)
rc_results=0
catkin_test_results "$results" > "$ROOT/build/test_results.txt" 2>&1 || rc_results=$?
catkin_test_results --verbose "$results" 2>&1 | grep -E "^(Failure|Error)|FAILURE" | head -n 60 || true
echo "$summary"
# "Summary: T tests, E errors, F failures, S skipped"
read -r total errors failures skipped < <(echo "$summary" | sed -E 's/[^0-9]+/ /g')
total=${total:-0}; errors=${errors:-0}; failures=${failures:-0}; skipped=${skipped:-0}
failed=$((errors + failures))
passed=$((total - failed - skipped))
if [ "$total" -eq 0 ]; then failed=$((failed + 1)); echo "no test results found"; fi
if [ $run_rc -ne 0 ] && [ $failed -eq 0 ]; then failed=1; echo "catkin_make run_tests exited with $run_rc"; fi
echo "$passed passed, $failed failed, $skipped skipped"
[ $failed -eq 0 ] && [ $rc_results -eq 0 ]
