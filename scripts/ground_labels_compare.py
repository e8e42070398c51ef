#!/usr/bin/env python3
"""Compares the ground labels of two builds, case by case: BEFORE and AFTER are folders written by
`ground_segmentation_bench --dump_labels=DIR` (one GroundLabel byte per point: 0 invalid, 1 ground, 2 non-ground;
CASE.model: the ground model's cells; CASE.truth: the simulator's PointLabel, 1 = ground). Prints per case the
points whose label differs, whether the ground model is bit for bit the same (if not: how many cells changed state
and the largest change of a plane's coefficients) and, where the truth is known, precision and recall of the ground label before and after (points with a truth label only).
Usage: ground_labels_compare.py BEFORE AFTER. Exits 1 when a label or the model differs or a case is missing, 0 otherwise."""
import os
import struct
import sys


def quality(labels, truth):
    tp = fp = fn = 0
    for p, t in zip(labels, truth):
        if t == 0:  # a miss or no truth label
            continue
        predicted, ground = p == 1, t == 1
        tp += predicted and ground
        fp += predicted and not ground
        fn += ground and not predicted
    precision = tp / (tp + fp) if tp + fp else 0.0
    recall = tp / (tp + fn) if tp + fn else 0.0
    return precision, recall


def model_difference(a, b):
    """Cells whose state differs, and the largest |change| of a, b (slopes) and c (offset, m) over the cells."""
    if len(a) != len(b) or len(a) % 13:
        return None
    states = 0
    worst = [0.0, 0.0, 0.0]
    for k in range(0, len(a), 13):
        pa, pb = struct.unpack_from("<3f", a, k), struct.unpack_from("<3f", b, k)
        states += a[k + 12] != b[k + 12]
        for i in range(3):
            worst[i] = max(worst[i], abs(pa[i] - pb[i]))
    return states, worst


def main():
    before, after = sys.argv[1], sys.argv[2]
    names = sorted(n[:-7] for n in os.listdir(before) if n.endswith(".labels"))
    if not names:
        print(f"no .labels in {before}")
        return 1
    bad = 0
    for name in names:
        a_path, b_path = os.path.join(before, name + ".labels"), os.path.join(after, name + ".labels")
        if not os.path.exists(b_path):
            print(f"{name}: missing in {after}")
            bad += 1
            continue
        a, b = open(a_path, "rb").read(), open(b_path, "rb").read()
        differ = sum(1 for x, y in zip(a, b) if x != y) + abs(len(a) - len(b))
        line = f"{name}: {len(a)} points, {sum(1 for x in a if x == 1)} ground before, {differ} labels differ"
        truth_path = os.path.join(before, name + ".truth")
        if os.path.exists(truth_path):
            truth = open(truth_path, "rb").read()
            pa, ra = quality(a, truth)
            pb, rb = quality(b, truth)
            line += f"; precision {pa:.5f} -> {pb:.5f}, recall {ra:.5f} -> {rb:.5f}"
        ma_path, mb_path = os.path.join(before, name + ".model"), os.path.join(after, name + ".model")
        model_same = None
        if os.path.exists(ma_path) and os.path.exists(mb_path):
            ma, mb = open(ma_path, "rb").read(), open(mb_path, "rb").read()
            model_same = ma == mb
            line += "; ground model " + ("identical" if model_same else "DIFFERS")
            diff = None if model_same else model_difference(ma, mb)
            if diff is not None:
                states, (da, db, dc) = diff
                line += f" ({states} cell states, max |da| {da:.2g}, |db| {db:.2g}, |dc| {dc:.2g} m)"
        print(line)
        bad += differ != 0 or model_same is False
    print(f"{len(names)} cases, {bad} with differences")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
