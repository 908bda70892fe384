"""Evaluate a NURBS surface with geomdl, as an independent oracle for tessera's evaluator.

usage: geomdl_eval.py (native|geomdl) SURFACE.json PARAMS.json

PARAMS.json is a list of [u, v] pairs. Prints JSON: {"points": [[x,y,z]...], "du": [...], "dv": [...]}
with derivatives from geomdl's own algorithm. For "native", SURFACE.json is tessera's layout
(control_points[i][j], i along u; weights[i][j]); for "geomdl", it is geomdl's exchange JSON and
geomdl's own importer reads it.
"""
import json
import sys

from geomdl import NURBS, exchange


def native_surface(path):
    d = json.load(open(path))
    s = NURBS.Surface()
    s.degree_u = d["degree_u"]
    s.degree_v = d["degree_v"]
    cu = len(d["control_points"])
    cv = len(d["control_points"][0])
    s.ctrlpts_size_u = cu
    s.ctrlpts_size_v = cv
    # geomdl's flat order has v varying fastest
    s.ctrlpts = [p for row in d["control_points"] for p in row]
    weights = d.get("weights") or [[1.0] * cv for _ in range(cu)]
    s.weights = [w for row in weights for w in row]
    s.knotvector_u = d["knots_u"]
    s.knotvector_v = d["knots_v"]
    return s


def main():
    kind, surface_path, params_path = sys.argv[1:4]
    if kind == "native":
        s = native_surface(surface_path)
    else:
        s = exchange.import_json(surface_path)[0]
    params = json.load(open(params_path))
    out = {"points": [], "du": [], "dv": []}
    for u, v in params:
        skl = s.derivatives(u, v, order=1)
        out["points"].append(list(skl[0][0]))
        out["du"].append(list(skl[1][0]))
        out["dv"].append(list(skl[0][1]))
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
