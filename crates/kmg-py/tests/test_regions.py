"""Regions through the Python module (issue 21): m.regions, m.region_names, the inner edges,
to_meshio's cell sets, files and pickles; and the FEM proof: a scikit-fem P1 solve of
-div(kappa grad u) = f with kappa = 10 inside a circular inclusion and 1 outside converges at
the optimal rates on meshes that conform to the interface, and loses them on meshes that
ignore it."""

import math
import pickle

import numpy as np
import pytest

import kmg

R = 0.5

SCENE = """(
    geometry: Named(name: "outer", shape: Rectangle(min: (-1, -1), max: (1, 1))),
    regions: [
        (name: "inclusion", shape: Named(name: "interface", shape: Circle(center: (0, 0), radius: 0.5))),
    ],
    background: "matrix",
    h0: 0.1,
    bbox: (min: (-1, -1), max: (1, 1)),
)"""

PLAIN = """(
    geometry: Named(name: "outer", shape: Rectangle(min: (-1, -1), max: (1, 1))),
    h0: 0.1,
    bbox: (min: (-1, -1), max: (1, 1)),
)"""


@pytest.fixture(scope="module")
def inclusion():
    m = kmg.mesh(SCENE, h0=0.1)
    m.validate()
    return m


def areas(p, t):
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def test_regions_and_inner_edges_of_an_inclusion(inclusion):
    m = inclusion
    assert m.region_names == ["matrix", "inclusion"]
    r = m.regions
    assert r.shape == (len(m.triangles),) and r.dtype == np.int64
    assert not r.flags.writeable
    inc = m.region_names.index("inclusion")
    # Each triangle's region is the side of the circle its centroid lies on.
    c = m.points[m.triangles].mean(axis=1)
    assert ((np.hypot(c[:, 0], c[:, 1]) < R) == (r == inc)).all()
    # The inclusion is the disc less the chord segments of its interface edges.
    ie = m.inner_edges
    assert ie.shape[1] == 2 and len(ie) > 20
    assert (np.asarray(m.tag_names)[m.inner_tags] == "interface").all()
    rad = np.hypot(m.points[ie][..., 0], m.points[ie][..., 1])
    assert np.abs(rad - R).max() < 1e-10
    chord = np.linalg.norm(m.points[ie[:, 1]] - m.points[ie[:, 0]], axis=1)
    theta = 2 * np.arcsin(chord / (2 * R))
    loss = (0.5 * R * R * (theta - np.sin(theta))).sum()
    a = areas(m.points, m.triangles)
    assert abs(a[r == inc].sum() + loss - math.pi * R * R) < 1e-12
    assert abs(a.sum() - 4) < 1e-12
    # Left and right: a point just left of each edge's midpoint is in its left region.
    d = m.points[ie[:, 1]] - m.points[ie[:, 0]]
    left = 0.5 * (m.points[ie[:, 0]] + m.points[ie[:, 1]]) + 1e-3 * np.column_stack([-d[:, 1], d[:, 0]])
    sides = m.inner_sides
    assert ((np.hypot(left[:, 0], left[:, 1]) < R) == (sides[:, 0] == inc)).all()
    assert (sides[:, 0] != sides[:, 1]).all()


def test_a_mesh_without_regions_has_one():
    m = kmg.example("lshape")
    assert m.region_names == ["domain"]
    assert (m.regions == 0).all() and len(m.regions) == len(m.triangles)
    assert m.inner_edges.shape == (0, 2) and m.inner_sides.shape == (0, 2) and len(m.inner_tags) == 0
    mm = m.to_meshio()
    assert "region" not in mm.cell_data and "domain" in mm.cell_sets


