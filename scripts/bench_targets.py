#!/usr/bin/env python3
"""Prints each speed target of bench/targets.tsv beside its figure (median CPU time from the benchmarks' JSON
output in DIR) and says which are missed. Usage: bench_targets.py bench/targets.tsv DIR. Exits 0: a report, not a
test (nothing in `make test` depends on timing); exits 2 when a figure is missing."""
import json
import os
import re
import sys

TO_MS = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}


def medians(directory):
    out = {}
    for name in os.listdir(directory):
        if not name.endswith(".json"):
            continue
        with open(os.path.join(directory, name)) as f:
            data = json.load(f)
        for b in data.get("benchmarks", []):
            if b.get("aggregate_name") == "median" or b.get("run_type") == "iteration" and "run_name" in b:
                # A benchmark that sets its own repetitions has "/repeats:N" in its run name; the targets do not.
                key = (name[:-5], re.sub(r"/repeats:\d+$", "", b.get("run_name", b["name"])))
                if b.get("aggregate_name") == "median" or key not in out:
                    out[key] = b["cpu_time"] * TO_MS[b.get("time_unit", "ns")]
    return out


def main():
    targets_path, directory = sys.argv[1], sys.argv[2]
    figures = medians(directory)
    met = missed = absent = 0
    print(f"{'target':>10} {'figure':>10}  {'':6}  what")
    with open(targets_path) as f:
        for line in f:
            if not line.strip() or line.startswith("#"):
                continue
            binary, bench, target, what = line.rstrip("\n").split("\t")
            target = float(target)
            fig = figures.get((binary, bench))
            if fig is None:
                absent += 1
                print(f"{target:8.3f}ms {'-':>10}  absent  {what} ({binary} {bench})")
                continue
            ok = fig <= target
            met += ok
            missed += not ok
            print(f"{target:8.3f}ms {fig:8.3f}ms  {'met' if ok else 'MISSED':6}  {what}"
                  + ("" if ok else f" ({fig / target:.1f}x the target)"))
    print(f"speed targets: {met} met, {missed} missed, {absent} not measured (median CPU time, one thread)")
    return 2 if absent else 0


if __name__ == "__main__":
    sys.exit(main())
