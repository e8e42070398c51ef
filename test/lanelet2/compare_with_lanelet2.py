#!/usr/bin/env python3
"""Compares `lane_map_tool graph --json` with Lanelet2's own RoutingGraph (the PyPI wheel), relation by relation.

Usage: compare_with_lanelet2.py --tool LANE_MAP_TOOL [--route-pairs N] MAP.osm...

For every map: the speed limit of every lane (Lanelet2's traffic rules), successors, lane-changeable left/right neighbours (Lanelet2 `left`/`right`), adjacent neighbours
without permission (`adjacentLeft`/`adjacentRight`) must agree exactly; conflicts (Lanelet2 `conflicting`) are compared
with their type (merging: the two share a successor, diverging: a predecessor, else crossing) and every difference
must fall under a documented reason, checked here with Shapely (GEOS), not with the code under test:
  sliver        the overlap's area is under conflict_min_area (we drop it, Lanelet2 keeps any interior overlap)
  joined_ends   the two lanes connect in our graph through bound ends within connect_tolerance that are distinct
                OSM nodes (Lanelet2 connects by node identity only)
  duplicated    the two lanes share a boundary drawn twice (two ways, same line): neighbours for us
  lanelet2_inverted_pair  both lanes are driven against their lanelets' bounds: Lanelet2 never tests two
                inverted lanelets against each other (it reports the other direction pairs of the same lanelets)
Successor and neighbour differences are allowed only for the two kept behaviours (joined_ends, duplicated) and
are listed; a conflict's type may differ only through a joined successor. An unexplained difference fails (exit 1). Lanes are ids; a two-way lanelet driven against its bounds is -id, which is
Lanelet2's inverted lanelet; Lanelet2's conflict between a two-way lanelet's two directions is our "reverse"
relation. Map frames (maps with lat/lon): every bound vertex of `lane_map_tool graph --json --bounds` in the local frame
must agree with Lanelet2's LocalCartesianProjector, in --frame utm with Lanelet2's UtmProjector (same origin, no
offset), within FRAME_TOLERANCE_M. The wheel has no MGRS projector (Autoware's MGRSProjector is in
lanelet2_extension, not on PyPI): --frame mgrs is checked against Lanelet2's UTM minus the south-west corner of the
origin's 100 km grid square (MGRS's definition, written here). With --route-pairs N, N seeded random pairs of
lanes are routed by both
(`lane_map_tool route` and `RoutingGraph.getRoute`) and the connected shares must be equal pair by pair.
VRU lanes (issue 17): for pedestrians and for bicycles, the lanes that are not for vehicles but that Lanelet2's
German pedestrian / bicycle rules let the participant pass (lanelet and inverted lanelet) must be our lanes with that
participant, and their successors Lanelet2's RoutingGraph for that participant restricted to them (the rest of
Lanelet2's bicycle graph is roads, which are vehicle lanes here); their conflicts with vehicle lanes must be the pairs
Lanelet2's geometry::overlaps3d finds between them and the vehicle graph's lanelets (what
RoutingGraphContainer::conflictingInGraph does; not in the Python binding), each with its overlap area and station
intervals checked with Shapely on Lanelet2's own polygons and bounds (VRU_AREA_TOLERANCE, VRU_STATION_TOLERANCE_M;
the stations on the centerline as the README defines it, built here with Shapely: Lanelet2's own centerline is
another construction, its deviation is printed, not checked). Documented differences, checked here: sliver, joined_ends (as above) and
  crosswalk_both_ways  a crosswalk tagged one_way=yes (Autoware's tools write it on every lanelet): Lanelet2 walks it
                one way only, we walk every crosswalk both ways (a crossing is entered from either kerb)
Exit 0: all agree; 1: a disagreement; 2: usage or tool failure.
"""
import argparse
import json
import math
import random
import subprocess
import sys

import lanelet2
from lanelet2.projection import LocalCartesianProjector, UtmProjector
import shapely.geometry as sg


FRAME_TOLERANCE_M = 0.005
# A conflict's overlap area: ours (GEOS on our polygons) against Shapely on Lanelet2's, relative or absolute [m^2].
VRU_AREA_TOLERANCE = (0.01, 0.05)
# A conflict's station interval ends: ours against Shapely's projection of the overlap onto the centerline as the
# README defines it, built here from Lanelet2's bounds (station_line); ours is resampled every 0.5 m [m].
VRU_STATION_TOLERANCE_M = 0.02
CENTERLINE_STEP_M = 0.5  # lane_map_tool's default centerline_step


