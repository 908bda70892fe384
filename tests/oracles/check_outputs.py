"""Independent checks of a tessera output folder with trimesh, pymeshlab and plain Python.

usage: check_outputs.py OUTDIR

Reads report.json, types.csv, panels.csv, panels.obj/.mtl, panels.glb and the cut files
(cut/T*.dxf, cut/T*.svg) written by `tessera panelize` and checks them with tools tessera did
not write (trimesh, pymeshlab, ezdxf, an XML parser). Prints one JSON line of what it measured; exits
non-zero (AssertionError) at the first disagreement.
"""
import csv
import json
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import ezdxf
import numpy as np
import pymeshlab
import trimesh

REL = 1e-6


UNITS_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4, "ft": 304.8}


def obj_frame(path):
    """The unit (mm per file unit) and whether +Y is up, from the header line tessera writes."""
    header = open(path).readline()
    assert header.startswith("# tessera panel layout:"), f"{path}: no header: {header!r}"
    unit = header.split("units ")[1].split(",")[0].strip()
    return UNITS_MM[unit], "up +Y" in header


def blender_import(raw_verts):
    """Blender's OBJ importer with its defaults (forward -Z, up Y, scale 1): the file's (x, y, z)
    becomes Blender's (x, -z, y), in metres."""
    v = np.asarray(raw_verts, dtype=float)
    return np.column_stack([v[:, 0], -v[:, 2], v[:, 1]])


def read_obj(path):
    """A minimal OBJ reader of our own: vertices (mm, +Z up, undoing the header's frame), and
    faces per group."""
    verts, groups, current = [], {}, None
    mm, y_up = obj_frame(path)
    for line in open(path):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            verts.append([float(x) for x in parts[1:4]])
        elif parts[0] == "g":
            current = parts[1]
            groups.setdefault(current, [])
        elif parts[0] == "f":
            groups[current].append([int(x.split("/")[0]) - 1 for x in parts[1:4]])
    verts = np.array(verts) * mm
    if y_up:
        verts = np.column_stack([verts[:, 0], -verts[:, 2], verts[:, 1]])
    return verts, groups


def sorted_edges(p):
    a, b, c = p
    d = lambda x, y: math.sqrt((x[0] - y[0]) ** 2 + (x[1] - y[1]) ** 2 + (x[2] - y[2]) ** 2)
    return sorted([d(a, b), d(b, c), d(c, a)])


def heron(k):
    """Area of a triangle from its sorted edges (Kahan's stable form)."""
    c, b, a = k
    s = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c))
    return 0.25 * math.sqrt(max(s, 0.0))


def close(a, b, tol):
    return all(abs(a[k] - b[k]) <= tol for k in range(3))


def hex_rgb(h):
    return [int(h[1:3], 16), int(h[3:5], 16), int(h[5:7], 16)]


