"""kmg.read, kmg.Mesh(points, triangles), pickling, plot, repr, meshio's caveats, Ctrl+C in
refine and to_quadratic, and the stub checked against the module."""

import os
import pathlib
import pickle
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import kmg
from geometry import DOMAINS, check_mesh, dcircle

HERE = pathlib.Path(__file__).resolve().parent


def by_coordinates(m):
    """Each boundary tag's edges as sets of coordinate pairs (node numbering aside)."""
    p = m.points
    out = {}
    for k, name in enumerate(m.tag_names):
        be = m.boundary_edges[m.boundary_tags == k]
        out[name] = {tuple(sorted((tuple(p[a]), tuple(p[b])))) for a, b in be}
    return {k: v for k, v in out.items() if v}


def triangles_by_coordinates(m):
    p = m.points
    return {frozenset(tuple(p[v]) for v in t[:3]) for t in m.triangles}


@pytest.mark.parametrize("name, fmt", [
    ("h.msh", None), ("h.msh", "msh22"), ("h.msh", "msh-binary"), ("h.vtu", None),
    ("h.vtk", None), ("h.json", None), ("h.m", None), ("h", "triangle"),
])
def test_read_gives_back_what_write_wrote(tmp_path, name, fmt):
    m = kmg.example("holes", h0=0.08)
    written = m.write(tmp_path / name, format=fmt)
    r = kmg.read(written[0], format=fmt)
    check_mesh(r, DOMAINS["holes"])
    r.validate()
    assert len(r.points) == len(m.points) and len(r.triangles) == len(m.triangles)
    assert triangles_by_coordinates(r) == triangles_by_coordinates(m)
    assert by_coordinates(r) == by_coordinates(m)
    assert "converged" not in repr(r) or r.converged


def test_read_6_node_and_errors(tmp_path):
    q = kmg.example("disc", h0=0.2).to_quadratic()
    q.write(tmp_path / "q.msh")
    r = kmg.read(tmp_path / "q.msh")
    assert r.order == 2 and r.triangles.shape == q.triangles.shape
    check_mesh(r)
    with pytest.raises(OSError, match="missing.msh"):
        kmg.read(tmp_path / "missing.msh")
    with pytest.raises(ValueError, match="format"):
        kmg.read(tmp_path / "q.xyz")
    with pytest.raises(ValueError, match="does not read"):
        kmg.read(tmp_path / "q.svg")


def test_mesh_from_arrays_is_checked_and_has_its_boundary():
    m = kmg.example("holes", h0=0.08)
    a = kmg.Mesh(m.points, m.triangles, n_fixed=m.n_fixed)
    check_mesh(a)
    a.validate()
    assert np.array_equal(a.edges, m.edges) and np.array_equal(a.neighbours, m.neighbours)
    assert set(map(tuple, a.boundary_edges)) == set(map(tuple, m.boundary_edges))
    assert a.tag_names == ["boundary"] and a.n_fixed == m.n_fixed
    # Clockwise triangles are turned.
    cw = m.triangles[:, [0, 2, 1]]
    b = kmg.Mesh(m.points, cw)
    assert np.array_equal(b.triangles, m.triangles)
    # Names from a callable of the edge midpoints.
    t = kmg.Mesh(m.points, m.triangles, tags=lambda mid: np.where(np.hypot(*mid.T) > 0.99, "outer", "inner"))
    assert set(t.tag_names) <= {"outer", "inner"} and len(t.tag_names) == 2
    # 6-node arrays.
    q = m.to_quadratic()
    c = kmg.Mesh(q.points, q.triangles)
    assert c.order == 2 and np.array_equal(c.triangles, q.triangles)
    check_mesh(c)
    # Refined without a geometry: boundary midpoints stay on the straight edges.
    r = a.refine(1)
    check_mesh(r)
    assert len(r.triangles) == 4 * len(a.triangles)
    # Refusals, each naming what is wrong.
    p, tri = m.points, m.triangles
    with pytest.raises(ValueError, match="refers to node"):
        kmg.Mesh(p, np.vstack([tri, [[0, 1, len(p)]]]))
    with pytest.raises(ValueError, match="no area"):
        kmg.Mesh(p, np.vstack([tri, [[0, 0, 1]]]))
    with pytest.raises(ValueError, match="in no triangle|no corner"):
        kmg.Mesh(np.vstack([p, [[9, 9]]]), tri)
    with pytest.raises(ValueError, match=r"\(m, 3\)"):
        kmg.Mesh(p, tri.astype(float))
    with pytest.raises(ValueError, match=r"\(n, 2\)"):
        kmg.Mesh(p[:, :1], tri)
    with pytest.raises(kmg.MeshError):
        kmg.Mesh(p, np.vstack([tri, tri[:1]]))  # a triangle twice


