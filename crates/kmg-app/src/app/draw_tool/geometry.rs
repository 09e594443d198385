//! The drawing tool's pure geometry: primitive outlines, handles and what dragging one does,
//! the shapes a rubber band draws, the side of a primitive a boundary point belongs to, and the
//! set formula with a label taken out. No state, no UI: unit-tested below.

use kmg_core::DVec2;
use kmg_core::drawing::{Drawing, Primitive, PrimitiveShape};
use kmg_core::geometry::Distance;

use super::Tool;

/// A handle of the selected primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Handle {
    /// The body: moves the primitive.
    Move,
    /// A rectangle's or square's upper-right corner (before rotation).
    Corner,
    /// A circle's radius.
    Radius,
    /// An ellipse's first semi-axis.
    RadiusX,
    /// An ellipse's second semi-axis.
    RadiusY,
    /// A polygon's vertex.
    Vertex(usize),
    /// The rotation handle.
    Rotate,
}

/// A boundary segment's owner: a primitive's label and its side (`None`: a circle's or an
/// ellipse's whole boundary).
pub type SideKey = (String, Option<u32>);

/// A coordinate as the Draw mode shows it, four decimals.
pub fn coordinate_text(x: f64) -> String {
    // No "-0.0000": what rounds to zero is shown as zero.
    let x = if x.abs() < 0.5e-4 { 0.0 } else { x };
    format!("{x:.4}")
}

fn rot(v: DVec2, angle: f64) -> DVec2 {
    DVec2::from_angle(angle).rotate(v)
}

/// The primitive's outline in world coordinates (closed: the last point joins the first).
pub fn outline(p: &Primitive) -> Vec<DVec2> {
    let c = DVec2::from(p.shape.center());
    match &p.shape {
        PrimitiveShape::Circle { center, radius } => (0..96)
            .map(|i| {
                let t = i as f64 / 96.0 * std::f64::consts::TAU;
                DVec2::from(*center) + *radius * DVec2::new(t.cos(), t.sin())
            })
            .collect(),
        PrimitiveShape::Ellipse { radii, .. } => (0..96)
            .map(|i| {
                let t = i as f64 / 96.0 * std::f64::consts::TAU;
                c + rot(DVec2::new(radii[0] * t.cos(), radii[1] * t.sin()), p.angle)
            })
            .collect(),
        _ => p.vertices(),
    }
}

/// The handles of a primitive and where they are.
pub fn handles(p: &Primitive) -> Vec<(Handle, DVec2)> {
    let c = DVec2::from(p.shape.center());
    let mut out = vec![(Handle::Move, c)];
    let b = p.bbox();
    let reach = 0.5 * (b.max[0] - b.min[0]).max(b.max[1] - b.min[1]);
    match &p.shape {
        PrimitiveShape::Rectangle { .. } | PrimitiveShape::Square { .. } => {
            if let Some(v) = p.vertices().get(2) {
                out.push((Handle::Corner, *v));
            }
        }
        PrimitiveShape::Circle { center, radius } => {
            out.push((
                Handle::Radius,
                DVec2::from(*center) + DVec2::new(*radius, 0.0),
            ));
        }
        PrimitiveShape::Ellipse { radii, .. } => {
            out.push((Handle::RadiusX, c + rot(DVec2::new(radii[0], 0.0), p.angle)));
            out.push((Handle::RadiusY, c + rot(DVec2::new(0.0, radii[1]), p.angle)));
        }
        PrimitiveShape::Polygon { .. } => {
            for (i, v) in p.vertices().into_iter().enumerate() {
                out.push((Handle::Vertex(i), v));
            }
        }
    }
    if !matches!(p.shape, PrimitiveShape::Circle { .. }) {
        out.push((
            Handle::Rotate,
            c + rot(DVec2::new(0.0, 1.3 * reach), p.angle),
        ));
    }
    out
}

