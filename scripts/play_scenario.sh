#!/usr/bin/env bash
# play_scenario.sh SCENARIO.yaml BAG [rosbag play options]: generates BAG from the scenario with simulate_scenario
# when it is missing or older than the scenario or than simulate_scenario (a bag from an older build carries an older
# ground truth), then plays it (used by demo.launch).
set -euo pipefail
scenario="$1"; bag="$2"; shift 2
sim="$(catkin_find --first-only interaction_lane_grid simulate_scenario 2>/dev/null || true)"
[ -n "$sim" ] || sim="$(dirname "$(rospack find interaction_lane_grid)")/../devel/lib/interaction_lane_grid/simulate_scenario"
if [ ! -f "$bag" ] || [ "$scenario" -nt "$bag" ] || [ "$sim" -nt "$bag" ]; then
  mkdir -p "$(dirname "$bag")"
  "$sim" - "$scenario" "$bag"
fi
# rosbag play leaves at the end of the bag; demo.launch marks this node required, so the demo ends with it.
exec rosbag play "$@" "$bag" __name:=player_bag
