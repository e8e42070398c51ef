#!/usr/bin/env python3
"""Writes the pending OSM input timeout-project-geometry_cpp_122-quadratic_overlap.osm (900 KB, so generated rather
than committed): two lanelets over the same two 40 km bounds of 4000 nodes each. Their overlap polygon has ~8000
vertices, and LaneMap::buildGraph (src/core/lane_map.cpp:379) projects every one onto both 80000-point centerlines
(Polyline::project, geometry.cpp:122, linear in the centerline): ~1.3e9 segment tests, past libFuzzer's 10 s.

usage: make_quadratic_overlap.py OUT.osm
"""
import sys

n, length = 4000, 40000.0
out = ['<?xml version="1.0"?>\n<osm version="0.6">\n']
for i in range(n):
    x = length * i / (n - 1)
    out.append('<node id="%d" lat="0" lon="0"><tag k="local_x" v="%.3f"/><tag k="local_y" v="0"/></node>\n' % (1 + i, x))
    out.append('<node id="%d" lat="0" lon="0"><tag k="local_x" v="%.3f"/><tag k="local_y" v="3.5"/></node>\n'
               % (100001 + i, x))
for way, first in ((900001, 1), (900002, 100001)):
    out.append('<way id="%d">%s<tag k="type" v="line_thin"/></way>\n'
               % (way, "".join('<nd ref="%d"/>' % (first + i) for i in range(n))))
for lanelet in (1, 2):
    out.append('<relation id="%d"><member type="way" ref="900002" role="left"/><member type="way" ref="900001" '
               'role="right"/><tag k="type" v="lanelet"/><tag k="subtype" v="road"/></relation>\n' % lanelet)
out.append('</osm>\n')
with open(sys.argv[1], "w") as f:
    f.write("".join(out))
