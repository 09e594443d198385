"""The kmg Python module: meshes checked with NumPy alone (geometry.py), distmesh callables
against typed expressions, errors, meshio round trips, stepping, Ctrl+C and a scikit-fem solve."""

import importlib.util
import os
import pathlib
import signal
import threading
import time

import numpy as np
import pytest

import kmg
from geometry import DOMAINS, LSHAPE, check_mesh, dpolygon

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[2]
DISC_FIXED = [(-1, 0), (1, 0), (0, -1), (0, 1), (0, 0)]


def fd_disc(p):
    return np.sqrt(p[:, 0] ** 2 + p[:, 1] ** 2) - 1


@pytest.mark.parametrize("name", kmg.examples())
def test_every_example_meshes_and_validates(name):
    m = kmg.example(name)
    assert m.converged
    check_mesh(m, DOMAINS[name], q_min=0.5)
    m.validate()
    assert m.n_fixed == len(kmg.Scene.example(name).fixed)
    assert np.array_equal(m.points[: m.n_fixed], np.array(kmg.Scene.example(name).fixed))


def test_examples_are_all_known():
    assert set(kmg.examples()) == set(DOMAINS)


def test_distmesh_callable_is_bit_for_bit_the_typed_expression():
    calls = []

    def fd(p):
        calls.append(p.shape)
        return fd_disc(p)

    a = kmg.distmesh(fd, None, 0.1, [-1, -1, 1, 1], DISC_FIXED)
    b = kmg.distmesh("sqrt(x^2 + y^2) - 1", None, 0.1, [[-1, -1], [1, 1]], DISC_FIXED)
    c = kmg.distmesh(fd_disc, kmg.huniform, 0.1, (-1, -1, 1, 1), np.array(DISC_FIXED))
    for m in (a, b, c):
        check_mesh(m, DOMAINS["disc"], q_min=0.5)
        m.validate()
    assert a.points.tobytes() == b.points.tobytes() == c.points.tobytes()
    assert np.array_equal(a.triangles, b.triangles) and np.array_equal(a.triangles, c.triangles)
    # Called with (n, 2) arrays, Step 0's grid in one call.
    assert all(len(s) == 2 and s[1] == 2 for s in calls)
    assert max(s[0] for s in calls) > 300
    assert a.stats["fd_points"] > a.stats["fd_calls"]
    p, t = a
    assert p is not None and t.shape == (len(a.triangles), 3)


def test_distmesh_callables_on_the_lshape_match_the_example():
    ref = kmg.example("lshape")
    fd = lambda p: dpolygon(p, LSHAPE)  # noqa: E731
    fh = lambda p: 1 + 5 * np.sqrt((p**2).sum(1))  # noqa: E731
    m = kmg.distmesh(fd, fh, 0.05, [-1, -2, 2, 2], LSHAPE)
    check_mesh(m, DOMAINS["lshape"], q_min=0.5)
    m.validate()
    assert abs(len(m.points) - len(ref.points)) <= 0.01 * len(ref.points)
    assert m.stats["fh_points"] > 10 * m.stats["fh_calls"]
    typed = kmg.distmesh(fd, "1 + 5*sqrt(x^2 + y^2)", 0.05, [-1, -2, 2, 2], LSHAPE)
    assert typed.points.tobytes() == m.points.tobytes()


def test_same_seed_same_bits_other_seed_other_mesh():
    a, b = kmg.example("holes", seed=3), kmg.example("holes", seed=3)
    assert a.points.tobytes() == b.points.tobytes()
    assert np.array_equal(a.triangles, b.triangles)
    c = kmg.example("holes", seed=4)
    assert a.points.shape != c.points.shape or not np.array_equal(a.points, c.points)


def test_scene_sources_and_overrides(tmp_path):
    path = REPO / "assets" / "scenes" / "annulus.ron"
    a = kmg.mesh(path)
    b = kmg.mesh(str(path))
    c = kmg.mesh(path.read_text())
    d = kmg.mesh(kmg.Scene(path))
    assert a.points.tobytes() == b.points.tobytes() == c.points.tobytes() == d.points.tobytes()
    check_mesh(a)
    a.validate()
    s = kmg.Scene.example("disc").replace(h0=0.2, seed=1)
    assert s.h0 == 0.2 and s.seed == 1
    again = kmg.Scene.from_ron(s.to_ron())
    assert kmg.mesh(again).points.tobytes() == kmg.mesh(s).points.tobytes()
    m = kmg.example("disc", h0=0.2, refine=1, order=2, curved=True)
    assert m.order == 2 and m.triangles.shape[1] == 6
    check_mesh(m)
    m.validate()
    coarse = kmg.example("disc", h0=0.2)
    assert len(m.triangles) == 4 * len(coarse.triangles)
    with pytest.raises(kmg.SceneError, match="alpha applies only"):
        kmg.example("disc", alpha=0.3)
    g = kmg.example("hook", h0=0.05, alpha=0.8)
    check_mesh(g, DOMAINS["hook"], q_min=0.5)
    assert kmg.example("disc", q_min=0.7).quality.min() >= 0.7


