#!/usr/bin/env bash
# make snapshot: under Xvfb, plays a scenario through the stack with the four-panel RViz view (one window, 2 x 2 views on a
# 1400 x 900 screen), lets RViz render, and captures the screen: docs/snapshots/SCENARIO.png.
#   scripts/snapshot.sh [SCENARIO [MAP GOAL [SECONDS]]]   default: t_intersection builtin:t_intersection 1013 30
# Environment: SNAPSHOT_OUT (the PNG, default docs/snapshots/SCENARIO.png), SNAPSHOT_LOG (roslaunch's output,
# default build/snapshot/SCENARIO.log), SNAPSHOT_MASTER_PORT (12011), ROS_HOME / ROS_LOG_DIR (the nodes' logs),
# SNAPSHOT_BAG_TIME (capture when playback is this far into the bag [s], SECONDS at the most; unset: after SECONDS),
# SNAPSHOT_FINAL_PANEL (the fourth view: lane_grid, default, or arrival: cells by earliest arrival, issue 16),
# SNAPSHOT_HOLD (a file: after the capture, write the X display into it and keep the scene up until it is removed).
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SCENARIO="${1:-t_intersection}"; MAP="${2:-builtin:t_intersection}"; GOAL="${3:-1013}"; WAIT="${4:-30}"
export PATH="/usr/bin:$PATH" ROS_HOME="${ROS_HOME:-$ROOT/build/ros_home}" LIBGL_ALWAYS_SOFTWARE=1
# Mesa's softpipe, not llvmpipe: Debian bookworm's llvmpipe (Mesa 22.3, LLVM 15) corrupts the heap inside its JIT /
# swap path under load (every RViz core dump: docs/snapshot_stress.md). ILG_GALLIUM_DRIVER=llvmpipe brings it back.
export GALLIUM_DRIVER="${ILG_GALLIUM_DRIVER:-softpipe}"
# shellcheck disable=SC1091
source "$ROOT/build/ws/devel/setup.bash"
OUT="${SNAPSHOT_OUT:-$ROOT/docs/snapshots/$SCENARIO.png}"
LOG="${SNAPSHOT_LOG:-$ROOT/build/snapshot/$SCENARIO.log}"
mkdir -p "$ROOT/build/snapshot" "$(dirname "$OUT")" "$(dirname "$LOG")"
BAG="$ROOT/build/snapshot/$SCENARIO.bag"
if [ ! -f "$BAG" ] || [ "$ROOT/scenarios/$SCENARIO.yaml" -nt "$BAG" ]; then
  # Written aside (a name of this process's own: two snapshots may generate at once) and moved, so a snapshot running
  # beside this one never reads half a bag. No truth grid: the view shows none, and the sweep observer's truth took
  # 5 minutes under load (the snapshot test, which waits 3, timed out on a fresh build and left it writing).
  "$ROOT/build/ws/devel/lib/interaction_lane_grid/simulate_scenario" - "$ROOT/scenarios/$SCENARIO.yaml" \
    "${BAG%.bag}.tmp.$$.bag" --no-truth-grid
  mv "${BAG%.bag}.tmp.$$.bag" "$BAG"
fi

XPID=""; LPID=""; DISPLAY_FILE=""
cleanup() {
  if [ -n "$LPID" ]; then
    # roslaunch stops its nodes on SIGINT; one that has only just started may not listen yet: then SIGTERM.
    kill -INT "$LPID" 2> /dev/null || true
    for _ in $(seq 100); do kill -0 "$LPID" 2> /dev/null || break; sleep 0.1; done
    kill -TERM "$LPID" 2> /dev/null || true
    wait "$LPID" 2> /dev/null || true
  fi
  if [ -n "$XPID" ]; then kill "$XPID" 2> /dev/null || true; wait "$XPID" 2> /dev/null || true; fi
  rm -f "$DISPLAY_FILE"
}
trap cleanup EXIT
# Xvfb picks a free display itself and writes its number (runs beside other X servers and snapshots).
DISPLAY_FILE="$(mktemp)"
# Without MIT-SHM: every RViz core dump under load was in Mesa's swap path (glXSwapBuffers -> swrast_dri.so) with a
# deleted SysV shared-memory segment mapped, the XShm put-image path of Mesa 22.3's drisw (docs/snapshot_stress.md).
Xvfb -displayfd 3 -screen 0 1400x900x24 ${ILG_XVFB_SHM:--extension MIT-SHM} 3> "$DISPLAY_FILE" > /dev/null 2>&1 &
XPID=$!
for _ in $(seq 50); do [ -s "$DISPLAY_FILE" ] && break; sleep 0.1; done
if [ ! -s "$DISPLAY_FILE" ]; then echo "snapshot: Xvfb did not start" >&2; exit 1; fi
DISP=":$(head -n 1 "$DISPLAY_FILE")"
PORT="${SNAPSHOT_MASTER_PORT:-12011}"
export DISPLAY="$DISP" ROS_MASTER_URI="http://localhost:$PORT"
# Slow playback so software rendering keeps up; the capture is taken while the bag still plays.
roslaunch -p "$PORT" interaction_lane_grid demo.launch map:="$MAP" goal_lanelet:="$GOAL" scenario:="$SCENARIO" \
  bag:="$BAG" rate:=0.15 rviz:=true four_panel:=true final_panel:="${SNAPSHOT_FINAL_PANEL:-lane_grid}" > "$LOG" 2>&1 &
LPID=$!
if [ -n "${SNAPSHOT_BAG_TIME:-}" ]; then
  # rosbag play's progress line ("Duration: 4.52 / 8.00") in the log: the same scene however long start-up took.
  for _ in $(seq $((WAIT * 4))); do
    played="$(tail -c 4000 "$LOG" | tr '\r' '\n' | grep -oE 'Duration: [0-9.]+' | tail -n 1 | cut -d' ' -f2 || true)"
    if [ -n "$played" ] && awk -v p="$played" -v t="$SNAPSHOT_BAG_TIME" 'BEGIN { exit !(p >= t) }'; then break; fi
    kill -0 "$LPID" 2> /dev/null || break
    sleep 0.25
  done
  sleep 1  # RViz draws what has just arrived
else
  sleep "$WAIT"
fi
if ! kill -0 "$LPID" 2> /dev/null; then
  echo "snapshot: roslaunch ended before the capture, see $LOG" >&2
  exit 1
fi
import -display "$DISP" -window root "$OUT"
echo "snapshot: $OUT"
if [ -n "${SNAPSHOT_HOLD:-}" ]; then
  # For a test that interacts with the windows: the display goes into the file; the scene stays up (the bag still
  # playing) until the file is removed, 60 s at the most.
  echo "$DISP" > "$SNAPSHOT_HOLD.tmp" && mv "$SNAPSHOT_HOLD.tmp" "$SNAPSHOT_HOLD"
  for _ in $(seq 600); do
    [ -e "$SNAPSHOT_HOLD" ] && kill -0 "$LPID" 2> /dev/null || break
    sleep 0.1
  done
  rm -f "$SNAPSHOT_HOLD"
fi
