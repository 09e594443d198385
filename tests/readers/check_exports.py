#!/usr/bin/env python3
"""Checks KMG's mesh files with real readers.

Usage: check_exports.py DIR [--kmg PATH_TO_KMG]

DIR holds what `cargo run -p kmg-core --example export_samples -- DIR` writes: the holes mesh,
3-node and 6-node, in every format, and manifest.json saying what each mesh holds. Checked:

- meshio reads every .msh (MSH 4.1 and 2.2, ASCII and binary, file_format="gmsh"), .vtu and
  .vtk and finds the node, triangle and boundary-line counts, the physical groups named after
  the boundary tags plus "domain", the edges per tag, and the quality cell data;
- the gmsh Python package opens each .msh file and lists the same physical groups, with the
  same numbers of elements and nodes, and opens the legacy .vtk with the same elements;
- the triangle package (Shewchuk's Triangle) loads the .node/.ele/.edge/.neigh/.poly files,
  and Triangle itself meshes the .poly boundary: its holes stay empty;
- GNU Octave, when installed, runs each .m file and finds the sizes of p, t, be, bn, bt,
  tag_names and the PDE Toolbox arrays, 1-based indices and positive areas;
- with --kmg, the other way round: Gmsh re-writes the .msh as MSH 4.1 and 2.2, ASCII and
  binary, and meshio as MSH 2.2, .vtu and .vtk (5.1 layout); `kmg check FILE --example holes`
  reads each, finds every invariant holding and the same node and triangle counts.

The region sample (regions-p1, regions-p2: the unit square as a grid, the sub-square
[1/4, 3/4]^2 the region "inclusion", the rest "matrix", the interface "interface" and an
embedded curve "crack" as inner edges) is checked against the exact areas 1/4 and 3/4:

- meshio reads each .msh with physical surfaces named after the regions (MSH 4.1: as cell sets
  by name too) and physical curves "interface" and "crack" with their line counts; each
  region's triangles have the exact area;
- the gmsh package finds the physical surfaces by name, their elements' area exact, and the
  interface's and crack's lines;
- meshio reads the `region` cell data of .vtu and .vtk, the areas per region exact (meshio
  makes no cell sets from VTK files: it has cell data only);
- the triangle package reads the .ele attribute column (areas per attribute exact), and
  Triangle itself meshes the .poly with -A: its regional attributes give the sub-square
  exactly the inclusion's attribute;
- Octave, when installed, finds pde_t(4,:) and pde_e(6:7,:) with the inclusion's area.

Exits with status 1 and a list of failures if anything differs.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what)
    return cond


def expected_groups(m):
    """Physical groups as (dim, tag, name): boundary tags 1..K, the domain K+1."""
    k = len(m["tag_names"])
    groups = [(1, i + 1, name) for i, name in enumerate(m["tag_names"])]
    groups.append((2, k + 1, "domain"))
    return groups


def cell_kinds(m):
    return ("triangle6", "line3") if m["order"] == 2 else ("triangle", "line")


def check_meshio_msh(path, m):
    import meshio

    mesh = meshio.read(path, file_format="gmsh")
    tri, line = cell_kinds(m)
    name = os.path.basename(path)
    check(len(mesh.points) == m["nodes"], f"{name}: meshio finds {len(mesh.points)} nodes, expected {m['nodes']}")
    cells = {}
    phys = {}
    for block, tags in zip(mesh.cells, mesh.cell_data["gmsh:physical"]):
        cells[block.type] = cells.get(block.type, 0) + len(block.data)
        phys.setdefault(block.type, []).extend(tags.tolist())
    check(cells.get(tri, 0) == m["triangles"], f"{name}: {cells.get(tri, 0)} {tri}, expected {m['triangles']}")
    check(cells.get(line, 0) == m["boundary_edges"], f"{name}: {cells.get(line, 0)} {line}, expected {m['boundary_edges']}")
    check(set(cells) == {tri, line}, f"{name}: unexpected cell types {sorted(cells)}")
    groups = {n: (int(v[0]), int(v[1])) for n, v in mesh.field_data.items()}
    want = {n: (t, d) for d, t, n in expected_groups(m)}
    check(groups == want, f"{name}: meshio physical groups {groups}, expected {want}")
    per_tag = [phys.get(line, []).count(i + 1) for i in range(len(m["tag_names"]))]
    check(per_tag == m["edges_per_tag"], f"{name}: lines per tag {per_tag}, expected {m['edges_per_tag']}")
    k = len(m["tag_names"])
    check(set(phys.get(tri, [])) == {k + 1}, f"{name}: triangles not all in the domain group {k + 1}")


def check_gmsh_msh(path, m):
    import gmsh

    name = os.path.basename(path)
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(path)
        got = []
        for dim, tag in gmsh.model.getPhysicalGroups():
            got.append((dim, tag, gmsh.model.getPhysicalName(dim, tag)))
        want = [g for g in expected_groups(m) if g[0] == 2 or m["edges_per_tag"][g[1] - 1] > 0]
        check(sorted(got) == sorted(want), f"{name}: gmsh physical groups {got}, expected {want}")
        tri_type = 9 if m["order"] == 2 else 2
        line_type = 8 if m["order"] == 2 else 1
        types, tags, _ = gmsh.model.mesh.getElements(dim=2)
        counts = {int(t): len(x) for t, x in zip(types, tags)}
        check(counts == {tri_type: m["triangles"]}, f"{name}: gmsh 2-d elements {counts}")
        types, tags, _ = gmsh.model.mesh.getElements(dim=1)
        counts = {int(t): len(x) for t, x in zip(types, tags)}
        check(counts == {line_type: m["boundary_edges"]}, f"{name}: gmsh 1-d elements {counts}")
        node_tags, _, _ = gmsh.model.mesh.getNodes()
        check(len(node_tags) == m["nodes"], f"{name}: gmsh finds {len(node_tags)} nodes")
        # Boundary lines of each named group.
        for dim, tag, gname in want:
            if dim != 1:
                continue
            n = 0
            for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
                _, et, _ = gmsh.model.mesh.getElements(dim, ent)
                n += sum(len(x) for x in et)
            check(n == m["edges_per_tag"][tag - 1], f"{name}: gmsh group {gname} has {n} lines")
    finally:
        gmsh.finalize()


def check_gmsh_vtk(path, m):
    """Gmsh reads the legacy .vtk (4.2 layout): the same elements and nodes."""
    import gmsh

    name = os.path.basename(path)
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(path)
        tri_type = 9 if m["order"] == 2 else 2
        line_type = 8 if m["order"] == 2 else 1
        counts = {}
        for dim in (1, 2):
            types, tags, _ = gmsh.model.mesh.getElements(dim=dim)
            counts.update({int(t): len(x) for t, x in zip(types, tags)})
        want = {tri_type: m["triangles"], line_type: m["boundary_edges"]}
        check(counts == want, f"{name}: gmsh elements {counts}, expected {want}")
        node_tags, _, _ = gmsh.model.mesh.getNodes()
        check(len(node_tags) == m["nodes"], f"{name}: gmsh finds {len(node_tags)} nodes")
    finally:
        gmsh.finalize()


def check_meshio_vtk(path, m, fmt):
    import meshio

    name = os.path.basename(path)
    mesh = meshio.read(path, file_format=fmt)
    tri, line = cell_kinds(m)
    check(len(mesh.points) == m["nodes"], f"{name}: meshio finds {len(mesh.points)} nodes")
    cells = {}
    for block in mesh.cells:
        cells[block.type] = cells.get(block.type, 0) + len(block.data)
    check(cells == {tri: m["triangles"], line: m["boundary_edges"]}, f"{name}: cells {cells}")
    check("quality" in mesh.cell_data and "boundary_tag" in mesh.cell_data, f"{name}: cell data {list(mesh.cell_data)}")
    q_tri = np.concatenate([q for b, q in zip(mesh.cells, mesh.cell_data["quality"]) if b.type == tri])
    check(abs(q_tri.min() - m["q_min"]) < 1e-12 and q_tri.max() <= 1 + 1e-12, f"{name}: quality range {q_tri.min()}..{q_tri.max()}")
    tags = np.concatenate([t for b, t in zip(mesh.cells, mesh.cell_data["boundary_tag"]) if b.type == line])
    per_tag = [int((tags == i + 1).sum()) for i in range(len(m["tag_names"]))]
    check(per_tag == m["edges_per_tag"], f"{name}: lines per tag {per_tag}")
    if fmt in ("vtu", "vtk"):
        # The legacy file encodes the array names as VTK does (%20 for a space).
        from urllib.parse import unquote

        decode = unquote if fmt == "vtk" else (lambda n: n)
        names = {decode(n): int(np.asarray(v).ravel()[0]) for n, v in mesh.field_data.items()}
        want = {n: i + 1 for i, n in enumerate(m["tag_names"])}
        check(names == want, f"{name}: field data {names}, expected {want}")


def check_triangle(base, m):
    import triangle

    name = os.path.basename(base)
    parts = {}
    for ext in ("node", "ele", "edge", "neigh", "poly"):
        with open(f"{base}.{ext}") as f:
            parts[ext] = f.read()
    edge = parts.pop("edge")
    data = triangle.loads(**parts)
    # triangle.loads cannot read an .edge file without Voronoi rays; count its rows here.
    rows = [r.split() for r in edge.splitlines() if r.strip() and not r.lstrip().startswith("#")]
    edge_markers = [int(r[3]) for r in rows[1:]]
    check(int(rows[0][0]) == len(rows) - 1, f"{name}.edge: header says {rows[0][0]} edges, has {len(rows) - 1}")
    per_tag = [edge_markers.count(i + 1) for i in range(len(m["tag_names"]))]
    check(per_tag == m["edges_per_tag"], f"{name}.edge: edges per marker {per_tag}")
    v, t = data["vertices"], data["triangles"]
    check(len(v) == m["nodes"], f"{name}: triangle loads {len(v)} vertices")
    check(t.shape == (m["triangles"], 3 * m["order"]), f"{name}: triangles shape {t.shape}")
    check(len(data["segments"]) == m["boundary_edges"], f"{name}: {len(data['segments'])} segments")
    markers = data["segment_markers"].ravel()
    per_tag = [int((markers == i + 1).sum()) for i in range(len(m["tag_names"]))]
    check(per_tag == m["edges_per_tag"], f"{name}: segments per marker {per_tag}")
    a = v[t[:, 0]]
    b = v[t[:, 1]]
    c = v[t[:, 2]]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    check((area > 0).all(), f"{name}: triangles not all counter-clockwise")
    if m["order"] == 2:
        # Triangle's order: the midpoints opposite corners 1, 2, 3.
        err = max(
            np.abs(v[t[:, 3]] - (b + c) / 2).max(),
            np.abs(v[t[:, 4]] - (c + a) / 2).max(),
            np.abs(v[t[:, 5]] - (a + b) / 2).max(),
        )
        check(err < 1e-12, f"{name}: 6-node midpoints off Triangle's order by {err}")
    # Neighbour j lies across the side opposite corner j.
    nb = data["triangle_neighbors"]
    bad = 0
    for i in range(len(t)):
        for j in range(3):
            n = nb[i, j]
            if n >= 0:
                shared = set(t[i, :3]) & set(t[n, :3])
                if shared != set(t[i, :3]) - {t[i, j]}:
                    bad += 1
    check(bad == 0 and (nb < 0).sum() == m["boundary_edges"], f"{name}: {bad} neighbours on the wrong side")
    # Triangle itself meshes the boundary of the .poly: the hole points keep the holes empty.
    pslg = {
        "vertices": v,
        "segments": data["segments"],
        "segment_markers": data["segment_markers"],
        "holes": data["holes"],
    }
    check(len(data["holes"]) == 4, f"{name}: {len(data['holes'])} hole points, expected 4")
    out = triangle.triangulate(pslg, "pQ")
    cen = out["vertices"][out["triangles"]].mean(axis=1)
    in_holes = 0
    for cx, cy in ((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)):
        in_holes += int((np.hypot(cen[:, 0] - cx, cen[:, 1] - cy) < 0.2).sum())
    check(in_holes == 0 and len(out["triangles"]) > 0, f"{name}: Triangle put {in_holes} triangles in the holes")
    # Triangle's own 6-node output follows the order we convert to.
    o2 = triangle.triangulate({"vertices": [[0, 0], [1, 0], [0, 1]]}, "o2Q")
    w, tt = o2["vertices"], o2["triangles"][0]
    check(
        np.allclose(w[tt[3]], (w[tt[1]] + w[tt[2]]) / 2) and np.allclose(w[tt[5]], (w[tt[0]] + w[tt[1]]) / 2),
        "Triangle's -o2 order is not 'midpoints opposite corners 1, 2, 3'",
    )


def check_octave(path, m):
    octave = shutil.which("octave-cli") or shutil.which("octave")
    if not octave:
        print("octave not installed: .m files checked by the Rust tests only")
        return
    name = os.path.basename(path)
    script = f"""
