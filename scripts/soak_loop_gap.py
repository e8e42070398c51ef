#!/usr/bin/env python3
# Soak helper (scripts/soak.sh runs it; Debian's python3 with rosbag): appends one std_msgs/Empty on /soak/loop_end
# GAP seconds of bag time after the bag's last message, so that `rosbag play -l` waits that long before it starts the
# next loop. Without it the player sends the first /tf of the next loop (8 s back in time) right after the last
# cloud: the stack's tf feeds clear their buffers on that jump (as they must: a bag loop), and under load the last
# cloud, still in flight, finds no transform and is dropped (the 1-hour soak of 2026-12-18: the only drops at 2x).
# A car never sees time jump back; the gap keeps that artifact of the loop out of the drop count.
#   soak_loop_gap.py BAG GAP_S
import sys

import rosbag
import rospy
from std_msgs.msg import Empty


def main():
    if len(sys.argv) != 3:
        print("usage: soak_loop_gap.py BAG GAP_S", file=sys.stderr)
        return 2
    path, gap = sys.argv[1], float(sys.argv[2])
    if not gap > 0.0:
        print(f"soak_loop_gap: GAP_S must be > 0, got {sys.argv[2]}", file=sys.stderr)
        return 2
    # The last message's time, read from the messages: the index's end time can be older than the last message.
    with rosbag.Bag(path) as bag:
        end = max(t.to_sec() for _, _, t in bag.read_messages(raw=True))
    with rosbag.Bag(path, "a") as bag:
        bag.write("/soak/loop_end", Empty(), rospy.Time.from_sec(end + gap))
    print(f"soak_loop_gap: {path}: loops after a gap of {gap:.2f} s of bag time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
