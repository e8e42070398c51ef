#!/usr/bin/env bash
# Are two builds' LaneGrids byte for byte identical? Simulates shipped scenarios once (with this checkout's
# simulate_scenario), runs offline_lane_grid over each bag with the libraries of BASE_LIB and of this checkout, and
# compares every /lane_grid message's serialized bytes (every cell's fractions, states, summaries).
# Usage: scripts/lane_grid_identical.sh BASE_LIB [scenario ...]
#   BASE_LIB: a copy of an earlier build's build/ws/devel/lib, its tools and libraries (run with LD_LIBRARY_PATH,
#   which overrides the tools' RUNPATH: a tool of one build with the libraries of another may not match their ABI).
#   Exits non-zero when any message differs.
# For a speed change that must not change results (issue 20): copy build/ws/devel/lib before it, rebuild, run this.
# NEW_ARGS: extra arguments for this checkout's offline_lane_grid only (e.g. NEW_ARGS="--hand-off core").
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
base="${1:?usage: $0 BASE_LIB [scenario ...]}"
shift
tools="$here/build/ws/devel/lib/interaction_lane_grid"
karlsruhe="$here/../shared/data/maps/lanelet2_mapping_example_karlsruhe.osm"
# scenario map goal (as test/unit/offline_lane_grid_ros_test.cpp runs them)
cases=(
  "ground_slope builtin:overtaking 2013"
  "ground_camber_kerbs builtin:overtaking 2012"
  "t_intersection_building builtin:t_intersection 1013"
  "overtaking_moving builtin:overtaking 2015"
  "left_turn_bus builtin:t_intersection 1006"
  "parked_half_off builtin:overtaking 2023"
  "truck_parked builtin:overtaking 2015"
  "karlsruhe $karlsruhe 45320"
)
work="$(mktemp -d /tmp/ilg_identical.XXXXXX)"
trap 'rm -rf "$work"' EXIT
fail=0
for c in "${cases[@]}"; do
  read -r name map goal <<<"$c"
  if [ $# -gt 0 ] && [[ " $* " != *" $name "* ]]; then continue; fi
  if [ "${map:0:8}" != "builtin:" ] && [ ! -f "$map" ]; then
    echo "skip $name: $map not present"
    continue
  fi
  "$tools/simulate_scenario" - "$here/scenarios/$name.yaml" "$work/$name.bag" >/dev/null
  LD_LIBRARY_PATH="$base" "$base/interaction_lane_grid/offline_lane_grid" "$work/$name.bag" "$work/$name.base.bag" --map "$map" \
    --goal "$goal" >/dev/null
  # shellcheck disable=SC2086
  "$tools/offline_lane_grid" "$work/$name.bag" "$work/$name.new.bag" --map "$map" --goal "$goal" ${NEW_ARGS:-} >/dev/null
  PATH=/usr/bin:$PATH python3 - "$name" "$work/$name.base.bag" "$work/$name.new.bag" <<'PY' || fail=1
import sys
import rosbag
name, a, b = sys.argv[1:4]
def msgs(path):
    with rosbag.Bag(path) as bag:
        return [(t.to_nsec(), m[1]) for _, m, t in bag.read_messages(topics=['/lane_grid'], raw=True)]
ma, mb = msgs(a), msgs(b)
diff = sum(1 for x, y in zip(ma, mb) if x != y) + abs(len(ma) - len(mb))
print('%s: %d and %d /lane_grid messages, %d bytes, %d differ' % (name, len(ma), len(mb), sum(len(m[1]) for m in ma), diff))
if diff:
    # What differs: cells whose state or base state differ, and the largest fraction difference (float32 fields).
    def cells(path):
        with rosbag.Bag(path) as bag:
            return [[c for l in m.lanes for c in l.cells] for _, m, _ in bag.read_messages(topics=['/lane_grid'])]
    ca, cb = cells(a), cells(b)
    n = states = 0
    worst = 0.0
    for x, y in zip(ca, cb):
        for p, q in zip(x, y):
            n += 1
            states += (p.state, p.base_state) != (q.state, q.base_state)
            worst = max(worst, *(abs(getattr(p, f) - getattr(q, f)) for f in
                                 ('free_fraction', 'occupied_fraction', 'hidden_fraction', 'unknown_fraction')))
    print('%s: %d cells, %d with another state or base state, largest fraction difference %.3g' % (name, n, states, worst))
sys.exit(1 if diff or not ma else 0)
PY
done
exit $fail
