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
    cell_data = {"gmsh:physical": physical, "gmsh:geometrical": [p.copy() for p in physical]}
    if _has_regions(mesh):
        _add_regions(mesh, cells, cell_data, field_data, cell_sets, line_type, domain_id)
    return meshio.Mesh(
        points,
        cells,
        cell_data=cell_data,
        field_data=field_data,
        cell_sets=cell_sets,
        point_data={"gmsh:dim_tags": dim_tags},
    )


def _has_regions(mesh):
    """Whether the mesh has regions of its own (region lists, inner edges or names)."""
    return (
        len(mesh.inner_edges) > 0
        or bool(np.asarray(mesh.regions).any())
        or list(mesh.region_names) != ["domain"]
    )


def _inner_midpoints(mesh):
    """The midpoint node of each inner edge of a 6-node mesh."""
    t = mesh.triangles
    n = len(mesh.points)
    corners = [(0, 1, 3), (1, 2, 4), (2, 0, 5)]
    keys = np.concatenate(
        [np.minimum(t[:, a], t[:, b]) * n + np.maximum(t[:, a], t[:, b]) for a, b, _ in corners]
    )
    mids = np.concatenate([t[:, m] for _, _, m in corners])
    order = np.argsort(keys, kind="stable")
    keys, mids = keys[order], mids[order]
    ie = mesh.inner_edges
    want = np.minimum(ie[:, 0], ie[:, 1]) * n + np.maximum(ie[:, 0], ie[:, 1])
    return mids[np.searchsorted(keys, want)]


def _add_regions(mesh, cells, cell_data, field_data, cell_sets, line_type, domain_id):
    """Regions: the triangles' physical group is `domain_id + region` (a physical surface per
    region, named after it in field_data, "domain" no longer) and a cell set per region (no
    extra cell data: meshio's Gmsh writer would write it as $ElementData that its reader cannot
    read back); the inner edges as line blocks per tag after the
    boundary lines (physical group tag + 1, in their tag's cell set)."""
    regions = np.asarray(mesh.regions, dtype=np.int64)
    names = list(mesh.tag_names)
    empty = np.zeros(0, dtype=np.int64)
    cell_data["gmsh:physical"][0] = domain_id + regions
    cell_data["gmsh:geometrical"][0] = 1 + regions
    del field_data["domain"]
    del cell_sets["domain"]
    ie = np.asarray(mesh.inner_edges)
    tags = np.asarray(mesh.inner_tags)
    lines = np.column_stack([ie, _inner_midpoints(mesh)]) if mesh.order == 2 else ie
    for k in [k for k in range(len(names)) if (tags == k).any()]:
        sel = np.flatnonzero(tags == k)
        cells.append((line_type, lines[sel]))
        for key in ("gmsh:physical", "gmsh:geometrical"):
            cell_data[key].append(np.full(len(sel), k + 1, dtype=np.int64))
        for sets in cell_sets.values():
            sets.append(empty)
        if names[k] not in cell_sets:
            cell_sets[names[k]] = [empty] * len(cells)
        cell_sets[names[k]][-1] = np.arange(len(sel))
    for r, rname in enumerate(mesh.region_names):
        field_data[rname] = np.array([domain_id + r, 2])
        cell_sets[rname] = [np.flatnonzero(regions == r)] + [empty] * (len(cells) - 1)
