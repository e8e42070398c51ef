#!/usr/bin/env python3
# Soak monitor (scripts/soak.sh runs it; Debian's python3 with rospy): for one phase of the soak, every 10 s of wall
# time it samples the nodelet manager's RSS and the rates of the stack's topics, and it matches every cloud to the
# LaneGrid of the same stamp (latency: wall time from the cloud's arrival here to its LaneGrid's). At the end it
# writes one CSV line per sample and a summary, and exits 1 when the phase fails: memory grew by more than
# --max-growth between the end of the warm-up and the end, frames were dropped (when --no-drops), or a stage of the
# stack stopped publishing (a dead nodelet) or the manager process disappeared.
import argparse
import collections
import csv
import os
import sys
import threading
import time

import rospy
from interaction_lane_grid.msg import AreaOfInterest, LaneGrid, TrackedObjectArray
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import PointCloud2

# Every stage's output: all must keep coming, or a nodelet is dead.
STAGES = {
    "/points_ground": PointCloud2,  # ground segmentation
    "/occupancy_grid": OccupancyGrid,  # free space
    "/objects": TrackedObjectArray,  # objects
    "/area_of_interest": AreaOfInterest,  # lane-map server
    "/lane_grid": LaneGrid,  # grid characterizer
}


def rss_kib(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def percentile(values, p):
    if not values:
        return float("nan")
    v = sorted(values)
    k = min(len(v) - 1, max(0, int(round(p / 100.0 * (len(v) - 1)))))
    return v[k]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pid", type=int, required=True, help="the nodelet manager's process id")
    ap.add_argument("--seconds", type=float, required=True)
    ap.add_argument("--label", required=True)
    ap.add_argument("--csv", required=True)
    ap.add_argument("--warmup", type=float, default=60.0, help="memory baseline after this [s]")
    ap.add_argument("--max-growth", type=float, default=0.05)
    ap.add_argument("--no-drops", action="store_true", help="fail on any cloud without its LaneGrid")
    ap.add_argument("--settle", type=float, default=5.0,
                    help="clouds of the phase's first seconds are not counted as drops (the stack starts up) [s]")
    args = ap.parse_args()

    rospy.init_node("soak_monitor_" + args.label, anonymous=True, disable_signals=True)
    lock = threading.Lock()
    counts = collections.Counter()
    cloud_wall = {}  # (loop, stamp ns) -> wall arrival; the bag loops, and each loop repeats the stamps
    loop = [0, -1]  # current loop, last cloud stamp
    latencies = []
    matched = set()
    statuses = collections.Counter()

    def on_cloud(msg):
        with lock:
            counts["/velodyne_points"] += 1
            stamp = msg.header.stamp.to_nsec()
            if stamp < loop[1]:
                loop[0] += 1
            loop[1] = stamp
            cloud_wall[(loop[0], stamp)] = time.monotonic()

    def on_stage(topic):
        def cb(msg):
            now = time.monotonic()
            with lock:
                counts[topic] += 1
                if topic == "/lane_grid":
                    statuses[msg.status] += 1
                    stamp = msg.header.stamp.to_nsec()
                    # A lane grid of the previous loop's last scans may come after this loop's first cloud.
                    for key in ((loop[0], stamp), (loop[0] - 1, stamp)):
                        t = cloud_wall.get(key)
                        if t is not None and key not in matched and msg.status != LaneGrid.NO_OUTPUT:
                            matched.add(key)
                            latencies.append((now - t) * 1e3)
                            break
        return cb

    subs = [rospy.Subscriber("/velodyne_points", PointCloud2, on_cloud, queue_size=50, tcp_nodelay=True)]
    for topic, typ in STAGES.items():
        subs.append(rospy.Subscriber(topic, typ, on_stage(topic), queue_size=50, tcp_nodelay=True))

    start = time.monotonic()
    rows = []
    dead = []
    last = collections.Counter()
    next_sample = start + 10.0
    end = start + args.seconds
    while time.monotonic() < end:
        time.sleep(max(0.0, min(next_sample, end) - time.monotonic()))
        now = time.monotonic()
        if now < next_sample and now < end:
            continue
        window = 10.0
        next_sample += window
        rss = rss_kib(args.pid)
        with lock:
            snap = collections.Counter(counts)
        rates = {t: (snap[t] - last[t]) / window for t in ["/velodyne_points"] + list(STAGES)}
        last = snap
        row = {"t_s": round(now - start, 1), "rss_kib": rss}
        row.update({t.strip("/") + "_hz": round(r, 2) for t, r in rates.items()})
        rows.append(row)
        print(f"[{args.label}] t={row['t_s']:7.1f} s  RSS {rss} KiB  cloud {rates['/velodyne_points']:.1f} Hz  "
              f"lane_grid {rates['/lane_grid']:.1f} Hz", flush=True)
        if rss is None:
            dead.append(f"t={row['t_s']} s: the manager process {args.pid} is gone")
            break
        if rates["/velodyne_points"] > 0:
            for t in STAGES:
                if rates[t] == 0:
                    dead.append(f"t={row['t_s']} s: nothing on {t} while clouds arrive")
    for s in subs:
        s.unregister()
    time.sleep(1.0)  # the last clouds' lane grids

    with lock:
        clouds = dict(cloud_wall)
        lat = list(latencies)
        got = set(matched)
        st = dict(statuses)
    # A cloud of the last second may still be in flight: only clouds before it count.
    cutoff = time.monotonic() - 2.0
    considered = [k for k, w in clouds.items() if start + args.settle <= w < cutoff]
    dropped = [k for k in considered if k not in got]
    # Where in the bag the drops were (seconds from its first scan): at a loop's start time jumps back.
    first_stamp = min(k[1] for k in clouds) if clouds else 0
    where = collections.Counter(round((k[1] - first_stamp) * 1e-9, 1) for k in dropped)
    exists = os.path.exists(args.csv)
    with open(args.csv, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["phase"] + list(rows[0].keys()) if rows else ["phase"])
        if not exists:
            w.writeheader()
        for r in rows:
            w.writerow(dict(phase=args.label, **r))

    base = [r["rss_kib"] for r in rows if r["t_s"] >= args.warmup and r["rss_kib"]]
    baseline = base[0] if base else (rows[0]["rss_kib"] if rows else None)
    final = rows[-1]["rss_kib"] if rows and rows[-1]["rss_kib"] else None
    growth = (final - baseline) / baseline if baseline and final else float("nan")
    cloud_rate = len(clouds) / args.seconds
    grid_rate = sum(v for k, v in st.items() if k != LaneGrid.NO_OUTPUT) / args.seconds
    fails = list(dead)
    if not (growth <= args.max_growth):
        fails.append(f"memory grew {growth * 100:.2f} % (> {args.max_growth * 100:.0f} %) from {baseline} to {final} KiB")
    if args.no_drops and dropped:
        fails.append(f"{len(dropped)} of {len(considered)} clouds without their LaneGrid")
    if not considered:
        fails.append("no clouds arrived")
    print(f"[{args.label}] summary: {args.seconds:.0f} s, {len(considered)} clouds ({cloud_rate:.1f} Hz), "
          f"lane grids {grid_rate:.1f} Hz (statuses {st}), dropped {len(dropped)}, latency ms "
          f"p50 {percentile(lat, 50):.1f} p90 {percentile(lat, 90):.1f} p99 {percentile(lat, 99):.1f} "
          f"max {max(lat) if lat else float('nan'):.1f}; RSS after warm-up {baseline} KiB, at the end {final} KiB "
          f"({growth * 100:+.2f} %)", flush=True)
    if where:
        print(f"[{args.label}] drops by position in the bag [s: count]: "
              + ", ".join(f"{t:.1f}: {n}" for t, n in sorted(where.items())), flush=True)
    for f in fails:
        print(f"[{args.label}] FAIL: {f}", flush=True)
    sys.exit(1 if fails else 0)


if __name__ == "__main__":
    main()
