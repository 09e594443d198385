//! Import of outlines: the sample SVG and DXF files of `assets/drawings/` as drawings, their
//! areas against the exact values, units, the nesting formula, and clear errors for open paths,
//! self-crossing outlines and unsupported entities; an imported drawing meshes.

use std::path::{Path, PathBuf};

use kmg_core::drawing::{Drawing, PrimitiveShape};
use kmg_core::geometry::polygon_area;
use kmg_core::import::{self, ImportError, ImportOptions, Unit};
use kmg_core::scene_file::SceneFile;
use kmg_core::{DVec2, Mesher};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/drawings")
        .join(name)
}

fn area_of(d: &Drawing, label: &str) -> f64 {
    match &d.primitive(label).unwrap().shape {
        PrimitiveShape::Polygon { vertices } => {
            let v: Vec<DVec2> = vertices.iter().map(|&p| DVec2::from(p)).collect();
            polygon_area(&v).abs()
        }
        PrimitiveShape::Circle { radius, .. } => std::f64::consts::PI * radius * radius,
        other => panic!("{other:?}"),
    }
}

/// The largest distance of a polygon's vertices from the circle (c, r), and their count.
fn circle_fit(d: &Drawing, label: &str, c: DVec2, r: f64) -> (f64, usize) {
    let PrimitiveShape::Polygon { vertices } = &d.primitive(label).unwrap().shape else {
        panic!("a polygon")
    };
    let worst = vertices
        .iter()
        .map(|&p| ((DVec2::from(p) - c).length() - r).abs())
        .fold(0.0, f64::max);
    (worst, vertices.len())
}

#[test]
fn svg_plate_has_its_exact_area_in_millimetres() {
    let tol = 1e-3;
    let opts = ImportOptions::default()
        .with_unit(Unit::Millimetre)
        .with_tolerance(tol);
    let d = import::load(asset("plate.svg"), &opts).unwrap();
    // The plate, the circle and the rectangle; the holes subtracted.
    assert_eq!(d.labels(), ["P1", "P2", "P3"]);
    assert_eq!(d.formula, "(P1) - (P2 + P3)");
    // The plate and the rectangle are exact (up to f32 coordinates); y is flipped.
    assert!(
        (area_of(&d, "P1") - 800.0).abs() < 1e-3,
        "{}",
        area_of(&d, "P1")
    );
    assert!(
        (area_of(&d, "P3") - 24.0).abs() < 1e-4,
        "{}",
        area_of(&d, "P3")
    );
    let PrimitiveShape::Polygon { vertices } = &d.primitive("P3").unwrap().shape else {
        panic!()
    };
    for v in vertices {
        assert!((25.0 - 1e-4..=31.0 + 1e-4).contains(&v[0]), "{v:?}");
        // y flipped about the page (20 mm high): the slot's y 8–12 down the page is 12–8 up.
        assert!((8.0 - 1e-4..=12.0 + 1e-4).contains(&v[1]), "{v:?}");
    }
    // The pieces: the rectangles' sides are lines, each its own piece (none recorded); the
    // circle's four cubic arcs are four pieces of several sides each.
    assert!(d.primitive("P1").unwrap().pieces.is_empty());
    let p2 = d.primitive("P2").unwrap();
    assert_eq!(p2.pieces.len(), 4, "{:?}", p2.pieces);
    let n = p2.shape.side_count() as u32;
    let covered: usize = p2.pieces.iter().map(|&s| p2.piece_sides(s).len()).sum();
    assert_eq!(covered, n as usize, "the pieces cover the sides once");
    // The circle: usvg writes it as four cubic arcs (radial error 2.7e-4 r), flattened to tol.
    let r = 4.0;
    let (worst, n) = circle_fit(&d, "P2", DVec2::new(10.0, 10.0), r);
    assert!(worst < 3e-4 * r + tol + 1e-5, "{worst}");
    assert!(n >= 24, "{n}");
    let exact_hole = std::f64::consts::PI * r * r;
    let bound = 2.0 * std::f64::consts::PI * r * (3e-4 * r + tol + 1e-5);
    assert!((area_of(&d, "P2") - exact_hole).abs() < bound);
    let area = area_of(&d, "P1") - area_of(&d, "P2") - area_of(&d, "P3");
    let exact = 800.0 - 16.0 * std::f64::consts::PI - 24.0;
    assert!((area - exact).abs() < bound + 2e-3, "{area} vs {exact}");
    // In the file's own units (CSS pixels, 96 per inch) everything is 96/25.4 times larger.
    let px = import::load(asset("plate.svg"), &ImportOptions::default()).unwrap();
    let s = 96.0 / 25.4;
    assert!((area_of(&px, "P1") - 800.0 * s * s).abs() < 1e-2);
}

