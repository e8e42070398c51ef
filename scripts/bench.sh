#!/usr/bin/env bash
# make bench: every Google Benchmark in bench/ (medians), the end-to-end latency runs on the T-intersection (with
# transport, and inside the manager: 300 clouds, BENCH_SCANS), and the
# RViz display load picture (build/bench/rviz_load.png).
# Figures go into docs/performance.md by hand, with this command and the machine they ran on; the speed targets
# of bench/targets.tsv are printed beside their figures (scripts/bench_targets.py).
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="$ROOT/build/ws/devel/lib/interaction_lane_grid"
REPS="${BENCH_REPETITIONS:-5}"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1-3 /proc/loadavg)"
shopt -s nullglob
JSON_DIR="$ROOT/build/bench/json"
rm -rf "$JSON_DIR" && mkdir -p "$JSON_DIR"
for b in "$BIN"/*_bench; do
  [ "$(basename "$b")" = latency_bench ] && continue
  echo "== $(basename "$b")"
  "$b" --benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true ${BENCH_FILTER:+--benchmark_filter="$BENCH_FILTER"} \
    --benchmark_out="$JSON_DIR/$(basename "$b").json" --benchmark_out_format=json 2>&1 \
    | grep -E "_median|_BigO|ERROR|SKIPPED|error" || true
done
# Each target beside its figure, and which are missed (bench/targets.tsv).
python3 "$ROOT/scripts/bench_targets.py" "$ROOT/bench/targets.tsv" "$JSON_DIR" || true
export PATH="/usr/bin:$PATH" ROS_HOME="${ROS_HOME:-$ROOT/build/ros_home}"
# shellcheck disable=SC1091
source "$ROOT/build/ws/devel/setup.bash"
mkdir -p "$ROOT/build/bench"
"$BIN/simulate_scenario" - "$ROOT/scenarios/t_intersection.yaml" "$ROOT/build/bench/t_intersection.bag" --no-truth-grid
PORT="${BENCH_MASTER_PORT:-11511}"
ROS_MASTER_URI="http://localhost:$PORT" roslaunch -p "$PORT" interaction_lane_grid latency.launch \
  bag:="$ROOT/build/bench/t_intersection.bag" 2>&1 | grep -A2 "^latency_bench" || true
# The same inside the manager (transport out of the figure), 300 clouds: the bag looped by the LatencyPlayer nodelet.
ROS_MASTER_URI="http://localhost:$PORT" roslaunch -p "$PORT" interaction_lane_grid latency.launch mode:=in_manager \
  scans:="${BENCH_SCANS:-300}" bag:="$ROOT/build/bench/t_intersection.bag" 2>&1 | grep -A2 "^latency_bench (in" || true
# The RViz LaneGrid display at 1,953 cells and 10 Hz: read its Update status in the picture.
if command -v Xvfb > /dev/null && command -v import > /dev/null; then
  "$ROOT/scripts/rviz_load.sh" "$ROOT/build/bench/rviz_load.png" 25 10
fi
