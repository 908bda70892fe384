"""Times, in the Python tools a user would otherwise reach for, the work that
`examples/compare.rs` times in tessera, on the same files, and prints the ratios.

    cargo run --release --example compare -- target/compare
    .venv/bin/python scripts/compare_python.py target/compare

(`scripts/compare.sh` runs both.) Stages: trimesh loading the OBJ and the GLB;
scipy.spatial.Delaunay on the (u, v) points; a numpy-vectorised spring relaxation for the same
number of iterations (3D springs only, no surface projection: less work than tessera's);
a numpy first-fit binning of the sorted edge lengths at 1 mm.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np
import scipy.spatial
import trimesh


def best(repeat, f):
    """The shortest of `repeat` runs of f, after one untimed run (the first pays for lazy imports
    and first-touched memory), and the last run's result."""
    f()
    out, t_best = None, float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        t_best = min(t_best, time.perf_counter() - t)
    return t_best, out


def relax(vertices, edges, boundary, iterations):
    x = vertices.copy()
    a, b = edges[:, 0], edges[:, 1]
    rest = 0.5 * np.linalg.norm(x[a] - x[b], axis=1).mean()
    degree = np.bincount(edges.ravel(), minlength=len(x)).astype(float)
    free = ~boundary
    velocity = np.zeros_like(x)
    for _ in range(iterations):
        d = x[b] - x[a]
        length = np.linalg.norm(d, axis=1)
        f = d * ((length - rest) / np.maximum(length, 1e-12))[:, None]
        force = np.zeros_like(x)
        np.add.at(force, a, f)
        np.add.at(force, b, -f)
        velocity = 0.9 * velocity + force / np.maximum(degree, 1.0)[:, None] * 0.5
        x[free] += velocity[free]
    return x


def first_fit(keys, tol):
    refs = np.empty((0, 3))
    for k in keys:
        if len(refs):
            hit = np.nonzero(np.all(np.abs(refs - k) <= tol, axis=1))[0]
            if len(hit):
                continue
        refs = np.vstack([refs, k])
    return len(refs)


def main():
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "target/compare")
    rust = json.loads((out / "rust.json").read_text())
    # the same number of runs as tessera's side, each stage after one untimed run (the best counts)
    repeat = rust["repeat"]
    t_obj, m = best(repeat, lambda: trimesh.load(out / "mesh.obj", force="mesh"))
    t_glb, g = best(repeat, lambda: trimesh.load(out / "mesh.glb", force="mesh"))
    points = np.loadtxt(out / "points.csv", delimiter=",")
    t_del, tri = best(repeat, lambda: scipy.spatial.Delaunay(points))
    edges = m.edges_unique
    boundary = np.zeros(len(m.vertices), dtype=bool)
    # boundary vertices: on edges used by one face
    counts = np.bincount(m.edges_unique_inverse, minlength=len(edges))
    boundary[edges[counts == 1].ravel()] = True
    iterations = rust["relax_iterations"]
    t_relax, _ = best(repeat, lambda: relax(np.asarray(m.vertices, dtype=float), edges, boundary, iterations))
    keys = np.loadtxt(out / "keys.csv", delimiter=",")
    t_bin, types = best(repeat, lambda: first_fit(keys, 1.0))
    python = {
        "triangles": int(len(m.faces)),
        "read_obj_s": t_obj,
        "read_glb_s": t_glb,
        "glb_triangles": int(len(g.faces)),
        "delaunay_s": t_del,
        "delaunay_triangles": int(len(tri.simplices)),
        "relax_s": t_relax,
        "bin_s": t_bin,
        "types": int(types),
    }
    (out / "python.json").write_text(json.dumps(python, indent=2))
    print(f"{rust['triangles']} triangles, {rust['vertices']} vertices")
    print(f"{'stage':<34} {'tessera s':>10} {'python s':>10} {'ratio':>8}")
    rows = [
        ("read OBJ (trimesh.load)", "read_obj_s"),
        ("read GLB (trimesh.load)", "read_glb_s"),
        ("Delaunay of the (u, v) points (scipy)", "delaunay_s"),
        (f"relaxation, {iterations} iterations (numpy)", "relax_s"),
        ("first-fit binning at 1 mm (numpy)", "bin_s"),
    ]
    for name, key in rows:
        print(f"{name:<34} {rust[key]:>10.4f} {python[key]:>10.4f} {python[key] / rust[key]:>7.1f}x")
    print(f"check: triangles {rust['obj_triangles']} / {python['triangles']}, "
          f"Delaunay triangles {rust['delaunay_triangles']} / {python['delaunay_triangles']}, "
          f"types {rust['types']} / {python['types']}")


if __name__ == "__main__":
    main()