def test_refine_and_quadratic():
    m = kmg.example("two-circles", h0=0.1)
    r = m.refine(2)
    check_mesh(r, DOMAINS["two-circles"])
    r.validate()
    assert len(r.triangles) == 16 * len(m.triangles)
    # One refinement adds a node on every edge.
    assert len(m.refine(1).points) == len(m.points) + len(m.edges)
    q = m.to_quadratic(curved=True)
    assert q.triangles.shape == (len(m.triangles), 6)
    assert len(q.points) == len(m.points) + len(m.edges)
    check_mesh(q)
    q.validate()
    p = q.points
    mids = q.triangles[:, 3:]
    on = np.unique(q.boundary_nodes)
    curved_mid = np.intersect1d(on, mids.ravel())
    assert np.abs(DOMAINS["two-circles"]["signed"](p[curved_mid])).max() < 1e-9
    with pytest.raises(ValueError):
        q.refine(1)


def test_arrays_are_read_only_and_cached():
    m = kmg.example("disc")
    assert m.points is m.points
    with pytest.raises(ValueError):
        m.points[0, 0] = 5.0
    assert m.neighbours.min() == -1
    assert m.tag_names == ["circle"]
    s = m.stats
    assert s["nodes"] == len(m.points)
    # Every level counted: the finest level's (stats["iterations"]) and the coarse levels'.
    assert m.iterations == s["iterations"] + s["coarse_iterations"] == sum(m.level_iterations)
    assert m.level_iterations[-1] == s["iterations"] > 0


def test_scene_errors_carry_line_and_column(tmp_path):
    text = "(\n    geometry: Circle(center: (0, 0), radius: 1),\n    h0: 0.1,\n    bbox: (min: (-1, -1), max: (1, 1)),\n    colour: 3,\n)"
    with pytest.raises(kmg.SceneError) as e:
        kmg.mesh(text)
    assert e.value.line == 5 and e.value.column is not None
    text = "(\n    geometry: Circle(center: (0, 0), radius: 1),\n    h0: -0.1,\n    bbox: (min: (-1, -1), max: (1, 1)),\n)"
    with pytest.raises(kmg.SceneError) as e:
        kmg.mesh(text)
    assert (e.value.line, e.value.column) == (3, 5)
    assert "h0" in str(e.value)
    text = '(\n  geometry: Expr("sqrt(x^2 + y^2) - 1 +* 2"),\n  h0: 0.1,\n  bbox: (min: (-1, -1), max: (1, 1)),\n)'
    with pytest.raises(kmg.SceneError) as e:
        kmg.mesh(text)
    assert e.value.line == 2
    col = e.value.column
    assert text.splitlines()[1][col - 1] in "+*", (col, str(e.value))
    with pytest.raises(kmg.SceneError) as e:
        kmg.distmesh("sqrt(x^2 + y^2) - q", None, 0.1, [-1, -1, 1, 1])
    assert (e.value.line, e.value.column) == (1, 19)
    with pytest.raises(kmg.SceneError) as e:
        kmg.mesh(tmp_path / "missing.ron")
    assert e.value.line is None and "missing.ron" in str(e.value)
    with pytest.raises(kmg.SceneError, match="unknown example"):
        kmg.example("nope")
    assert issubclass(kmg.SceneError, kmg.KmgError) and issubclass(kmg.MeshError, kmg.KmgError)


def test_mesh_errors_and_callable_errors():
    with pytest.raises(kmg.MeshError, match="empty"):
        kmg.distmesh(lambda p: np.sqrt((p**2).sum(1)) + 1, None, 0.1, [-1, -1, 1, 1])
    with pytest.raises(kmg.MeshError, match="fixed point 0"):
        kmg.distmesh(fd_disc, None, 0.1, [-1, -1, 1, 1], [(3, 3)])
    with pytest.raises(kmg.SceneError, match="h0=-0.1: must be a positive"):
        kmg.distmesh(fd_disc, None, -0.1, [-1, -1, 1, 1])
    with pytest.raises(kmg.SceneError, match="h0=nan: must be a positive"):
        kmg.example("disc", h0=float("nan"))
    with pytest.raises(kmg.MeshError, match="bounding box"):
        kmg.distmesh(fd_disc, None, 0.1, [1, 1, -1, -1])

    class Boom(RuntimeError):
        pass

    n = {"calls": 0}

    def fd_late(p):
        n["calls"] += 1
        if n["calls"] > 50:
            raise Boom("fd gave up")
        return fd_disc(p)

    with pytest.raises(Boom, match="fd gave up"):
        kmg.distmesh(fd_late, None, 0.1, [-1, -1, 1, 1])
    with pytest.raises(ValueError, match="fh returned an array of shape"):
        kmg.distmesh(fd_disc, lambda p: np.ones((len(p), 2)), 0.1, [-1, -1, 1, 1])
    with pytest.raises(kmg.MeshError, match="distance function returned NaN"):
        kmg.distmesh(lambda p: np.full(len(p), np.nan), None, 0.1, [-1, -1, 1, 1])
    with pytest.raises(kmg.MeshError, match="size function returned -1"):
        kmg.distmesh(fd_disc, lambda p: -np.ones(len(p)), 0.1, [-1, -1, 1, 1])
    with pytest.raises(ZeroDivisionError):
        kmg.distmesh(lambda p: 1 / 0, None, 0.1, [-1, -1, 1, 1])
    with pytest.raises(kmg.SceneError, match="bbox"):
        kmg.distmesh(fd_disc, None, 0.1, [-1, 1, 1])


