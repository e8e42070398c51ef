#!/usr/bin/env bash
# The core and its unit tests under AddressSanitizer + UndefinedBehaviorSanitizer (optional; README "Tests"): builds
# with clang in a build directory of its own (default build/sanitize; the plain CMake build of test/fuzz/CMakeLists.txt,
# which instruments every src/core/**/*.cpp, and its asan_*_test targets: the core's unit tests, not the _ros_ ones,
# which need catkin), then runs each test and reports every sanitizer finding and failing test. make fuzz runs the
# same tests through this script in its own build (SANITIZE_BUILD=build/fuzz/obj), where the fuzz targets share the
# instrumented core.
#
# Environment:
#   SANITIZE_BUILD=DIR      build directory (default build/sanitize)
#   SANITIZE_TESTS="..."    tests to build and run, e.g. "lane_grid_test simulator_test" (default: all)
#   SANITIZE_TIMEOUT=900    time one test binary may take [s] (a hang is a finding)
#   JOBS=1                  build jobs (the machine is shared)
# Exit status: non-zero when the build fails or any test fails or reports (ASan, UBSan, LeakSanitizer).
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OBJ="${SANITIZE_BUILD:-$ROOT/build/sanitize}"
JOBS="${JOBS:-1}"
TIMEOUT="${SANITIZE_TIMEOUT:-900}"
LOGS="$OBJ/logs"

"$ROOT/scripts/install_deps.sh" clang libclang-rt-14-dev || exit 1  # as make fuzz: make test needs neither

mkdir -p "$OBJ" "$LOGS"
LAUNCHER=()
if command -v ccache > /dev/null 2>&1; then
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(dirname "$ROOT")}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
  LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
if ! (cd "$OBJ" && cmake "$ROOT/test/fuzz" -DCMAKE_CXX_COMPILER=clang++ "${LAUNCHER[@]}" > "$LOGS/configure.log" 2>&1); then
  tail -n 40 "$LOGS/configure.log"
  echo "sanitize: configure failed (log $LOGS/configure.log)"
  exit 1
fi
if [ -n "${SANITIZE_TESTS:-}" ]; then
  TESTS=$SANITIZE_TESTS
else
  TESTS="$(cd "$OBJ" && make help | sed -nE 's/^\.\.\. asan_(.*)$/\1/p' | sort)"
fi
TARGETS=()
for t in $TESTS; do TARGETS+=("asan_$t"); done
echo "sanitize: building ${#TARGETS[@]} tests (clang, ASan + UBSan) in $OBJ"
if ! (cd "$OBJ" && make -j"$JOBS" "${TARGETS[@]}" > "$LOGS/build.log" 2>&1); then
  grep -E "error" "$LOGS/build.log" | head -n 20
  echo "sanitize: build failed (log $LOGS/build.log)"
  exit 1
fi

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
passed=0
failed=()
for t in $TESTS; do
  bin="$OBJ/asan_$t"
  log="$LOGS/asan_$t.log"
  opts="$ASAN_OPTIONS"
  # test/support/allocation_counter.hpp replaces operator new/delete but not the nothrow new that
  # std::get_temporary_buffer uses: ASan's nothrow new then meets the replaced delete (a mismatch of the counter,
  # not of the code under test).
  if grep -q "support/allocation_counter.hpp" "$ROOT/test/unit/$t.cpp"; then opts="$opts:alloc_dealloc_mismatch=0"; fi
  start=$(date +%s)
  if (cd "$LOGS" && ASAN_OPTIONS="$opts" timeout "$TIMEOUT" "$bin" > "$log" 2>&1); then
    passed=$((passed + 1))
    echo "sanitize: $t passed ($(($(date +%s) - start)) s)"
  else
    failed+=("$t")
    echo "sanitize: $t FAILED ($(($(date +%s) - start)) s, log $log)"
    grep -E "ERROR: AddressSanitizer|runtime error|ERROR: LeakSanitizer|SUMMARY|\[  FAILED  \]" "$log" | head -n 5
  fi
done
echo "sanitize: $passed passed, ${#failed[@]} failed ${failed[*]:-} (logs in $LOGS)"
[ ${#failed[@]} -eq 0 ]
