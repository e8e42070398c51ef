#!/usr/bin/env bash
# make fuzz: builds the libFuzzer targets and the core's unit tests with clang under ASan + UBSan (build/fuzz/obj,
# separate from the catkin build), runs the sanitized unit tests, then each fuzz target for FUZZ_SECONDS, and
# stores every crash / timeout / out-of-memory input as a regression input: test/fuzz/regressions/<target>/, one
# file per distinct stack top, named <kind>-<function>-<file_line>-<sha1 prefix>, with the sanitizer report beside
# it (<name>.txt); a finding of a kind and file_line already stored there or in test/fuzz/pending/ is reported, not
# stored again. `make test` replays those files (test/unit/fuzz_regressions_ros_test.cpp).
#
# Environment:
#   FUZZ_SECONDS=300        run time of each target [s]
#   FUZZ_TARGETS="..."      targets to run (default: osm_loader point_cloud scenario characterizer local_map)
#   FUZZ_UNIT_TESTS=1       0: skip the sanitized unit tests (and their build: only the targets are built)
#   FUZZ_STORE=DIR          where found inputs go (default test/fuzz/regressions)
#   FUZZ_MINIMIZE_SECONDS=30  time to shrink each distinct crash input before storing it (0: store as found)
#   FUZZ_BUILD=DIR          build directory (default build/fuzz/obj; build/sanitize reuses sanitize.sh's build)
#   JOBS=1                  build jobs (the machine is shared)
# Exit status: non-zero when the build fails, a sanitized unit test fails or a target found anything.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="$ROOT/build/fuzz"
OBJ="${FUZZ_BUILD:-$OUT/obj}"  # FUZZ_BUILD=build/sanitize shares scripts/sanitize.sh's instrumented core
FUZZ_SECONDS="${FUZZ_SECONDS:-300}"
FUZZ_TARGETS="${FUZZ_TARGETS:-osm_loader point_cloud scenario characterizer local_map}"
FUZZ_UNIT_TESTS="${FUZZ_UNIT_TESTS:-1}"
FUZZ_STORE="${FUZZ_STORE:-$ROOT/test/fuzz/regressions}"
FUZZ_MINIMIZE_SECONDS="${FUZZ_MINIMIZE_SECONDS:-30}"
JOBS="${JOBS:-1}"
SHARED_MAPS="$ROOT/../shared/data/maps"

# Only `make fuzz` needs clang and libFuzzer's runtime (libclang-rt-14-dev on bookworm): make test does not.
"$ROOT/scripts/install_deps.sh" clang libclang-rt-14-dev || exit 1

# Per target: the longest input, the time one input may take [s], the memory it may use [MB]. A map piece or a
# cloud of a few thousand points is enough to reach every branch; a timeout at 10 s is a hang at 10 Hz.
declare -A MAX_LEN=([osm_loader]=65536 [point_cloud]=65536 [scenario]=16384 [characterizer]=8192 [local_map]=65536)
declare -A TIMEOUT=([osm_loader]=10 [point_cloud]=10 [scenario]=10 [characterizer]=10 [local_map]=10)
declare -A RSS_MB=([osm_loader]=2048 [point_cloud]=2048 [scenario]=2048 [characterizer]=2048 [local_map]=2048)
declare -A DICT=([osm_loader]=osm.dict [scenario]=scenario.dict [local_map]=osm.dict)

mkdir -p "$OBJ" "$OUT"
OBJ="$(cd "$OBJ" && pwd)"  # absolute: the steps below run in other folders
LAUNCHER=()
if command -v ccache > /dev/null 2>&1; then
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(dirname "$ROOT")}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
  LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
echo "fuzz: building (clang, ASan + UBSan + libFuzzer) in $OBJ"
# Without the sanitized unit tests only the targets (and the seed writer) are built: the tests are most of the build.
MAKE_TARGETS=()
if [ "$FUZZ_UNIT_TESTS" = "0" ]; then
  for target in $FUZZ_TARGETS; do MAKE_TARGETS+=("fuzz_$target"); done
  MAKE_TARGETS+=(fuzz_write_seeds)
