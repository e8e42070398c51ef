#!/usr/bin/env bash
# make snapshot: under Xvfb, plays a scenario through the stack with the four-panel RViz view (tiled 2 x 2 on a
# 1400 x 900 screen), lets RViz render, and captures the screen: docs/snapshots/SCENARIO.png.
#   scripts/snapshot.sh [SCENARIO [MAP GOAL [SECONDS]]]   default: t_intersection builtin:t_intersection 1013 30
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SCENARIO="${1:-t_intersection}"; MAP="${2:-builtin:t_intersection}"; GOAL="${3:-1013}"; WAIT="${4:-30}"
export PATH="/usr/bin:$PATH" ROS_HOME="${ROS_HOME:-$ROOT/build/ros_home}" LIBGL_ALWAYS_SOFTWARE=1
# shellcheck disable=SC1091
source "$ROOT/build/ws/devel/setup.bash"
mkdir -p "$ROOT/build/snapshot" "$ROOT/docs/snapshots"
BAG="$ROOT/build/snapshot/$SCENARIO.bag"
[ -f "$BAG" ] || "$ROOT/build/ws/devel/lib/interaction_lane_grid/simulate_scenario" - "$ROOT/scenarios/$SCENARIO.yaml" "$BAG"
DISP=":$((90 + RANDOM % 9))"
Xvfb "$DISP" -screen 0 1400x900x24 > /dev/null 2>&1 &
XPID=$!
PORT="${SNAPSHOT_MASTER_PORT:-12011}"
export DISPLAY="$DISP" ROS_MASTER_URI="http://localhost:$PORT"
# Slow playback so software rendering keeps up; the capture is taken while the bag still plays.
roslaunch -p "$PORT" interaction_lane_grid demo.launch map:="$MAP" goal_lanelet:="$GOAL" scenario:="$SCENARIO" \
  bag:="$BAG" rate:=0.15 rviz:=true four_panel:=true > "$ROOT/build/snapshot/$SCENARIO.log" 2>&1 &
LPID=$!
sleep "$WAIT"
OUT="$ROOT/docs/snapshots/$SCENARIO.png"
import -display "$DISP" -window root "$OUT"
kill -INT "$LPID" 2> /dev/null || true
wait "$LPID" 2> /dev/null || true
kill "$XPID" 2> /dev/null || true
echo "snapshot: $OUT"
