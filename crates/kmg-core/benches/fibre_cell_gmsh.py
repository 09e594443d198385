#!/usr/bin/env python3
"""Gmsh's side of the 3 x 3 fibre cell benchmark (issue 21): the unit cell with nine disks
of radius 0.12, fragmented (one surface per fibre and the matrix, conforming at every
interface), meshed by Frontal-Delaunay (`Mesh.Algorithm = 6`, one thread) with a uniform
size scaled until the node count is within 2 % of KMG's (read from the JSON that
`cargo run --release -p kmg-core --example fibre_cell` writes), then timed.

    fibre_cell_gmsh.py target/fibre_cell.json [--repeats 5]

Prints one JSON object: n, seconds (median, `gmsh.model.mesh.generate(2)` only), q_min and
q_mean (q = 2 r_in / r_out, as kmg computes it), the fibres' area against 9 pi r^2, and
KMG's figures beside them.
"""

import argparse
import json
import math
import statistics
import time

import gmsh
import numpy as np

R = 0.12


def build(c):
    gmsh.model.add("fibre")
    occ = gmsh.model.occ
    cell = occ.addRectangle(0, 0, 0, 1, 1)
    disks = [occ.addDisk((i + 0.5) / 3, (j + 0.5) / 3, 0, R, R) for j in range(3) for i in range(3)]
    occ.fragment([(2, cell)], [(2, d) for d in disks])
    occ.synchronize()
    gmsh.option.setNumber("Mesh.MeshSizeMin", c)
    gmsh.option.setNumber("Mesh.MeshSizeMax", c)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.option.setNumber("General.Terminal", 0)


def mesh_once(c):
    gmsh.clear()
    build(c)
    t = time.perf_counter()
    gmsh.model.mesh.generate(2)
    seconds = time.perf_counter() - t
    tags, coords, _ = gmsh.model.mesh.getNodes()
    xy = coords.reshape(-1, 3)[:, :2]
    index = {int(tag): i for i, tag in enumerate(tags)}
    tris = []
    fibre_area = 0.0
    for dim, tag in gmsh.model.getEntities(2):
        types, _, nodes = gmsh.model.mesh.getElements(dim, tag)
        for ty, nd in zip(types, nodes):
            if ty != 2:
                continue
            t3 = np.array([index[int(v)] for v in nd]).reshape(-1, 3)
            tris.append(t3)
            p1, p2, p3 = xy[t3[:, 0]], xy[t3[:, 1]], xy[t3[:, 2]]
            u, v = p2 - p1, p3 - p1
            area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).sum()
            # A fibre's surface: its first triangle's centroid within R of a centre.
            cx, cy = xy[t3[0]].mean(axis=0)
            if min(math.hypot(cx - (i + 0.5) / 3, cy - (j + 0.5) / 3) for i in range(3) for j in range(3)) < R:
                fibre_area += area
    tri = np.concatenate(tris)
    used = np.unique(tri)
    p1, p2, p3 = xy[tri[:, 0]], xy[tri[:, 1]], xy[tri[:, 2]]
    a = np.linalg.norm(p2 - p3, axis=1)
    b = np.linalg.norm(p3 - p1, axis=1)
    cc = np.linalg.norm(p1 - p2, axis=1)
    q = np.maximum((b + cc - a) * (cc + a - b) * (a + b - cc) / (a * b * cc), 0.0)
    return len(used), seconds, float(q.min()), float(q.mean()), fibre_area


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("kmg_json")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    kmg = json.load(open(args.kmg_json))
    target = next(k for k in kmg if k["regions"])["nodes"]
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    c = math.sqrt(1.155 / target)
    tries = []
    for _ in range(12):
        n = mesh_once(c)[0]
        tries.append((c, n))
        if abs(n / target - 1.0) <= 0.02:
            break
        c *= math.sqrt(n / target)
    runs = [mesh_once(c) for _ in range(args.repeats)]
    out = {
        "gmsh": {
            "n": runs[0][0],
            "seconds": statistics.median(r[1] for r in runs),
            "q_min": runs[0][2],
            "q_mean": runs[0][3],
            "fibre_area": runs[0][4],
            "size": c,
            "version": gmsh.__version__,
        },
        "exact_fibre_area": 9 * math.pi * R * R,
        "kmg": kmg,
    }
    gmsh.finalize()
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
