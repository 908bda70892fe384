"""Solve a tessera frame model with PyNiteFEA, as an independent check of tessera's frame solver.

usage: pynite_frame.py MODEL.json

MODEL.json: {"nodes": [[x,y,z]...] (mm), "members": [[i,j]...], "E", "G", "A", "Iy", "Iz", "J"
(N, mm), "supports": [[node, [6 bools]]...], "loads": [[Fx,Fy,Fz,Mx,My,Mz]...] (N, N·mm)}.
The section must be square (Iy == Iz) so that results do not depend on how either program orients
the members' local y and z axes. Prints JSON: displacements per node (global), and per member the
axial force, torsion and the resultant bending moment at each end; reactions per supported node.
"""
import contextlib
import json
import math
import sys

from Pynite import FEModel3D


def main():
    m = json.load(open(sys.argv[1]))
    assert abs(m["Iy"] - m["Iz"]) <= 1e-9 * m["Iy"], "the comparison needs a square section"
    model = FEModel3D()
    for k, (x, y, z) in enumerate(m["nodes"]):
        model.add_node(f"N{k}", x, y, z)
    model.add_material("steel", m["E"], m["G"], 0.3, 0.0)
    model.add_section("rhs", m["A"], m["Iy"], m["Iz"], m["J"])
    for k, (i, j) in enumerate(m["members"]):
        model.add_member(f"M{k}", f"N{i}", f"N{j}", "steel", "rhs")
    for node, r in m["supports"]:
        model.def_support(f"N{node}", *r)
    for k, load in enumerate(m["loads"]):
        for direction, value in zip(["FX", "FY", "FZ", "MX", "MY", "MZ"], load):
            if value != 0.0:
                model.add_node_load(f"N{k}", direction, value)
    with contextlib.redirect_stdout(sys.stderr):  # PyNite prints its statics check
        model.analyze_linear(check_statics=True)
    combo = "Combo 1"
    out = {"displacements": [], "members": [], "reactions": []}
    for k in range(len(m["nodes"])):
        n = model.nodes[f"N{k}"]
        out["displacements"].append([n.DX[combo], n.DY[combo], n.DZ[combo], n.RX[combo], n.RY[combo], n.RZ[combo]])
    for k in range(len(m["members"])):
        f = [float(v) for v in model.members[f"M{k}"].f(combo).flatten()]
        out["members"].append({
            "axial": f[6],
            "torsion": f[9],
            "moment_i": math.hypot(f[4], f[5]),
            "moment_j": math.hypot(f[10], f[11]),
        })
    for node, _ in m["supports"]:
        n = model.nodes[f"N{node}"]
        out["reactions"].append([n.RxnFX[combo], n.RxnFY[combo], n.RxnFZ[combo]])
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
