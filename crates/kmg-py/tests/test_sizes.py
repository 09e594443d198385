"""Size objects from Python: sizes=, grade=, the classes, kmg.estimate, the warnings, the
achieved sizes in stats (issue 22). Asked lengths are computed here from the closed forms."""

import os
import warnings

import numpy as np
import pytest

import kmg

ASSETS = os.path.join(os.path.dirname(__file__), "..", "..", "..", "assets", "scenes")


def interior_ratios(m, asked):
    """5 %, 50 %, 95 % of edge length / asked over the edges with no boundary node."""
    p, e = m.points, m.edges
    b = np.zeros(len(p), bool)
    b[m.boundary_nodes] = True
    e = e[~b[e[:, 0]] & ~b[e[:, 1]]]
    length = np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1)
    r = length / asked(0.5 * (p[e[:, 0]] + p[e[:, 1]]))
    return np.quantile(r, [0.05, 0.5, 0.95])


def test_sizes_keyword_meshes_a_point_size_at_the_lengths_asked():
    square = kmg.Rectangle((0, 0), (1, 1))
    sizes = [kmg.Near((0.5, 0.5), 0.005)]
    m = kmg.mesh(square, h0=0.05, sizes=sizes, grade=0.3)
    m.validate()
    lo, mid, hi = interior_ratios(
        m, lambda q: np.minimum(0.005 + 0.3 * np.linalg.norm(q - 0.5, axis=1), 0.05)
    )
    assert 0.85 <= mid <= 1.15 and lo >= 0.7 and hi <= 1.35, (lo, mid, hi)
    f = m.stats["size_fidelity"]
    assert abs(f["median"] - mid) < 0.02
    e = kmg.estimate(square, h0=0.05, sizes=sizes, grade=0.3)
    assert 0.75 <= len(m.points) / e["nodes"] <= 1.25, (len(m.points), e)
    assert e["h_min"] == 0.005


def test_the_issue_plate_file_and_python_objects_agree():
    path = os.path.join(ASSETS, "sizes-plate.ron")
    a = kmg.mesh(path)
    scene = kmg.Scene(path)
    b = kmg.mesh(
        scene,
        sizes=[kmg.Near(kmg.Part("hole"), 0.004), kmg.Box((1.6, 0.2), (1.9, 0.8), 0.01)],
        grade=0.25,
    )
    # The same objects, from the file or from Python: the same mesh.
    assert np.array_equal(a.points, b.points) and np.array_equal(a.triangles, b.triangles)
    a.validate()
    est = kmg.estimate(path)
    assert 0.75 <= len(a.points) / est["nodes"] <= 1.25
    assert abs(est["area"] - (2 - np.pi * 0.01)) < 1e-3


def test_an_expression_size_object():
    m = kmg.mesh(kmg.Rectangle((0, 0), (1, 1)), h0=0.05, sizes=[kmg.Expr("0.01 + 0.1*x")])
    m.validate()
    lo, mid, hi = interior_ratios(m, lambda q: np.minimum(0.01 + 0.1 * q[:, 0], 0.05))
    assert 0.8 <= mid <= 1.2, (lo, mid, hi)


def test_no_effect_inputs_warn():
    square = kmg.Rectangle((0, 0), (1, 1))
    with pytest.warns(kmg.SizeWarning, match="not below h0"):
        kmg.estimate(square, h0=0.05, sizes=[kmg.Near((0.5, 0.5), 0.1)])
    with pytest.warns(kmg.SizeWarning, match="outside the domain"):
        kmg.estimate(square, h0=0.05, sizes=[kmg.Box((3, 0), (4, 1), 0.01)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        kmg.estimate(square, h0=0.05, sizes=[kmg.Near((0.5, 0.5), 0.01)])


def test_bad_size_objects_are_refused():
    square = kmg.Rectangle((0, 0), (1, 1))
    with pytest.raises(kmg.SceneError, match="hole"):
        kmg.mesh(square, h0=0.05, sizes=[kmg.Near(kmg.Part("hole"), 0.01)])
    with pytest.raises(kmg.SceneError, match="h=-1"):
        kmg.mesh(square, h0=0.05, sizes=[kmg.Near((0.5, 0.5), -1)])
    with pytest.raises(kmg.SceneError, match="grade"):
        kmg.mesh(square, h0=0.05, sizes=[], grade=-1)
    with pytest.raises(kmg.SceneError, match="kmg.Near"):
        kmg.mesh(square, h0=0.05, sizes=[0.01])
