#!/usr/bin/env bash
# make bench: runs every Google Benchmark in bench/ (built by the catkin workspace) and prints the medians.
# Figures go into docs/performance.md by hand, with this command and the machine they ran on.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="$ROOT/build/ws/devel/lib/interaction_lane_grid"
REPS="${BENCH_REPETITIONS:-5}"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
shopt -s nullglob
for b in "$BIN"/*_bench; do
  echo "== $(basename "$b")"
  "$b" --benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true ${BENCH_FILTER:+--benchmark_filter="$BENCH_FILTER"} 2>&1 \
    | grep -E "_median|_p99|ERROR|SKIPPED|error" || true
done