#[test]
fn svg_quadratic_tab_has_its_exact_area() {
    for tol in [1e-2, 1e-4] {
        let d = import::load(
            asset("tab.svg"),
            &ImportOptions::default().with_tolerance(tol),
        )
        .unwrap();
        assert_eq!(d.labels(), ["P1"]);
        let a = area_of(&d, "P1");
        // The flattened parabola lies inside it, within tol: the area is short by at most
        // tol times the curve's length (< 50).
        let exact = 400.0 / 3.0;
        assert!(
            a <= exact + 1e-4 && exact - a <= 50.0 * tol + 1e-4,
            "{tol}: {a}"
        );
        // The 30° rotation: the chord's far end is at 20 (cos 30°, -sin 30°) with y flipped,
        // from the origin, which the viewBox (-20 -20 40 40) puts at (20, 20) down the page of
        // height 40, so at (20, 40 - 20) with y up.
        let PrimitiveShape::Polygon { vertices } = &d.primitive("P1").unwrap().shape else {
            panic!()
        };
        let origin = DVec2::new(20.0, 20.0);
        let end = origin
            + DVec2::new(
                20.0 * 30f64.to_radians().cos(),
                -20.0 * 30f64.to_radians().sin(),
            );
        assert!(
            vertices
                .iter()
                .any(|&v| (DVec2::from(v) - origin).length() < 1e-4)
        );
        assert!(
            vertices
                .iter()
                .any(|&v| (DVec2::from(v) - end).length() < 1e-4),
            "{vertices:?}"
        );
    }
}

#[test]
fn dxf_bracket_has_its_exact_area() {
    let tol = 1e-4;
    let opts = ImportOptions::default()
        .with_unit(Unit::Millimetre)
        .with_tolerance(tol);
    let d = import::load(asset("bracket.dxf"), &opts).unwrap();
    // In file order: the outer polyline, the circle (it stays a circle), the square
    // polyline, then the slot chained from its lines and arcs.
    assert_eq!(d.labels(), ["P1", "C1", "P2", "P3"]);
    assert_eq!(d.formula, "(P1) - (C1 + P2 + P3)");
    let pi = std::f64::consts::PI;
    let (p1, p2, p3, c1) = (
        area_of(&d, "P1"),
        area_of(&d, "P2"),
        area_of(&d, "P3"),
        area_of(&d, "C1"),
    );
    // Inscribed polygons: short of the exact area by at most tol times the arc length.
    let outer = 1800.0 + 112.5 * pi;
    assert!(p1 <= outer && outer - p1 < tol * 15.0 * pi, "{p1}");
    assert_eq!(p2, 16.0);
    let slot = 120.0 + 9.0 * pi;
    assert!(p3 <= slot + 1e-9 && slot - p3 < tol * 6.0 * pi, "{p3}");
    assert_eq!(c1, 25.0 * pi);
    let exact = 1664.0 + 78.5 * pi;
    let area = p1 - p2 - p3 - c1;
    assert!((area - exact).abs() < tol * 21.0 * pi, "{area} vs {exact}");
    // The slot's arcs stay on their circles.
    let PrimitiveShape::Polygon { vertices } = &d.primitive("P3").unwrap().shape else {
        panic!()
    };
    for v in vertices {
        let p = DVec2::from(*v);
        let on_line = ((p.y - 12.0).abs() < 1e-12 || (p.y - 18.0).abs() < 1e-12)
            && (30.0..=50.0).contains(&p.x);
        let on_arc = ((p - DVec2::new(30.0, 15.0)).length() - 3.0).abs() < 1e-12
            || ((p - DVec2::new(50.0, 15.0)).length() - 3.0).abs() < 1e-12;
        assert!(on_line || on_arc, "{p:?}");
    }
    // Metres: the coordinates are a thousand times smaller.
    let m = import::load(
        asset("bracket.dxf"),
        &ImportOptions::default().with_unit(Unit::Metre),
    )
    .unwrap();
    assert!((area_of(&m, "C1") - 25.0 * pi * 1e-6).abs() < 1e-15);
}