def test_meshio_round_trip_keeps_the_groups(tmp_path):
    meshio = pytest.importorskip("meshio")
    m = kmg.example("holes", h0=0.05)
    assert m.converged
    mm = m.to_meshio()
    tags = np.asarray(m.boundary_tags)
    for ext, fmt in (("msh", "gmsh"), ("msh", "gmsh22"), ("vtu", "vtu")):
        f = tmp_path / f"holes-{fmt}.{ext}"
        meshio.write(f, mm, file_format=fmt)
        back = meshio.read(f, file_format="vtu" if fmt == "vtu" else "gmsh")
        assert back.points.shape == (len(m.points), 3)
        # Gmsh 4.1 orders the nodes by entity: compare the cells' coordinates.
        tri = np.concatenate([c.data for c in back.cells if c.type == "triangle"])
        lines = np.concatenate([c.data for c in back.cells if c.type == "line"])
        assert np.allclose(back.points[tri][:, :, :2], m.points[m.triangles])
        by_tag = np.concatenate([m.boundary_edges[tags == k] for k in range(len(m.tag_names))])
        assert np.allclose(back.points[lines][:, :, :2], m.points[by_tag])
        phys = back.cell_data["gmsh:physical"]
        line_phys = np.concatenate([d for d, c in zip(phys, back.cells) if c.type == "line"])
        assert np.array_equal(line_phys, np.sort(tags) + 1)
        if fmt != "vtu":
            for k, name in enumerate(m.tag_names):
                assert list(back.field_data[name]) == [k + 1, 1]
        if fmt == "gmsh":
            for k, name in enumerate(m.tag_names):
                got = np.concatenate([s for s, c in zip(back.cell_sets[name], back.cells)
                                      if c.type == "line" and s is not None])
                assert len(got) == (tags == k).sum()
    q = m.to_quadratic().to_meshio()
    assert [c.type for c in q.cells] == ["triangle6"] + ["line3"] * len(m.tag_names)
    line3 = np.concatenate([c.data for c in q.cells[1:]])
    mid = 0.5 * (q.points[line3[:, 0]] + q.points[line3[:, 1]])
    assert np.allclose(q.points[line3[:, 2]], mid)


def test_write_through_the_core_writers(tmp_path):
    m = kmg.example("lshape")
    written = m.write(tmp_path / "l.msh")
    assert written == [str(tmp_path / "l.msh")]
    assert (tmp_path / "l.msh").read_text().startswith("$MeshFormat")
    assert len(m.write(tmp_path / "l", format="triangle")) >= 3
    with pytest.raises(OSError, match="no-such-folder"):
        m.write(tmp_path / "no-such-folder" / "l.vtu")
    with pytest.raises(ValueError, match="format"):
        m.write(tmp_path / "l.xyz")


def test_mesher_steps_like_the_whole_run():
    scene = kmg.Scene.example("disc")
    m = kmg.Mesher(scene)
    ev = m.step()
    assert ev["kind"] == "moved" and ev["iteration"] == 1 and ev["retriangulated"]
    assert m.points.shape[1] == 2 and m.triangles.shape[1] == 3 and len(m.events) == 1
    ev = m.step(10)
    assert m.iteration == 11 and len(m.events) == 11
    partial = m.result()
    check_mesh(partial)
    whole = m.run()
    assert m.finished and m.converged and m.events[-1]["kind"] == "converged"
    ref = kmg.mesh(scene)
    assert whole.points.tobytes() == ref.points.tobytes()
    assert m.step()["kind"] == "converged"


