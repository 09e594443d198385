#!/usr/bin/env python3
"""Gmsh's side of `kmg bench --peers`: one case meshed by Gmsh's Frontal-Delaunay
(`Mesh.Algorithm = 6`, `General.NumThreads = 1`) with the same size function as ours,
its size scaled until the node count is within +-5 % of a target, then timed.

    peers_gmsh.py CASE TARGET_N [--repeats 5]

CASE is `lshape` (the paper's L-shape, h = 1 + 5r through a MathEval field), `disc` (unit
disc, uniform) or `holes` (the square with four holes, uniform). Prints one JSON object:
n, seconds (median of the repeats, `gmsh.model.mesh.generate(2)` only), q_min and q_mean
(q = 2 r_in / r_out, as kmg computes it), the size factor used, the calibration tries.
"""

import argparse
import json
import math
import statistics
import time

import gmsh
import numpy as np

LSHAPE = [(-1.0, -1.0), (0.0, -2.0), (2.0, 0.0), (0.0, 2.0), (-1.0, 1.0), (0.0, 0.0)]


def build(case, c):
    """The geometry of `case` with the size `c * h(x, y)` through a MathEval field."""
    gmsh.model.add(case)
    occ = gmsh.model.occ
    if case == "lshape":
        pts = [occ.addPoint(x, y, 0) for x, y in LSHAPE]
        lines = [occ.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
        loop = occ.addCurveLoop(lines)
        occ.addPlaneSurface([loop])
        field = f"{c!r} * (1 + 5 * Sqrt(x^2 + y^2))"
    elif case == "disc":
        occ.addDisk(0, 0, 0, 1, 1)
        field = f"{c!r}"
    elif case == "holes":
        square = occ.addRectangle(-1, -1, 0, 2, 2)
        holes = [occ.addDisk(x, y, 0, 0.25, 0.25) for x, y in
                 [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]]
        occ.cut([(2, square)], [(2, h) for h in holes])
        field = f"{c!r}"
    else:
        raise SystemExit(f"unknown case {case!r}: lshape, disc or holes")
    occ.synchronize()
    f = gmsh.model.mesh.field.add("MathEval")
    gmsh.model.mesh.field.setString(f, "F", field)
    gmsh.model.mesh.field.setAsBackgroundMesh(f)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.option.setNumber("General.Terminal", 0)


def mesh_once(case, c):
    """Meshes once; returns (nodes, seconds, q_min, q_mean)."""
    gmsh.clear()
    build(case, c)
    t = time.perf_counter()
    gmsh.model.mesh.generate(2)
    seconds = time.perf_counter() - t
    tags, coords, _ = gmsh.model.mesh.getNodes()
    xy = coords.reshape(-1, 3)[:, :2]
    index = {int(tag): i for i, tag in enumerate(tags)}
    types, _, nodes = gmsh.model.mesh.getElements(2)
    tri = None
    for ty, nd in zip(types, nodes):
        if ty == 2:
            tri = np.array([index[int(v)] for v in nd]).reshape(-1, 3)
    if tri is None:
        raise SystemExit(f"{case}: Gmsh made no triangles")
    used = np.unique(tri)
    p1, p2, p3 = xy[tri[:, 0]], xy[tri[:, 1]], xy[tri[:, 2]]
    a = np.linalg.norm(p2 - p3, axis=1)
    b = np.linalg.norm(p3 - p1, axis=1)
    cc = np.linalg.norm(p1 - p2, axis=1)
    q = np.maximum((b + cc - a) * (cc + a - b) * (a + b - cc) / (a * b * cc), 0.0)
    return len(used), seconds, float(q.min()), float(q.mean())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case")
    ap.add_argument("target", type=int)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    # Start from the paper's h0 (L-shape) or the uniform estimate N ~ (2 / sqrt 3) A / c^2
    # and correct by N ~ 1 / c^2 until within 5 %.
    c = 0.05 / 8 if args.case == "lshape" else math.sqrt(2.31 * 3.0 / args.target)
    tries = []
    for _ in range(12):
        n, _, _, _ = mesh_once(args.case, c)
        tries.append((c, n))
        if abs(n / args.target - 1.0) <= 0.02:
            break
        c *= math.sqrt(n / args.target)
    runs = [mesh_once(args.case, c) for _ in range(args.repeats)]
    n = runs[0][0]
    if abs(n / args.target - 1.0) > 0.05:
        raise SystemExit(f"{args.case}: could not reach N = {args.target} +-5 % (tries {tries})")
    out = {
        "case": args.case,
        "n": n,
        "seconds": statistics.median(r[1] for r in runs),
        "q_min": runs[0][2],
        "q_mean": runs[0][3],
        "size_factor": c,
        "tries": len(tries),
        "gmsh": gmsh.__version__,
    }
    gmsh.finalize()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
