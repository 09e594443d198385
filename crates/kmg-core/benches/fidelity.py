#!/usr/bin/env python3
"""Size fidelity side by side: the paper's graded L-shape (h = 1 + 5r) meshed by KMG (both
schedules, the `kmg` release binary) and by Gmsh's Frontal-Delaunay at the same node count.

    fidelity.py [--kmg target/release/kmg] [--h0 0.00625,0.003125] [--schedules multilevel,paper]
                [--param multilevel_max_iterations=40 ...] [--naca] [--repeats 1] [--json]

For every mesh it prints:
- slope: the least-squares slope of log(edge length) against log h(edge midpoint), every
  edge (1 for a mesh that follows h; the intercept is the size's scale);
- spread: the coefficient of variation (std / mean) of length / h^slope over the edges;
- q_min, q_mean (q = 2 r_in / r_out) and the meshing seconds (KMG: `mesh_seconds` of
  `--stats-json`, and the CPU seconds of the process; Gmsh: `generate(2)`; medians of the
  repeats);
- the P1 errors (L2 and H1 seminorm) of the Poisson problem -Δu = f on the mesh with
  u = sin(πx) sin(πy) (1 - x² - y²), Dirichlet data from u (scikit-fem, quadrature of
  order 4), and KMG's over Gmsh's.
Gmsh's size c·(1 + 5r) (a MathEval field; `Mesh.Algorithm = 6`, one thread, no sizes from
points, curvature or boundary) is scaled until its node count is within 0.5 % of KMG's (the
error ratios are also given corrected to KMG's N: L2 ∝ 1/N, H1 ∝ 1/√N).
`--naca` meshes distmesh's NACA0012 script (issue 25) as a typed scene and prints its node
count beside distmesh's 367.
Needs gmsh, numpy, scipy and scikit-fem (`/work/main/.venv/bin/python`, the CI venv).
"""

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

LSHAPE = [(-1.0, -1.0), (0.0, -2.0), (2.0, 0.0), (0.0, 2.0), (-1.0, 1.0), (0.0, 0.0)]
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", ".."))


def size(xy):
    """The L-shape's relative size at points (n, 2)."""
    return 1.0 + 5.0 * np.hypot(xy[:, 0], xy[:, 1])


def edges_of(t):
    e = np.sort(np.vstack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    return np.unique(e, axis=0)


def fidelity(p, t, h=size):
    """(slope, spread, q_min, q_mean) of a triangle mesh against the size h."""
    e = edges_of(t)
    length = np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1)
    hm = h(0.5 * (p[e[:, 0]] + p[e[:, 1]]))
    slope, _ = np.polyfit(np.log(hm), np.log(length), 1)
    r = length / hm**slope
    spread = r.std() / r.mean()
    a = np.linalg.norm(p[t[:, 1]] - p[t[:, 2]], axis=1)
    b = np.linalg.norm(p[t[:, 2]] - p[t[:, 0]], axis=1)
    c = np.linalg.norm(p[t[:, 0]] - p[t[:, 1]], axis=1)
    q = np.maximum((b + c - a) * (c + a - b) * (a + b - c) / (a * b * c), 0.0)
    return float(slope), float(spread), float(q.min()), float(q.mean())


PI = math.pi


def u_exact(x, y):
    return np.sin(PI * x) * np.sin(PI * y) * (1 - x**2 - y**2)


def grad_exact(x, y):
    s, g = np.sin(PI * x) * np.sin(PI * y), 1 - x**2 - y**2
    sx = PI * np.cos(PI * x) * np.sin(PI * y)
    sy = PI * np.sin(PI * x) * np.cos(PI * y)
    return sx * g - 2 * x * s, sy * g - 2 * y * s


def f_rhs(x, y):
    """-Δu for u = S g, S = sin πx sin πy, g = 1 - x² - y²: ΔS = -2π² S, ∇g = -2 (x, y),
    Δg = -4, Δu = ΔS g + 2 ∇S·∇g + S Δg."""
    s, g = np.sin(PI * x) * np.sin(PI * y), 1 - x**2 - y**2
    sx = PI * np.cos(PI * x) * np.sin(PI * y)
    sy = PI * np.sin(PI * x) * np.cos(PI * y)
    lap = -2 * PI**2 * s * g - 4 * (x * sx + y * sy) - 4 * s
    return -lap