def key(ll):
    return -ll.id if ll.inverted() else ll.id


def run_tool(tool, args):
    p = subprocess.run([tool] + args, capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def ours_graph(tool, path):
    rc, out, err = run_tool(tool, ["graph", path, "--json"])
    if rc != 0:
        print(f"FAIL {path}: lane_map_tool graph exited {rc}: {err.strip()}")
        sys.exit(2)
    return json.loads(out)


def check_frames(tool, path, ours):
    """Our bound vertices in each frame against Lanelet2's projectors. Returns (summary line, failures)."""
    if ours.get("projection") == "local_xy":
        return "frames: not checked (local_x/local_y map, no lat/lon)", []
    origin = lanelet2.io.Origin(ours["origin"]["lat"], ours["origin"]["lon"])
    utm = UtmProjector(origin, False, False)
    o = utm.forward(lanelet2.core.GPSPoint(ours["origin"]["lat"], ours["origin"]["lon"]))
    corner = (100000.0 * (o.x // 100000.0), 100000.0 * (o.y // 100000.0))
    frames = (("local", LocalCartesianProjector(origin), (0.0, 0.0)), ("utm", utm, (0.0, 0.0)),
              ("mgrs", utm, corner))
    parts, failures = [], []
    for frame, proj, shift in frames:
        rc, out, err = run_tool(tool, ["graph", path, "--json", "--bounds", "--frame", frame])
        if rc != 0:
            failures.append(f"frame {frame}: lane_map_tool graph exited {rc}: {err.strip()}")
            continue
        mine = json.loads(out)
        l2map, _ = lanelet2.io.loadRobust(path, proj)
        worst, n, bad = 0.0, 0, 0
        for lane in mine["lanes"]:
            for side in ("left", "right"):
                b = lane["bounds"][side]
                if b["way"] not in l2map.lineStringLayer:
                    failures.append(f"frame {frame}: lane {lane['id']} {side} bound way {b['way']} not in Lanelet2's map")
                    continue
                ref = []
                for p in l2map.lineStringLayer[b["way"]]:
                    q = (p.x - shift[0], p.y - shift[1])
                    if not ref or q != ref[-1]:  # the loader drops repeated vertices
                        ref.append(q)
                if b["inverted"]:
                    ref.reverse()
                pts = b["points"]
                if len(pts) != len(ref):
                    failures.append(f"frame {frame}: lane {lane['id']} {side} bound: {len(pts)} vertices, "
                                    f"Lanelet2 {len(ref)}")
                    continue
                for (x, y), (rx, ry) in zip(pts, ref):
                    d = ((x - rx) ** 2 + (y - ry) ** 2) ** 0.5
                    worst = max(worst, d)
                    n += 1
                    if d > FRAME_TOLERANCE_M:
                        bad += 1
        if bad:
            failures.append(f"frame {frame}: {bad} of {n} vertices differ from Lanelet2 by more than "
                            f"{FRAME_TOLERANCE_M * 1000:.0f} mm (worst {worst * 1000:.2f} mm)")
        parts.append(f"{frame} ({mine.get('frame_name')}) {n} vertices, worst {worst * 1000:.2f} mm")
    return "frames vs Lanelet2's projectors: " + "; ".join(parts), failures


def polygon(ll):
    pts = [(p.x, p.y) for p in ll.rightBound] + [(p.x, p.y) for p in reversed(list(ll.leftBound))]
    poly = sg.Polygon(pts)
    return poly if poly.is_valid else poly.buffer(0)


def line(ls):
    return sg.LineString([(p.x, p.y) for p in ls])


class Lanelet2Side:
    def __init__(self, path, lat, lon):
        proj = LocalCartesianProjector(lanelet2.io.Origin(lat, lon))
        self.map, errors = lanelet2.io.loadRobust(path, proj)
        self.rules = lanelet2.traffic_rules.create(lanelet2.traffic_rules.Locations.Germany,
                                                   lanelet2.traffic_rules.Participants.Vehicle)
        self.graph = lanelet2.routing.RoutingGraph(self.map, self.rules)
        self.lanes = {}
        for ll in self.map.laneletLayer:
            for cand in (ll, ll.invert()):
                if self.rules.canPass(cand):
                    self.lanes[key(cand)] = cand

    def relations(self):
        succ, left, right, adj_left, adj_right, conf = set(), {}, {}, {}, {}, set()
        for k, ll in self.lanes.items():
            for f in self.graph.following(ll, False):
                succ.add((k, key(f)))
            for name, fn, out in (("left", self.graph.left, left), ("right", self.graph.right, right),
                                  ("adjacentLeft", self.graph.adjacentLeft, adj_left),
                                  ("adjacentRight", self.graph.adjacentRight, adj_right)):
                n = fn(ll)
                if n is not None:
                    out[k] = key(n)
            for c in self.graph.conflicting(ll):
                other = c.lanelet() if hasattr(c, "lanelet") else c
                if other is None:
                    continue
                kb = key(other)
                conf.add((min(k, kb), max(k, kb)))
        return succ, left, right, adj_left, adj_right, conf


_station_lines = {}


def station_line(ll):
    """The centerline stations are measured on, as the README defines it (midpoints of the two bounds at equal
    normalised arc length), built here with Shapely from Lanelet2's bounds: not our code. Lanelet2's own centerline
    pairs vertices otherwise and differs by metres on the asymmetric crosswalks of vm03."""
    k = key(ll)
    if k not in _station_lines:
        left, right = line(ll.leftBound), line(ll.rightBound)
        # Paired every half step of normalised arc length, then resampled every step along that raw line.
        n = max(1, int(math.ceil(max(left.length, right.length) / (0.5 * CENTERLINE_STEP_M))))
        raw = []
        for i in range(n + 1):
            t = i / n
            p, q = left.interpolate(t, normalized=True), right.interpolate(t, normalized=True)
            raw.append(((p.x + q.x) / 2, (p.y + q.y) / 2))
        raw = sg.LineString(raw)
        m = max(1, int(math.ceil(raw.length / CENTERLINE_STEP_M - 1e-9)))
        _station_lines[k] = sg.LineString([raw.interpolate(raw.length * i / m).coords[0] for i in range(m + 1)])
    return _station_lines[k]


def compare_vru(ours, l2, path, failures):
    """Our VRU lanes, their graph and their conflicts with vehicle lanes against Lanelet2. Returns summary lines."""
    opts = ours.get("graph_options", {})
    min_area = opts.get("conflict_min_area", 0.5)
    tol = opts.get("connect_tolerance", 0.25)
    max_dz = opts.get("conflict_max_height_difference", 3.0)
    by_id = {l["id"]: l for l in ours["lanes"]}
    lines = []
    loc = lanelet2.traffic_rules.Locations.Germany
    veh = l2.rules
    for pname, participant in (("pedestrian", lanelet2.traffic_rules.Participants.Pedestrian),
                               ("bicycle", lanelet2.traffic_rules.Participants.Bicycle)):
        rules = lanelet2.traffic_rules.create(loc, participant)
        graph = lanelet2.routing.RoutingGraph(l2.map, rules)
        theirs = {}
        for ll in l2.map.laneletLayer:
            if veh.canPass(ll):
                continue  # a vehicle lane: the vehicle graph's
            for cand in (ll, ll.invert()):
                if rules.canPass(cand):
                    theirs[key(cand)] = cand
        mine = {i for i, l in by_id.items() if not l["vehicle"] and pname in l.get("participants", "").split("+")}
        explained = []
        for i in sorted(mine - set(theirs)):
            attrs = dict(l2.map.laneletLayer[abs(i)].attributes)
            if i < 0 and pname == "pedestrian" and attrs.get("subtype") == "crosswalk" and attrs.get("one_way") == "yes":
                explained.append(f"{pname} lane {i}: ours only: crosswalk_both_ways (crosswalk {abs(i)} is tagged "
                                 f"one_way=yes)")
            else:
                failures.append(f"{pname} lane {i}: ours only, not passable for Lanelet2's {pname} rules")
        for i in sorted(set(theirs) - mine):
            failures.append(f"{pname} lane {i}: passable for Lanelet2's {pname} rules (not for vehicles), not ours")
        common = mine & set(theirs)
        succ1 = {(a, b) for a in common for b in by_id[a]["successors"] if b in common}
        succ2 = set()
        for a in common:
            for f in graph.following(theirs[a], False):
                if key(f) in common:
                    succ2.add((a, key(f)))
        for a, b in sorted(succ1 - succ2):
            la, lb = theirs[a], theirs[b]
            ex, st = (la.leftBound[-1], la.rightBound[-1]), (lb.leftBound[0], lb.rightBound[0])
            d = max(((ex[k].x - st[k].x) ** 2 + (ex[k].y - st[k].y) ** 2) ** 0.5 for k in range(2))
            if d <= tol and (ex[0].id, ex[1].id) != (st[0].id, st[1].id):
                explained.append(f"{pname} successor {a} -> {b}: ours only: joined_ends ({d:.3f} m)")
            else:
                failures.append(f"{pname} successor {a} -> {b}: ours only")
        for a, b in sorted(succ2 - succ1):
            failures.append(f"{pname} successor {a} -> {b}: Lanelet2 only")

        # Conflicts with the vehicle lanes: Lanelet2's overlaps3d (conflictingInGraph) against ours.
        conf1 = {}
        for a in common:
            for c in by_id[a]["conflicts"]:
                if c["id"] in l2.lanes:
                    conf1[(a, c["id"])] = c
        conf2 = set()
        boxes = {}
        for b, vl in l2.lanes.items():
            boxes[b] = polygon(vl).bounds
        for a in common:
            pa = polygon(theirs[a])
            ba = pa.bounds
            for b, vl in l2.lanes.items():
                bb = boxes[b]
                if bb[0] > ba[2] or ba[0] > bb[2] or bb[1] > ba[3] or ba[1] > bb[3]:
                    continue
                if lanelet2.geometry.overlaps3d(theirs[a], vl, max_dz):
                    conf2.add((a, b))
        worst_area = worst_s = worst_l2 = 0.0
        n_checked = 0
        for p in sorted(set(conf1) | conf2):
            a, b = p
            inter = polygon(theirs[a]).intersection(polygon(l2.lanes[b]))
            if p in conf1 and p in conf2:
                c = conf1[p]
                area_tol = max(VRU_AREA_TOLERANCE[0] * inter.area, VRU_AREA_TOLERANCE[1])
                worst_area = max(worst_area, abs(c["area"] - inter.area))
                if abs(c["area"] - inter.area) > area_tol:
                    failures.append(f"{pname} conflict {a} x {b}: area ours {c['area']:.3f}, Shapely on Lanelet2's "
                                    f"polygons {inter.area:.3f} m^2")
                pts = []
                for g in getattr(inter, "geoms", [inter]):
                    if hasattr(g, "exterior"):
                        pts += list(g.exterior.coords)
                if pts:
                    for side, ll, rng in (("s", theirs[a], c["s"]), ("other_s", l2.lanes[b], c["other_s"])):
                        st = [station_line(ll).project(sg.Point(q)) for q in pts]
                        dev = max(abs(min(st) - rng[0]), abs(max(st) - rng[1]))
                        worst_s = max(worst_s, dev)
                        if dev > VRU_STATION_TOLERANCE_M:
                            failures.append(f"{pname} conflict {a} x {b}: {side} ours [{rng[0]}, {rng[1]}], "
                                            f"Shapely [{min(st):.3f}, {max(st):.3f}] m")
                        cl = sg.LineString([(q.x, q.y) for q in ll.centerline])
                        st2 = [cl.project(sg.Point(q)) for q in pts]
                        worst_l2 = max(worst_l2, abs(min(st2) - rng[0]), abs(max(st2) - rng[1]))
                    n_checked += 1
                continue
            if inter.area < min_area:
                explained.append(f"{pname} conflict {a} x {b}: {'Lanelet2' if p in conf2 else 'ours'} only: sliver "
                                 f"(overlap {inter.area:.3f} m^2 < conflict_min_area {min_area})")
                continue
            la, lb = theirs[a], l2.lanes[b]
            joined = False
            for x, y in ((la, lb), (lb, la)):
                ex, st = (x.leftBound[-1], x.rightBound[-1]), (y.leftBound[0], y.rightBound[0])
                d = max(((ex[k].x - st[k].x) ** 2 + (ex[k].y - st[k].y) ** 2) ** 0.5 for k in range(2))
                joined = joined or d <= tol
            if joined and p in conf2:
                explained.append(f"{pname} conflict {a} x {b}: Lanelet2 only: joined_ends (consecutive lanes)")
                continue
            failures.append(f"{pname} conflict {a} x {b}: {'Lanelet2' if p in conf2 else 'ours'} only, overlap "
                            f"{inter.area:.3f} m^2")
        agree_c = len(set(conf1) & conf2)
        n_c = len(set(conf1) | conf2)
        crossing = sum(1 for c in conf1.values() if c["type"] == "CROSSING")
        lines.append(f"{pname} lanes ours {len(mine)} / Lanelet2 {len(theirs)} ({len(common)} common); successors "
                     f"{len(succ1 & succ2)}/{len(succ1 | succ2)} identical; conflicts with vehicle lanes "
                     f"{agree_c}/{n_c} identical ({crossing} crossing), {n_checked} checked: area within "
                     f"{worst_area * 1e4:.1f} cm^2, stations within {worst_s * 1e3:.1f} mm (JSON: 1 mm; on "
                     f"Lanelet2's own centerline, another construction: within {worst_l2:.3f} m, not checked)")
        lines += [f"explained: {e}" for e in explained]
    return lines


def compare_map(tool, path, route_pairs):
    ours = ours_graph(tool, path)
    opts = ours.get("graph_options", {})
    min_area = opts.get("conflict_min_area", 0.5)
    tol = opts.get("connect_tolerance", 0.25)
    l2 = Lanelet2Side(path, ours["origin"]["lat"], ours["origin"]["lon"])
    succ2, left2, right2, adjl2, adjr2, conf2 = l2.relations()

    lanes = {l["id"]: l for l in ours["lanes"] if l["vehicle"]}
    failures = []
    name = path.split("/")[-1]

    # The lane sets: which lanelets a car may drive, and in which directions.
    ids1, ids2 = set(lanes), set(l2.lanes)
    for i in sorted(ids1 - ids2):
        failures.append(f"lane {i}: a vehicle lane for us, not passable for Lanelet2's vehicle rules")
    for i in sorted(ids2 - ids1):
        failures.append(f"lane {i}: passable for Lanelet2's vehicle rules, not a vehicle lane for us")
    common = ids1 & ids2

    # Speed limits: Lanelet2's traffic rules (regulatory element, tag, German default) against ours, lane by lane.
    n_speed = speed_agree = 0
    for i in sorted(common):
        theirs = l2.rules.speedLimit(l2.lanes[i]).speedLimit  # km/h
        mine = lanes[i].get("speed_limit")
        n_speed += 1
        if mine is not None and abs(mine * 3.6 - theirs) < 0.05:
            speed_agree += 1
        else:
            failures.append(f"speed limit of {i}: ours {None if mine is None else round(mine * 3.6, 2)} km/h "
                            f"({lanes[i].get('speed_limit_source')}), Lanelet2 {theirs:.2f} km/h")

    succ1 = {(a, b) for a in lanes for b in lanes[a]["successors"]}
    succ1 = {p for p in succ1 if p[0] in common and p[1] in common}
    succ2 = {p for p in succ2 if p[0] in common and p[1] in common}
    explained = []

    def joined(x, y):
        """x's end edge within tol of y's start edge, through at least one pair of distinct nodes."""
        ex, st = (x.leftBound[-1], x.rightBound[-1]), (y.leftBound[0], y.rightBound[0])
        d = max(((ex[i].x - st[i].x) ** 2 + (ex[i].y - st[i].y) ** 2) ** 0.5 for i in range(2))
        if d <= tol and (ex[0].id, ex[1].id) != (st[0].id, st[1].id):
            return d
        return None

    joined_succ = set()
    for a, b in sorted(succ1 - succ2):
        d = joined(l2.lanes[a], l2.lanes[b])
        if d is None:
            failures.append(f"successor {a} -> {b}: ours only, no documented reason")
        else:
            joined_succ.add((a, b))
            explained.append(f"successor {a} -> {b}: ours only: joined_ends ({a} ends {d:.3f} m from where {b} "
                             f"starts, distinct nodes; connect_tolerance {tol} m)")
    for a, b in sorted(succ2 - succ1):
        failures.append(f"successor {a} -> {b}: Lanelet2 only")
    n_succ = len(succ1 | succ2)
    succ_agree = len(succ1 & succ2)

    nb_total = nb_agree = nb_explained = 0
    for side, chg, adj in (("left", left2, adjl2), ("right", right2, adjr2)):
        for a in sorted(common):
            n = lanes[a][side]
            mine = (n["id"], bool(n["lane_change"])) if n and n["id"] in common else None
            theirs = (chg[a], True) if a in chg else (adj[a], False) if a in adj else None
            if theirs is not None and theirs[0] not in common:
                theirs = None
            if mine is None and theirs is None:
                continue
            nb_total += 1
            if mine == theirs:
                nb_agree += 1
                continue
            if theirs is None and mine is not None:
                la, lb = l2.lanes[a], l2.lanes[mine[0]]
                mb, ob = (la.leftBound, lb.rightBound) if side == "left" else (la.rightBound, lb.leftBound)
                hd = line(mb).hausdorff_distance(line(ob))
                if mb.id != ob.id and hd <= tol:
                    nb_explained += 1
                    explained.append(f"{side} neighbour of {a}: ours {mine[0]}, Lanelet2 none: duplicated (ways "
                                     f"{mb.id} and {ob.id} draw the same line, Hausdorff {hd:.3f} m)")
                    continue
            failures.append(f"{side} neighbour of {a}: ours {mine}, Lanelet2 {theirs} (id, lane change allowed)")

    # Conflicts with their type from Lanelet2's own successors.
    pred2 = {}
    for a, b in succ2:
        pred2.setdefault(b, set()).add(a)
    fol2 = {}
    for a, b in succ2:
        fol2.setdefault(a, set()).add(b)

    def l2_type(a, b, extra=()):
        fol = {k: set(v) for k, v in fol2.items()}
        pred = {k: set(v) for k, v in pred2.items()}
        for x, y in extra:
            fol.setdefault(x, set()).add(y)
            pred.setdefault(y, set()).add(x)
        if fol.get(a, set()) & fol.get(b, set()):
            return "MERGING"
        if pred.get(a, set()) & pred.get(b, set()):
            return "DIVERGING"
        return "CROSSING"

    conf1 = {}
    for a, l in lanes.items():
        for c in l["conflicts"]:
            b = c["id"]
            if a in common and b in common:
                conf1[(min(a, b), max(a, b))] = c["type"]
    conf2 = {p for p in conf2 if p[0] in common and p[1] in common}
    polys = {}

    def poly(i):
        if i not in polys:
            polys[i] = polygon(l2.lanes[i])
        return polys[i]

    def reason(a, b):
        la, lb = l2.lanes[a], l2.lanes[b]
        area = poly(a).intersection(poly(b)).area
        if area < min_area:
            return f"sliver (overlap {area:.3f} m^2 < conflict_min_area {min_area})"
        for x, y in ((la, lb), (lb, la)):
            d = joined(x, y)
            if d is not None:
                return f"joined_ends ({key(x)} ends {d:.3f} m from where {key(y)} starts, distinct nodes)"
        for bx in (la.leftBound, la.rightBound):
            for by in (lb.leftBound, lb.rightBound):
                if bx.id != by.id and line(bx).hausdorff_distance(line(by)) <= tol:
                    return f"duplicated (ways {bx.id} and {by.id} draw the same line)"
        return None

    reverse_pairs = type_mismatch = 0
    for p in sorted(set(conf1) | conf2):
        in1, in2 = p in conf1, p in conf2
        # Lanelet2 makes a two-way lanelet's two directions conflict; we relate them as each other's reverse lane.
        if in2 and not in1 and p[0] == -p[1] and lanes[p[1]].get("reverse") == p[0]:
            reverse_pairs += 1
            continue
        if in1 and in2:
            t2 = l2_type(*p)
            if conf1[p] != t2:
                type_mismatch += 1
                t_joined = l2_type(*p, extra=joined_succ)
                if joined_succ and conf1[p] == t_joined:
                    explained.append(f"conflict {p[0]} x {p[1]}: type ours {conf1[p]}, from Lanelet2's graph {t2}: "
                                     f"joined_ends (the type of Lanelet2's graph plus the joined successors)")
                else:
                    failures.append(f"conflict {p[0]} x {p[1]}: type ours {conf1[p]}, from Lanelet2's graph {t2}")
            continue
        # Lanelet2 tests a lanelet's lanes only against non-inverted lanelets (its spatial search returns lanelets as
        # stored), so two lanes both driven against their bounds never conflict there; it does report the same
        # two lanelets' other direction pairs.
        if in1 and not in2 and p[0] < 0 and p[1] < 0:
            a, b = -p[0], -p[1]
            others = {(min(a, b), max(a, b)), (min(-p[0], p[1]), max(-p[0], p[1])), (min(p[0], -p[1]), max(p[0], -p[1]))}
            if others & conf2:
                explained.append(f"conflict {p[0]} x {p[1]}: ours only: lanelet2_inverted_pair (Lanelet2 never "
                                 f"tests two inverted lanelets; it reports {sorted(others & conf2)})")
                continue
        why = reason(*p)
        side = "Lanelet2 only" if in2 else "ours only"
        if why is None:
            failures.append(f"conflict {p[0]} x {p[1]}: {side}, no documented reason")
        else:
            explained.append(f"conflict {p[0]} x {p[1]}: {side}: {why}")
    n_conf = len(set(conf1) | conf2)
    conf_agree = len(set(conf1) & conf2) - type_mismatch + reverse_pairs

    def pct(a, n):
        return 100.0 if n == 0 else 100.0 * a / n

    n_conf_explained = sum(1 for e in explained if e.startswith("conflict"))
    print(f"{name}: lanes ours {len(ids1)} / Lanelet2 {len(ids2)}; successors {succ_agree}/{n_succ} identical "
          f"({pct(succ_agree, n_succ):.1f} %, {len(joined_succ)} explained); neighbours incl. permission "
          f"{nb_agree}/{nb_total} identical ({pct(nb_agree, nb_total):.1f} %, {nb_explained} explained); conflicts "
          f"{conf_agree}/{n_conf} identical ({pct(conf_agree, n_conf):.1f} %, {n_conf_explained} explained, "
          f"{reverse_pairs} of them two-way lanelets' reverse pairs); speed limits {speed_agree}/{n_speed}")

    for line_ in compare_vru(ours, l2, path, failures):
        print(f"  VRU {line_}")

    frames_line, frame_failures = check_frames(tool, path, ours)
    print(f"  {frames_line}")
    failures += frame_failures

    if route_pairs > 0 and common:
        rng = random.Random(13)
        ids = sorted(common)
        pairs = [(rng.choice(ids), rng.choice(ids)) for _ in range(route_pairs)]
        pairs = [(a, b) for a, b in pairs if a != b]
        found1 = found2 = routes_explained = 0

        def reaches(a, b, extra):
            edges = {}
            for x, y in succ2 | set(extra):
                edges.setdefault(x, set()).add(y)
            for d in (left2, right2):
                for x, y in d.items():
                    edges.setdefault(x, set()).add(y)
            seen, todo = {a}, [a]
            while todo:
                x = todo.pop()
                for y in edges.get(x, ()):
                    if y not in seen:
                        seen.add(y)
                        todo.append(y)
            return b in seen

        arg = ",".join(f"{a}:{b}" for a, b in pairs)
        rc, out, err = run_tool(tool, ["route", path, "--pairs", arg])
        if rc != 0:
            failures.append(f"routing: lane_map_tool route --pairs exited {rc}: {err.strip()}")
            answers = []
        else:
            answers = [json.loads(x) for x in out.splitlines() if x.strip()]
        for (a, b), ans in zip(pairs, answers):
            r1 = bool(ans["found"])
            r2 = l2.graph.getRoute(l2.lanes[a], l2.lanes[b], 0, True) is not None
            found1 += r1
            found2 += r2
            if r1 and not r2 and joined_succ and reaches(a, b, joined_succ):
                explained.append(f"route {a} -> {b}: ours found, Lanelet2 none: joined_ends (Lanelet2's own graph "
                                 f"plus the joined successors connects them)")
                routes_explained += 1
                continue
            if r1 != r2:
                failures.append(f"route {a} -> {b}: ours {'found' if r1 else 'none'}, Lanelet2 "
                                f"{'found' if r2 else 'none'}")
        print(f"  routing: {found1}/{len(pairs)} pairs connect for us, {found2}/{len(pairs)} for Lanelet2 "
              f"({routes_explained} explained)")

    for e in explained:
        print(f"  explained: {e}")
    for f in failures:
        print(f"  DIFFERENCE: {f}")
    return not failures


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tool", required=True)
    ap.add_argument("--route-pairs", type=int, default=0)
    ap.add_argument("maps", nargs="+")
    a = ap.parse_args()
    ok = True
    for m in a.maps:
        ok = compare_map(a.tool, m, a.route_pairs) and ok
    print("lanelet2 comparison:", "all agree" if ok else "DIFFERENCES FOUND")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