/// The primitive with `handle` dragged from `start` to `to` (`None`: it would degenerate).
pub fn drag_handle(p: &Primitive, handle: Handle, start: DVec2, to: DVec2) -> Option<Primitive> {
    let mut q = p.clone();
    let c = DVec2::from(p.shape.center());
    // The pointer in the primitive's own (unrotated) frame.
    let local = c + rot(to - c, -p.angle);
    let ok = |x: f64| x.is_finite() && x > 1e-9;
    match (handle, &mut q.shape) {
        (Handle::Move, shape) => {
            let d = to - start;
            let sh = |v: &mut [f64; 2]| {
                v[0] += d.x;
                v[1] += d.y;
            };
            match shape {
                PrimitiveShape::Rectangle { min, max } => {
                    sh(min);
                    sh(max);
                }
                PrimitiveShape::Square { min, .. } => sh(min),
                PrimitiveShape::Circle { center, .. } | PrimitiveShape::Ellipse { center, .. } => {
                    sh(center)
                }
                PrimitiveShape::Polygon { vertices } => vertices.iter_mut().for_each(sh),
            }
        }
        (Handle::Rotate, _) => {
            let v = to - c;
            if v.length() <= 0.0 {
                return None;
            }
            let a = v.y.atan2(v.x) - std::f64::consts::FRAC_PI_2;
            // Whole degrees.
            q.angle = (a.to_degrees().round()).to_radians();
        }
        (Handle::Corner, PrimitiveShape::Rectangle { min, max }) => {
            if !(ok(local.x - min[0]) && ok(local.y - min[1])) {
                return None;
            }
            *max = [local.x, local.y];
        }
        (Handle::Corner, PrimitiveShape::Square { min, side }) => {
            let s = (local.x - min[0]).max(local.y - min[1]);
            if !ok(s) {
                return None;
            }
            *side = s;
        }
        (Handle::Radius, PrimitiveShape::Circle { center, radius }) => {
            let r = (to - DVec2::from(*center)).length();
            if !ok(r) {
                return None;
            }
            *radius = r;
        }
        (Handle::RadiusX, PrimitiveShape::Ellipse { center, radii }) => {
            let r = (local.x - center[0]).abs();
            if !ok(r) {
                return None;
            }
            radii[0] = r;
        }
        (Handle::RadiusY, PrimitiveShape::Ellipse { center, radii }) => {
            let r = (local.y - center[1]).abs();
            if !ok(r) {
                return None;
            }
            radii[1] = r;
        }
        (Handle::Vertex(i), PrimitiveShape::Polygon { vertices }) => {
            let v = vertices.get_mut(i)?;
            *v = [local.x, local.y];
        }
        _ => return None,
    }
    Some(q)
}

/// The primitive a rubber band from `a` to `b` draws with `tool` (`None`: too small, or the
/// tool draws none).
pub fn rubber_shape(tool: Tool, a: DVec2, b: DVec2) -> Option<PrimitiveShape> {
    let d = b - a;
    let tiny = 1e-9 * (1.0 + a.abs().max_element() + b.abs().max_element());
    let shape = match tool {
        Tool::Rectangle => PrimitiveShape::Rectangle {
            min: [a.x.min(b.x), a.y.min(b.y)],
            max: [a.x.max(b.x), a.y.max(b.y)],
        },
        Tool::RectangleCentre => {
            let h = d.abs();
            PrimitiveShape::Rectangle {
                min: [a.x - h.x, a.y - h.y],
                max: [a.x + h.x, a.y + h.y],
            }
        }
        Tool::Square => {
            let s = d.x.abs().max(d.y.abs());
            let x = if d.x >= 0.0 { a.x } else { a.x - s };
            let y = if d.y >= 0.0 { a.y } else { a.y - s };
            PrimitiveShape::Square {
                min: [x, y],
                side: s,
            }
        }
        Tool::Circle => PrimitiveShape::Circle {
            center: [a.x, a.y],
            radius: d.length(),
        },
        Tool::Ellipse => PrimitiveShape::Ellipse {
            center: [a.x, a.y],
            radii: [d.x.abs(), d.y.abs()],
        },
        Tool::Select | Tool::Polygon => return None,
    };
    let b = Primitive::new("X", shape.clone()).bbox();
    let big = (b.max[0] - b.min[0]).min(b.max[1] - b.min[1]);
    (big.is_finite() && big > tiny).then_some(shape)
}

