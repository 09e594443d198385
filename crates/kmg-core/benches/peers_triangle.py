#!/usr/bin/env python3
"""Triangle's side of `kmg bench --triangle`: one case meshed by Shewchuk's Triangle (the
`triangle` PyPI package) with `-pq30a<area>`, the area bound scaled until the node count is
within +-3 % of a target, then run once in a fresh process and measured.

    peers_triangle.py CASE TARGET_N
    peers_triangle.py CASE --area A      (one measured run; what the first form calls)

CASE is `disc` (the unit disc, its circle as a polygon of segments about as long as the
triangles' edges) or `lshape` (the paper's L-shape, its sides split likewise), both
uniform. Prints one JSON object: n, triangles, cpu (user + system seconds of
`triangle.triangulate` only), wall, rss_mib (the peak resident memory of this whole Python
process, getrusage ru_maxrss, as the Linux VmHWM), q_min and q_mean (q = 2 r_in / r_out, as
kmg computes it), the area bound and the calibration tries.
"""

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import time

import numpy as np
import triangle

LSHAPE = [(-1.0, -1.0), (0.0, -2.0), (2.0, 0.0), (0.0, 2.0), (-1.0, 1.0), (0.0, 0.0)]


def edge_length(area):
    """The edge of an equilateral triangle of `area`."""
    return math.sqrt(4.0 * area / math.sqrt(3.0))


def geometry(case, area):
    """Vertices and segments of `case`'s boundary, split into pieces about one edge long."""
    h = edge_length(area)
    if case == "disc":
        k = max(8, round(2.0 * math.pi / h))
        a = np.arange(k) * (2.0 * math.pi / k)
        v = np.stack([np.cos(a), np.sin(a)], axis=1)
    elif case == "lshape":
        pts = []
        for i, (x0, y0) in enumerate(LSHAPE):
            x1, y1 = LSHAPE[(i + 1) % len(LSHAPE)]
            k = max(1, round(math.hypot(x1 - x0, y1 - y0) / h))
            for j in range(k):
                s = j / k
                pts.append((x0 + s * (x1 - x0), y0 + s * (y1 - y0)))
        v = np.array(pts)
    else:
        raise SystemExit(f"unknown case {case!r}: disc or lshape")
    n = len(v)
    seg = np.stack([np.arange(n), (np.arange(n) + 1) % n], axis=1)
    return {"vertices": v, "segments": seg}


def quality(xy, tri):
    p1, p2, p3 = xy[tri[:, 0]], xy[tri[:, 1]], xy[tri[:, 2]]
    a = np.linalg.norm(p2 - p3, axis=1)
    b = np.linalg.norm(p3 - p1, axis=1)
    c = np.linalg.norm(p1 - p2, axis=1)
    q = (b + c - a) * (c + a - b) * (a + b - c) / (a * b * c)
    return float(q.min()), float(q.mean())


def one(case, area):
    """One measured run in this process."""
    g = geometry(case, area)
    c0 = time.process_time()
    w0 = time.perf_counter()
    # Fixed-point digits: Triangle reads no exponent (an "e" would be its -e switch).
    out = triangle.triangulate(g, f"pq30a{area:.17f}Q")
    cpu = time.process_time() - c0
    wall = time.perf_counter() - w0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    xy, tri = out["vertices"], out["triangles"]
    q_min, q_mean = quality(xy, tri)
    return {
        "n": int(len(xy)),
        "triangles": int(len(tri)),
        "cpu": cpu,
        "wall": wall,
        "rss_mib": rss,
        "q_min": q_min,
        "q_mean": q_mean,
        "area": area,
    }


def fresh(case, area):
    """One measured run in a fresh Python process (its own peak RSS)."""
    r = subprocess.run(
        [sys.executable, os.path.abspath(__file__), case, "--area", repr(area)],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(r.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case")
    ap.add_argument("target", nargs="?", type=int)
    ap.add_argument("--area", type=float)
    args = ap.parse_args()
    if args.area is not None:
        print(json.dumps(one(args.case, args.area)))
        return
    if not args.target:
        raise SystemExit("give TARGET_N or --area")
    dom = math.pi if args.case == "disc" else 6.0
    # Twice as many triangles as nodes: start there, then scale by the count found.
    area = dom / (2.0 * args.target)
    tries = []
    # Calibrate on a sixteenth of the nodes first (cheap), then at full size.
    small = one(args.case, 16.0 * area)
    area *= small["n"] / (args.target / 16.0)
    tries.append(small["n"] * 16)
    for _ in range(4):
        r = fresh(args.case, area)
        tries.append(r["n"])
        if abs(r["n"] - args.target) <= 0.03 * args.target:
            break
        area *= r["n"] / args.target
    r["tries"] = tries
    print(json.dumps(r))


if __name__ == "__main__":
    main()
