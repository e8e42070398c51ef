#!/usr/bin/env python3
"""Seeds for the OSM fuzz target from large Lanelet2 maps: small, valid maps cut out of each (a few consecutive
lanelets with the ways and nodes they use, the regulatory elements they name left dangling on purpose in some), and
the map's first bytes (a truncated document). Written at fuzz time into build/, never committed (the maps are
shared data, not the project's).

usage: osm_pieces.py OUT_DIR MAP.osm [MAP.osm ...]
"""
import os
import sys
import xml.etree.ElementTree as ET


def piece(root, relations, keep_regulatory):
    ways = {w.get("id"): w for w in root.iter("way")}
    nodes = {n.get("id"): n for n in root.iter("node")}
    rels = {r.get("id"): r for r in root.iter("relation")}
    out = ET.Element("osm", root.attrib)
    for child in root:
        if child.tag not in ("node", "way", "relation"):
            out.append(child)  # geoReference, MetaInfo, bounds
    want_ways, want_rels = [], []
    for rel in relations:
        want_rels.append(rel)
        for m in rel.iter("member"):
            if m.get("type") == "way" and m.get("ref") in ways:
                want_ways.append(ways[m.get("ref")])
            elif keep_regulatory and m.get("type") == "relation" and m.get("ref") in rels:
                reg = rels[m.get("ref")]
                if reg not in want_rels:
                    want_rels.append(reg)
                    for rm in reg.iter("member"):
                        if rm.get("type") == "way" and rm.get("ref") in ways:
                            want_ways.append(ways[rm.get("ref")])
    seen_nodes, seen_ways = set(), set()
    for w in want_ways:
        for nd in w.iter("nd"):
            ref = nd.get("ref")
            if ref in nodes and ref not in seen_nodes:
                seen_nodes.add(ref)
                out.append(nodes[ref])
    for w in want_ways:
        if w.get("id") not in seen_ways:
            seen_ways.add(w.get("id"))
            out.append(w)
    for r in want_rels:
        out.append(r)
    return ET.tostring(out, encoding="utf-8", xml_declaration=True)


def main():
    out_dir = sys.argv[1]
    os.makedirs(out_dir, exist_ok=True)
    for path in sys.argv[2:]:
        stem = os.path.splitext(os.path.basename(path))[0]
        root = ET.parse(path).getroot()
        lanelets = [r for r in root.iter("relation")
                    if any(t.get("k") == "type" and t.get("v") == "lanelet" for t in r.iter("tag"))]
        count = 0
        for n in (1, 2, 4, 8):
            for start in range(0, len(lanelets), max(1, len(lanelets) // 4)):
                data = piece(root, lanelets[start:start + n], keep_regulatory=(start // n) % 2 == 0)
                if len(data) > 60000:
                    continue
                with open(os.path.join(out_dir, "%s_%d_at%d.osm" % (stem, n, start)), "wb") as f:
                    f.write(data)
                count += 1
        with open(path, "rb") as f:
            head = f.read(8192)
        with open(os.path.join(out_dir, "%s_truncated.osm" % stem), "wb") as f:
            f.write(head)
        print("osm_pieces: %s: %d pieces" % (stem, count + 1))


if __name__ == "__main__":
    main()
