"""The geometry builder (kmg.Rectangle, Circle, Ellipse, Polygon, |, &, -, shapely), `tags=`
for callables, and every mesher parameter as a keyword."""

import numpy as np
import pytest

import kmg
from geometry import check_mesh, dcircle, dpolygon, drectangle, polygon_segments, rect_segments


def edge_lengths(m, k):
    be = m.boundary_edges[m.boundary_tags == k]
    return np.linalg.norm(m.points[be[:, 1]] - m.points[be[:, 0]], axis=1), be


def test_the_plate_has_its_inlet_on_top_only_and_its_hole():
    plate = (kmg.Rectangle((0, 0), (2, 1), name="wall", sides={2: "inlet"})
             - kmg.Circle((0.5, 0.5), 0.2, name="hole"))
    m = kmg.mesh(plate, h0=0.05)
    assert m.converged
    domain = dict(signed=lambda p: np.maximum(drectangle(p, 0, 2, 0, 1), -dcircle(p, 0.5, 0.5, 0.2)),
                  circles=[(0.5, 0.5, 0.2)], segments=rect_segments(0, 2, 0, 1))
    check_mesh(m, domain, q_min=0.5)
    m.validate()
    assert sorted(m.tag_names) == ["hole", "inlet", "wall"]
    p = m.points
    inlet = m.tag_names.index("inlet")
    lengths, be = edge_lengths(m, inlet)
    # The top side, all of it, and nothing else.
    assert np.all(p[be][:, :, 1] == 1.0)
    assert abs(lengths.sum() - 2.0) < 1e-12
    top = np.all(p[m.boundary_edges][:, :, 1] == 1.0, axis=1)
    assert np.array_equal(top, m.boundary_tags == inlet)
    hole = m.tag_names.index("hole")
    lengths, be = edge_lengths(m, hole)
    r = np.hypot(p[be][:, :, 0] - 0.5, p[be][:, :, 1] - 0.5)
    assert np.abs(r - 0.2).max() < 1e-9
    assert abs(lengths.sum() - 2 * np.pi * 0.2) < 0.01 * 2 * np.pi * 0.2
    wall = m.tag_names.index("wall")
    lengths, _ = edge_lengths(m, wall)
    assert abs(lengths.sum() - 4.0) < 1e-12  # bottom 2 + the two sides of 1
    # The rectangle's corners are fixed points.
    corners = {(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.0, 1.0)}
    assert corners <= set(map(tuple, p[: m.n_fixed]))
    # The shape's scene as RON text gives the same mesh.
    again = kmg.mesh(kmg.Scene(plate.to_ron(0.05)))
    assert again.points.tobytes() == m.points.tobytes()


def test_union_intersection_and_polygon():
    a, b = kmg.Circle((0, 0), 1, name="a"), kmg.Circle((1, 0), 1, name="b")
    u = kmg.mesh(a | b, h0=0.1)
    check_mesh(u, dict(signed=lambda p: np.minimum(dcircle(p, 0, 0, 1), dcircle(p, 1, 0, 1)),
                       circles=[(0, 0, 1), (1, 0, 1)], segments=[]), q_min=0.5)
    # Two discs of radius 1 at distance 1: the union's area is 2π − the lens (2π/3 − √3/2).
    lens = 2 * np.pi / 3 - np.sqrt(3) / 2
    assert abs(np.abs(u.areas()).sum() - (2 * np.pi - lens)) < 0.01 * 2 * np.pi
    assert sorted(u.tag_names) == ["a", "b"]
    i = kmg.mesh(a & b, h0=0.05)
    check_mesh(i, q_min=0.5)
    i.validate()
    assert abs(np.abs(i.areas()).sum() - lens) < 0.01 * lens
    tri = np.array([(0, 0), (3, 0), (0, 2)], float)
    t = kmg.mesh(kmg.Polygon(tri, name="tri"), h0=0.1)
    check_mesh(t, dict(signed=lambda p: dpolygon(p, tri), circles=[],
                       segments=polygon_segments(tri)), q_min=0.5)
    assert t.tag_names == ["tri"] and abs(np.abs(t.areas()).sum() - 3.0) < 1e-12
    # Sides of a polygon by index: side 0 runs from vertex 0 to vertex 1.
    s = kmg.mesh(kmg.Polygon(tri, name="tri", sides={0: "base"}), h0=0.1)
    base = s.tag_names.index("base")
    assert np.all(s.points[s.boundary_edges[s.boundary_tags == base]][:, :, 1] == 0)
    with pytest.raises(ValueError, match="sides"):
        kmg.Rectangle((0, 0), (1, 1), sides={4: "x"})
    with pytest.raises(ValueError, match="min must be below"):
        kmg.Rectangle((1, 1), (0, 0))
    with pytest.raises(kmg.SceneError, match="h0"):
        kmg.mesh(a)
    with pytest.raises(TypeError, match="cannot combine"):
        a | 3


