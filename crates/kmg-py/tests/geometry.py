"""The built-in examples' domains written again in NumPy, for checks independent of kmg.

Each domain has `signed(p)` (< 0 inside, 0 on the boundary, as a composition of primitives
by max/min) and `segments`/`circles`: the primitive curves its boundary is made of, so that
"on the boundary" is checked as a small unsigned distance to one of them.
"""

import numpy as np

LSHAPE = [(-1, -1), (0, -2), (2, 0), (0, 2), (-1, 1), (0, 0)]
POLYGON = [(-0.4, -0.5), (0.4, -0.2), (0.4, -0.7), (1.5, -0.4), (0.9, 0.1), (1.6, 0.8),
           (0.5, 0.5), (0.2, 1.0), (0.1, 0.4), (-0.7, 0.7)]


def dcircle(p, cx, cy, r):
    return np.hypot(p[:, 0] - cx, p[:, 1] - cy) - r


def drectangle(p, x1, x2, y1, y2):
    x, y = p[:, 0], p[:, 1]
    return -np.minimum(np.minimum(np.minimum(-y1 + y, y2 - y), -x1 + x), x2 - x)


def segment_distance(p, a, b):
    """Distance from each point of p to the segment ab."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    ab = b - a
    s = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
    q = a + s[:, None] * ab
    return np.hypot(p[:, 0] - q[:, 0], p[:, 1] - q[:, 1])


def polygon_segments(v):
    return [(v[i], v[(i + 1) % len(v)]) for i in range(len(v))]


def dpolygon(p, v):
    """Signed distance to a polygon: distance to its sides, negative inside (even-odd rule)."""
    d = np.min([segment_distance(p, a, b) for a, b in polygon_segments(v)], axis=0)
    inside = np.zeros(len(p), dtype=bool)
    x, y = p[:, 0], p[:, 1]
    for (x1, y1), (x2, y2) in polygon_segments(v):
        crosses = (y1 > y) != (y2 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (x < xc)
    return np.where(inside, -d, d)


def rect_segments(x1, x2, y1, y2):
    return polygon_segments([(x1, y1), (x2, y1), (x2, y2), (x1, y2)])


DOMAINS = {
    "disc": dict(signed=lambda p: dcircle(p, 0, 0, 1), circles=[(0, 0, 1)], segments=[]),
    "lshape": dict(signed=lambda p: dpolygon(p, LSHAPE), circles=[],
                   segments=polygon_segments(LSHAPE)),
    "polygon": dict(signed=lambda p: dpolygon(p, POLYGON), circles=[],
                    segments=polygon_segments(POLYGON)),
    "hook": dict(
        signed=lambda p: np.maximum(np.maximum(dcircle(p, 0, 0, 1), -p[:, 1]),
                                    -dcircle(p, -0.4, 0, 0.55)),
        circles=[(0, 0, 1), (-0.4, 0, 0.55)], segments=[((-5, 0), (5, 0))]),
    "holes": dict(
        signed=lambda p: np.maximum(
            drectangle(p, -1, 1, -1, 1),
            -np.min([dcircle(p, cx, cy, 0.25) for cx in (-0.5, 0.5) for cy in (-0.5, 0.5)],
                    axis=0)),
        circles=[(cx, cy, 0.25) for cx in (-0.5, 0.5) for cy in (-0.5, 0.5)],
        segments=rect_segments(-1, 1, -1, 1)),
    "cavity": dict(
        signed=lambda p: np.minimum(drectangle(p, 0, 1, -1, 0), drectangle(p, -0.25, 1.25, 0, 0.25)),
        circles=[], segments=rect_segments(0, 1, -1, 0) + rect_segments(-0.25, 1.25, 0, 0.25)),
    "two-circles": dict(
        signed=lambda p: np.maximum(dcircle(p, 0, 0, 1), -dcircle(p, -0.4, 0, 0.5)),
        circles=[(0, 0, 1), (-0.4, 0, 0.5)], segments=[]),
}
DOMAINS["disc-graded"] = DOMAINS["disc"]


def boundary_distance(p, domain):
    """Unsigned distance of each point to the nearest primitive curve of the domain."""
    d = [np.abs(np.hypot(p[:, 0] - cx, p[:, 1] - cy) - r) for cx, cy, r in domain["circles"]]
    d += [segment_distance(p, a, b) for a, b in domain["segments"]]
    return np.min(d, axis=0)


def triangle_quality(p, t):
    """q = 2 r_in / r_out = (b + c - a)(c + a - b)(a + b - c) / (a b c) of each triangle."""
    a = np.linalg.norm(p[t[:, 1]] - p[t[:, 2]], axis=1)
    b = np.linalg.norm(p[t[:, 2]] - p[t[:, 0]], axis=1)
    c = np.linalg.norm(p[t[:, 0]] - p[t[:, 1]], axis=1)
    return (b + c - a) * (c + a - b) * (a + b - c) / (a * b * c)


def signed_areas(p, t):
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def check_mesh(m, domain=None, q_min=None):
    """Checks a kmg.Mesh with NumPy alone; raises AssertionError naming what is wrong."""
    p = np.asarray(m.points)
    t = np.asarray(m.triangles)
    assert p.ndim == 2 and p.shape[1] == 2 and p.dtype == np.float64
    assert np.isfinite(p).all()
    assert t.ndim == 2 and t.shape[1] in (3, 6) and np.issubdtype(t.dtype, np.integer)
    n = len(p)
    assert t.min() >= 0 and t.max() < n, "triangle index out of range"
    corners = t[:, :3]
    areas = signed_areas(p, corners)
    assert (areas > 0).all(), f"{(areas <= 0).sum()} triangles with non-positive area"
    used = np.zeros(n, dtype=bool)
    used[t.ravel()] = True
    assert used.all(), f"{(~used).sum()} unused nodes"
    # Boundary edges from the triangles: directed edges whose reverse is in no triangle.
    directed = np.concatenate([corners[:, [0, 1]], corners[:, [1, 2]], corners[:, [2, 0]]])
    keys = set(map(tuple, directed))
    assert len(keys) == len(directed), "a directed edge appears twice (orientation or overlap)"
    boundary = {e for e in keys if (e[1], e[0]) not in keys}
    be = np.asarray(m.boundary_edges)
    assert set(map(tuple, be)) == boundary, "boundary_edges differ from the triangles' boundary"
    assert len(be) == len(boundary)
    tags = np.asarray(m.boundary_tags)
    assert len(tags) == len(be) and (tags >= 0).all() and (tags < len(m.tag_names)).all()
    # Unique undirected edges.
    und = np.sort(directed, axis=1)
    uniq = np.unique(und, axis=0)
    assert np.array_equal(np.asarray(m.edges), uniq)
    # Neighbours: across local edge k (corners k, k+1) the neighbour holds the reverse edge.
    nb = np.asarray(m.neighbours)
    assert nb.shape == (len(t), 3)
    for k in range(3):
        a, b = corners[:, k], corners[:, (k + 1) % 3]
        has = nb[:, k] >= 0
        on_boundary = np.array([(x, y) in boundary for x, y in zip(a, b)])
        assert np.array_equal(~has, on_boundary), "neighbour -1 exactly on boundary edges"
        u = nb[has, k]
        assert all(set((x, y)) <= set(corners[v]) for x, y, v in zip(a[has], b[has], u))
    bn = np.asarray(m.boundary_nodes)
    if t.shape[1] == 3:
        assert np.array_equal(bn, np.unique(be.ravel()))
    q = triangle_quality(p, corners)
    assert np.allclose(np.asarray(m.quality), q, rtol=1e-9, atol=1e-12)
    if q_min is not None:
        assert q.min() >= q_min, f"q_min {q.min()} < {q_min}"
    if domain is not None:
        extent = np.hypot(*(p.max(0) - p.min(0)))
        tol = 1e-9 * extent
        bc = np.unique(be.ravel())
        off = boundary_distance(p[bc], domain)
        assert off.max() < tol, f"boundary node {bc[off.argmax()]} is {off.max():.3e} off the boundary"
        inside = domain["signed"](p[:n if t.shape[1] == 3 else t[:, :3].max() + 1])
        assert inside.max() < tol, f"a node lies outside the domain: d = {inside.max():.3e}"
    return True
