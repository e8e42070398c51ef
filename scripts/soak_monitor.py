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
import signal
import struct
import sys
import threading
import time

import rospy
from interaction_lane_grid.msg import LaneGrid

# Every stage's output: all must keep coming, or a nodelet is dead.
STAGES = [
    "/points_ground",  # ground segmentation
    "/occupancy_grid",  # free space
    "/objects",  # objects
    "/area_of_interest",  # lane-map server
    "/lane_grid",  # grid characterizer
]


def rss_kib(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def load1():
    """The machine's 1-minute load average (the soak's conditions, with every sample)."""
    try:
        with open("/proc/loadavg") as f:
            return float(f.read().split()[0])
    except (OSError, ValueError, IndexError):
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
    # SIGTERM or SIGINT ends the phase early, with its summary and samples (a stopped soak still reports).
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    lock = threading.Lock()
    counts = collections.Counter()
    events = []  # (wall, kind, stamp ns, status): clouds and lane grids, matched at the end

    # Raw messages (rospy.AnyMsg): only the header and the LaneGrid status are read, so that deserializing
    # megabyte clouds and grids in Python does not make the monitor the bottleneck (or its arrival times late).
    def header(buf):
        _, secs, nsecs = struct.unpack_from("<III", buf, 0)
        (frame_len,) = struct.unpack_from("<I", buf, 12)
        return secs * 1000000000 + nsecs, 16 + frame_len

    def on_raw(topic):
        def cb(msg):
            now = time.monotonic()
            stamp, end = header(msg._buff)
            with lock:
                counts[topic] += 1
                if topic == "/velodyne_points":
                    events.append((now, "cloud", stamp, None))
                elif topic == "/lane_grid":
                    events.append((now, "grid", stamp, msg._buff[end]))
        return cb

    subs = []
    for topic in ["/velodyne_points"] + list(STAGES):
        subs.append(rospy.Subscriber(topic, rospy.AnyMsg, on_raw(topic), queue_size=100, tcp_nodelay=True))

    start = time.monotonic()
    rows = []
    dead = []
    last = collections.Counter()
    next_sample = start + 10.0
    end = start + args.seconds
    while time.monotonic() < end and not stop.is_set():
        stop.wait(max(0.0, min(next_sample, end) - time.monotonic()))
        if stop.is_set():
            print(f"[{args.label}] stopped after {time.monotonic() - start:.0f} s", flush=True)
            break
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
        row = {"t_s": round(now - start, 1), "rss_kib": rss, "load1": load1()}
        row.update({t.strip("/") + "_hz": round(r, 2) for t, r in rates.items()})
        rows.append(row)
        print(f"[{args.label}] t={row['t_s']:7.1f} s  RSS {rss} KiB  cloud {rates['/velodyne_points']:.1f} Hz  "
              f"lane_grid {rates['/lane_grid']:.1f} Hz  load {row['load1']}", flush=True)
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
        evs = sorted(events)
    # Each lane grid (not NO_OUTPUT) is matched with the cloud of its stamp that came last before it; a grid may
    # also overtake its cloud on the way here (then latency 0). The bag loops, so a stamp repeats every loop: a
    # cloud still unmatched when its stamp comes round again was dropped.
    pending = {}  # stamp -> wall of the unmatched cloud
    early = {}  # stamp -> wall of a grid that came before its cloud
    lat, dropped_stamps, considered = [], [], 0
    statuses = collections.Counter()
    cutoff = time.monotonic() - 2.0  # later clouds may still be in flight

    def counted(wall):
        return start + args.settle <= wall < cutoff

    for wall, kind, stamp, status in evs:
        if kind == "cloud":
            if stamp in pending and counted(pending[stamp]):
                dropped_stamps.append(stamp)
            considered += 1 if counted(wall) else 0
            if stamp in early and wall - early.pop(stamp) < 0.5:
                if counted(wall):
                    lat.append(0.0)
                pending.pop(stamp, None)
            else:
                pending[stamp] = wall
        else:
            statuses[status] += 1
            if status == LaneGrid.NO_OUTPUT:
                continue
            if stamp in pending:
                cw = pending.pop(stamp)
                if counted(cw):
                    lat.append((wall - cw) * 1e3)
            else:
                early[stamp] = wall
    dropped_stamps += [st for st, w in pending.items() if counted(w)]
    names = {LaneGrid.OK: "OK", LaneGrid.DEGRADED: "DEGRADED", LaneGrid.NO_OUTPUT: "NO_OUTPUT"}
    st = {names.get(k, k): v for k, v in statuses.items()}
    first_stamp = min((e[2] for e in evs if e[1] == "cloud"), default=0)
    where = collections.Counter(round((k - first_stamp) * 1e-9, 1) for k in dropped_stamps)
    dropped = dropped_stamps
    exists = os.path.exists(args.csv)
    with open(args.csv, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["phase"] + list(rows[0].keys()) if rows else ["phase"])
        if not exists:
            w.writeheader()
        for r in rows:
            w.writerow(dict(phase=args.label, **r))

    # Growth: the median RSS of the last minute's samples over that of the first minute after the warm-up. RSS
    # swings by +-3 % from sample to sample (allocator arenas, message queues), so two single samples measure that
    # swing; a leak moves the medians as well.
    base = [r["rss_kib"] for r in rows if r["t_s"] >= args.warmup and r["rss_kib"]]
    if not base:
        base = [r["rss_kib"] for r in rows if r["rss_kib"]]
    k = min(6, max(1, len(base) // 2))
    baseline = percentile(base[:k], 50) if base else None
    final = percentile(base[-k:], 50) if base else None
    growth = (final - baseline) / baseline if baseline and final else float("nan")
    first_last = (base[0], base[-1]) if base else (None, None)
    ran = max(1e-9, min(time.monotonic(), end) - start)
    cloud_rate = sum(1 for e in evs if e[1] == "cloud") / ran
    grid_rate = sum(v for k, v in statuses.items() if k != LaneGrid.NO_OUTPUT) / ran
    fails = list(dead)
    if not (growth <= args.max_growth):
        fails.append(f"memory grew {growth * 100:.2f} % (> {args.max_growth * 100:.0f} %) from {baseline} to {final} KiB")
    if args.no_drops and dropped:
        fails.append(f"{len(dropped)} of {considered} clouds without their LaneGrid")
    if not considered:
        fails.append("no clouds arrived")
    print(f"[{args.label}] summary: {ran:.0f} s, {considered} clouds ({cloud_rate:.1f} Hz), "
          f"lane grids {grid_rate:.1f} Hz (statuses {st}), dropped {len(dropped)}, latency ms "
          f"p50 {percentile(lat, 50):.1f} p90 {percentile(lat, 90):.1f} p99 {percentile(lat, 99):.1f} "
          f"max {max(lat) if lat else float('nan'):.1f}; RSS median of the first minute after warm-up {baseline} KiB, "
          f"of the last minute {final} KiB ({growth * 100:+.2f} %); first / last sample {first_last[0]} / "
          f"{first_last[1]} KiB, min {min(base) if base else None}, max {max(base) if base else None}", flush=True)
    loads = [r["load1"] for r in rows if r["load1"] is not None]
    if loads:
        print(f"[{args.label}] load average (1 min) over the phase: min {min(loads):.2f}, "
              f"mean {sum(loads) / len(loads):.2f}, max {max(loads):.2f}", flush=True)
    if where:
        print(f"[{args.label}] drops by position in the bag [s: count]: "
              + ", ".join(f"{t:.1f}: {n}" for t, n in sorted(where.items())), flush=True)
    for f in fails:
        print(f"[{args.label}] FAIL: {f}", flush=True)
    sys.exit(1 if fails else 0)


if __name__ == "__main__":
    main()