def test_to_meshio_has_a_cell_set_per_region(inclusion, tmp_path):
    pytest.importorskip("meshio")
    import meshio

    m = inclusion
    mm = m.to_meshio()
    tri = np.asarray(m.triangles)
    for k, name in enumerate(m.region_names):
        sets = mm.cell_sets[name]
        assert mm.cells[0].type == "triangle"
        assert (sets[0] == np.flatnonzero(m.regions == k)).all()
        assert all(len(s) == 0 for s in sets[1:])
    assert "domain" not in mm.cell_sets
    assert (mm.cell_data["gmsh:physical"][0] == len(m.tag_names) + 1 + m.regions).all()
    # The interface's lines in its own cell set.
    iface = mm.cell_sets["interface"]
    n = sum(len(s) for s in iface)
    assert n == len(m.inner_edges)
    # Written by meshio as MSH 2.2 and read back by meshio: physical surfaces per region.
    path = tmp_path / "inc.msh"
    meshio.write(path, mm, file_format="gmsh22", binary=False)
    back = meshio.read(path, file_format="gmsh")
    phys = np.concatenate([p for b, p in zip(back.cells, back.cell_data["gmsh:physical"]) if b.type == "triangle"])
    got = {name: int((phys == int(v[0])).sum()) for name, v in back.field_data.items() if int(v[1]) == 2}
    want = {name: int((m.regions == k).sum()) for k, name in enumerate(m.region_names)}
    assert got == want
    del tri


@pytest.mark.parametrize("ext", ["msh", "vtu", "vtk", "json", "m", "node"])
def test_files_and_pickles_keep_the_regions(inclusion, tmp_path, ext):
    m = inclusion
    path = tmp_path / f"inc.{ext}"
    m.write(path)
    for back in (kmg.read(path), pickle.loads(pickle.dumps(m))):
        back.validate()
        assert back.region_names == m.region_names
        assert (back.regions == m.regions).all()
        assert (back.inner_edges == m.inner_edges).all()
        assert (back.inner_sides == m.inner_sides).all()
        assert (np.asarray(back.tag_names)[back.inner_tags] == np.asarray(m.tag_names)[m.inner_tags]).all()


def test_refinement_and_six_nodes_keep_the_regions(inclusion):
    m = inclusion
    r = m.refine(1)
    r.validate()
    assert (r.regions == np.repeat(m.regions, 4)).all()
    assert len(r.inner_edges) == 2 * len(m.inner_edges)
    q = m.to_quadratic()
    q.validate()
    assert (q.regions == m.regions).all() and (q.inner_edges == m.inner_edges).all()


# --- The FEM proof -------------------------------------------------------------------------

K_IN, K_OUT = 10.0, 1.0
C = R * R * (1 / K_IN - 1 / K_OUT)


def exact(x, y):
    """u = r^2 / kappa (+ C outside): continuous, kappa du/dr = 2r continuous, -div(kappa grad u) = -4."""
    r2 = x * x + y * y
    return np.where(r2 < R * R, r2 / K_IN, r2 / K_OUT + C)


def exact_grad(x, y):
    k = np.where(x * x + y * y < R * R, K_IN, K_OUT)
    return 2 * x / k, 2 * y / k


def solve(p, t, kappa_per_triangle):
    """P1 solve with Dirichlet data from the exact solution; the L2 and H1-seminorm errors."""
    from skfem import Basis, BilinearForm, ElementTriP0, ElementTriP1, Functional, LinearForm, MeshTri, asm, condense, solve as fsolve
    from skfem.helpers import dot, grad

    mesh = MeshTri(p.T.copy(), t.T.copy())
    basis = Basis(mesh, ElementTriP1(), intorder=6)
    b0 = basis.with_element(ElementTriP0())
    kappa = b0.interpolate(kappa_per_triangle)

    @BilinearForm
    def a(u, v, w):
        return w.kappa * dot(grad(u), grad(v))

    @LinearForm
    def rhs(v, w):
        return -4.0 * v

    A = asm(a, basis, kappa=kappa)
    b = asm(rhs, basis)
    x = np.zeros(basis.N)
    boundary = basis.get_dofs().all()
    x[boundary] = exact(*mesh.p[:, boundary])
    uh = fsolve(*condense(A, b, x=x, D=boundary))

    @Functional
    def l2(w):
        return (w.uh - exact(w.x[0], w.x[1])) ** 2

    @Functional
    def h1(w):
        gx, gy = exact_grad(w.x[0], w.x[1])
        return (w.uh.grad[0] - gx) ** 2 + (w.uh.grad[1] - gy) ** 2

    u = basis.interpolate(uh)
    return math.sqrt(l2.assemble(basis, uh=u)), math.sqrt(h1.assemble(basis, uh=u))


