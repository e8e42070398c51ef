#!/usr/bin/env python3
"""Issue 17's per-scan figure for pedestrians and cyclists, offline.

vru_figure.py IN.bag OUT.bag: IN.bag from simulate_scenario (/ground_truth/lane_grid, /ground_truth/objects), OUT.bag
from offline_lane_grid (/lane_grid, /objects). For every pedestrian or two-wheeler of the truth, in every scan where
the truth's ideal observer knows it on the AOI (truth cells Occupied by it): are all those cells Occupied in the
stack's LaneGrid (same lane, same cell)? Its track is confirmed from the first scan where the stack has a track
within 1.5 m of it; after that, the longest run of scans with a cell missed must not exceed 1 (the issue's "none is
missed over more than one scan after its track is confirmed"). Prints one row per road user and a summary; exits 1
when a road user breaks the rule, 2 on usage. Run with Debian's python3 (rosbag): PATH=/usr/bin:$PATH.
"""
import math
import sys

import rosbag

VRU = (3, 4)  # TrackedObject CLASS_TWO_WHEELER, CLASS_PEDESTRIAN
OCCUPIED = 1


def read(bag_path, topic):
    out = {}
    with rosbag.Bag(bag_path) as bag:
        for _, msg, _ in bag.read_messages(topics=[topic]):
            out[msg.header.stamp.to_nsec()] = msg
    return out


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    truth_grids = read(argv[1], "/ground_truth/lane_grid")
    truth_objects = read(argv[1], "/ground_truth/objects")
    grids = read(argv[2], "/lane_grid")
    tracks = read(argv[2], "/objects")
    if not truth_grids or not grids:
        print("vru_figure: no LaneGrid in %s or %s" % (argv[1], argv[2]), file=sys.stderr)
        return 2
    users = {}  # id -> {"cls", "frames": [(stamp, cells, occupied, confirmed)]}
    for stamp in sorted(truth_grids):
        if stamp not in grids or stamp not in truth_objects:
            continue
        vrus = {o.id: o for o in truth_objects[stamp].objects if o.classification in VRU}
        stack = {}
        for lane in grids[stamp].lanes:
            for c in lane.cells:
                stack[(lane.lane, c.index)] = c.state
        cells = {}
        for lane in truth_grids[stamp].lanes:
            for c in lane.cells:
                if c.state == OCCUPIED and c.occupying_object in vrus:
                    cells.setdefault(c.occupying_object, []).append((lane.lane, c.index))
        near = set()
        for o in vrus.values():
            for t in (tracks[stamp].objects if stamp in tracks else []):
                if math.hypot(t.pose.position.x - o.pose.position.x, t.pose.position.y - o.pose.position.y) < 1.5:
                    near.add(o.id)
        for vid, cs in cells.items():
            u = users.setdefault(vid, {"cls": vrus[vid].classification, "frames": [], "confirmed": False})
            u["confirmed"] = u["confirmed"] or vid in near
            hit = sum(1 for k in cs if stack.get(k) == OCCUPIED)
            u["frames"].append((stamp, len(cs), hit, u["confirmed"]))
    bad = 0
    total = all_hit = 0
    t0 = min(truth_grids)
    print("id  class       in view  all cells  confirmed from  frames after  all cells after  longest miss run")
    for vid in sorted(users):
        u = users[vid]
        fr = u["frames"]
        whole = sum(1 for f in fr if f[2] == f[1])
        after = [f for f in fr if f[3]]
        first = "%.1f s" % ((after[0][0] - t0) * 1e-9) if after else "never"
        run = longest = 0
        for f in after:
            run = run + 1 if f[2] < f[1] else 0
            longest = max(longest, run)
        whole_after = sum(1 for f in after if f[2] == f[1])
        total += len(after)
        all_hit += whole_after
        bad += longest > 1
        print("%-3d %-11s %7d  %9d  %14s  %12d  %15d  %16d" %
              (vid, "pedestrian" if u["cls"] == 4 else "two-wheeler", len(fr), whole, first, len(after), whole_after,
               longest))
    print("after confirmation: %d of %d scans with every cell Occupied (%.1f %%); road users missed over more than "
          "one scan: %d of %d" % (all_hit, total, 100.0 * all_hit / total if total else 0.0, bad, len(users)))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