run('{os.path.abspath(path)}');
a = (p(t(:,2),1)-p(t(:,1),1)).*(p(t(:,3),2)-p(t(:,1),2)) - (p(t(:,2),2)-p(t(:,1),2)).*(p(t(:,3),1)-p(t(:,1),1));
printf('%d ', size(p), size(t), size(be), size(bn), size(bt), numel(tag_names), nfix, size(pde_p), size(pde_e), size(pde_t), min(t(:)), max(t(:)), all(a > 0), max(bt), numel(q));
printf('\\n%s\\n', strjoin(tag_names, ','));
"""
    with tempfile.NamedTemporaryFile("w", suffix=".m", delete=False) as f:
        f.write(script)
        runner = f.name
    try:
        res = subprocess.run([octave, "--no-gui", "--quiet", "--norc", runner], capture_output=True, text=True, timeout=300)
    finally:
        os.unlink(runner)
    if not check(res.returncode == 0, f"{name}: octave failed: {res.stderr.strip()}"):
        return
    lines = res.stdout.strip().splitlines()
    got = [int(x) for x in lines[0].split()]
    n, nt, nb, k = m["nodes"], m["triangles"], m["boundary_edges"], len(m["tag_names"])
    width = 3 * m["order"]
    want = [n, 2, nt, width, nb, 2 + (m["order"] == 2), m["boundary_nodes"], 1, nb, 1, k, m["n_fixed"],
            2, n, 7, nb, 4, nt, 1, n, 1, k, nt]
    check(got == want, f"{name}: octave sizes {got}, expected {want}")
    check(lines[1].split(",") == m["tag_names"], f"{name}: octave tag_names {lines[1]}")


EXACT_AREA = {"matrix": 0.75, "inclusion": 0.25}


def areas(points, tris):
    a, b, c = points[tris[:, 0], :2], points[tris[:, 1], :2], points[tris[:, 2], :2]
    return 0.5 * np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def check_areas(name, got, what):
    ok = set(got) == set(EXACT_AREA) and all(abs(got[k] - EXACT_AREA[k]) < 1e-12 for k in EXACT_AREA)
    check(ok, f"{name}: {what} areas {got}, expected {EXACT_AREA}")


def check_regions_meshio_msh(path, m, r):
    import meshio

    name = os.path.basename(path)
    mesh = meshio.read(path, file_format="gmsh")
    tri, line = cell_kinds(m)
    groups = {n: (int(v[0]), int(v[1])) for n, v in mesh.field_data.items()}
    for rn in r["region_names"]:
        check(rn in groups and groups[rn][1] == 2, f"{name}: meshio finds no physical surface {rn!r} in {groups}")
    for cn in ("interface", "crack"):
        check(cn in groups and groups[cn][1] == 1, f"{name}: meshio finds no physical curve {cn!r} in {groups}")
    got = {}
    lines = {}
    for block, phys in zip(mesh.cells, mesh.cell_data["gmsh:physical"]):
        for rn in r["region_names"]:
            if block.type == tri:
                sel = block.data[phys == groups[rn][0]]
                got[rn] = got.get(rn, 0.0) + float(areas(mesh.points, sel).sum())
        if block.type == line:
            for cn in ("interface", "crack"):
                lines[cn] = lines.get(cn, 0) + int((phys == groups[cn][0]).sum())
    check_areas(name, got, "gmsh:physical")
    k = m["tag_names"]
    want = {cn: r["inner_edges_per_tag"][k.index(cn)] for cn in ("interface", "crack")}
    check(lines == want, f"{name}: meshio lines per physical curve {lines}, expected {want}")
    if "v22" not in name:
        # MSH 4.1: meshio turns the physical groups into cell sets by name.
        got = {}
        for rn in r["region_names"]:
            sets = mesh.cell_sets.get(rn)
            if not check(sets is not None, f"{name}: no cell set {rn!r} in {list(mesh.cell_sets)}"):
                continue
            total = 0.0
            for block, idx in zip(mesh.cells, sets):
                if idx is not None and len(idx) and block.type == tri:
                    total += float(areas(mesh.points, block.data[idx]).sum())
            got[rn] = total
        check_areas(name, got, "cell set")


def check_regions_gmsh_msh(path, m, r):
    import gmsh

    name = os.path.basename(path)
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(path)
        by_name = {gmsh.model.getPhysicalName(d, t): (d, t) for d, t in gmsh.model.getPhysicalGroups()}
        tags, coords, _ = gmsh.model.mesh.getNodes()
        xyz = np.zeros((int(tags.max()) + 1, 3))
        xyz[tags.astype(int)] = coords.reshape(-1, 3)
        got = {}
        for rn in r["region_names"]:
            if not check(by_name.get(rn, (0,))[0] == 2, f"{name}: gmsh has no physical surface {rn!r}: {by_name}"):
                continue
            total = 0.0
            for ent in gmsh.model.getEntitiesForPhysicalGroup(2, by_name[rn][1]):
                types, _, nodes = gmsh.model.mesh.getElements(2, ent)
                for ty, nd in zip(types, nodes):
                    per = 6 if ty == 9 else 3
                    total += float(areas(xyz, nd.astype(int).reshape(-1, per)).sum())
            got[rn] = total
        check_areas(name, got, "gmsh physical surface")
        k = m["tag_names"]
        for cn in ("interface", "crack"):
            if not check(by_name.get(cn, (0,))[0] == 1, f"{name}: gmsh has no physical curve {cn!r}"):
                continue
            n = 0
            for ent in gmsh.model.getEntitiesForPhysicalGroup(1, by_name[cn][1]):
                _, et, _ = gmsh.model.mesh.getElements(1, ent)
                n += sum(len(x) for x in et)
            want = r["inner_edges_per_tag"][k.index(cn)]
            check(n == want, f"{name}: gmsh curve {cn} has {n} lines, expected {want}")
    finally:
        gmsh.finalize()


def check_regions_meshio_vtk(path, m, r, fmt):
    import meshio

    name = os.path.basename(path)
    mesh = meshio.read(path, file_format=fmt)
    tri, _ = cell_kinds(m)
    if not check("region" in mesh.cell_data, f"{name}: no region cell data in {list(mesh.cell_data)}"):
        return
    got = {}
    for block, reg in zip(mesh.cells, mesh.cell_data["region"]):
        if block.type != tri:
            continue
        for i, rn in enumerate(r["region_names"]):
            got[rn] = got.get(rn, 0.0) + float(areas(mesh.points, block.data[np.asarray(reg).ravel() == i]).sum())
    check_areas(name, got, "region cell data")


def poly_regions(text):
    """The regional attribute list of a .poly file without its own nodes, as the triangle
    package's `regions` (x, y, attribute, area)."""
    tok = [w for line in text.splitlines() for w in line.split("#")[0].split()]
    i = 4  # the node header: 0 2 0 1
    ns, marks = int(tok[i]), int(tok[i + 1])
    i += 2 + ns * (3 + marks)
    nh = int(tok[i])
    i += 1 + 3 * nh
    if i >= len(tok):
        return np.zeros((0, 4))
    nr = int(tok[i])
    rows = np.array(tok[i + 1 : i + 1 + 5 * nr], dtype=float).reshape(nr, 5)
    return rows[:, 1:5]