/// The side of `p` nearest to `x` (`None` for a circle or an ellipse).
pub fn nearest_side(p: &Primitive, x: DVec2) -> Option<u32> {
    let v = p.vertices();
    if v.len() < 2 {
        return None;
    }
    let dist = |a: DVec2, b: DVec2| {
        let ab = b - a;
        let t = ((x - a).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
        (a + t * ab - x).length()
    };
    (0..v.len())
        .map(|i| (i, dist(v[i], v[(i + 1) % v.len()])))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i as u32)
}

/// The primitive side a boundary point belongs to: the primitive whose boundary is nearest;
/// a side of an imported outline stands for its whole piece (the piece's first side).
pub fn side_of(d: &Drawing, x: DVec2) -> Option<SideKey> {
    let p = d
        .primitives
        .iter()
        .map(|p| (p, p.to_shape().distance(x).abs()))
        .min_by(|a, b| a.1.total_cmp(&b.1))?
        .0;
    let side = nearest_side(p, x).map(|i| p.piece_sides(i).first().copied().unwrap_or(i));
    Some((p.label.clone(), side))
}

/// The boundary name of a side (what the exports call it).
pub fn side_name(d: &Drawing, key: &SideKey) -> String {
    let Some(p) = d.primitive(&key.0) else {
        return key.0.clone();
    };
    let names = p.leaf_names();
    names
        .get(key.1.unwrap_or(0) as usize)
        .cloned()
        .unwrap_or_else(|| key.0.clone())
}

/// The set formula `text` with `label` taken out: a union or an intersection loses the
/// operand, a difference loses what was subtracted (or, when its first operand goes, the whole
/// difference). An empty formula stays empty (the union of all); one that names only the
/// label, or does not parse, becomes the union of the `remaining` labels.
pub fn formula_without(text: &str, label: &str, remaining: &[&str]) -> String {
    use kmg_core::drawing::Formula;
    fn strip(f: &Formula, label: &str) -> Option<Formula> {
        match f {
            Formula::Label(l) => (l != label).then(|| f.clone()),
            Formula::Union(v) | Formula::Intersection(v) => {
                let mut kept: Vec<Formula> = v.iter().filter_map(|x| strip(x, label)).collect();
                match kept.len() {
                    0 => None,
                    1 => kept.pop(),
                    _ if matches!(f, Formula::Union(_)) => Some(Formula::Union(kept)),
                    _ => Some(Formula::Intersection(kept)),
                }
            }
            Formula::Difference(a, b) => {
                let a = strip(a, label)?;
                Some(match strip(b, label) {
                    Some(b) => Formula::Difference(Box::new(a), Box::new(b)),
                    None => a,
                })
            }
        }
    }
    if text.trim().is_empty() {
        return String::new();
    }
    let mut all: Vec<&str> = remaining.to_vec();
    all.push(label);
    match kmg_core::drawing::formula::parse(text, &all) {
        Ok(f) => strip(&f, label).map(|f| f.to_string()).unwrap_or_default(),
        Err(_) => String::new(),
    }
}

