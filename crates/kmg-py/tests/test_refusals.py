"""What the Python package refuses, warns about and names: a bounding box that
cuts the domain, an fd negative everywhere, a size function whose edges outgrow the domain, a
(2, k) pfix, an fd without `return`, arguments of the wrong type or range; distmesh's closed
vertex list as pfix; ConvergenceWarning."""

import warnings

import numpy as np
import pytest

import kmg
from geometry import POLYGON, check_mesh, dcircle, dpolygon

DISC = "sqrt(x^2 + y^2) - 1"


def fd_disc(p):
    return dcircle(p, 0, 0, 1)


def test_a_bbox_cutting_the_domain_is_refused_as_the_scene_path_refuses_it():
    # The box holds only the disc's first quadrant: the old binding meshed the whole disc.
    with pytest.raises(kmg.SceneError) as py_err:
        kmg.distmesh(fd_disc, None, 0.1, [0, 0, 1, 1])
    ron = f'(geometry: Expr("{DISC}"), h0: 0.1, bbox: (min: (0, 0), max: (1, 1)))'
    with pytest.raises(kmg.SceneError) as scene_err:
        kmg.mesh(ron)
    said = str(py_err.value)
    assert said.startswith("bbox: ") and "cuts the domain" in said
    # The same words as the scene path's (which prefixes its place in the file).
    assert said[len("bbox: "):] in str(scene_err.value)
    # Typed fd, and the box given as corners: the same refusal.
    with pytest.raises(kmg.SceneError, match="cuts the domain"):
        kmg.distmesh(DISC, None, 0.1, [[-1, -1], [0.5, 1]])
    # A box that only touches the domain is fine.
    m = kmg.distmesh(fd_disc, None, 0.2, [-1, -1, 1, 1])
    check_mesh(m)
    m.validate()


def test_an_fd_negative_everywhere_is_refused():
    # The old binding returned a mesh of the whole box with q_min 0.
    with pytest.raises(kmg.SceneError, match="negative everywhere"):
        kmg.distmesh(lambda p: -np.ones(len(p)), None, 0.1, [-1, -1, 1, 1])
    # fd with its sign turned: negative outside the disc, so on every side of the box.
    with pytest.raises(kmg.SceneError, match="wrong sign"):
        kmg.distmesh(lambda p: -fd_disc(p), None, 0.1, [-1.5, -1.5, 1.5, 1.5])


def test_a_size_function_whose_edges_outgrow_the_domain_is_refused():
    # distmesh's fh is relative: fh = 0.01 + 0.3 r at h0 = 0.2 asks for edges of up to 31 h0,
    # and the old binding returned one triangle, converged.
    fh = lambda p: 0.01 + 0.3 * np.sqrt((p**2).sum(1))  # noqa: E731
    with pytest.raises(kmg.MeshError, match="covers") as e:
        kmg.distmesh(fd_disc, fh, 0.2, [-1, -1, 1, 1])
    said = str(e.value)
    assert "h0 = 0.2" in said and "fh runs from" in said
    # The typed size and a scene file: the same refusal.
    with pytest.raises(kmg.MeshError, match="covers"):
        kmg.distmesh(DISC, "0.01 + 0.3*sqrt(x^2 + y^2)", 0.2, [-1, -1, 1, 1])
    # The fh the message suggests (h0 at fh's smallest value, the edges fh's own lengths):
    # a real mesh whose edges follow fh.
    m = kmg.distmesh(fd_disc, lambda p: 0.05 + 0.3 * np.sqrt((p**2).sum(1)), 0.05,
                     [-1, -1, 1, 1])
    check_mesh(m, q_min=0.5)
    m.validate()
    area = np.abs(m.areas()).sum()
    assert abs(area - np.pi) < 0.02 * np.pi


def test_a_2_by_k_pfix_is_refused_and_a_closed_vertex_list_merged_once():
    pts = np.array([[0.0, 0.5, -0.5], [0.0, 0.0, 0.0]])  # three points as columns
    with pytest.raises(kmg.SceneError, match=r"shape \(2, 3\).*pfix\.T"):
        kmg.distmesh(fd_disc, None, 0.2, [-1, -1, 1, 1], pts)
    m = kmg.distmesh(fd_disc, None, 0.2, [-1, -1, 1, 1], pts.T)
    assert m.n_fixed == 3 and np.array_equal(m.points[:3], pts.T)
    with pytest.raises(kmg.SceneError, match="pfix"):
        kmg.distmesh(fd_disc, None, 0.2, [-1, -1, 1, 1], np.zeros((3, 3)))
    # distmesh's polygon example: the vertex list closed (last row = first) as pfix.
    pv = np.array(POLYGON + [POLYGON[0]])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = kmg.distmesh(lambda p: dpolygon(p, POLYGON), None, 0.1, [-1, -1, 2, 1], pv)
    said = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    assert len(said) == 1, said
    assert "row 10 repeats row 0" in said[0] and "closed vertex list" in said[0]
    assert m.n_fixed == len(POLYGON)
    assert np.array_equal(m.points[: m.n_fixed], np.array(POLYGON, float))
    check_mesh(m, dict(signed=lambda p: dpolygon(p, POLYGON), circles=[],
                       segments=[(POLYGON[i], POLYGON[(i + 1) % 10]) for i in range(10)]),
               q_min=0.5)
    m.validate()


