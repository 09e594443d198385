"""`kmg.Mesh.to_meshio()`: a meshio.Mesh with cell sets and Gmsh physical groups per tag."""

import numpy as np


def _boundary_midpoints(mesh):
    """The midpoint node of each boundary edge of a 6-node mesh."""
    t = mesh.triangles
    n = len(mesh.points)
    corners = [(0, 1, 3), (1, 2, 4), (2, 0, 5)]
    keys = np.concatenate(
        [np.minimum(t[:, a], t[:, b]) * n + np.maximum(t[:, a], t[:, b]) for a, b, _ in corners]
    )
    mids = np.concatenate([t[:, m] for _, _, m in corners])
    order = np.argsort(keys, kind="stable")
    keys, mids = keys[order], mids[order]
    be = mesh.boundary_edges
    want = np.minimum(be[:, 0], be[:, 1]) * n + np.maximum(be[:, 0], be[:, 1])
    return mids[np.searchsorted(keys, want)]


def to_meshio(mesh):
    """The kmg.Mesh `mesh` as a meshio.Mesh (see kmg.Mesh.to_meshio)."""
    try:
        import meshio  # type: ignore[import-untyped]
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("kmg.Mesh.to_meshio() needs meshio: pip install meshio") from e
    points = np.zeros((len(mesh.points), 3))
    points[:, :2] = mesh.points
    tags = np.asarray(mesh.boundary_tags)
    names = list(mesh.tag_names)
    be = np.asarray(mesh.boundary_edges)
    if mesh.order == 2:
        tri_type, line_type = "triangle6", "line3"
        lines = np.column_stack([be, _boundary_midpoints(mesh)])
    else:
        tri_type, line_type = "triangle", "line"
        lines = be
    tris = np.asarray(mesh.triangles)
    domain_id = len(names) + 1
    # One cell block per boundary tag that has edges (meshio's Gmsh writers give each block
    # one entity and one physical group), in tag order.
    present = [k for k in range(len(names)) if (tags == k).any()]
    blocks = [np.flatnonzero(tags == k) for k in present]
    cells = [(tri_type, tris)] + [(line_type, lines[b]) for b in blocks]
    physical = [np.full(len(tris), domain_id, dtype=np.int64)]
    physical += [np.full(len(b), k + 1, dtype=np.int64) for k, b in zip(present, blocks)]
    field_data = {name: np.array([k + 1, 1]) for k, name in enumerate(names)}
    field_data["domain"] = np.array([domain_id, 2])
    empty = np.zeros(0, dtype=np.int64)
    cell_sets = {}
    for j, k in enumerate(present):
        cell_sets[names[k]] = [empty] + [
            np.arange(len(b)) if i == j else empty for i, b in enumerate(blocks)
        ]
    cell_sets["domain"] = [np.arange(len(tris))] + [empty for _ in blocks]
    # Gmsh 4.1 wants each node's entity: the domain's, or for a boundary node the tag of a
    # boundary edge through it.
    dim_tags = np.column_stack([np.full(len(points), 2), np.full(len(points), domain_id)])
    dim_tags[lines.ravel(), 0] = 1
    dim_tags[lines.ravel(), 1] = np.repeat(tags + 1, lines.shape[1])
    return meshio.Mesh(
        points,
        cells,
        cell_data={"gmsh:physical": physical, "gmsh:geometrical": [p.copy() for p in physical]},
        field_data=field_data,
        cell_sets=cell_sets,
        point_data={"gmsh:dim_tags": dim_tags},
    )