/// The distance from `x` to the segment `s`.
pub fn seg_dist(s: [DVec2; 2], x: DVec2) -> f64 {
    let ab = s[1] - s[0];
    let t = ((x - s[0]).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
    (s[0] + t * ab - x).length()
}

/// Most copies an array makes.
pub const MAX_ARRAY: usize = 400;

/// The copies of `p` an array of `rows` × `cols` adds (`p` itself is the first, at row 0 and
/// column 0, and is not among them), offset by `spacing` in x per column and in y per row,
/// without boundary names (a copy's parts are named by its label). Refused when there would
/// be none or more than [`MAX_ARRAY`] in all, or the spacing is not finite.
pub fn array_copies(
    p: &Primitive,
    rows: usize,
    cols: usize,
    spacing: [f64; 2],
) -> Result<Vec<Primitive>, String> {
    let total = rows.saturating_mul(cols);
    if !(2..=MAX_ARRAY).contains(&total) {
        return Err(format!(
            "an array of {rows} × {cols}: 2 to {MAX_ARRAY} primitives in all"
        ));
    }
    if !spacing.iter().all(|s| s.is_finite()) || spacing == [0.0, 0.0] {
        return Err("the array's spacing must be finite and not zero".into());
    }
    let mut out = Vec::with_capacity(total - 1);
    for i in 0..rows {
        for j in 0..cols {
            if (i, j) == (0, 0) {
                continue;
            }
            let step = DVec2::new(j as f64 * spacing[0], i as f64 * spacing[1]);
            let Some(mut q) = drag_handle(p, Handle::Move, DVec2::ZERO, step) else {
                return Err("the array's copies would degenerate".into());
            };
            q.name.clear();
            q.sides.clear();
            out.push(q);
        }
    }
    Ok(out)
}

/// What the Measure mode says of its clicked points: the distance of the first two (with Δx,
/// Δy), and with a third the angle at the second between the first and the third.
pub fn measure_text(points: &[DVec2]) -> Option<String> {
    let [a, b, rest @ ..] = points else {
        return None;
    };
    let d = *b - *a;
    let mut t = format!(
        "distance = {}  (Δx = {}, Δy = {})",
        coordinate_text(d.length()),
        coordinate_text(d.x),
        coordinate_text(d.y)
    );
    if let Some(c) = rest.first() {
        let (u, v) = (*a - *b, *c - *b);
        if u.length() > 0.0 && v.length() > 0.0 {
            let angle = u.perp_dot(v).abs().atan2(u.dot(v)).to_degrees();
            t.push_str(&format!(
                ";  second leg = {};  angle at the 2nd point = {angle:.2}°",
                coordinate_text(v.length())
            ));
        }
    }
    Some(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use kmg_core::drawing::formula::parse;

    fn rect(min: [f64; 2], max: [f64; 2]) -> Primitive {
        Primitive::new("R1", PrimitiveShape::Rectangle { min, max })
    }

    fn shoelace(v: &[DVec2]) -> f64 {
        let n = v.len();
        0.5 * (0..n).map(|i| v[i].perp_dot(v[(i + 1) % n])).sum::<f64>()
    }

    #[test]
    fn coordinates_round_to_four_decimals_and_never_show_minus_zero() {
        assert_eq!(coordinate_text(-0.00001), "0.0000");
        assert_eq!(coordinate_text(1.23456), "1.2346");
        assert_eq!(coordinate_text(-2.5), "-2.5000");
    }

    #[test]
    fn outlines_are_the_shapes_boundaries() {
        let c = Primitive::new(
            "C1",
            PrimitiveShape::Circle {
                center: [1.0, -2.0],
                radius: 0.5,
            },
        );
        let o = outline(&c);
        assert_eq!(o.len(), 96);
        for v in &o {
            assert!(((*v - DVec2::new(1.0, -2.0)).length() - 0.5).abs() < 1e-12);
        }
        // A rotated rectangle keeps its area (counter-clockwise: positive).
        let mut r = rect([0.0, 0.0], [2.0, 1.0]);
        r.angle = 0.7;
        let o = outline(&r);
        assert_eq!(o.len(), 4);
        assert!((shoelace(&o) - 2.0).abs() < 1e-12);
        // An ellipse's points satisfy (x/a)² + (y/b)² = 1 in its own frame.
        let e = Primitive::new(
            "E1",
            PrimitiveShape::Ellipse {
                center: [0.0, 0.0],
                radii: [2.0, 1.0],
            },
        );
        for v in outline(&e) {
            assert!(((v.x / 2.0).powi(2) + v.y.powi(2) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn handles_sit_on_the_centre_the_corner_and_above_for_rotation() {
        let r = rect([0.0, 0.0], [2.0, 1.0]);
        let h = handles(&r);
        assert_eq!(h[0], (Handle::Move, DVec2::new(1.0, 0.5)));
        assert!(h.contains(&(Handle::Corner, DVec2::new(2.0, 1.0))));
        let (_, rot_at) = h
            .iter()
            .find(|(k, _)| *k == Handle::Rotate)
            .copied()
            .unwrap();
        assert!((rot_at.x - 1.0).abs() < 1e-12 && rot_at.y > 1.0);
        let c = Primitive::new(
            "C1",
            PrimitiveShape::Circle {
                center: [0.0, 0.0],
                radius: 1.0,
            },
        );
        let h = handles(&c);
        assert!(h.contains(&(Handle::Radius, DVec2::new(1.0, 0.0))));
        assert!(
            h.iter().all(|(k, _)| *k != Handle::Rotate),
            "a circle has no rotation"
        );
    }

    #[test]
    fn dragging_handles_moves_and_resizes() {
        let r = rect([0.0, 0.0], [2.0, 1.0]);
        let moved =
            drag_handle(&r, Handle::Move, DVec2::new(1.0, 1.0), DVec2::new(1.5, 0.0)).unwrap();
        assert_eq!(
            moved.shape,
            PrimitiveShape::Rectangle {
                min: [0.5, -1.0],
                max: [2.5, 0.0]
            }
        );
        let c = Primitive::new(
            "C1",
            PrimitiveShape::Circle {
                center: [0.0, 0.0],
                radius: 1.0,
            },
        );
        let grown = drag_handle(
            &c,
            Handle::Radius,
            DVec2::new(1.0, 0.0),
            DVec2::new(0.0, 3.0),
        )
        .unwrap();
        match grown.shape {
            PrimitiveShape::Circle { radius, .. } => assert!((radius - 3.0).abs() < 1e-12),
            other => panic!("{other:?}"),
        }
        // Dragged onto the centre, the circle would vanish: refused.
        assert!(drag_handle(&c, Handle::Radius, DVec2::new(1.0, 0.0), DVec2::ZERO).is_none());
    }

    #[test]
    fn rubber_bands_draw_the_tools_shapes_and_nothing_when_too_small() {
        let (a, b) = (DVec2::new(1.0, 2.0), DVec2::new(0.0, 0.0));
        assert_eq!(
            rubber_shape(Tool::Rectangle, a, b),
            Some(PrimitiveShape::Rectangle {
                min: [0.0, 0.0],
                max: [1.0, 2.0]
            })
        );
        assert_eq!(
            rubber_shape(Tool::RectangleCentre, a, b),
            Some(PrimitiveShape::Rectangle {
                min: [0.0, 0.0],
                max: [2.0, 4.0]
            })
        );
        // The square takes the larger extent, towards the drag.
        assert_eq!(
            rubber_shape(Tool::Square, a, DVec2::new(0.0, 2.5)),
            Some(PrimitiveShape::Square {
                min: [0.0, 2.0],
                side: 1.0
            })
        );
        assert_eq!(
            rubber_shape(Tool::Circle, DVec2::ZERO, DVec2::new(3.0, 4.0)),
            Some(PrimitiveShape::Circle {
                center: [0.0, 0.0],
                radius: 5.0
            })
        );
        assert_eq!(
            rubber_shape(Tool::Circle, a, a),
            None,
            "a click draws nothing"
        );
        assert_eq!(
            rubber_shape(Tool::Rectangle, a, DVec2::new(3.0, 2.0)),
            None,
            "no height"
        );
        assert_eq!(rubber_shape(Tool::Select, a, b), None);
        assert_eq!(rubber_shape(Tool::Polygon, a, b), None);
    }

    #[test]
    fn the_nearest_side_and_its_owner_are_picked() {
        let r = rect([0.0, 0.0], [2.0, 1.0]);
        let v = r.vertices();
        let i = nearest_side(&r, DVec2::new(2.1, 0.5)).unwrap() as usize;
        // The right edge: both ends at x = 2.
        assert_eq!((v[i].x, v[(i + 1) % 4].x), (2.0, 2.0));
        let c = Primitive::new(
            "C1",
            PrimitiveShape::Circle {
                center: [5.0, 0.0],
                radius: 1.0,
            },
        );
        assert_eq!(nearest_side(&c, DVec2::new(6.0, 0.0)), None);
        let d = Drawing::new(vec![r, c]);
        assert_eq!(
            side_of(&d, DVec2::new(5.0, 1.0)),
            Some(("C1".to_owned(), None))
        );
        assert_eq!(
            side_of(&d, DVec2::new(1.0, 1.0)).map(|k| k.0),
            Some("R1".to_owned())
        );
        assert!(
            (seg_dist([DVec2::ZERO, DVec2::new(2.0, 0.0)], DVec2::new(3.0, 4.0)) - 17f64.sqrt())
                .abs()
                < 1e-12
        );
    }

    #[test]
    fn an_array_offsets_copies_by_the_spacing_and_refuses_silly_sizes() {
        let c = Primitive::new(
            "C1",
            PrimitiveShape::Circle {
                center: [0.0, 0.0],
                radius: 0.1,
            },
        );
        let v = array_copies(&c, 2, 3, [0.5, 0.4]).unwrap();
        assert_eq!(v.len(), 5);
        let mut centres: Vec<[f64; 2]> = v.iter().map(|q| q.shape.center()).collect();
        centres.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let want = [[0.0, 0.4], [0.5, 0.0], [0.5, 0.4], [1.0, 0.0], [1.0, 0.4]];
        for (got, want) in centres.iter().zip(want) {
            assert!((got[0] - want[0]).abs() < 1e-12 && (got[1] - want[1]).abs() < 1e-12);
        }
        assert!(array_copies(&c, 1, 1, [1.0, 1.0]).is_err());
        assert!(array_copies(&c, 100, 100, [1.0, 1.0]).is_err());
        assert!(array_copies(&c, 2, 2, [f64::NAN, 1.0]).is_err());
        assert!(array_copies(&c, 2, 2, [0.0, 0.0]).is_err());
    }

    #[test]
    fn measure_says_the_distance_and_the_angle_at_the_second_point() {
        assert_eq!(measure_text(&[DVec2::ZERO]), None);
        let t = measure_text(&[DVec2::ZERO, DVec2::new(3.0, 4.0)]).unwrap();
        assert!(
            t.starts_with("distance = 5.0000  (Δx = 3.0000, Δy = 4.0000)"),
            "{t}"
        );
        // A right angle at (1, 0) between (0, 0) and (1, 2).
        let t = measure_text(&[DVec2::ZERO, DVec2::new(1.0, 0.0), DVec2::new(1.0, 2.0)]).unwrap();
        assert!(t.contains("second leg = 2.0000"), "{t}");
        assert!(t.contains("angle at the 2nd point = 90.00°"), "{t}");
        // 135° the other way round (the angle is unsigned).
        let t = measure_text(&[DVec2::new(1.0, 0.0), DVec2::ZERO, DVec2::new(-1.0, -1.0)]).unwrap();
        assert!(t.contains("= 135.00°"), "{t}");
    }

    #[test]
    fn a_label_leaves_the_formula_and_the_rest_stays() {
        let labels = ["R1", "C2"];
        let out = formula_without("R1 - C1 - C2", "C1", &labels);
        assert_eq!(
            parse(&out, &labels).unwrap(),
            parse("R1 - C2", &labels).unwrap()
        );
        let out = formula_without("R1 + C1", "C1", &["R1"]);
        assert_eq!(parse(&out, &["R1"]).unwrap(), parse("R1", &["R1"]).unwrap());
        // The first operand of a difference takes the whole difference with it.
        assert_eq!(formula_without("C1 - R1", "C1", &["R1"]), "");
        assert_eq!(formula_without("", "C1", &["R1"]), "");
    }
}
