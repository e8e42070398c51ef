#!/usr/bin/env bash
# make demo: the main job on the embedded default scenario, the paper's T-intersection: the simulator's bag
# played through the whole stack, a text report of what the lane grid saw (build/demo/report.txt).
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PATH="/usr/bin:$PATH"
export ROS_HOME="${ROS_HOME:-$ROOT/build/ros_home}"
# shellcheck disable=SC1091
source "$ROOT/build/ws/devel/setup.bash"
PORT="${DEMO_MASTER_PORT:-11411}"
export ROS_MASTER_URI="http://localhost:$PORT"
mkdir -p "$ROOT/build/demo"
RVIZ=false
if [ -n "${DISPLAY:-}" ] && [ -z "${CI:-}" ]; then RVIZ=true; fi
roslaunch -p "$PORT" interaction_lane_grid demo.launch rviz:="$RVIZ" \
  bag:="$ROOT/build/demo/t_intersection.bag" report:="$ROOT/build/demo/report.txt" "$@" \
  2>&1 | grep --line-buffered -vE "^\s*$|^(\.\.\. |started roslaunch|process\[|setting /run_id|ROS_MASTER_URI|SUMMARY|PARAMETERS|NODES| \* /|  /|auto-starting|Checking log|=+$)"
echo "report: $ROOT/build/demo/report.txt"