def p1_error(p, t):
    """(L2 error, H1 seminorm error) of the P1 solution on the mesh (p, t)."""
    from skfem import Basis, BilinearForm, ElementTriP1, Functional, LinearForm, MeshTri
    from skfem import condense, solve
    from skfem.helpers import dot, grad

    m = MeshTri(np.ascontiguousarray(p.T), np.ascontiguousarray(t.T))
    basis = Basis(m, ElementTriP1(), intorder=4)

    @BilinearForm
    def a(u, v, _):
        return dot(grad(u), grad(v))

    @LinearForm
    def rhs(v, w):
        return f_rhs(w.x[0], w.x[1]) * v

    A, b = a.assemble(basis), rhs.assemble(basis)
    D = m.boundary_nodes()
    x = np.zeros(m.p.shape[1])
    x[D] = u_exact(m.p[0, D], m.p[1, D])
    uh = solve(*condense(A, b, x=x, D=D))

    @Functional
    def l2(w):
        return (w["uh"] - u_exact(w.x[0], w.x[1])) ** 2

    @Functional
    def h1(w):
        gx, gy = grad_exact(w.x[0], w.x[1])
        du = grad(w["uh"])
        return (du[0] - gx) ** 2 + (du[1] - gy) ** 2

    ui = basis.interpolate(uh)
    return math.sqrt(l2.assemble(basis, uh=ui)), math.sqrt(h1.assemble(basis, uh=ui))


def lshape_scene(h0, schedule, params):
    extra = "".join(f", {k}: {v}" for k, v in params)
    verts = ", ".join(f"({x}, {y})" for x, y in LSHAPE)
    return (
        "(\n"
        f'    geometry: Named(name: "lshape", shape: Polygon(vertices: [{verts}])),\n'
        "    size: Radial(a: 1, b: 5),\n"
        f"    h0: {h0!r},\n"
        "    bbox: (min: (-1, -2), max: (2, 2)),\n"
        f"    fixed: [{verts}],\n"
        f"    params: (schedule: {schedule}{extra}),\n"
        ")\n"
    )


def naca_scene(schedule, params):
    """distmesh's NACA0012 script (issue 25) as a typed scene: the same fd, fh, h0, box and
    fixed points (fh is relative in both: distmesh normalises it as KMG does)."""
    a = [0.12 / 0.2 * c for c in [0.2969, -0.1260, -0.3516, 0.2843, -0.1036]]
    hlead, htrail, hmax, cx, cr = 0.01, 0.04, 2.0, 2.0, 4.0
    poly = f"(({a[4]!r}*x + {a[3]!r})*x + {a[2]!r})*x*x + {a[1]!r}*x"
    fd = f"max(dcircle(x,y,{cx},0,{cr}), -((abs(y) - ({poly}))^2 - {a[0]**2!r}*x))"
    fh = f"min(min({hlead} + 0.3*sqrt(x^2+y^2), {htrail} + 0.3*sqrt((x-1)^2+y^2)), {hmax})"
    fixx = 1 - htrail * np.cumsum(1.3 ** np.arange(5))
    poly_np = np.polyval([a[4], a[3], a[2], a[1], 0], fixx)
    fixy = a[0] * np.sqrt(fixx) + poly_np
    fixed = [(cx - cr, 0), (cx + cr, 0), (cx, -cr), (cx, cr), (0, 0), (1, 0)]
    fixed += list(zip(fixx, fixy)) + list(zip(fixx, -fixy))
    fixed_s = ", ".join(f"({float(x)!r}, {float(y)!r})" for x, y in fixed)
    extra = "".join(f", {k}: {v}" for k, v in params)
    return (
        "(\n"
        f'    geometry: Named(name: "naca", shape: Expr("{fd}")),\n'
        f'    size: Expr("{fh}"),\n'
        f"    h0: {min(hlead, htrail, hmax)!r},\n"
        f"    bbox: (min: ({cx - cr}, {-cr}), max: ({cx + cr}, {cr})),\n"
        f"    fixed: [{fixed_s}],\n"
        f"    params: (schedule: {schedule}{extra}),\n"
        ")\n"
    )