def check_regions_triangle(base, m, r):
    import triangle

    name = os.path.basename(base)
    parts = {}
    for ext in ("node", "ele", "poly"):
        with open(f"{base}.{ext}") as f:
            parts[ext] = f.read()
    data = triangle.loads(**parts)
    v, t = data["vertices"], data["triangles"]
    attr = data["triangle_attributes"].ravel()
    got = {rn: float(areas(v, t[attr == i + 1]).sum()) for i, rn in enumerate(r["region_names"])}
    check_areas(name, got, ".ele attribute")
    # Triangle meshes the .poly (boundary, interface and crack segments) with -A: the regional
    # points spread each region's attribute up to the segments around it.
    # (The triangle package's .poly reader takes four numbers per regional point, Triangle's
    # format has five: number, x, y, attribute, area; the list is read here.)
    regions = poly_regions(parts["poly"])
    pslg = {"vertices": v, "segments": data["segments"], "regions": regions}
    check(len(regions) == 2, f"{name}: {len(regions)} regional points, expected 2")
    out = triangle.triangulate(pslg, "pAQ")
    attr = out["triangle_attributes"].ravel()
    got = {rn: float(areas(out["vertices"], out["triangles"][attr == i + 1]).sum()) for i, rn in enumerate(r["region_names"])}
    check_areas(name, got, "Triangle -A of the .poly")


