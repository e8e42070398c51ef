#!/usr/bin/env bash
# The RViz LaneGrid display under load: under Xvfb (software OpenGL), one RViz window with the lane-grid view and
# lane_grid_load publishing the characterizer benchmark's 1,953-cell grid at 10 Hz; after SECONDS it captures the
# screen to OUT. The display's "Update" status (expanded in the picture) gives the GUI thread's time per message,
# and RViz's frame rate is at the bottom right.
#   scripts/rviz_load.sh [OUT [SECONDS [RATE_HZ]]]   default: build/rviz_load.png 20 10
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${1:-$ROOT/build/rviz_load.png}"; WAIT="${2:-20}"; RATE="${3:-10}"
export PATH="/usr/bin:$PATH" ROS_HOME="${ROS_HOME:-$ROOT/build/ros_home}" LIBGL_ALWAYS_SOFTWARE=1
# Mesa's softpipe, not llvmpipe: Debian bookworm's llvmpipe (Mesa 22.3, LLVM 15) corrupts the heap inside its JIT /
# swap path under load (every RViz core dump: docs/snapshot_stress.md). ILG_GALLIUM_DRIVER=llvmpipe brings it back.
export GALLIUM_DRIVER="${ILG_GALLIUM_DRIVER:-softpipe}"
# shellcheck disable=SC1091
source "$ROOT/build/ws/devel/setup.bash"
for d in $(seq 70 89); do [ -e "/tmp/.X11-unix/X$d" ] || { DISP=":$d"; break; }; done
Xvfb "$DISP" -screen 0 1400x900x24 > /dev/null 2>&1 &
XPID=$!
PORT="${RVIZ_LOAD_MASTER_PORT:-12211}"
export DISPLAY="$DISP" ROS_MASTER_URI="http://localhost:$PORT"
roscore -p "$PORT" > /dev/null 2>&1 &
CPID=$!
cleanup() { kill "$LPID" "$RPID" 2> /dev/null || true; kill -INT "$CPID" 2> /dev/null || true; wait "$CPID" 2> /dev/null || true; kill "$XPID" 2> /dev/null || true; }
trap cleanup EXIT
until rostopic list > /dev/null 2>&1; do sleep 0.5; done
rosrun interaction_lane_grid lane_grid_load _rate:="$RATE" &
LPID=$!
rosrun rviz rviz -d "$ROOT/rviz/lane_grid_load.rviz" > "$ROOT/build/rviz_load.log" 2>&1 &
RPID=$!
sleep "$WAIT"
# RViz restores the display's expansion but not its Status row's (its children come later): open it by a click on
# the row's arrow (the window fills the screen; the row is the fourth of the Displays tree).
if command -v xdotool > /dev/null; then
  xdotool mousemove 31 151 click 1
  sleep 2
fi
mkdir -p "$(dirname "$OUT")"
import -display "$DISP" -window root "$OUT"
echo "rviz_load: $OUT"