def test_shapely_polygons_mesh_as_the_builder_does():
    shapely = pytest.importorskip("shapely")
    from shapely.geometry import Point
    from shapely.geometry import Polygon as SPolygon
    square = SPolygon([(0, 0), (2, 0), (2, 2), (0, 2)], holes=[[(0.5, 0.5), (1.5, 0.5), (1.5, 1.5), (0.5, 1.5)]])
    m = kmg.mesh(square, h0=0.1)
    mine = kmg.mesh(kmg.Polygon([(0, 0), (2, 0), (2, 2), (0, 2)])
                    - kmg.Polygon([(0.5, 0.5), (1.5, 0.5), (1.5, 1.5), (0.5, 1.5)]), h0=0.1)
    assert m.points.tobytes() == mine.points.tobytes()
    check_mesh(m, q_min=0.5)
    m.validate()
    assert abs(np.abs(m.areas()).sum() - 3.0) < 1e-12
    assert m.tag_names == ["P1", "P2"]
    # Combined with a kmg shape, and a MultiPolygon.
    both = kmg.mesh(kmg.Circle((5, 0), 0.5) | square, h0=0.1)
    assert abs(np.abs(both.areas()).sum() - 3.0 - np.pi * 0.25) < 0.01
    multi = shapely.MultiPolygon([Point(0, 0).buffer(1, 64), Point(3, 0).buffer(1, 64)])
    mm = kmg.mesh(multi, h0=0.1)
    check_mesh(mm, q_min=0.5)
    # The 256-gons' sides are shorter than h0: the mesh's boundary is inscribed in them.
    assert abs(np.abs(mm.areas()).sum() - multi.area) < 0.005 * multi.area
    assert mm.tag_names == ["P1", "P2"]


def test_tags_name_the_boundary_of_callables():
    def names(mid):
        return np.where(mid[:, 1] > 0, "upper", "lower")

    m = kmg.distmesh(lambda p: dcircle(p, 0, 0, 1), None, 0.1, [-1, -1, 1, 1],
                     [(-1, 0), (1, 0)], tags=names)
    check_mesh(m, q_min=0.5)
    assert m.tag_names == ["lower", "upper"] or m.tag_names == ["upper", "lower"]
    mid = 0.5 * (m.points[m.boundary_edges[:, 0]] + m.points[m.boundary_edges[:, 1]])
    got = np.array(m.tag_names)[m.boundary_tags]
    assert np.array_equal(got, np.where(mid[:, 1] > 0, "upper", "lower"))
    # The tags survive refinement and the writers.
    r = m.refine(1)
    rmid = 0.5 * (r.points[r.boundary_edges[:, 0]] + r.points[r.boundary_edges[:, 1]])
    assert np.array_equal(np.array(r.tag_names)[r.boundary_tags], np.where(rmid[:, 1] > 0, "upper", "lower"))
    with pytest.raises(ValueError, match="names for"):
        kmg.distmesh(lambda p: dcircle(p, 0, 0, 1), None, 0.2, [-1, -1, 1, 1], tags=lambda mid: ["x"])