def check_regions_octave(path, m, r):
    octave = shutil.which("octave-cli") or shutil.which("octave")
    if not octave:
        print("octave not installed: the .m subdomains checked by the Rust tests only")
        return
    name = os.path.basename(path)
    script = f"""
run('{os.path.abspath(path)}');
a = abs((p(t(:,2),1)-p(t(:,1),1)).*(p(t(:,3),2)-p(t(:,1),2)) - (p(t(:,2),2)-p(t(:,1),2)).*(p(t(:,3),1)-p(t(:,1),1))) / 2;
printf('%.15g %.15g %d %d\\n', sum(a(pde_t(4,:) == 1)), sum(a(pde_t(4,:) == 2)), sum(pde_e(6,:) == 2 & pde_e(7,:) == 1), size(pde_e, 2));
"""
    with tempfile.NamedTemporaryFile("w", suffix=".m", delete=False) as f:
        f.write(script)
        runner = f.name
    try:
        res = subprocess.run([octave, "--no-gui", "--quiet", "--norc", runner], capture_output=True, text=True, timeout=300)
    finally:
        os.unlink(runner)
    if not check(res.returncode == 0, f"{name}: octave failed: {res.stderr.strip()}"):
        return
    got = res.stdout.split()
    check_areas(name, {"matrix": float(got[0]), "inclusion": float(got[1])}, "pde_t(4,:)")
    k = m["tag_names"]
    want = r["inner_edges_per_tag"][k.index("interface")]
    check(int(got[2]) == want, f"{name}: {got[2]} pde_e columns with subdomains 2 | 1, expected {want}")
    check(int(got[3]) == m["boundary_edges"] + r["inner_edges"], f"{name}: pde_e has {got[3]} columns")


