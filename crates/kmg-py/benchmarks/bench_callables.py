"""The cost of Python callables against typed expressions (and kmg's own geometry tree).

    python crates/kmg-py/benchmarks/bench_callables.py [--repeat 3]

Cases: the hook (the paper's Section 8 formula, geometry-based size α = 0.4, h0 = 0.0125)
with `fd` as a NumPy callable, as the same typed expression, and as kmg's built-in tree
(`kmg.example("hook")`, exact gradients); the graded disc (h0 = 0.0125) with `fh = 1 + r` as a
NumPy callable and as a typed expression (`fd` typed in both); and the uniform unit disc of
about 88 000 nodes (h0 = 0.0064) with `fd` typed and as a NumPy callable (`--no-big` skips
it). Prints the
least CPU and wall time of each, the CPU-time ratio to the first case of its group, and how
often Python was called and for how many points. The callable and the typed expression give
the same mesh, bit for bit (checked).
"""

import argparse
import time

import numpy as np

import kmg

HOOK_TEXT = "max(max(sqrt(x^2+y^2)-1, -(sqrt((x+.4)^2+y^2)-.55)), -y)"
HOOK_FIXED = [(-1, 0), (0, 1), (-0.95, 0), (0.15, 0)]
DISC_TEXT = "sqrt(x^2 + y^2) - 1"
DISC_FIXED = [(-1, 0), (1, 0), (0, -1), (0, 1), (0, 0)]


def fd_hook(p):
    x, y = p[:, 0], p[:, 1]
    return np.maximum(
        np.maximum(np.sqrt(x**2 + y**2) - 1, -(np.sqrt((x + 0.4) ** 2 + y**2) - 0.55)), -y
    )


def fd_disc(p):
    return np.sqrt(p[:, 0] ** 2 + p[:, 1] ** 2) - 1


def fh_disc(p):
    return 1 + np.sqrt(p[:, 0] ** 2 + p[:, 1] ** 2)


def best(f, repeat):
    """The least CPU time of the process (and the least wall time) over `repeat` runs: CPU time
    is what a shared machine's load disturbs least."""
    cpu, wall, out = [], [], None
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        out = f()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - t0)
    return min(cpu), min(wall), out


def row(name, t, wall, base, m):
    s = m.stats
    calls = s.get("fd_calls", 0) + s.get("fh_calls", 0)
    points = s.get("fd_points", 0) + s.get("fh_points", 0)
    print(f"{name:34} {t:7.3f} {wall:7.3f} {t / base:7.2f} {len(m.points):7d} "
          f"{m.iterations:6d} {calls:9d} {points:10d}")


def table(cases, repeat):
    results, base = {}, None
    for name, f in cases:
        t, wall, m = best(f, repeat)
        base = base or t
        results[name] = m
        row(name, t, wall, base, m)
    return results


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-big", action="store_true", help="skip the 88 000-node disc")
    args = ap.parse_args()
    print(f"{'case':34} {'cpu s':>7} {'wall s':>7} {'ratio':>7} {'nodes':>7} {'iters':>6} "
          f"{'py calls':>9} {'py points':>10}")
    hook = dict(h0=0.0125, bbox=[-1, 0, 1, 1], pfix=HOOK_FIXED, alpha=0.4)
    r = table([
        ("hook, fd typed expression", lambda: kmg.distmesh(HOOK_TEXT, None, **hook)),
        ("hook, fd NumPy callable", lambda: kmg.distmesh(fd_hook, None, **hook)),
        ("hook, kmg geometry tree", lambda: kmg.example("hook")),
    ], args.repeat)
    a, b = r["hook, fd typed expression"], r["hook, fd NumPy callable"]
    assert a.points.tobytes() == b.points.tobytes(), "callable and expression differ"
    print("hook: the NumPy fd gives the typed expression's mesh, bit for bit")
    disc = dict(h0=0.0125, bbox=[-1, -1, 1, 1], pfix=DISC_FIXED)
    r = table([
        ("graded disc, fh typed expression",
         lambda: kmg.distmesh(DISC_TEXT, "1 + sqrt(x^2 + y^2)", **disc)),
        ("graded disc, fh NumPy callable", lambda: kmg.distmesh(DISC_TEXT, fh_disc, **disc)),
    ], args.repeat)
    a, b = r["graded disc, fh typed expression"], r["graded disc, fh NumPy callable"]
    assert a.points.tobytes() == b.points.tobytes(), "callable and expression differ"
    print("graded disc: the NumPy fh gives the typed expression's mesh, bit for bit")
    if args.no_big:
        return
    big = dict(h0=0.0064, bbox=[-1, -1, 1, 1], pfix=DISC_FIXED)
    r = table([
        ("88k disc, fd typed expression", lambda: kmg.distmesh(DISC_TEXT, None, **big)),
        ("88k disc, fd NumPy callable", lambda: kmg.distmesh(fd_disc, None, **big)),
    ], args.repeat)
    a, b = r["88k disc, fd typed expression"], r["88k disc, fd NumPy callable"]
    assert a.points.tobytes() == b.points.tobytes(), "callable and expression differ"
    print("88k disc: the NumPy fd gives the typed expression's mesh, bit for bit")


if __name__ == "__main__":
    main()
