//! Every `.wgsl` file in `shaders/` parses and validates with naga (no GPU needed), and the
//! binary's embedded copies are those files.

use std::path::PathBuf;

#[test]
fn every_wgsl_file_parses_and_validates() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shaders");
    let mut count = 0;
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "wgsl"))
        .collect();
    entries.sort();
    for path in &entries {
        let src = std::fs::read_to_string(path).unwrap();
        let module = naga::front::wgsl::parse_str(&src)
            .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&src)));
        let mut v = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        );
        v.validate(&module)
            .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&src)));
        for entry in ["vs_main", "fs_main"] {
            assert!(
                module.entry_points.iter().any(|e| e.name == entry),
                "{}: no {entry}",
                path.display()
            );
        }
        count += 1;
    }
    assert_eq!(count, kmg_app::render::shaders::ALL.len());
    for (name, embedded) in kmg_app::render::shaders::ALL {
        let on_disk = std::fs::read_to_string(dir.join(name)).unwrap();
        assert_eq!(on_disk, embedded, "{name}");
    }
}

#[test]
fn gpu_structs_match_the_wgsl_layouts() {
    use kmg_app::gpu_mesh::{PointInstance, SegmentInstance, TriVertex};
    assert_eq!(size_of::<TriVertex>(), 12);
    assert_eq!(size_of::<PointInstance>(), 16);
    assert_eq!(size_of::<SegmentInstance>(), 24);
    // View: three vec4s.
    assert_eq!(size_of::<kmg_app::render::ViewUniform>(), 48);
}
