#!/usr/bin/env bash
# The snapshot test N times in a row (default 20) while HOGS CPU hogs (`yes > /dev/null`, default 2) load the
# machine: the proof that it does not flake on a busy machine. Needs a build (make build). Each run's folder
# (pictures, roslaunch output, the nodes' logs, the test's output) is kept in build/snapshot_stress/run_I/; the last
# line says "snapshot stress: G/N green" with the date and the CPU. Exits 1 when any run fails.
#   scripts/snapshot_stress.sh [N [HOGS]]
# ILG_GUARD=1: the view runs with test/support/small_alloc_guard.c preloaded (built here into build/guard/): small
# allocations (ILG_GUARD_SIZES, default 17-24 bytes) end before PROT_NONE guard pages, so a write past one or into a
# freed one faults on the writer's stack (raise vm.max_map_count for wide ranges). SNAPSHOT_STRESS_OUT: the runs'
# folder (default build/snapshot_stress), so that two loops can run side by side.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
N="${1:-20}"; HOGS="${2:-2}"
TEST="$ROOT/build/ws/devel/lib/interaction_lane_grid/snapshot_ros_test"
if [ ! -x "$TEST" ]; then echo "snapshot_stress: $TEST missing: make build first" >&2; exit 1; fi
export PATH="/usr/bin:$PATH"
set +u  # catkin's setup scripts read unset variables
# shellcheck disable=SC1091
source "$ROOT/build/ws/devel/setup.bash"
set -u
if [ "${ILG_GUARD:-0}" = "1" ]; then
  mkdir -p "$ROOT/build/guard"
  # Built aside and moved: a second loop may be preloading it.
  cc -shared -fPIC -O2 -o "$ROOT/build/guard/small_alloc_guard.so.$$" "$ROOT/test/support/small_alloc_guard.c" -ldl -lpthread
  mv "$ROOT/build/guard/small_alloc_guard.so.$$" "$ROOT/build/guard/small_alloc_guard.so"
  export ILG_VIEW_PREFIX="env LD_PRELOAD=$ROOT/build/guard/small_alloc_guard.so"
fi
OUT="${SNAPSHOT_STRESS_OUT:-$ROOT/build/snapshot_stress}"
rm -rf "$OUT"
mkdir -p "$OUT"

HOG_PIDS=()
cleanup() { for p in "${HOG_PIDS[@]}"; do kill "$p" 2> /dev/null || true; done; }
trap cleanup EXIT
trap "exit 130" INT TERM  # the hogs go with the script however it ends
for _ in $(seq "$HOGS"); do
  yes > /dev/null &
  HOG_PIDS+=($!)
done

green=0
for i in $(seq "$N"); do
  dir="$OUT/run_$i"
  mkdir -p "$dir"
  start=$(date +%s)
  # The test fails on a dead node and on a core file (it turns core dumps on) as well as on the picture.
  if (cd "$dir" && "$TEST" > test.out 2>&1); then
    green=$((green + 1))
    verdict=green
  else
    verdict="FAILED (see $dir/test.out)"
  fi
  echo "run $i/$N: $verdict, $(($(date +%s) - start)) s, load $(cut -d" " -f1 /proc/loadavg)"
done
cpu="$(grep -m 1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')"
echo "snapshot stress: $green/$N green, $HOGS CPU hogs, $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) x $cpu"
[ "$green" -eq "$N" ]