def run_kmg(kmg, scene_text, repeats=1):
    """Meshes a scene with the CLI; returns (points, triangles, seconds, stats); the stats
    get `cpu_seconds`, the median CPU time (user + system) of the whole `kmg mesh` process,
    steadier than the wall clock on a loaded machine."""
    with tempfile.TemporaryDirectory() as d:
        scene = os.path.join(d, "scene.ron")
        out = os.path.join(d, "mesh.json")
        stats = os.path.join(d, "stats.json")
        with open(scene, "w") as f:
            f.write(scene_text)
        secs, cpus = [], []
        for _ in range(repeats):
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            r = subprocess.run([kmg, "mesh", scene, "-o", out, "--stats-json", stats, "-q"],
                               capture_output=True, text=True)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
            if r.returncode not in (0, 2):
                raise SystemExit(f"kmg failed ({r.returncode}): {r.stderr.strip()}")
            with open(stats) as f:
                st = json.load(f)
            secs.append(st.get("mesh_seconds") or st.get("seconds") or float("nan"))
        with open(out) as f:
            m = json.load(f)
    st["cpu_seconds"] = statistics.median(cpus)
    return (np.array(m["points"], float), np.array(m["triangles"], int),
            statistics.median(secs), st)


def gmsh_mesh(c):
    """Gmsh Frontal-Delaunay on the L-shape with size c (1 + 5r); (p, t, seconds)."""
    import gmsh

    gmsh.clear()
    gmsh.model.add("lshape")
    occ = gmsh.model.occ
    pts = [occ.addPoint(x, y, 0) for x, y in LSHAPE]
    lines = [occ.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
    occ.addPlaneSurface([occ.addCurveLoop(lines)])
    occ.synchronize()
    f = gmsh.model.mesh.field.add("MathEval")
    gmsh.model.mesh.field.setString(f, "F", f"{c!r} * (1 + 5 * Sqrt(x^2 + y^2))")
    gmsh.model.mesh.field.setAsBackgroundMesh(f)
    for k, v in [("Mesh.MeshSizeExtendFromBoundary", 0), ("Mesh.MeshSizeFromPoints", 0),
                 ("Mesh.MeshSizeFromCurvature", 0), ("Mesh.Algorithm", 6),
                 ("General.NumThreads", 1), ("General.Terminal", 0)]:
        gmsh.option.setNumber(k, v)
    t0 = time.perf_counter()
    gmsh.model.mesh.generate(2)
    secs = time.perf_counter() - t0
    tags, coords, _ = gmsh.model.mesh.getNodes()
    xy = coords.reshape(-1, 3)[:, :2]
    index = np.zeros(int(tags.max()) + 1, int)
    index[tags.astype(int)] = np.arange(len(tags))
    types, _, nodes = gmsh.model.mesh.getElements(2)
    tri = next(index[nd.astype(int)].reshape(-1, 3) for ty, nd in zip(types, nodes) if ty == 2)
    used = np.unique(tri)
    remap = np.full(len(xy), -1)
    remap[used] = np.arange(len(used))
    return xy[used], remap[tri], secs


def gmsh_at(n_target, repeats):
    """Gmsh's mesh with its node count within 0.5 % of n_target (the closest of 14 tries)."""
    c = 0.05 / 8 * math.sqrt(7450.0 / n_target)
    best = None
    for _ in range(14):
        p, t, s = gmsh_mesh(c)
        if best is None or abs(len(p) - n_target) < abs(len(best[0]) - n_target):
            best = (p, t, s, c)
        if abs(len(p) / n_target - 1) <= 0.005:
            break
        c *= math.sqrt(len(p) / n_target) ** 0.9 * (1 + 0.001 * (np.random.rand() - 0.5))
    p, t, _, c = best
    secs = [best[2]] + [gmsh_mesh(c)[2] for _ in range(repeats - 1)]
    return p, t, statistics.median(secs)


def row(name, n, fid, secs, err):
    slope, spread, qmin, qmean = fid
    return (f"{name:<28} {n:>7} {slope:7.4f} {spread:7.4f} {qmin:7.3f} {qmean:7.4f} "
            f"{secs:8.3f} {err[0]:10.4e} {err[1]:10.4e}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kmg", default=os.path.join(ROOT, "target", "release", "kmg"))
    ap.add_argument("--h0", default="0.00625,0.003125",
                    help="KMG's h0 values (the paper's 0.05/8 and 0.05/16: about 7 500 and "
                         "30 000 nodes)")
    ap.add_argument("--schedules", default="multilevel,paper")
    ap.add_argument("--param", action="append", default=[],
                    help="a mesher parameter for KMG's scene, NAME=VALUE (repeatable)")
    ap.add_argument("--naca", action="store_true", help="also the NACA0012 node count")
    ap.add_argument("--no-gmsh", action="store_true")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--json", action="store_true", help="one JSON object per line as well")
    args = ap.parse_args()
    params = [tuple(s.split("=", 1)) for s in args.param]
    names = {"multilevel": "Multilevel", "paper": "Paper"}
    gm = None
    if not args.no_gmsh:
        import gmsh

        gmsh.initialize()
        gmsh.option.setNumber("General.Terminal", 0)
        gm = gmsh
    print(f"{'mesh':<28} {'N':>7} {'slope':>7} {'spread':>7} {'q_min':>7} {'q_mean':>7} "
          f"{'seconds':>8} {'L2 error':>10} {'H1 error':>10}")
    records = []
    for h0 in [float(s) for s in args.h0.split(",")]:
        for sched in args.schedules.split(","):
            p, t, secs, st = run_kmg(args.kmg, lshape_scene(h0, names[sched], params),
                                     args.repeats)
            fid, err = fidelity(p, t), p1_error(p, t)
            print(row(f"kmg {sched} h0={h0:g}", len(p), fid, secs, err)
                  + f"   (CPU {st['cpu_seconds']:.3f} s, {st.get('iterations')} + "
                  f"{st.get('coarse_iterations')} coarse iterations)", flush=True)
            rec = {"mesh": "kmg", "schedule": sched, "h0": h0, "n": len(p), "slope": fid[0],
                   "spread": fid[1], "q_min": fid[2], "q_mean": fid[3], "seconds": secs,
                   "l2": err[0], "h1": err[1], "cpu_seconds": st["cpu_seconds"],
                   "iterations": st.get("iterations"),
                   "coarse_iterations": st.get("coarse_iterations"),
                   "converged": st.get("converged")}
            records.append(rec)
            if gm is not None:
                gp, gt, gs = gmsh_at(len(p), args.repeats)
                gfid, gerr = fidelity(gp, gt), p1_error(gp, gt)
                print(row(f"gmsh FD at N={len(p)}", len(gp), gfid, gs, gerr))
                k = len(gp) / len(p)
                r2, r1 = err[0] / gerr[0], err[1] / gerr[1]
                print(f"{'  kmg / gmsh':<28} {len(p) / len(gp):7.4f} "
                      f"{fid[0] / gfid[0]:7.4f} {fid[1] / gfid[1]:7.4f} {fid[2] / gfid[2]:7.3f} "
                      f"{fid[3] / gfid[3]:7.4f} {secs / gs:8.2f} {r2:10.4f} {r1:10.4f}"
                      f"   (at equal N: L2 {r2 / k:.4f}, H1 {r1 / math.sqrt(k):.4f})", flush=True)
                records.append({"mesh": "gmsh", "h0": h0, "n": len(gp), "slope": gfid[0],
                                "spread": gfid[1], "q_min": gfid[2], "q_mean": gfid[3],
                                "seconds": gs, "l2": gerr[0], "h1": gerr[1],
                                "l2_ratio": r2, "h1_ratio": r1,
                                "l2_ratio_equal_n": r2 / k, "h1_ratio_equal_n": r1 / math.sqrt(k)})
    if args.naca:
        for sched in args.schedules.split(","):
            p, t, secs, st = run_kmg(args.kmg, naca_scene(names[sched], params))
            print(f"NACA0012 {sched}: {len(p)} nodes (distmesh: 367), q_min "
                  f"{st.get('q_min'):.3f}, {secs:.3f} s")
            records.append({"mesh": "naca", "schedule": sched, "n": len(p),
                            "q_min": st.get("q_min")})
    if gm is not None:
        gm.finalize()
    if args.json:
        for r in records:
            print(json.dumps(r))


if __name__ == "__main__":
    sys.exit(main())