fi
if ! (cd "$OBJ" && cmake "$ROOT/test/fuzz" -DCMAKE_CXX_COMPILER=clang++ "${LAUNCHER[@]}" > "$OUT/configure.log" 2>&1 &&
  make -j"$JOBS" "${MAKE_TARGETS[@]}" > "$OUT/build.log" 2>&1); then
  tail -n 40 "$OUT/configure.log" "$OUT/build.log"
  echo "fuzz: build failed (logs in $OUT)"
  exit 1
fi

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0

# ---------------------------------------------------------------- the core's unit tests under the sanitizers
# scripts/sanitize.sh in this build (its tests are built above: make is a no-op there).
if [ "$FUZZ_UNIT_TESTS" != "0" ]; then
  SANITIZE_BUILD="$OBJ" JOBS="$JOBS" "$ROOT/scripts/sanitize.sh" || status=1
fi

# ---------------------------------------------------------------- regression inputs under the sanitizers
# make test replays them in the gcc build, which cannot see undefined behaviour that has no visible effect (a
# float-to-int overflow that happens to give a harmless value): the sanitized targets can.
for target in $FUZZ_TARGETS; do
  dir="$ROOT/test/fuzz/regressions/$target"
  [ -d "$dir" ] || continue
  for f in "$dir"/*; do
    case "$f" in *.txt | *.md | */.gitkeep) continue ;; esac
    [ -f "$f" ] || continue
    if ! (cd "$OUT" && "$OBJ/fuzz_$target" -timeout="${TIMEOUT[$target]}" -rss_limit_mb="${RSS_MB[$target]}" \
      -malloc_limit_mb="${RSS_MB[$target]}" "$f") > "$OUT/replay.log" 2>&1; then
      echo "fuzz: regression input fails under the sanitizers: ${f#$ROOT/}"
      grep -E "ERROR:|runtime error|what\(\)" "$OUT/replay.log" | head -n 3
      status=1
    fi
  done
done

# ---------------------------------------------------------------- seeds
SEEDS="$OUT/seeds"
rm -rf "$SEEDS"
"$OBJ/fuzz_write_seeds" "$SEEDS" || exit 1
mkdir -p "$SEEDS/scenario" "$SEEDS/osm_loader"
cp "$ROOT"/scenarios/*.yaml "$SEEDS/scenario/"
if ls "$SHARED_MAPS"/*.osm > /dev/null 2>&1; then
  python3 "$ROOT/test/fuzz/osm_pieces.py" "$SEEDS/osm_loader" "$SHARED_MAPS"/*.osm || exit 1
else
  echo "fuzz: $SHARED_MAPS not found: OSM seeds are the built-in maps and test/fuzz/seeds only"
fi
# The OSM seeds again as local-map inputs whose map goes through the loader.
"$OBJ/fuzz_write_seeds" --wrap-local-map "$SEEDS/osm_loader" "$SEEDS/local_map" || exit 1

# Name of a found input: function-file_line of the first stack frame in the project's core / ROS glue sources, else
# in the fuzz target itself (an InvariantViolation's throw site), else the first symbolised one; for a UBSan report
# the file_line is the one it names.
stack_top() {
  local report="$1" frame="" frames
  frames="$(grep -E "^ +#[0-9]+ 0x[0-9a-f]+ in .*:[0-9]+(:[0-9]+)?$" "$report")"
  for where in "/(src/(core|ros)|include/interaction_lane_grid)/" "/test/fuzz/" "."; do
    frame="$(echo "$frames" | grep -E "$where" | grep -vE "LLVMFuzzerTestOneInput|compiler-rt|/sanitizer_common/" |
      head -n 1)"
    [ -n "$frame" ] && break
  done
  local fn file ub
  fn="$(echo "$frame" | sed -E 's/^ +#[0-9]+ 0x[0-9a-f]+ in //; s/\(anonymous namespace\)/anon/g; s/\(.*//; s/<.*//;
    s/ .*//; s/.*:://; s/[^A-Za-z0-9_]/_/g')"
  file="$(echo "$frame" | grep -oE '[A-Za-z0-9_]+\.(cpp|hpp|h|cc):[0-9]+' | tail -n 1 | tr ':.' '__')"
  ub="$(grep -oE '[A-Za-z0-9_]+\.(cpp|hpp|h|cc):[0-9]+:[0-9]+: runtime error' "$report" | head -n 1 | cut -d: -f1,2)"
  [ -n "$ub" ] && file="$(echo "$ub" | tr ':.' '__')"
  echo "${fn:-unknown}-${file:-nofile}"
}