def check_region_sample(files, m):
    r = m["regions"]
    for fmt in ("msh41", "msh22", "msh41-binary", "msh22-binary"):
        check_regions_meshio_msh(files[fmt][0], m, r)
        check_regions_gmsh_msh(files[fmt][0], m, r)
    check_regions_meshio_vtk(files["vtu"][0], m, r, "vtu")
    check_regions_meshio_vtk(files["vtk"][0], m, r, "vtk")
    check_regions_triangle(os.path.splitext(files["triangle"][0])[0], m, r)
    check_regions_octave(files["matlab"][0], m, r)


def check_kmg_reads_others(kmg, d, m, files):
    """Files written by Gmsh and meshio from ours: `kmg check` reads them and finds them valid."""
    import gmsh
    import meshio
    import re

    label = m["label"]
    made = []
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        for version, binary in ((4.1, 0), (4.1, 1), (2.2, 0), (2.2, 1)):
            gmsh.clear()
            gmsh.open(files["msh41"][0])
            gmsh.option.setNumber("Mesh.MshFileVersion", version)
            gmsh.option.setNumber("Mesh.Binary", binary)
            out = os.path.join(d, f"{label}-by-gmsh-{version}{'-binary' if binary else ''}.msh")
            gmsh.write(out)
            made.append(out)
    finally:
        gmsh.finalize()
    mesh = meshio.read(files["msh41"][0], file_format="gmsh")
    out = os.path.join(d, f"{label}-by-meshio-22.msh")
    meshio.write(out, mesh, file_format="gmsh22", binary=False)
    made.append(out)
    mesh = meshio.read(files["vtu"][0], file_format="vtu")
    out = os.path.join(d, f"{label}-by-meshio.vtu")
    meshio.write(out, mesh, file_format="vtu", binary=False)
    made.append(out)
    out = os.path.join(d, f"{label}-by-meshio-51.vtk")
    meshio.write(out, mesh, file_format="vtk", binary=False)
    made.append(out)
    for path in made:
        name = os.path.basename(path)
        res = subprocess.run([kmg, "check", path, "--example", "holes"], capture_output=True, text=True, timeout=120)
        if not check(res.returncode == 0, f"{name}: kmg check failed ({res.returncode}): {res.stderr.strip()} {res.stdout[-300:]}"):
            continue
        nodes = re.search(r"^nodes\s+(\d+)", res.stdout, re.M)
        tris = re.search(r"^triangles\s+(\d+)", res.stdout, re.M)
        check(nodes and int(nodes.group(1)) == m["nodes"], f"{name}: kmg check reports nodes {nodes and nodes.group(1)}")
        check(tris and int(tris.group(1)) == m["triangles"], f"{name}: kmg check reports triangles {tris and tris.group(1)}")


