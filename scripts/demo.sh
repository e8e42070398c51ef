#!/usr/bin/env bash
# make demo: runs the main job on the embedded default scenario (the paper's T-intersection).
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PATH="/usr/bin:$PATH"
export ROS_HOME="${ROS_HOME:-$ROOT/build/ros_home}"
# shellcheck disable=SC1091
source "$ROOT/build/ws/devel/setup.bash"
# A private master port keeps the demo away from any roscore already running on this machine.
PORT="${DEMO_MASTER_PORT:-11411}"
export ROS_MASTER_URI="http://localhost:$PORT"
roslaunch -p "$PORT" interaction_lane_grid demo.launch "$@"