def test_pickle_round_trip_is_exact():
    m = kmg.example("holes", h0=0.08)
    for mesh in (m, m.to_quadratic(curved=True), m.refine(1)):
        back = pickle.loads(pickle.dumps(mesh))
        for name in ("points", "triangles", "edges", "neighbours", "boundary_edges",
                     "boundary_tags", "boundary_nodes", "quality"):
            assert getattr(back, name).tobytes() == getattr(mesh, name).tobytes(), name
        assert back.tag_names == mesh.tag_names and back.n_fixed == mesh.n_fixed
        assert back.converged == mesh.converged and back.stats == mesh.stats
        assert back.iterations == mesh.iterations
        back.validate()


def test_repr_is_short():
    m = kmg.example("disc", h0=0.2)
    r = repr(m)
    assert r.startswith("<kmg.Mesh ") and len(r) < 120, r
    assert f"{len(m.points)} nodes" in r and f"{len(m.triangles)} triangles" in r


def test_plot_draws_the_triangles_and_the_groups():
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    m = kmg.example("holes", h0=0.08)
    ax = m.plot()
    colours = ax.collections[0].get_array()
    assert np.allclose(colours, m.quality)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert sorted(labels) == sorted(m.tag_names)
    import matplotlib.pyplot as plt
    plt.close("all")


def test_meshio_msh_needs_file_format_gmsh_and_vtu_drops_the_names(tmp_path):
    meshio = pytest.importorskip("meshio")
    m = kmg.example("holes", h0=0.08)
    mm = m.to_meshio()
    # By extension meshio takes .msh for ANSYS's format, which it cannot write this way.
    with pytest.raises(Exception):
        meshio.write(tmp_path / "a.msh", mm)
    meshio.write(tmp_path / "a.msh", mm, file_format="gmsh")
    back = meshio.read(tmp_path / "a.msh", file_format="gmsh")
    assert set(m.tag_names) <= set(back.field_data)
    # meshio's .vtu keeps the groups' numbers but not their names; m.write keeps both.
    meshio.write(tmp_path / "a.vtu", mm)
    back = meshio.read(tmp_path / "a.vtu")
    assert not set(m.tag_names) & set(back.field_data)
    assert "gmsh:physical" in back.cell_data
    m.write(tmp_path / "b.vtu")
    assert kmg.read(tmp_path / "b.vtu").tag_names == m.tag_names
    doc = kmg.Mesh.to_meshio.__doc__
    assert 'file_format="gmsh"' in doc and "drops" in doc


def interrupt_after(seconds, work):
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            work()
    finally:
        timer.cancel()
    return time.perf_counter() - t0


def timed(work):
    t0 = time.perf_counter()
    out = work()
    return time.perf_counter() - t0, out


@pytest.mark.skipif(not hasattr(signal, "SIGINT") or os.name == "nt", reason="POSIX signals")
def test_ctrl_c_stops_refine():
    # The built-in disc (no Python calls, which would see the signal themselves): refine(6)
    # does about 16 times the work of refine(4); interrupted at refine(4)'s time it must end
    # long before that.
    m = kmg.example("disc", h0=0.05)
    t4, _ = timed(lambda: m.refine(4))
    delay = max(0.2, t4)
    elapsed = interrupt_after(delay, lambda: m.refine(6))
    assert elapsed < delay + 4 * t4, (elapsed, t4)


@pytest.mark.skipif(not hasattr(signal, "SIGINT") or os.name == "nt", reason="POSIX signals")
def test_ctrl_c_stops_to_quadratic():
    big = kmg.example("disc", h0=0.1).refine(5)
    full, q = timed(lambda: big.to_quadratic(curved=True))
    assert q.order == 2 and len(q.triangles) == len(big.triangles)
    delay = 0.2 * full
    elapsed = interrupt_after(delay, lambda: big.to_quadratic(curved=True))
    assert elapsed < delay + 0.5 * full, (elapsed, full)


def test_the_stub_matches_the_module():
    pytest.importorskip("mypy")
    env = dict(os.environ, MYPYPATH=str(HERE.parent / "python"))
    # stubtest imports kmg as installed and checks every name and signature of the stubs.
    out = subprocess.run([sys.executable, "-m", "mypy.stubtest", "kmg",
                          "--allowlist", str(HERE / "stubtest-allowlist.txt")],
                         capture_output=True, text=True, cwd=HERE, env=env, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    # The stub names every event kind the mesher gives.
    stub = (HERE.parent / "python" / "kmg" / "_kmg.pyi").read_text()
    for kind in ("moved", "edges_split", "negative_area", "resized", "nodes_outside",
                 "quality_fix", "level_refined", "converged", "iteration_limit"):
        assert f'"{kind}"' in stub
    assert shutil.which is not None