def rates(meshes):
    """Least-squares rates of the L2 and H1 errors against h ~ 1/sqrt(nodes), for meshes
    given as (points, triangles, kappa per triangle)."""
    rows = [(len(p),) + solve(p, t, kappa) for p, t, kappa in meshes]
    n, e0, e1 = (np.array(c, dtype=float) for c in zip(*rows))
    logh = -0.5 * np.log(n)
    return np.polyfit(logh, np.log(e0), 1)[0], np.polyfit(logh, np.log(e1), 1)[0], rows


def refine_on_circle(p, t, reg):
    """One regular 1 -> 4 refinement in NumPy (independent of kmg's), the midpoints of the
    interface edges (between triangles of two regions) put on the circle r = R."""
    pairs = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    keys = np.sort(pairs, axis=1)
    edges, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = inv.ravel()
    lo = np.full(len(edges), np.iinfo(np.int64).max)
    hi = np.full(len(edges), -1)
    r3 = np.tile(reg, 3)
    np.minimum.at(lo, inv, r3)
    np.maximum.at(hi, inv, r3)
    mid = 0.5 * (p[edges[:, 0]] + p[edges[:, 1]])
    on = lo != hi
    mid[on] *= R / np.hypot(mid[on, 0], mid[on, 1])[:, None]
    n, nt = len(p), len(t)
    m01, m12, m20 = (n + inv[k * nt : (k + 1) * nt] for k in range(3))
    v0, v1, v2 = t.T
    kids = np.stack(
        [np.column_stack(c) for c in ([v0, m01, m20], [m01, v1, m12], [m20, m12, v2], [m01, m12, m20])],
        axis=1,
    ).reshape(-1, 3)
    return np.vstack([p, mid]), kids, np.repeat(reg, 4)


def test_p1_rates_with_an_inclusion_conforming_and_not():
    """Four conforming meshes: the mesher's inclusion mesh at h0 = 0.2 (checked with
    validate, which checks conformity) refined 0-3 times with the interface midpoints put on
    the circle (the mesher itself does not yet give a conforming mesh below h0 = 0.1); four
    meshes of the plain square (h0 = 0.2 ... 0.025) with kappa by centroid ignore the
    interface."""
    pytest.importorskip("skfem")
    m0 = kmg.mesh(SCENE, h0=0.2)
    m0.validate()
    inc = m0.region_names.index("inclusion")
    p, t, reg = np.asarray(m0.points), np.asarray(m0.triangles), np.asarray(m0.regions)
    conforming = []
    for level in range(4):
        if level:
            p, t, reg = refine_on_circle(p, t, reg)
        kmg.Mesh(p, t).validate()  # a valid triangulation
        c = p[t].mean(axis=1)
        assert ((np.hypot(c[:, 0], c[:, 1]) < R) == (reg == inc)).all()
        conforming.append((p, t, np.where(reg == inc, K_IN, K_OUT)))
    l2, h1, rows = rates(conforming)
    print("conforming", rows, l2, h1)
    assert l2 >= 1.9 and h1 >= 0.95, (l2, h1, rows)

    # The same solve on meshes of the square that ignore the interface: kappa by centroid.
    plain = []
    for h in [0.2, 0.1, 0.05, 0.025]:
        m = kmg.mesh(PLAIN, h0=h)
        m.validate()
        p, t = np.asarray(m.points), np.asarray(m.triangles)
        c = p[t].mean(axis=1)
        plain.append((p, t, np.where(np.hypot(c[:, 0], c[:, 1]) < R, K_IN, K_OUT)))
    l2p, h1p, rows = rates(plain)
    print("ignoring the interface", rows, l2p, h1p)
    # The loss: about 1 and 1/2 where the interface cuts the triangles.
    assert l2p < 1.5 and h1p < 0.75, (l2p, h1p, rows)
