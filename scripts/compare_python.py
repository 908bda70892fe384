"""Times, in the Python tools a user would otherwise reach for, the work that
`examples/compare.rs` times in tessera, on the same files, and prints the ratios.

    cargo run --release --example compare -- target/compare
    .venv/bin/python scripts/compare_python.py target/compare

(`scripts/compare.sh` runs both, in alternating rounds, then
`compare_python.py --summary OUT_DIR ROUNDS` over the rounds.) Stages: trimesh loading the OBJ and the GLB;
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
    """The shortest and the median of `repeat` runs of f (seconds), after one untimed run (the
    first pays for lazy imports and first-touched memory), and the last run's result."""
    f()
    out, times = None, []
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    times.sort()
    return (times[0], times[len(times) // 2]), out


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
    # the same numbers of runs as tessera's side, each stage after one untimed run
    repeat, repeat_read = rust["repeat"], rust["repeat_read"]
    t_obj, m = best(repeat_read, lambda: trimesh.load(out / "mesh.obj", force="mesh"))
    t_glb, g = best(repeat_read, lambda: trimesh.load(out / "mesh.glb", force="mesh"))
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
        "glb_triangles": int(len(g.faces)),
        "delaunay_triangles": int(len(tri.simplices)),
        "types": int(types),
    }
    for key, (t_best, t_median) in [
        ("read_obj", t_obj), ("read_glb", t_glb), ("delaunay", t_del), ("relax", t_relax), ("bin", t_bin)
    ]:
        python[f"{key}_s"], python[f"{key}_median_s"] = t_best, t_median
    (out / "python.json").write_text(json.dumps(python, indent=2))
    table(rust, python, f"best and median of {repeat_read} runs (reads) or {repeat} (the rest)")


STAGES = ["read_obj", "read_glb", "delaunay", "relax", "bin"]


def table(rust, python, how):
    """Prints both sides' times per stage and the ratios of their bests and of their medians."""
    print(f"{rust['triangles']} triangles, {rust['vertices']} vertices; {how}")
    print(f"{'stage':<40} {'tessera s':>10} {'python s':>10} {'ratio':>8} {'medians':>8}")
    names = [
        "read OBJ (trimesh.load)",
        "read GLB (trimesh.load)",
        "Delaunay of the (u, v) points (scipy)",
        f"relaxation, {rust['relax_iterations']} iterations (numpy)",
        "first-fit binning at 1 mm (numpy)",
    ]
    for name, key in zip(names, STAGES):
        b, m = f"{key}_s", f"{key}_median_s"
        print(f"{name:<40} {rust[b]:>10.4f} {python[b]:>10.4f} {python[b] / rust[b]:>7.1f}x"
              f" {python[m] / rust[m]:>7.1f}x")
    print(f"check: triangles {rust['obj_triangles']} / {python['triangles']}, "
          f"Delaunay triangles {rust['delaunay_triangles']} / {python['delaunay_triangles']}, "
          f"types {rust['types']} / {python['types']}")


def summary(out, rounds):
    """The rounds together: per side and stage, the best of the rounds' bests and the median of
    their medians (rounds alternate between the two sides, so that a noisy minute of the
    machine does not fall on one side only)."""
    rust = [json.loads((out / f"rust-{k}.json").read_text()) for k in range(1, rounds + 1)]
    python = [json.loads((out / f"python-{k}.json").read_text()) for k in range(1, rounds + 1)]

    def merged(sides):
        m = dict(sides[0])
        for key in STAGES:
            m[f"{key}_s"] = min(s[f"{key}_s"] for s in sides)
            m[f"{key}_median_s"] = float(np.median([s[f"{key}_median_s"] for s in sides]))
        return m

    print()
    table(merged(rust), merged(python), f"{rounds} rounds: the best of their bests, the median of their medians")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--summary"]:
        summary(Path(sys.argv[2]), int(sys.argv[3]))
    else:
        main()