def main():
    args = sys.argv[1:]
    kmg = None
    if len(args) == 3 and args[1] == "--kmg":
        kmg = args[2]
        args = args[:1]
    if len(args) != 1:
        print(__doc__)
        return 2
    d = args[0]
    with open(os.path.join(d, "manifest.json")) as f:
        manifest = json.load(f)
    for m in manifest:
        files = {k: [os.path.join(d, x) for x in v] for k, v in m["files"].items()}
        label = m["label"]
        print(f"== {label}: {m['nodes']} nodes, {m['triangles']} triangles, {m['boundary_edges']} boundary edges")
        if m.get("regions"):
            check_region_sample(files, m)
            continue
        for fmt in ("msh41", "msh22", "msh41-binary", "msh22-binary"):
            check_meshio_msh(files[fmt][0], m)
            check_gmsh_msh(files[fmt][0], m)
        check_meshio_vtk(files["vtu"][0], m, "vtu")
        check_meshio_vtk(files["vtk"][0], m, "vtk")
        check_gmsh_vtk(files["vtk"][0], m)
        check_triangle(os.path.splitext(files["triangle"][0])[0], m)
        check_octave(files["matlab"][0], m)
        if kmg:
            check_kmg_reads_others(kmg, d, m, files)
    if FAILURES:
        print(f"{len(FAILURES)} check(s) failed")
        return 1
    print("all reader checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
