//! Hostile mesh files and hostile write targets: each class the hostile-input campaign found, with
//! its reproducer. Readers must answer a clear error, never panic, never allocate from a
//! declared count, and stay linear; writes must never replace a special file, never leave a
//! temporary file, and replace Triangle's five files all or none.

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};

use kmg_core::io::{Format, IoError, read_mesh, write_mesh};
use kmg_core::{DVec2, Mesh};

/// A fresh empty folder.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kmg-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The names in a folder, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The unit square in four triangles around its centre, its boundary in two tags.
fn square(names: [&str; 2]) -> Mesh {
    let p = vec![
        DVec2::new(0.0, 0.0),
        DVec2::new(1.0, 0.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(0.0, 1.0),
        DVec2::new(0.5, 0.5),
    ];
    let t = vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
    let mut m = Mesh::from_triangles(p, t, 0);
    m.tag_names = names.iter().map(|s| (*s).to_owned()).collect();
    // Bottom and right edges tag 0, the others tag 1.
    m.boundary_tags = m
        .boundary_edges
        .iter()
        .map(|e| {
            let mid = (m.points[e[0] as usize] + m.points[e[1] as usize]) * 0.5;
            u32::from(!(mid.y == 0.0 || mid.x == 1.0))
        })
        .collect();
    m.validate().unwrap();
    m
}

/// Reads `text` as a file `name` in `format`; the error it gives (a panic fails the test).
fn read_text(dir: &Path, name: &str, format: Format, text: &[u8]) -> Result<Mesh, IoError> {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    read_mesh(&path, format)
}

/// A mesh read back from a file kmg wrote: it must pass `validate()`.
fn read_valid(path: &Path, format: Format) -> Mesh {
    let m = read_mesh(path, format).unwrap();
    m.validate().unwrap();
    m
}

const HUGE: &str = "4611686018427387904";

#[test]
fn declared_counts_are_not_trusted() {
    let dir = temp_dir("counts");
    // Legacy VTK: a cell of 2^62 points.
    let vtk = format!(
        "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 3 double\n\
         0 0 0 1 0 0 0 1 0\nCELLS 1 4\n{HUGE} 0 1 2\nCELL_TYPES 1\n5\n"
    );
    let e = read_text(&dir, "a.vtk", Format::Vtk, vtk.as_bytes()).unwrap_err();
    assert!(e.to_string().contains("a.vtk"), "{e}");
    // …and as many points, a FIELD whose components × tuples overflow, SCALARS that overflow.
    for body in [
        format!("POINTS {HUGE} double\n0 0 0\n"),
        format!("FIELD f 1\nnames {HUGE} {HUGE} int\n1\n"),
        format!("CELL_DATA {HUGE}\nSCALARS q double {HUGE}\nLOOKUP_TABLE default\n1\n"),
    ] {
        let text =
            format!("# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n{body}");
        let e = read_text(&dir, "b.vtk", Format::Vtk, text.as_bytes()).unwrap_err();
        assert!(matches!(e, IoError::Parse { .. }), "{body}: {e:?}");
    }
    // MSH 4.1 and 2.2 ASCII node blocks of 2^62 nodes.
    let msh41 = format!(
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 {HUGE} 1 {HUGE}\n2 1 0 {HUGE}\n1\n$EndNodes\n"
    );
    let e = read_text(&dir, "a.msh", Format::Msh41, msh41.as_bytes()).unwrap_err();
    assert!(e.to_string().contains("expected a node tag"), "{e}");
    let msh22 =
        format!("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n{HUGE}\n1 0 0 0\n$EndNodes\n");
    assert!(read_text(&dir, "b.msh", Format::Msh22, msh22.as_bytes()).is_err());
    // Binary MSH 4.1: a node block declaring 2^40 nodes in a file of a few hundred bytes.
    let mut bin = b"$MeshFormat\n4.1 1 8\n".to_vec();
    bin.extend_from_slice(&1i32.to_le_bytes());
    bin.extend_from_slice(b"\n$EndMeshFormat\n$Nodes\n");
    for v in [1u64, 1 << 40, 1, 1 << 40] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    for v in [2i32, 1, 0] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    bin.extend_from_slice(&(1u64 << 40).to_le_bytes());
    bin.extend_from_slice(b"\n$EndNodes\n");
    let e = read_text(&dir, "c.msh", Format::Msh41Binary, &bin).unwrap_err();
    assert!(e.to_string().contains("larger than the file"), "{e}");
    // Triangle: 2^62 nodes, and attributes per node that overflow with the marker.
    let base = dir.join("t");
    std::fs::write(
        base.with_extension("node"),
        format!("{HUGE} 2 0 1\n1 0 0 1\n"),
    )
    .unwrap();
    std::fs::write(base.with_extension("ele"), "1 3 0\n1 1 2 3\n").unwrap();
    assert!(read_mesh(&base.with_extension("node"), Format::Triangle).is_err());
    std::fs::write(
        base.with_extension("node"),
        format!("3 2 {} 1\n1 0 0 1\n", usize::MAX),
    )
    .unwrap();
    let e = read_mesh(&base.with_extension("node"), Format::Triangle).unwrap_err();
    assert!(e.to_string().contains("too many"), "{e}");
    // Found by the fuzz campaign: a node number of i64::MIN overflowed `v - base`.
    std::fs::write(
        base.with_extension("node"),
        "3 2 0 0\n1 0 0\n2 1 0\n3 0 1\n",
    )
    .unwrap();
    std::fs::write(
        base.with_extension("ele"),
        format!("1 3 0\n1 {} 2 3\n", i64::MIN),
    )
    .unwrap();
    let e = read_mesh(&base.with_extension("node"), Format::Triangle).unwrap_err();
    assert!(e.to_string().contains("out of range"), "{e}");
    // Triangle .ele with 2^62 triangles.
    std::fs::write(
        base.with_extension("node"),
        "3 2 0 0\n1 0 0\n2 1 0\n3 0 1\n",
    )
    .unwrap();
    std::fs::write(base.with_extension("ele"), format!("{HUGE} 3 0\n1 1 2 3\n")).unwrap();
    assert!(read_mesh(&base.with_extension("node"), Format::Triangle).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn devices_and_folders_are_not_read_as_meshes() {
    // /dev/zero never ends: refused at once rather than read until memory runs out.
    for format in [Format::Msh41, Format::Json, Format::Vtu] {
        let e = read_mesh(Path::new("/dev/zero"), format).unwrap_err();
        assert!(e.to_string().contains("is a device"), "{e}");
    }
    let dir = temp_dir("folder");
    let e = read_mesh(&dir, Format::Json).unwrap_err();
    assert!(e.to_string().contains("folder"), "{e}");
    // A pipe is read: the mesh comes through a FIFO.
    let mesh = square(["a", "b"]);
    let file = dir.join("m.json");
    write_mesh(&file, &mesh, Format::Json).unwrap();
    let fifo = dir.join("in.json");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let writer = {
        let (fifo, bytes) = (fifo.clone(), std::fs::read(&file).unwrap());
        std::thread::spawn(move || std::fs::write(fifo, bytes).unwrap())
    };
    assert_eq!(read_valid(&fifo, Format::Json).points, mesh.points);
    writer.join().unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn crafted_6_node_json_gets_an_error_not_a_panic() {
    let dir = temp_dir("json6");
    // A 6-node triangle whose lists are complete but hold more edge midpoints than points.
    let text = r#"{"points": [[0,0],[1,0],[0,1],[0.5,0],[0.5,0.5],[0,0.5]],
        "triangles": [[0,1,2,3,4,5]],
        "edges": [[0,1],[0,2],[1,2],[0,1],[0,2],[1,2],[0,1]],
        "edge_midpoints": [3,5,4,3,5,4,3],
        "triangle_edges": [[0,2,1]], "neighbours": [[-1,-1,-1]],
        "boundary_edges": [[0,1,3],[1,2,4],[2,0,5]], "boundary_edge_ids": [0,2,1],
        "boundary_tags": [0,0,0], "tag_names": ["b"], "boundary_nodes": [0,1,2,3,4,5]}"#;
    let mesh = read_text(&dir, "m.json", Format::Json, text.as_bytes()).unwrap();
    let e = mesh.validate().unwrap_err();
    assert!(e.0.contains("edge midpoints"), "{e}");
    assert_eq!(mesh.corner_count(), 0);
    // Lists whose lengths disagree are refused by check_indices, which validate calls first.
    let mut m = square(["a", "b"]);
    m.neighbours.pop();
    assert!(m.check_indices().unwrap_err().0.contains("neighbour rows"));
    assert!(m.validate().is_err());
    let mut m = square(["a", "b"]);
    m.boundary_edge_ids[0] = 99;
    assert!(m.validate().unwrap_err().0.contains("boundary edge id 99"));
    let mut m = square(["a", "b"]);
    m.edge_midpoints = Some(vec![0; m.edges.len()]);
    assert!(m.validate().unwrap_err().0.contains("3-node"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn readers_are_linear_in_many_empty_sections() {
    let dir = temp_dir("linear");
    // 50 000 empty <DataArray> in a .vtu (before: over 20 s); the file has no cells, so the
    // reader must get through them all to report that.
    let mut vtu = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\">\n<UnstructuredGrid>\n<FieldData>\n",
    );
    for _ in 0..50_000 {
        vtu.push_str("<DataArray type=\"Int32\" Name=\"x\" format=\"ascii\"></DataArray>\n");
    }
    vtu.push_str("</FieldData>\n</UnstructuredGrid>\n</VTKFile>\n");
    let e = read_text(&dir, "many.vtu", Format::Vtu, vtu.as_bytes()).unwrap_err();
    assert!(e.to_string().contains("connectivity"), "{e}");
    // 80 000 empty $PhysicalNames sections in a binary .msh (before: over 20 s).
    let mut bin = b"$MeshFormat\n2.2 1 8\n".to_vec();
    bin.extend_from_slice(&1i32.to_le_bytes());
    bin.extend_from_slice(b"\n$EndMeshFormat\n");
    for _ in 0..80_000 {
        bin.extend_from_slice(b"$PhysicalNames\n0\n$EndPhysicalNames\n");
    }
    let e = read_text(&dir, "many.msh", Format::Msh22Binary, &bin).unwrap_err();
    assert!(e.to_string().contains("no triangle"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The name each format gives back for a name it cannot carry as it is.
fn expected_name(format: Format, name: &str) -> String {
    let one_line = |s: &str| -> String {
        s.chars()
            .map(|c| if c.is_control() { ' ' } else { c })
            .collect()
    };
    match format {
        Format::Msh41 | Format::Msh22 | Format::Msh41Binary | Format::Msh22Binary => {
            one_line(name).replace('"', "'")
        }
        Format::Triangle => one_line(name).trim().to_owned(),
        Format::Matlab => one_line(name),
        _ => name.to_owned(),
    }
}

#[test]
fn names_with_line_breaks_and_quotes_read_back_in_every_format() {
    let dir = temp_dir("names");
    let names = ["wall \"north\"\nside", "it's <a> & b\t\r"];
    let mesh = square(names);
    for format in Format::ALL.into_iter().filter(|f| f.can_read()) {
        let path = dir.join(format!("m.{}", format.name()));
        let files = write_mesh(&path, &mesh, format).unwrap();
        let back = read_mesh(&files[0], format)
            .unwrap_or_else(|e| panic!("{format}: the file kmg wrote does not read back: {e}"));
        back.validate().unwrap();
        let want: Vec<String> = names.iter().map(|n| expected_name(format, n)).collect();
        assert_eq!(back.tag_names, want, "{format}");
        assert_eq!(back.boundary_tags.len(), mesh.boundary_tags.len());
        // Every line of a text format that holds a name is one line: no name breaks one.
        if format == Format::Msh41 || format == Format::Msh22 {
            let text = std::fs::read_to_string(&files[0]).unwrap();
            let lines: Vec<&str> = text.lines().collect();
            let at = lines.iter().position(|l| *l == "$PhysicalNames").unwrap();
            assert_eq!(lines[at + 1], "3", "{format}: two names and the domain");
            for l in &lines[at + 2..at + 5] {
                assert_eq!(l.matches('"').count(), 2, "{format}: {l}");
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn legacy_vtk_keeps_names_of_any_length_exactly() {
    let dir = temp_dir("vtk-long-names");
    // 1 000 bytes (far past the 255-byte title line), with spaces, a comma, a percent sign,
    // quotes, a line break and non-ASCII letters; and a short one after it.
    let long: String = "wall, 100% \"ok\"\nñ é "
        .chars()
        .cycle()
        .scan(0usize, |len, c| {
            *len += c.len_utf8();
            (*len <= 1000).then_some(c)
        })
        .collect();
    assert!(long.len() > 990 && long.len() <= 1000, "{}", long.len());
    let mesh = square([long.as_str(), "outlet"]);
    let path = dir.join("m.vtk");
    write_mesh(&path, &mesh, Format::Vtk).unwrap();
    let back = read_valid(&path, Format::Vtk);
    assert_eq!(back.tag_names, [long.as_str(), "outlet"]);
    assert_eq!(back.boundary_tags, mesh.boundary_tags);
    // The title line stays within VTK's 256 bytes.
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.lines().nth(1).unwrap().len() <= 255);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn tags_that_share_a_name_make_one_physical_group() {
    let dir = temp_dir("groups");
    // Three tags, two of them called "hole" (as a hand-built or read mesh may have).
    let mut mesh = square(["hole", "outer"]);
    mesh.tag_names.push("hole".to_owned());
    mesh.boundary_tags[0] = 2;
    mesh.validate().unwrap();
    for format in [
        Format::Msh41,
        Format::Msh22,
        Format::Msh41Binary,
        Format::Msh22Binary,
    ] {
        let path = dir.join(format!("g-{}.msh", format.name()));
        write_mesh(&path, &mesh, format).unwrap();
        let data = std::fs::read(&path).unwrap();
        let text = String::from_utf8_lossy(&data);
        assert_eq!(text.matches("\"hole\"").count(), 1, "{format}");
        let back = read_valid(&path, format);
        assert_eq!(back.tag_names, ["hole", "outer"], "{format}");
        // The edges of tags 0 and 2 are all "hole" now.
        let holes = back.boundary_tags.iter().filter(|&&t| t == 0).count();
        let want = mesh.boundary_tags.iter().filter(|&&t| t != 1).count();
        assert_eq!(holes, want, "{format}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn special_files_are_written_into_never_replaced() {
    let dir = temp_dir("special");
    let mesh = square(["a", "b"]);
    // /dev/null stays the character device it is.
    if Path::new("/dev/null").exists() {
        write_mesh(Path::new("/dev/null"), &mesh, Format::Json).unwrap();
        let ft = std::fs::metadata("/dev/null").unwrap().file_type();
        assert!(ft.is_char_device(), "/dev/null was replaced");
    }
    // A FIFO: a reader gets the whole file and the FIFO stays a FIFO.
    let fifo = dir.join("pipe.json");
    let ok = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(ok.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(&fifo).unwrap())
    };
    write_mesh(&fifo, &mesh, Format::Json).unwrap();
    let bytes = reader.join().unwrap();
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
    let copy = dir.join("copy.json");
    std::fs::write(&copy, &bytes).unwrap();
    assert_eq!(read_valid(&copy, Format::Json).points, mesh.points);
    // Triangle's five files cannot all go into one FIFO: refused, and the FIFO kept.
    let tri_fifo = dir.join("f.node");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&tri_fifo)
            .status()
            .unwrap()
            .success()
    );
    let e = write_mesh(&tri_fifo, &mesh, Format::Triangle).unwrap_err();
    assert!(e.to_string().contains("not a regular file"), "{e}");
    assert!(
        std::fs::symlink_metadata(&tri_fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
    assert!(
        !dir.join("f.ele").exists(),
        "nothing of the set was written"
    );
    // A symbolic link is followed: the file it names is replaced, the link kept.
    let real = dir.join("real.json");
    std::fs::write(&real, "old").unwrap();
    let link = dir.join("link.json");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    write_mesh(&link, &mesh, Format::Json).unwrap();
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(read_valid(&real, Format::Json).points, mesh.points);
    assert!(listing(&dir).iter().all(|n| !n.starts_with(".kmg-")));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn triangle_files_are_replaced_all_or_none() {
    let dir = temp_dir("tri-set");
    let old = square(["old", "old2"]);
    let new = square(["new", "new2"]);
    let base = dir.join("m");
    write_mesh(&base.with_extension("node"), &old, Format::Triangle).unwrap();
    let before: Vec<Vec<u8>> = ["node", "ele", "edge", "poly"]
        .iter()
        .map(|e| std::fs::read(base.with_extension(e)).unwrap())
        .collect();
    // The .neigh part cannot be replaced: a folder sits there.
    std::fs::remove_file(base.with_extension("neigh")).unwrap();
    std::fs::create_dir(base.with_extension("neigh")).unwrap();
    std::fs::write(base.with_extension("neigh").join("keep"), "x").unwrap();
    let e = write_mesh(&base.with_extension("node"), &new, Format::Triangle).unwrap_err();
    assert!(e.to_string().contains("m.neigh"), "{e}");
    for (ext, bytes) in ["node", "ele", "edge", "poly"].iter().zip(&before) {
        assert_eq!(
            &std::fs::read(base.with_extension(ext)).unwrap(),
            bytes,
            ".{ext} was replaced although the set was not"
        );
    }
    assert!(base.with_extension("neigh").join("keep").exists());
    assert!(listing(&dir).iter().all(|n| !n.starts_with(".kmg-")));
    // With the folder gone, the whole set is replaced.
    std::fs::remove_dir_all(base.with_extension("neigh")).unwrap();
    write_mesh(&base.with_extension("node"), &new, Format::Triangle).unwrap();
    let back = read_valid(&base.with_extension("node"), Format::Triangle);
    assert_eq!(back.tag_names, ["new", "new2"]);
    assert_eq!(
        listing(&dir),
        ["m.edge", "m.ele", "m.neigh", "m.node", "m.poly"]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn output_names_of_255_bytes_work() {
    let dir = temp_dir("long");
    let mesh = square(["a", "b"]);
    for len in [245usize, 250, 255] {
        let name = format!("{}.json", "n".repeat(len - 5));
        assert_eq!(name.len(), len);
        let path = dir.join(&name);
        write_mesh(&path, &mesh, Format::Json).unwrap();
        assert_eq!(read_valid(&path, Format::Json).points, mesh.points);
    }
    assert!(listing(&dir).iter().all(|n| !n.starts_with(".kmg-")));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `chattr` on `path`; whether it worked (the file system may not support the attribute).
fn chattr(flag: &str, path: &Path) -> bool {
    std::process::Command::new("chattr")
        .arg(flag)
        .arg(path)
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn an_immutable_part_rolls_the_whole_triangle_set_back() {
    let dir = temp_dir("tri-immutable");
    let base = dir.join("m");
    write_mesh(
        &base.with_extension("node"),
        &square(["old", "old2"]),
        Format::Triangle,
    )
    .unwrap();
    let exts = ["node", "ele", "edge", "neigh", "poly"];
    let before: Vec<Vec<u8>> = exts
        .iter()
        .map(|e| std::fs::read(base.with_extension(e)).unwrap())
        .collect();
    // The fourth part cannot be replaced: the renames of the first three succeed and must be
    // undone. (Needs a file system with the immutable attribute, as ext4 has; where chattr
    // fails this part is not run and says so.)
    let neigh = base.with_extension("neigh");
    if !chattr("+i", &neigh) {
        eprintln!("chattr +i is not supported here: the rollback case was not run");
        std::fs::remove_dir_all(&dir).unwrap();
        return;
    }
    let result = write_mesh(
        &base.with_extension("node"),
        &square(["new", "new2"]),
        Format::Triangle,
    );
    assert!(chattr("-i", &neigh));
    let e = result.unwrap_err();
    assert!(
        e.to_string().contains("none of the 5 files was replaced"),
        "{e}"
    );
    for (ext, bytes) in exts.iter().zip(&before) {
        assert_eq!(
            &std::fs::read(base.with_extension(ext)).unwrap(),
            bytes,
            ".{ext} differs from the old set"
        );
    }
    assert_eq!(
        listing(&dir),
        ["m.edge", "m.ele", "m.neigh", "m.node", "m.poly"]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