#[test]
fn an_imported_drawing_meshes() {
    let d = import::load(
        asset("bracket.dxf"),
        &ImportOptions::default().with_unit(Unit::Millimetre),
    )
    .unwrap();
    let file = SceneFile::from_drawing(d, 2.5).unwrap();
    let scene = file.to_scene().unwrap();
    let r = Mesher::new(scene.clone()).unwrap().run().unwrap();
    r.mesh.validate().unwrap();
    r.mesh
        .validate_on(&*scene.geometry, &scene.fixed, false)
        .unwrap_or_else(|e| panic!("{e}"));
    // The fixed points are the real corners: the outer outline's (0, 0) and (0, 30) and the
    // square hole's four; the semicircle and the slot's arcs meet their straight sides
    // tangentially, and their flattened vertices turn by less than the corner threshold.
    assert_eq!(scene.fixed.len(), 6, "{:?}", scene.fixed);
    for c in [
        [0.0, 0.0],
        [0.0, 30.0],
        [20.0, 24.0],
        [24.0, 24.0],
        [24.0, 28.0],
        [20.0, 28.0],
    ] {
        assert!(
            scene
                .fixed
                .iter()
                .any(|f| (*f - DVec2::from(c)).length() < 1e-9),
            "{c:?} not in {:?}",
            scene.fixed
        );
    }
}

fn outline_error(e: ImportError) -> (String, String) {
    match e {
        ImportError::Outline { what, message } => (what, message),
        other => panic!("{other}"),
    }
}

#[test]
fn bad_outlines_are_refused_by_name() {
    let svg = |body: &str| {
        format!(r#"<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10">{body}</svg>"#)
    };
    let opts = ImportOptions::default();
    // An open path.
    let (what, msg) = outline_error(
        import::svg::read(&svg(r#"<path id="wall" d="M 0 0 L 10 0 L 10 10"/>"#), &opts)
            .unwrap_err(),
    );
    assert!(what.contains("\"wall\""), "{what}");
    assert!(
        msg.contains("open") && msg.contains("(10.000000, 0.000000)"),
        "{msg}"
    );
    // A bow tie crosses itself.
    let (what, msg) = outline_error(
        import::svg::read(&svg(r#"<path d="M 0 0 L 10 10 L 10 0 L 0 10 Z"/>"#), &opts).unwrap_err(),
    );
    assert!(what.contains("path 1"), "{what}");
    assert!(msg.contains("crosses itself"), "{msg}");
    // Two outlines that cross each other.
    let (_, msg) = outline_error(
        import::svg::read(
            &svg(r#"<rect width="6" height="6"/><rect x="3" y="3" width="6" height="6"/>"#),
            &opts,
        )
        .unwrap_err(),
    );
    assert!(msg.contains("crosses path 2"), "{msg}");
    // Not SVG at all.
    assert!(matches!(
        import::svg::read("<svg", &opts),
        Err(ImportError::Syntax { .. })
    ));
    // Nothing to import.
    assert!(matches!(
        import::svg::read(&svg(""), &opts),
        Err(ImportError::Empty(_))
    ));

    let dxf =
        |entities: &str| format!("  0\nSECTION\n  2\nENTITIES\n{entities}  0\nENDSEC\n  0\nEOF\n");
    // Two lines that do not close.
    let (what, msg) = outline_error(
        import::dxf::read(
            &dxf("  0\nLINE\n 10\n0\n 20\n0\n 11\n5\n 21\n0\n  0\nLINE\n 10\n5\n 20\n0\n 11\n5\n 21\n5\n"),
            &opts,
        )
        .unwrap_err(),
    );
    assert!(
        what.contains("LINE at line 5") && what.contains("LINE at line 15"),
        "{what}"
    );
    assert!(
        msg.contains("open") && msg.contains("(5.000000, 5.000000)"),
        "{msg}"
    );
    // A spline is named.
    let (what, msg) =
        outline_error(import::dxf::read(&dxf("  0\nSPLINE\n 10\n0\n 20\n0\n"), &opts).unwrap_err());
    assert_eq!(what, "SPLINE at line 5");
    assert!(msg.contains("not supported"), "{msg}");
    // A bad number says where.
    let e = import::dxf::read(&dxf("  0\nCIRCLE\n 10\nabc\n 20\n0\n 40\n1\n"), &opts).unwrap_err();
    assert!(
        e.to_string().contains("line 8") && e.to_string().contains("abc"),
        "{e}"
    );
    // Millimetres asked of a file without a unit.
    let e = import::dxf::read(
        &dxf("  0\nCIRCLE\n 10\n0\n 20\n0\n 40\n1\n"),
        &ImportOptions::default().with_unit(Unit::Millimetre),
    )
    .unwrap_err();
    assert!(e.to_string().contains("$INSUNITS"), "{e}");
    // A file of another kind.
    let e = import::load(asset("README.md"), &opts).unwrap_err();
    assert!(e.to_string().contains(".md"), "{e}");
}