def params_ron(extra):
    return ('(geometry: Circle(center: (0, 0), radius: 1), h0: 0.1, '
            'bbox: (min: (-1, -1), max: (1, 1)), fixed: [(-1, 0), (1, 0), (0, -1), (0, 1), (0, 0)], '
            f'params: ({extra}))')


def test_every_mesher_parameter_is_a_keyword():
    # The same parameters through the scene file (the core's own RON reader) and as keywords.
    ron = params_ron(
        "fscale: 1.25, dt: 0.12, epsp: 0.004, epsr: 0.45, iter_max: 4000, freeze_after: 6, "
        "q_min: 0.55, split_threshold: 1.6, force: PerssonStrang, quality_fix: Original, seed: 7, "
        "ma_threshold: 0.98, size_eval: KdTree, rebuild_every: 8, flip_fraction: 0.9, "
        "coarse_levels: 1, parallel: true, relative_stop: false, schedule: Paper, polish_sweeps: 3, "
        "multilevel_epsp: 0.03, multilevel_max_iterations: 10")
    by_file = kmg.mesh(ron)
    by_keywords = kmg.mesh(params_ron(""), fscale=1.25, dt=0.12, epsp=0.004, epsr=0.45,
                           iter_max=4000, freeze_after=6, q_min=0.55, split_threshold=1.6,
                           force="persson_strang", quality_fix="original", seed=7,
                           ma_threshold=0.98, size_eval="kdtree", rebuild_every=8,
                           flip_fraction=0.9, coarse_levels=1, parallel=True,
                           relative_stop=False, schedule="paper", polish_sweeps=3,
                           multilevel_epsp=0.03, multilevel_max_iterations=10)
    assert by_keywords.points.tobytes() == by_file.points.tobytes()
    assert np.array_equal(by_keywords.triangles, by_file.triangles)
    check_mesh(by_keywords, q_min=0.55)
    # And they change the mesh: the paper's schedule is not the default one.
    default = kmg.mesh(params_ron(""))
    paper = kmg.mesh(params_ron(""), schedule="paper", polish_sweeps=0)
    assert paper.points.shape != default.points.shape or not np.array_equal(paper.points, default.points)
    assert paper.level_iterations == [paper.iterations]
    # distmesh and the Mesher take them too.
    fixed = [(-1, 0), (1, 0), (0, -1), (0, 1), (0, 0)]
    d = kmg.distmesh("sqrt(x^2 + y^2) - 1", None, 0.1, [-1, -1, 1, 1], fixed,
                     schedule="paper", polish_sweeps=0)
    typed = params_ron("schedule: Paper, polish_sweeps: 0").replace(
        "Circle(center: (0, 0), radius: 1)", 'Expr("sqrt(x^2 + y^2) - 1")')
    assert d.points.tobytes() == kmg.mesh(typed).points.tobytes()
    s = kmg.Mesher(params_ron(""), schedule="paper", polish_sweeps=0)
    assert s.run().points.tobytes() == paper.points.tobytes()
    assert kmg.Scene(params_ron("")).replace(schedule="paper", polish_sweeps=0).to_ron().count("Paper") == 1


def test_levels_stage_and_iterations_of_a_multilevel_run():
    s = kmg.Mesher(kmg.Scene.example("disc"), h0=0.02)
    level, levels = s.level
    assert level == 1 and levels >= 2
    s.step()
    assert s.stage.startswith(f"coarse level 1 of {levels}")
    seen = {s.level[0]}
    stages = set()
    while not s.finished:
        s.step()
        seen.add(s.level[0])
        stages.add(s.stage.split(":")[0])
    assert seen == set(range(1, levels + 1))
    assert any(st.startswith("quality polish") for st in stages), stages
    m = s.run()
    assert len(m.level_iterations) == levels
    assert m.iterations == sum(m.level_iterations) == s.iteration
    refined = [e for e in s.events if e["kind"] == "level_refined"]
    assert len(refined) == levels - 1