def main():
    out = Path(sys.argv[1])
    report = json.load(open(out / "report.json"))
    tol = report["tolerance_mm"]
    types = {r["type"]: r for r in csv.DictReader(open(out / "types.csv"))}
    verts, groups = read_obj(out / "panels.obj")
    n_faces = sum(len(f) for f in groups.values())
    assert n_faces == report["panels"], f"OBJ has {n_faces} faces, report says {report['panels']}"
    assert set(groups) == set(types), "OBJ groups differ from types.csv"
    for t, faces in groups.items():
        assert len(faces) == int(types[t]["count"]), f"{t}: {len(faces)} faces in OBJ, types.csv says {types[t]['count']}"

    # --- independent binning, recomputed from the OBJ's vertices: a panel joins the first type
    # it can join while every member stays within the tolerance of the type's mother (its
    # least-area member, the earliest on a tie); panels in the mesh's face order, as panels.csv
    # lists them
    rows = list(csv.DictReader(open(out / "panels.csv")))
    assert len(rows) == n_faces
    # --- handedness, recomputed from the OBJ's winding: R when the shortest, middle and longest
    # edges follow each other counter-clockwise seen from outside, L when clockwise, S when two
    # edges are within the tolerance (its own mirror image)
    distinct = report["options"]["handedness"] == "distinct"
    hands = []
    per_type = {t: {"R": 0, "L": 0, "S": 0} for t in types}
    for r in rows:
        a, b, c = [np.array(verts[int(r[k])]) for k in ("v0", "v1", "v2")]
        edges = [np.linalg.norm(b - a), np.linalg.norm(c - b), np.linalg.norm(a - c)]
        order = sorted(range(3), key=lambda k: edges[k])
        gaps = [edges[order[1]] - edges[order[0]], edges[order[2]] - edges[order[1]]]
        if min(gaps) <= tol:
            hand = "S"
        else:
            hand = "R" if order[1] == (order[0] + 1) % 3 else "L"
        # a gap within rounding of the tolerance is decided by digits the OBJ does not keep
        if all(abs(g - tol) > 1e-3 for g in gaps):
            assert hand == r["hand"], f"panel {r['panel']}: hand {r['hand']}, recomputed {hand}"
        hands.append(r["hand"])
        per_type[r["type"]][r["hand"]] += 1
    for t, n in per_type.items():
        written = {h: int(types[t]["count_" + h.lower()]) for h in "RLS"}
        assert written == n, f"{t}: types.csv gives hands {written}, panels.csv {n}"
        if distinct:
            assert sum(1 for v in n.values() if v) == 1, f"{t} mixes hands {n} with --handedness distinct"
    counted = report["mapping"]["hands"]
    assert counted == {h: hands.count(h) for h in "RLS"}, f"report hands {counted}"
    members, mothers, assign, group_of = [], [], [], []
    worst_mother = 0.0
    for r, hand in zip(rows, hands):
        tri = [verts[int(r[k])] for k in ("v0", "v1", "v2")]
        key = sorted_edges(tri)
        area = heron(key)
        group = hand if distinct else None
        found = None
        for i, (m_key, m_area) in enumerate(mothers):
            if group_of[i] != group or not close(key, m_key, tol):
                continue
            if area < m_area and not all(close(k, key, tol) for k in members[i]):
                continue
            found = i
            break
        if found is None:
            members.append([])
            mothers.append((key, area))
            group_of.append(group)
            found = len(mothers) - 1
        members[found].append(key)
        if area < mothers[found][1]:
            mothers[found] = (key, area)
        assign.append(found)
    # our type labels in order of foundation must be the same partition as the recomputed one
    label_of = {}
    for r, a in zip(rows, assign):
        label_of.setdefault(a, r["type"])
        assert label_of[a] == r["type"], f"panel {r['panel']}: recomputed type differs from {r['type']}"
    assert len(mothers) == len(types), f"recomputed {len(mothers)} types, tessera wrote {len(types)}"
    # the promise: every panel within the tolerance of the mother that types.csv says is cut
    # (written to 0.1 µm)
    for r in rows:
        key = sorted_edges([verts[int(r[k])] for k in ("v0", "v1", "v2")])
        mother = [float(types[r["type"]][k]) for k in ("edge_short_mm", "edge_medium_mm", "edge_long_mm")]
        worst_mother = max(worst_mother, max(abs(key[k] - mother[k]) for k in range(3)))
    assert worst_mother <= tol + 1e-4, f"a panel is {worst_mother} mm from its mother (tolerance {tol})"
    gap = report["worst_gap_mm"]
    assert abs(gap - worst_mother) <= 1e-3, f"report worst_gap_mm {gap}, measured against the mothers {worst_mother}"

    # --- trimesh: panels.glb
    scene = trimesh.load(out / "panels.glb", force="scene")
    glb_faces = {}
    for node in scene.graph.nodes_geometry:
        transform, geom_name = scene.graph[node]
        g = scene.geometry[geom_name]
        glb_faces[node] = g
    assert sum(len(g.faces) for g in glb_faces.values()) == report["panels"]
    for name, g in glb_faces.items():
        assert name in types, f"GLB node {name} is not a type"
        assert len(g.faces) == int(types[name]["count"]), f"GLB {name}: {len(g.faces)} faces"
        colour = np.asarray(g.visual.material.baseColorFactor)[:3]
        if colour.dtype != np.uint8:
            colour = np.round(colour * 255)
        assert np.all(np.abs(colour.astype(int) - hex_rgb(types[name]["colour"])) <= 1), f"GLB {name} colour {colour}"
        # positions: glTF frame (x, z, -y) in metres, back to mm +Z up
        ours = sorted(tuple(sorted(tuple(np.round(verts[v], 6)) for v in f)) for f in groups[name])
        theirs_v = np.column_stack([g.vertices[:, 0], -g.vertices[:, 2], g.vertices[:, 1]]) * 1000.0
        scale = np.abs(verts).max()
        theirs = [sorted(tuple(theirs_v[v]) for v in f) for f in g.faces]
        ours_arr = np.array(sorted(ours))
        theirs_arr = np.array(sorted(tuple(tuple(x) for x in t) for t in theirs))
        assert ours_arr.shape == theirs_arr.shape
        err = np.abs(ours_arr - theirs_arr).max() / scale
        assert err < REL, f"GLB {name}: positions differ by {err} relative"

    # --- panel ids in panels.glb: every corner carries its panel's index (`_PANEL`); a type's
    # primitive holds exactly the panels panels.csv gives that type, each at its OBJ position
    raw_scene = trimesh.load(out / "panels.glb", force="scene", process=False)
    type_of_panel = {int(r["panel"]): r["type"] for r in rows}
    obj_faces = [tuple(int(r[k]) for k in ("v0", "v1", "v2")) for r in rows]
    seen = 0
    for name, g in raw_scene.geometry.items():
        ids = np.asarray(g.vertex_attributes["_PANEL"]).reshape(-1)
        assert len(ids) == 3 * len(g.faces), f"GLB {name}: {len(ids)} panel ids for {len(g.faces)} faces"
        for f in g.faces:
            panel = int(ids[f[0]])
            assert ids[f[0]] == ids[f[1]] == ids[f[2]], f"GLB {name}: a face's corners name panels {ids[f]}"
            assert type_of_panel[panel] == name, f"GLB {name} holds panel {panel} of {type_of_panel[panel]}"
            theirs = np.column_stack([g.vertices[f, 0], -g.vertices[f, 2], g.vertices[f, 1]]) * 1000.0
            ours = np.array([verts[v] for v in obj_faces[panel]])
            assert np.abs(theirs - ours).max() < 1e-3 + REL * np.abs(ours).max(), f"panel {panel}: GLB corners {theirs}"
            seen += 1
    assert seen == report["panels"], f"GLB names {seen} panels"
    # MeshLab loads each primitive as a layer: together they hold three corners a panel, not the
    # whole model's vertices per type
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(out / "panels.glb"))
    meshlab_vertices = sum(ms.mesh(i).vertex_number() for i in range(ms.mesh_number()))
    assert meshlab_vertices == 3 * report["panels"], f"pymeshlab loads {meshlab_vertices} GLB vertices"

    # --- trimesh: panels.obj (split by material)
    obj_scene = trimesh.load(out / "panels.obj", force="scene", group_material=True)
    obj_total = sum(len(g.faces) for g in obj_scene.geometry.values())
    assert obj_total == report["panels"], f"trimesh reads {obj_total} OBJ faces"
    for g in obj_scene.geometry.values():
        name = g.visual.material.name
        assert len(g.faces) == int(types[name]["count"]), f"OBJ {name}: {len(g.faces)} faces"
        diffuse = np.asarray(g.visual.material.diffuse)[:3].astype(int)
        assert np.all(np.abs(diffuse - hex_rgb(types[name]["colour"])) <= 1), f"OBJ {name} colour {diffuse}"

    # --- pymeshlab: topology of the OBJ and the GLB after merging duplicate vertices
    topo = {}
    for fname in ("panels.obj", "panels.glb"):
        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(str(out / fname))
        if ms.mesh_number() > 1:
            ms.generate_by_merging_visible_meshes()
        ms.meshing_merge_close_vertices(threshold=pymeshlab.PercentageValue(0.0001))
        m = ms.current_mesh()
        t = ms.get_topological_measures()
        topo[fname] = {
            "faces": m.face_number(),
            "non_two_manifold_edges": t["non_two_manifold_edges"],
            "boundary_loops": t["number_holes"],
        }
        mesh_report = report["mesh"]
        assert m.face_number() == report["panels"], f"{fname}: pymeshlab sees {m.face_number()} faces"
        assert t["non_two_manifold_edges"] == mesh_report["non_manifold_edges"], f"{fname}: {t}"
        assert t["number_holes"] == mesh_report["boundary_loops"], f"{fname}: {t['number_holes']} holes"

    # --- nodes.csv and edges.csv against the OBJ: every node where the OBJ has it (the OBJ read
    # as Blender reads it, in metres with its default axes: a default run must come in upright
    # and to size), every edge once with its length, its panels' types and its kink and sense
    nodes = list(csv.DictReader(open(out / "nodes.csv")))
    assert len(nodes) == len(verts), f"nodes.csv has {len(nodes)} rows, the OBJ {len(verts)} vertices"
    node_xyz = np.array([[float(r[k]) for k in ("x_mm", "y_mm", "z_mm")] for r in nodes])
    raw = [[float(x) for x in l.split()[1:4]] for l in open(out / "panels.obj") if l.startswith("v ")]
    mm, y_up = obj_frame(out / "panels.obj")
    if mm == 1000.0 and y_up:
        blender = blender_import(raw) * 1000.0
        err = np.abs(blender - node_xyz).max()
        assert err < 1e-3 + REL * np.abs(node_xyz).max(), f"the OBJ as Blender imports it is {err} mm off nodes.csv"
    err = np.abs(np.asarray(verts) - node_xyz).max()
    assert err < 1e-3 + REL * np.abs(node_xyz).max(), f"OBJ vertices {err} mm off nodes.csv"
    dev_max = max(float(r["deviation_mm"]) for r in nodes)
    assert abs(dev_max - report["deviation_mm"]["max"]) < 1e-3, f"nodes.csv deviation max {dev_max}"
    edges_rows = list(csv.DictReader(open(out / "edges.csv")))
    sides = {}
    for r in rows:
        f = [int(r[k]) for k in ("v0", "v1", "v2")]
        for k in range(3):
            a, b = f[k], f[(k + 1) % 3]
            sides.setdefault((min(a, b), max(a, b)), []).append((int(r["panel"]), f))
    assert len(edges_rows) == len(sides), f"edges.csv has {len(edges_rows)} edges, the panels {len(sides)}"
    valence = {}
    for r in edges_rows:
        a, b = int(r["node_a"]), int(r["node_b"])
        valence[a] = valence.get(a, 0) + 1
        valence[b] = valence.get(b, 0) + 1
        on = sides[(min(a, b), max(a, b))]
        length = np.linalg.norm(node_xyz[a] - node_xyz[b])
        assert abs(length - float(r["length_mm"])) < 1e-3, f"edge {r['edge']}: length {r['length_mm']}, measured {length}"
        panels = sorted(p for p, _ in on)
        written = sorted(int(r[k]) for k in ("panel_1", "panel_2") if r[k] != "")
        assert panels == written, f"edge {r['edge']}: panels {written}, the OBJ has {panels}"
        for k, p in (("type_1", r["panel_1"]), ("type_2", r["panel_2"])):
            if p != "":
                assert r[k] == type_of_panel[int(p)], f"edge {r['edge']}: {k} {r[k]}"
        if len(on) == 2:
            (p1, f1), (p2, f2) = sorted(on) if int(r["panel_1"]) == min(panels) else sorted(on, reverse=True)
            normal = lambda f: np.cross(node_xyz[f[1]] - node_xyz[f[0]], node_xyz[f[2]] - node_xyz[f[0]])
            n1, n2 = normal(f1), normal(f2)
            n1, n2 = n1 / np.linalg.norm(n1), n2 / np.linalg.norm(n2)
            kink = math.degrees(math.acos(max(-1.0, min(1.0, float(np.dot(n1, n2))))))
            assert abs(kink - float(r["kink_deg"])) < 1e-3, f"edge {r['edge']}: kink {r['kink_deg']}, measured {kink}"
            off = [v for v in f2 if v not in (a, b)][0]
            sense = "ridge" if np.dot(node_xyz[off] - node_xyz[a], n1) < 0 else "valley"
            if kink > 1e-3:
                assert r["fold"] == sense, f"edge {r['edge']}: {r['fold']}, the normals say {sense}"
        else:
            assert r["kink_deg"] == "" and r["fold"] == "", f"boundary edge {r['edge']} has a kink"
    for r in nodes:
        assert int(r["edges"]) == valence.get(int(r["node"]), 0), f"node {r['node']}: {r['edges']} edges"

    # --- the cut files: ezdxf reads each type's DXF, an XML parser its SVG; the outline's edges
    # are the mother's (types.csv) to 0.01 mm; the corners A, B, C of the drawing go to the nodes
    # node_a, node_b, node_c of panels.csv (each slot edge within the tolerance of the drawn
    # one); and `turned_over` is what the orientations say: the drawing is seen from outside, so
    # a slot whose A, B, C run the other way round seen from outside takes the panel turned over
    drawn = {}
    for t, row in types.items():
        doc = ezdxf.readfile(out / "cut" / f"{t}.dxf")
        assert doc.header.get("$INSUNITS") == 4, f"{t}.dxf: $INSUNITS {doc.header.get('$INSUNITS')} (4 = mm)"
        outlines = [e for e in doc.modelspace() if e.dxftype() == "LWPOLYLINE"]
        assert len(outlines) == 1, f"{t}.dxf: {len(outlines)} outlines"
        poly = outlines[0]
        assert poly.closed and poly.dxf.layer == "CUT", f"{t}.dxf: outline closed {poly.closed}, layer {poly.dxf.layer}"
        corners = [np.array(p[:2]) for p in poly.get_points("xy")]
        assert len(corners) == 3, f"{t}.dxf: {len(corners)} corners"
        a, b, c = corners
        edges = [np.linalg.norm(b - c), np.linalg.norm(c - a), np.linalg.norm(a - b)]
        mother = [float(row[k]) for k in ("edge_short_mm", "edge_medium_mm", "edge_long_mm")]
        assert all(abs(edges[k] - mother[k]) < 0.01 for k in range(3)), f"{t}.dxf edges {edges}, types.csv {mother}"
        texts = [e.dxf.text for e in doc.modelspace() if e.dxftype() == "TEXT"]
        assert any(x.startswith(f"{t}  x{row['count']}") for x in texts), f"{t}.dxf: no title line in {texts}"
        for letter in "ABC":
            assert letter in texts, f"{t}.dxf: no corner label {letter}"
        svg = ET.parse(out / "cut" / f"{t}.svg").getroot()
        assert svg.get("width").endswith("mm"), f"{t}.svg is not sized in mm"
        polygon = svg.find("{http://www.w3.org/2000/svg}polygon")
        # SVG's y runs down: mirror it back
        pts = [np.array([float(x), -float(y)]) for x, y in (p.split(",") for p in polygon.get("points").split())]
        assert max(np.linalg.norm(pts[k] - corners[k]) for k in range(3)) < 0.01, f"{t}.svg outline differs from the DXF"
        drawn[t] = (corners, (b - a)[0] * (c - a)[1] - (b - a)[1] * (c - a)[0] > 0)
    turned = 0
    for r in rows:
        corners, ccw = drawn[r["type"]]
        v = [np.array(verts[int(r[k])]) for k in ("v0", "v1", "v2")]
        outward = np.cross(v[1] - v[0], v[2] - v[0])
        n = [np.array(verts[int(r[k])]) for k in ("node_a", "node_b", "node_c")]
        assert sorted(int(r[k]) for k in ("node_a", "node_b", "node_c")) == sorted(int(r[k]) for k in ("v0", "v1", "v2"))
        for k in range(3):
            slot = np.linalg.norm(n[(k + 1) % 3] - n[(k + 2) % 3])
            cut = np.linalg.norm(corners[(k + 1) % 3] - corners[(k + 2) % 3])
            assert abs(slot - cut) <= tol + 1e-3, f"panel {r['panel']}: edge {'abc'[k]} {slot} in the slot, {cut} cut"
        slot_ccw = np.dot(np.cross(n[1] - n[0], n[2] - n[0]), outward) > 0
        assert int(r["turned_over"]) == int(slot_ccw != ccw), f"panel {r['panel']}: turned_over {r['turned_over']}"
        turned += int(r["turned_over"])
        if distinct and r["hand"] != "S":
            assert r["turned_over"] == "0", f"panel {r['panel']} ({r['hand']}) is turned over with --handedness distinct"

    print(json.dumps({
        "panels": report["panels"],
        "types": len(types),
        "trimesh_glb_faces": sum(len(g.faces) for g in glb_faces.values()),
        "trimesh_obj_faces": obj_total,
        "pymeshlab": topo,
        "worst_gap_to_mother_mm": worst_mother,
        "cut_files": 2 * len(drawn),
        "pymeshlab_glb_vertices": meshlab_vertices,
        "turned_over": turned,
    }))


if __name__ == "__main__":
    main()
