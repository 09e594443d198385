//! Misspelt fields anywhere in a scene file are refused, naming the field and its line and
//! column (before, `params: (q_mni: 0.9)`, `Circle(…, r: 2)`, `Radial(…, centre: …)` were
//! ignored with the value lost). Every bundled scene gets an unknown field put into every
//! struct it has, one at a time; and the scene-level checks of the placement of the domain.

use std::path::Path;

use kmg_core::scene_file::{self, SceneError};

/// Struct openers of the scene format: a field may follow each.
const OPENERS: &[&str] = &[
    "Circle(",
    "Rectangle(",
    "Ellipse(",
    "Polygon(",
    "HalfPlane(",
    "Translate(",
    "Rotate(",
    "Scale(",
    "Named(",
    "Radial(",
    "Geometric(",
    "params: (",
    "bbox: (",
];

#[test]
fn an_unknown_field_in_any_struct_of_any_bundled_scene_is_refused() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes");
    let mut tried = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("ron") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        scene_file::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        for opener in OPENERS {
            for (at, _) in text.match_indices(opener) {
                let cut = at + opener.len();
                let bad = format!("{}misspelt_field: 1, {}", &text[..cut], &text[cut..]);
                let e = scene_file::parse(&bad).unwrap_err();
                let (line, _) = e
                    .position()
                    .unwrap_or_else(|| panic!("{}: no position: {e}", path.display()));
                let want_line = bad[..cut].matches('\n').count() + 1;
                assert!(
                    matches!(e, SceneError::Syntax { .. })
                        && e.to_string().contains("misspelt_field")
                        && line == want_line,
                    "{} at {opener}: {e}",
                    path.display()
                );
                tried += 1;
            }
        }
    }
    assert!(tried > 50, "only {tried} places tried");
}

#[test]
fn the_three_examples_of_the_issue() {
    let disc = "geometry: Circle(center: (0, 0), radius: 1), h0: 0.2";
    let bb = "bbox: (min: (-1, -1), max: (1, 1))";
    for (text, field, container) in [
        (
            format!("({disc}, {bb}, params: (q_mni: 0.9))"),
            "q_mni",
            "Params",
        ),
        (
            format!("(geometry: Circle(center: (0, 0), radius: 1, r: 2), h0: 0.2, {bb})"),
            "`r`",
            "Circle",
        ),
        (
            format!("({disc}, {bb}, size: Radial(a: 1, b: 1, centre: (0, 0)))"),
            "centre",
            "Radial",
        ),
    ] {
        let e = scene_file::parse(&text).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(container), "{e}");
        assert!(e.starts_with("line 1, column "), "{e}");
    }
}

#[test]
fn a_bbox_that_cuts_the_domain_and_a_fixed_point_outside_are_reported() {
    let disc = "geometry: Circle(center: (0, 0), radius: 1), h0: 0.2";
    // The unit disc in (-1, -1)–(0, 1) would be meshed as a half disc: the scene check
    // refuses it (parse, load, `kmg mesh` and the studio alike).
    let e =
        scene_file::parse(&format!("({disc}, bbox: (min: (-1, -1), max: (0, 1)))")).unwrap_err();
    match &e {
        SceneError::Invalid { path, message, .. } => {
            assert_eq!(path, "bbox");
            assert!(message.contains("cuts the domain"), "{message}");
            // The deepest point on the cut is the centre, d = -1.
            assert!(
                message.contains("at (0, 0)") && message.contains("d = -1e0"),
                "{message}"
            );
        }
        other => panic!("{other}"),
    }
    // A bbox that touches the domain (the square of the disc) is fine, and so is one larger.
    for bb in [
        "(min: (-1, -1), max: (1, 1))",
        "(min: (-3, -2), max: (2, 5))",
    ] {
        scene_file::parse(&format!("({disc}, bbox: {bb})"))
            .unwrap()
            .check()
            .unwrap();
    }
    // fixed: [(1.0001, 0)] on the unit disc: outside, with its position and d.
    let e = scene_file::parse(&format!(
        "({disc}, bbox: (min: (-1, -1), max: (1, 1)), fixed: [(0, 0), (1.0001, 0)])"
    ))
    .unwrap_err();
    match &e {
        SceneError::Invalid { path, message, .. } => {
            assert_eq!(path, "fixed/1");
            assert!(message.contains("(1.0001, 0)"), "{message}");
            let d: f64 = message
                .rsplit("d = ")
                .next()
                .and_then(|t| t.split_whitespace().next())
                .unwrap()
                .parse()
                .unwrap();
            assert!((d - 1e-4).abs() < 1e-9, "{message}");
        }
        other => panic!("{other}"),
    }
    // A fixed point on the boundary (d within rounding) is accepted.
    let c = std::f64::consts::FRAC_1_SQRT_2;
    scene_file::parse(&format!(
        "({disc}, bbox: (min: (-1, -1), max: (1, 1)), fixed: [({c}, {c})])"
    ))
    .unwrap();
    // An h0 so small that the grid count would overflow the mesher's integers.
    let e = scene_file::parse("(geometry: Circle(center: (0, 0), radius: 1), h0: 1e-20, bbox: (min: (-1, -1), max: (1, 1)))")
        .unwrap_err();
    assert!(e.to_string().contains("h0"), "{e}");
}

#[test]
fn scenes_save_under_names_of_255_bytes_and_leave_nothing_behind() {
    let dir = std::env::temp_dir().join(format!("kmg-scene-save-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = kmg_core::SceneFile::from_example("disc").unwrap();
    let path = dir.join(format!("{}.ron", "s".repeat(251)));
    scene_file::save(&path, &file).unwrap();
    assert_eq!(scene_file::load(&path).unwrap(), file);
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
