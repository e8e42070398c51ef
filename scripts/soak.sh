#!/usr/bin/env bash
# make soak: the whole stack in its nodelet manager (simulated time) fed by a scenario bag played in a loop, first at
# 2x then at 5x the sensor rate, SOAK_SECONDS in all (default 600, half per rate). Every 10 s: the manager's RSS and
# the rates of the cloud and of every stage's output; every cloud is matched with its LaneGrid (dropped frames,
# latency percentiles). Fails on memory growth over 5 % within a rate's phase (after a warm-up), on any dropped frame
# at 2x, or on a dead nodelet (a stage silent while clouds arrive, or the manager gone). Not part of make test.
# Output: build/soak/soak.log and build/soak/samples.csv. Own ROS master on SOAK_MASTER_PORT (default 11611).
# SOAK_NICE (default empty: none): the soak's processes run at this nice value, e.g. -10, as a car runs its perception
# above best-effort work on a shared machine (a negative value needs root): the stack (roslaunch and every process
# it starts, the manager included), the master, the bag player (the sensors and localization: starved, it left the
# tf silent for over 1 s) and the monitor (the instrument: starved, its queues lose grids and it counts false drops).
# SOAK_LOOP_GAP (default 0: none; e.g. 0.5 s of bag time): the player pauses this long between loops
# (scripts/soak_loop_gap.py). It kept the last cloud of a loop out of flight when the next loop's first /tf, 8 s back
# in time, cleared the stack's tf buffers (docs/soak.md); the tf feeds now keep the pre-jump transforms for it.
#   SOAK_SECONDS=3600 make soak        SOAK_SCENARIO=scenarios/roundabout.yaml SOAK_MAP=builtin:roundabout SOAK_GOAL=3032
#   SOAK_NICE=-10 SOAK_SECONDS=3600 make soak
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="$ROOT/build/ws/devel/lib/interaction_lane_grid"
TOTAL="${SOAK_SECONDS:-600}"
SCENARIO="${SOAK_SCENARIO:-$ROOT/scenarios/t_intersection.yaml}"
MAP="${SOAK_MAP:-builtin:t_intersection}"
GOAL="${SOAK_GOAL:-1013}"
RATES="${SOAK_RATES:-2 5}"
PORT="${SOAK_MASTER_PORT:-11611}"
NICE="${SOAK_NICE:-}"
GAP="${SOAK_LOOP_GAP:-0}"
OUT="$ROOT/build/soak"
mkdir -p "$OUT"
rm -f "$OUT/samples.csv"
export PATH="/usr/bin:$PATH" ROS_HOME="${ROS_HOME:-$ROOT/build/ros_home}" ROS_MASTER_URI="http://localhost:$PORT"
export ROS_LOG_DIR="${ROS_LOG_DIR:-$ROS_HOME/log}"
# shellcheck disable=SC1091
source "$ROOT/build/ws/devel/setup.bash"
exec > >(tee "$OUT/soak.log") 2>&1
echo "soak: $TOTAL s at rates ${RATES}x of $SCENARIO ($MAP, goal $GOAL); $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "soak: started $(date -u '+%Y-%m-%d %H:%M:%S UTC'), commit $(git -C "$ROOT" rev-parse --short HEAD)"
# Another master on the port would mix another run's nodes (or a helper's test) into this one: refuse.
if rosnode list > /dev/null 2>&1; then
  echo "soak: FAIL: a ROS master already answers on $ROS_MASTER_URI (set SOAK_MASTER_PORT)"
  exit 1
fi
prio=()
if [ -n "$NICE" ]; then
  [[ "$NICE" =~ ^-?[0-9]+$ ]] || { echo "soak: FAIL: SOAK_NICE=$NICE is not an integer"; exit 1; }
  prio=(nice -n "$NICE")
  echo "soak: the stack, the master, the player and the monitor run at nice $NICE"
fi
"$BIN/simulate_scenario" - "$SCENARIO" "$OUT/scenario.bag" --no-truth-grid
if [ "$GAP" != "0" ]; then python3 "$ROOT/scripts/soak_loop_gap.py" "$OUT/scenario.bag" "$GAP"; fi

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -INT "$p" 2> /dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2> /dev/null || true; done
}
trap cleanup EXIT
"${prio[@]}" roscore -p "$PORT" > "$OUT/roscore.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do rosparam list > /dev/null 2>&1 && break; sleep 0.2; done
rosparam set use_sim_time true
"${prio[@]}" roslaunch -p "$PORT" interaction_lane_grid stack.launch map:="$MAP" goal_lanelet:="$GOAL" > "$OUT/stack.log" 2>&1 &
pids+=($!)
manager_pid=""
for _ in $(seq 150); do
  manager_pid=$(rosnode info /ilg_manager 2> /dev/null | sed -n 's/^Pid: //p')
  [ -n "$manager_pid" ] && break
  sleep 0.2
done
[ -n "$manager_pid" ] || { echo "soak: FAIL: no nodelet manager"; exit 1; }
echo "soak: manager pid $manager_pid, nice $(ps -o ni= -p "$manager_pid" | tr -d ' ')"

# The player binary itself: `rosbag play` is a Python wrapper whose child would outlive a kill of the wrapper.
PLAY="$(catkin_find --first-only --libexec rosbag play)"
n=$(echo "$RATES" | wc -w)
per=$((TOTAL / n))
warmup=$((per / 5 < 60 ? per / 5 : 60))
failed=0
for r in $RATES; do
  "${prio[@]}" "$PLAY" --clock -l -q -r "$r" "$OUT/scenario.bag" > "$OUT/play_${r}x.log" 2>&1 &
  player=$!
  pids+=("$player")
  drops=""
  [ "$r" = 2 ] && drops="--no-drops"
  if ! "${prio[@]}" python3 "$ROOT/scripts/soak_monitor.py" --pid "$manager_pid" --seconds "$per" --label "${r}x" \
    --csv "$OUT/samples.csv" --warmup "$warmup" $drops; then
    failed=1
  fi
  kill "$player" 2> /dev/null || true
  wait "$player" 2> /dev/null || true
  sleep 2
done
echo "soak: finished $(date -u '+%Y-%m-%d %H:%M:%S UTC'); samples in $OUT/samples.csv"
if [ $failed -ne 0 ]; then
  echo "soak: FAILED"
  exit 1
fi
echo "soak: passed"
