"""Poisson's equation on kmg meshes of the unit disc, solved with scikit-fem (P1 elements).

    -Δu = 4 in the unit disc, u = 0 on its boundary; exact solution u = 1 - x² - y².

The disc is meshed by kmg at h0 = 0.2, 0.1, 0.05, 0.025 (every boundary node on the
circle); the script prints the L2 and H1-seminorm errors against h (the mean edge length)
the convergence rates between successive meshes, and the rates fitted over the series (least
squares of log error against log h): about 2 and 1 for P1.

    python crates/kmg-py/examples/poisson_skfem.py
"""

import numpy as np
import skfem
from skfem.helpers import dot, grad
from skfem.models.poisson import laplace, unit_load

import kmg


def exact(x, y):
    return 1.0 - x**2 - y**2


def solve(h0, seed=0):
    """Meshes the disc at h0, solves, and returns (h, L2 error, H1 error, nodes)."""
    m = kmg.example("disc", h0=h0, seed=seed)
    p, t = m
    mesh = skfem.MeshTri(np.ascontiguousarray(p.T), np.ascontiguousarray(t.T))
    basis = skfem.Basis(mesh, skfem.ElementTriP1(), intorder=4)
    A = skfem.asm(laplace, basis)
    b = 4.0 * skfem.asm(unit_load, basis)
    uh = skfem.solve(*skfem.condense(A, b, D=basis.get_dofs()))

    @skfem.Functional
    def l2(w):
        x, y = w.x
        return (w["uh"] - exact(x, y)) ** 2

    @skfem.Functional
    def h1(w):
        x, y = w.x
        gx, gy = -2.0 * x, -2.0 * y
        du = grad(w["uh"])
        return dot(du, du) - 2.0 * (du[0] * gx + du[1] * gy) + gx**2 + gy**2

    uhi = basis.interpolate(uh)
    e_l2 = np.sqrt(l2.assemble(basis, uh=uhi))
    e_h1 = np.sqrt(h1.assemble(basis, uh=uhi))
    e = np.asarray(m.edges)
    h = np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1).mean()
    return h, e_l2, e_h1, len(p)


def series(h0s=(0.2, 0.1, 0.05, 0.025)):
    """The errors on each mesh, the rates between successive ones, and the fitted rates."""
    rows = [solve(h0) for h0 in h0s]
    rates = []
    for (h1, l1, g1, _), (h2, l2, g2, _) in zip(rows, rows[1:]):
        r = np.log(h1 / h2)
        rates.append((np.log(l1 / l2) / r, np.log(g1 / g2) / r))
    logh = np.log([r[0] for r in rows])
    fitted = tuple(np.polyfit(logh, np.log([r[k] for r in rows]), 1)[0] for k in (1, 2))
    return rows, rates, fitted


def main():
    rows, rates, fitted = series()
    print(f"{'nodes':>7} {'h':>9} {'L2 error':>11} {'H1 error':>11} {'L2 rate':>8} {'H1 rate':>8}")
    for k, (h, el2, eh1, n) in enumerate(rows):
        r = f"{rates[k - 1][0]:8.3f} {rates[k - 1][1]:8.3f}" if k else " " * 17
        print(f"{n:7d} {h:9.5f} {el2:11.4e} {eh1:11.4e} {r}")
    print(f"fitted over the series: L2 rate {fitted[0]:.3f}, H1 rate {fitted[1]:.3f}")
    return fitted


if __name__ == "__main__":
    main()