def test_mesher_with_callables_steps_too():
    s = kmg.Scene.distmesh(fd_disc, lambda p: 1 + np.sqrt((p**2).sum(1)), 0.1, [-1, -1, 1, 1])
    m = kmg.Mesher(s)
    while not m.finished:
        m.step(5)
    r = m.run()
    check_mesh(r, DOMAINS["disc"], q_min=0.5)
    a, b = kmg.mesh(s), kmg.mesh(s)
    assert r.points.tobytes() == a.points.tobytes() == b.points.tobytes()
    # The counts are those of each run.
    assert a.stats["fh_calls"] == b.stats["fh_calls"] > 0
    assert a.stats["fd_points"] == b.stats["fd_points"] > a.stats["fd_calls"]


def test_gil_is_released_while_meshing():
    done = threading.Event()
    out = {}

    def work():
        out["m"] = kmg.example("hook", h0=0.003)
        done.set()

    th = threading.Thread(target=work)
    ticks = 0
    t0 = time.perf_counter()
    th.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    th.join()
    elapsed = time.perf_counter() - t0
    assert elapsed > 0.1, "the run is too short to tell"
    # With the GIL held for the whole run the main thread could not tick until it ends.
    assert ticks >= 20, (ticks, elapsed)
    check_mesh(out["m"])


@pytest.mark.skipif(not hasattr(signal, "SIGINT") or os.name == "nt", reason="POSIX signals")
def test_ctrl_c_interrupts_a_long_run():
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            kmg.example("disc", h0=0.006, iter_max=100000)
    finally:
        timer.cancel()
    # The whole run takes far longer (some 100 000 nodes, hundreds of iterations).
    assert time.perf_counter() - t0 < 5.0


def test_poisson_rates_with_scikit_fem():
    pytest.importorskip("skfem")
    spec = importlib.util.spec_from_file_location("poisson", HERE.parent / "examples" / "poisson_skfem.py")
    poisson = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(poisson)
    rows, rates, (l2, h1) = poisson.series()
    assert l2 >= 1.9, rows
    assert h1 >= 0.95, rows
    assert all(r[0] > 1.7 and r[1] > 0.9 for r in rates), rates


def test_sharp_corners_are_in_the_stats_and_lost_parts_raise():
    # The crescent: the unit disc minus a disc of radius 0.8, horn tips of 14°, fixed.
    r, theta = 0.8, float(np.radians(14.0))
    a = float(np.sqrt(1 + r * r - 2 * r * np.cos(theta)))
    x = (1 - r * r + a * a) / (2 * a)
    y = float(np.sqrt(1 - x * x))
    ron = (
        f"(geometry: Difference(Circle(center: (0, 0), radius: 1), "
        f"Circle(center: ({a!r}, 0), radius: 0.8)),\n"
        f" h0: 0.05, bbox: (min: (-1, -1), max: (1, 1)), fixed: [({x!r}, {y!r}), ({x!r}, {-y!r})])\n"
    )
    m = kmg.mesh(ron)
    m.validate()
    assert m.converged
    corners = m.stats["sharp_corners"]
    assert len(corners) == 2
    # The isosceles triangle with apex 14°: 8 sin(7°) sin²(41.5°).
    bound = 8 * np.sin(np.radians(7.0)) * np.sin(np.radians(41.5)) ** 2
    for c, sign in zip(corners, (1, -1)):
        assert set(c) == {"x", "y", "angle", "bound"}
        assert abs(c["x"] - x) < 1e-12 and abs(c["y"] - sign * y) < 1e-12
        assert abs(c["angle"] - 14.0) < 0.05
        assert abs(c["bound"] - bound) < 2e-3
    # The tips' triangles from 0.8 of the bound, the others from q_min.
    assert m.quality.min() >= 0.8 * bound - 1e-3
    # No sharp corner: an empty list.
    assert kmg.example("disc", h0=0.2).stats["sharp_corners"] == []
    # A named part the domain does not keep: kmg.MeshError naming it.
    lost = (
        '(geometry: Intersection([Named(name: "box", shape: Rectangle(min: (0, 0), max: (1, 1))), '
        'Named(name: "cap", shape: Circle(center: (0.5, 0.5), radius: 2))]),\n'
        " h0: 0.1, bbox: (min: (0, 0), max: (1, 1)))\n"
    )
    with pytest.raises(kmg.MeshError, match='"cap"'):
        kmg.mesh(lost)


def test_an_unreachable_q_min_is_reported_in_the_stats():
    # The hook at q_min 0.9: Step 5's repairs stop once they took a seventh of the nodes and
    # the best mesh of the run comes back, flagged; the worst triangle really is below 0.9.
    with pytest.warns(kmg.ConvergenceWarning, match="short of q_min"):
        m = kmg.example("hook", q_min=0.9)
    m.validate()
    assert not m.converged
    assert m.stats["q_min_not_reached"] is True
    assert m.stats["q_min"] < 0.9
    assert kmg.example("hook").stats["q_min_not_reached"] is False