def test_an_fd_without_return_is_named():
    def fd(p):
        np.sqrt((p**2).sum(1)) - 1  # no return

    with pytest.raises(TypeError, match="fd returned None"):
        kmg.distmesh(fd, None, 0.1, [-1, -1, 1, 1])
    with pytest.raises(TypeError, match="fh returned None"):
        kmg.distmesh(fd_disc, lambda p: None, 0.1, [-1, -1, 1, 1])


@pytest.mark.parametrize("call, said", [
    (lambda: kmg.distmesh(fd_disc, None, 0.1, [-1, -1, 1, 1], seed=-1), "seed=-1"),
    (lambda: kmg.distmesh(fd_disc, None, "0.1", [-1, -1, 1, 1]), "h0='0.1'"),
    (lambda: kmg.distmesh(fd_disc, None, -0.1, [-1, -1, 1, 1]), "h0=-0.1"),
    (lambda: kmg.distmesh(fd_disc, None, 0.1, [-1, -1, 1, 1], q_min=1.5), "q_min=1.5"),
    (lambda: kmg.distmesh(fd_disc, None, 0.1, "box"), "bbox='box'"),
    (lambda: kmg.distmesh(3, None, 0.1, [-1, -1, 1, 1]), "fd=3"),
    (lambda: kmg.distmesh(fd_disc, 2.5, 0.1, [-1, -1, 1, 1]), "fh=2.5"),
    (lambda: kmg.distmesh(fd_disc, None, 0.1, [-1, -1, 1, 1], [[0, "a"]]), "pfix=[[0, 'a']]"),
    (lambda: kmg.example("disc", h0=float("nan")), "h0=nan"),
    (lambda: kmg.example("disc", seed=1.5), "seed=1.5"),
    (lambda: kmg.example("disc", schedule="fast"), "schedule='fast'"),
    (lambda: kmg.example("disc", polish_sweeps=-3), "polish_sweeps=-3"),
    (lambda: kmg.example("disc", dt=0), "dt=0"),
    (lambda: kmg.example("disc", parallel=1), "parallel=1"),
    (lambda: kmg.example("disc", order=3), "order=3"),
    (lambda: kmg.example("disc", refine=13), "refine=13"),
    (lambda: kmg.example("disc", alpha=0.3), "alpha=0.3"),
    (lambda: kmg.example("disc", curved=True), "curved=True"),
    (lambda: kmg.mesh(kmg.Scene.example("disc"), iter_max=0), "iter_max=0"),
    (lambda: kmg.Scene.example("disc").replace(split_threshold=0.5), "split_threshold=0.5"),
    (lambda: kmg.Mesher(kmg.Scene.example("disc"), tags=3), "tags=3"),
])
def test_every_message_names_the_argument(call, said):
    with pytest.raises(kmg.SceneError) as e:
        call()
    assert said in str(e.value), str(e.value)


def test_an_unknown_keyword_is_a_type_error_listing_the_keywords():
    with pytest.raises(TypeError, match="'polish'|\"polish\"") as e:
        kmg.example("disc", polish=3)
    assert "polish_sweeps" in str(e.value) and "schedule" in str(e.value)


def test_unconverged_and_short_of_q_min_runs_warn():
    with pytest.warns(kmg.ConvergenceWarning, match="iter_max = 5"):
        m = kmg.example("disc", iter_max=5)
    assert not m.converged
    check_mesh(m)
    # q_min out of reach on the hook: Step 5 gives up, the best mesh comes back, flagged.
    with pytest.warns(kmg.ConvergenceWarning, match="short of q_min = 0.9"):
        m = kmg.example("hook", q_min=0.9)
    assert not m.converged and m.stats["q_min_not_reached"]
    m.validate()
    # The stepping Mesher's run warns too.
    s = kmg.Mesher(kmg.Scene.example("disc"), iter_max=3)
    with pytest.warns(kmg.ConvergenceWarning):
        s.run()
    # A converged run is silent.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert kmg.example("disc").converged
    assert issubclass(kmg.ConvergenceWarning, UserWarning)
