#!/usr/bin/env bash
# A fast reproducer for the four-panel view's start-up crash (issue 18, docs/snapshot_stress.md): one Xvfb, one
# master, the stack and the T-intersection bag (looped, 0.15x, as the snapshot test plays it) stay up while
# four_panel_view is started N times in a row, each for SECONDS (default 8: the crash came in the first frames), then
# stopped with SIGINT as roslaunch does. HOGS `yes > /dev/null` (default 2) load the machine. A start-up that dies by
# a signal, exits non-zero or leaves a core file counts as a crash; its folder (core, output) is kept in
# build/snapshot_startup_stress/run_I/. Last line: "startup stress: C crashes in N start-ups". Exits 1 on any crash.
#   scripts/snapshot_startup_stress.sh [N [HOGS [SECONDS]]]
# Environment: STARTUP_STRESS_CAPTURE (1: keep a screenshot of every start-up), ILG_VIEW_PREFIX (a command before
# four_panel_view, e.g. "env LD_PRELOAD=..."), ILG_GALLIUM_DRIVER (softpipe) and ILG_XVFB_SHM as in scripts/snapshot.sh,
# STARTUP_STRESS_PORT (master port, 12311), STARTUP_STRESS_CLICKS (1: while the view is up, xdotool goes round the four
# views pressing `s` (Select tool: RViz re-creates its picking textures at 512 x 512), clicking a point, pressing `m`
# (Move Camera: 1 x 1 again) and moving the pointer (hover picks): the selection click's path, many times a start-up).
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
N="${1:-20}"; HOGS="${2:-2}"; SECONDS_UP="${3:-8}"
VIEW="$ROOT/build/ws/devel/lib/interaction_lane_grid/four_panel_view"
if [ ! -x "$VIEW" ]; then echo "snapshot_startup_stress: $VIEW missing: make build first" >&2; exit 1; fi
export PATH="/usr/bin:$PATH" LIBGL_ALWAYS_SOFTWARE=1 GALLIUM_DRIVER="${ILG_GALLIUM_DRIVER:-softpipe}"
# shellcheck disable=SC1091
source "$ROOT/build/ws/devel/setup.bash"
OUT="$ROOT/build/snapshot_startup_stress"
rm -rf "$OUT"
mkdir -p "$OUT"
BAG="$ROOT/build/snapshot/t_intersection.bag"
if [ ! -f "$BAG" ]; then
  mkdir -p "$(dirname "$BAG")"
  "$ROOT/build/ws/devel/lib/interaction_lane_grid/simulate_scenario" - "$ROOT/scenarios/t_intersection.yaml" \
    "${BAG%.bag}.tmp.$$.bag" --no-truth-grid  # as scripts/snapshot.sh
  mv "${BAG%.bag}.tmp.$$.bag" "$BAG"
fi

PIDS=()
XPID=""; DISPLAY_FILE="$(mktemp)"
cleanup() {
  for p in "${PIDS[@]}"; do kill -INT "$p" 2> /dev/null || true; done
  sleep 2
  for p in "${PIDS[@]}"; do kill -TERM "$p" 2> /dev/null || true; done
  if [ -n "$XPID" ]; then kill "$XPID" 2> /dev/null || true; fi
  rm -f "$DISPLAY_FILE"
}
trap cleanup EXIT
trap "exit 130" INT TERM
Xvfb -displayfd 3 -screen 0 1400x900x24 ${ILG_XVFB_SHM:--extension MIT-SHM} 3> "$DISPLAY_FILE" > /dev/null 2>&1 &
XPID=$!
for _ in $(seq 50); do [ -s "$DISPLAY_FILE" ] && break; sleep 0.1; done
[ -s "$DISPLAY_FILE" ] || { echo "snapshot_startup_stress: Xvfb did not start" >&2; exit 1; }
PORT="${STARTUP_STRESS_PORT:-12311}"
export DISPLAY=":$(head -n 1 "$DISPLAY_FILE")" ROS_MASTER_URI="http://localhost:$PORT" ROS_HOME="$OUT/ros_home"
mkdir -p "$ROS_HOME"
roscore -p "$PORT" > "$OUT/roscore.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 100); do rosparam list > /dev/null 2>&1 && break; sleep 0.2; done
rosparam set use_sim_time true
roslaunch interaction_lane_grid stack.launch map:=builtin:t_intersection goal_lanelet:=1013 grid_timeout:=2 \
  > "$OUT/stack.log" 2>&1 &
PIDS+=($!)
rosbag play --clock -l -d 3 -r 0.15 "$BAG" __name:=player_bag > "$OUT/bag.log" 2>&1 &
PIDS+=($!)
for _ in $(seq "$HOGS"); do
  yes > /dev/null &
  PIDS+=($!)
done
sleep 10

crashes=0
for i in $(seq "$N"); do
  dir="$OUT/run_$i"
  mkdir -p "$dir"
  start=$(date +%s)
  # shellcheck disable=SC2086
  (cd "$dir" && ulimit -c unlimited && exec ${ILG_VIEW_PREFIX:-} "$VIEW" "$ROOT"/rviz/four_panel_{1_operational,2_tactical,3_strategic,4_lane_grid}.rviz \
    __name:=four_panel_view > view.out 2>&1) &
  vpid=$!
  cpid=""
  if [ "${STARTUP_STRESS_CLICKS:-0}" = "1" ]; then
    (
      sleep 6  # the views load and start drawing
      while kill -0 "$vpid" 2> /dev/null; do
        for v in "0 0" "700 0" "0 450" "700 450"; do
          set -- $v
          xdotool mousemove $(($1 + 350)) $(($2 + 40)) sleep 0.2 key s sleep 0.3 \
            mousemove $(($1 + RANDOM % 600 + 20)) $(($2 + RANDOM % 380 + 40)) sleep 0.2 click 1 sleep 0.4 \
            mousemove $(($1 + RANDOM % 600 + 20)) $(($2 + RANDOM % 380 + 40)) sleep 0.2 key m sleep 0.2 \
            > /dev/null 2>&1 || true
        done
      done
    ) &
    cpid=$!
  fi
  sleep "$SECONDS_UP"
  if [ -n "$cpid" ]; then kill "$cpid" 2> /dev/null || true; fi
  # STARTUP_STRESS_CAPTURE=1: the screen just before the stop, kept in the run's folder (to see that it drew).
  if [ -n "${STARTUP_STRESS_CAPTURE:-}" ]; then import -window root "$dir/screen.png" 2> /dev/null || true; fi
  kill -INT "$vpid" 2> /dev/null || true
  code=0
  wait "$vpid" || code=$?
  verdict="ok"
  if [ "$code" -ne 0 ] || ls "$dir"/core* > /dev/null 2>&1; then
    crashes=$((crashes + 1))
    verdict="CRASH (exit $code, $dir)"
  elif [ -z "${STARTUP_STRESS_CAPTURE:-}" ]; then
    rm -rf "$dir"
  fi
  echo "start-up $i/$N: $verdict, $(($(date +%s) - start)) s, load $(cut -d' ' -f1 /proc/loadavg)"
done
echo "startup stress: $crashes crashes in $N start-ups, $HOGS CPU hogs, ${SECONDS_UP} s each, GALLIUM_DRIVER=$GALLIUM_DRIVER, $(date -u '+%Y-%m-%d %H:%M UTC')"
[ "$crashes" -eq 0 ]