# ---------------------------------------------------------------- fuzzing
for target in $FUZZ_TARGETS; do
  bin="$OBJ/fuzz_$target"
  [ -x "$bin" ] || { echo "fuzz: no target $target"; status=1; continue; }
  corpus="$OUT/corpus/$target"
  artifacts="$OUT/artifacts/$target"
  rm -rf "$artifacts"
  mkdir -p "$corpus" "$artifacts"
  dirs=("$corpus" "$SEEDS/$target")
  for d in "$ROOT/test/fuzz/seeds/$target" "$ROOT/test/fuzz/regressions/$target"; do [ -d "$d" ] && dirs+=("$d"); done
  opts=(-max_total_time="$FUZZ_SECONDS" -max_len="${MAX_LEN[$target]}" -timeout="${TIMEOUT[$target]}"
    -rss_limit_mb="${RSS_MB[$target]}" -malloc_limit_mb="${RSS_MB[$target]}" -artifact_prefix="$artifacts/"
    -print_final_stats=1)
  [ -n "${DICT[$target]:-}" ] && opts+=(-dict="$ROOT/test/fuzz/${DICT[$target]}")
  echo "fuzz: $target for ${FUZZ_SECONDS} s (log $OUT/$target.log)"
  # One fork keeps fuzzing after a crash, so one run collects every input class it finds; the corpus grows across
  # runs in build/fuzz/corpus.
  (cd "$artifacts" && "$bin" "${opts[@]}" -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 "${dirs[@]}") \
    > "$OUT/$target.log" 2>&1
  grep -E "^#[0-9]+.*DONE|stat::number_of_executed_units|cov:" "$OUT/$target.log" | tail -n 1
  declare -A seen=()
  found=0
  for a in "$artifacts"/crash-* "$artifacts"/timeout-* "$artifacts"/oom-* "$artifacts"/leak-* "$artifacts"/slow-unit-*; do
    [ -f "$a" ] || continue
    case "$(basename "$a")" in *.*) continue ;; esac  # this loop's own .report / .min files
    kind="$(basename "$a" | cut -d- -f1)"
    report="$a.report"
    (cd "$artifacts" && "$bin" -timeout="${TIMEOUT[$target]}" -rss_limit_mb="${RSS_MB[$target]}" \
      -malloc_limit_mb="${RSS_MB[$target]}" "$a") > "$report" 2>&1
    top="$(stack_top "$report")"
    key="$kind-$top"
    if [ -n "${seen[$key]:-}" ]; then continue; fi
    seen[$key]=1
    input="$a"
    if [ "$kind" = "crash" ] && [ "$FUZZ_MINIMIZE_SECONDS" != "0" ]; then
      (cd "$artifacts" && "$bin" -minimize_crash=1 -max_total_time="$FUZZ_MINIMIZE_SECONDS" \
        -exact_artifact_path="$a.min" "$a") > "$a.min.log" 2>&1
      if [ -s "$a.min" ]; then
        (cd "$artifacts" && "$bin" "$a.min") > "$a.min.report" 2>&1
        [ "$(stack_top "$a.min.report")" = "$top" ] && input="$a.min" && report="$a.min.report"
      fi
    fi
    found=$((found + 1))
    # Known already (same kind at the same file_line): stored by an earlier run, or pending a fix.
    known=""
    for k in "$FUZZ_STORE/$target/$kind"-*-"${top##*-}"-* "$ROOT/test/fuzz/pending/$target/$kind"-*-"${top##*-}"-*; do
      [ -f "$k" ] && known="$k" && break
    done
    if [ -n "$known" ]; then
      echo "fuzz: $target: $kind at $top, known: ${known#$ROOT/}"
      continue
    fi
    mkdir -p "$FUZZ_STORE/$target"
    name="$key-$(sha1sum "$input" | cut -c1-8)"
    cp "$input" "$FUZZ_STORE/$target/$name"
    grep -vE "^(INFO|MERGE|#[0-9]+|Running|Executed|\*\*\*)" "$report" | head -n 60 > "$FUZZ_STORE/$target/$name.txt"
    echo "fuzz: $target: $kind at $top -> ${FUZZ_STORE#$ROOT/}/$target/$name"
  done
  unset seen
  [ $found -eq 0 ] && echo "fuzz: $target: nothing found" || status=1
done
exit $status
