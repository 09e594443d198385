//! SVG outlines: every path and basic shape (`rect`, `circle`, `ellipse`, `polygon`, ...) as
//! `usvg` resolves it (transforms, the viewBox and units applied), each subpath a closed
//! outline, curves flattened to the tolerance; y is flipped about the page so that the drawing
//! looks as it does in a viewer (SVG's y points down) and stays on the page (its bottom edge
//! at y = 0, its top at the page's height).

use glam::DVec2;
use usvg::tiny_skia_path::PathSegment;

use super::{ImportError, ImportOptions, MAX_TURN, Outline, source_tolerance};
use crate::drawing::Drawing;

/// Millimetres per SVG user unit after the viewBox (a CSS pixel).
const MM_PER_PX: f64 = 25.4 / 96.0;

/// One subpath in source units, before flattening.
enum Seg {
    Line(DVec2),
    Quad(DVec2, DVec2),
    Cubic(DVec2, DVec2, DVec2),
}

struct Subpath {
    what: String,
    start: DVec2,
    segs: Vec<Seg>,
    closed: bool,
}

/// The subpaths under `group`, with y flipped about the page (`height` its height): y up,
/// the page's bottom edge at y = 0, so that the outline sits where the page shows it.
fn collect(group: &usvg::Group, out: &mut Vec<Subpath>, count: &mut usize, height: f64) {
    for node in group.children() {
        match node {
            usvg::Node::Group(g) => collect(g, out, count, height),
            usvg::Node::Path(path) => {
                *count += 1;
                let id = path.id();
                let name = if id.is_empty() {
                    format!("path {count}")
                } else {
                    format!("path {count} (id {id:?})")
                };
                let ts = path.abs_transform();
                let map = |p: usvg::tiny_skia_path::Point| {
                    let (x, y) = (f64::from(p.x), f64::from(p.y));
                    DVec2::new(
                        x * f64::from(ts.sx) + y * f64::from(ts.kx) + f64::from(ts.tx),
                        height - (x * f64::from(ts.ky) + y * f64::from(ts.sy) + f64::from(ts.ty)),
                    )
                };
                let mut sub = 0;
                let mut cur: Option<Subpath> = None;
                for seg in path.data().segments() {
                    match seg {
                        PathSegment::MoveTo(p) => {
                            if let Some(s) = cur.take() {
                                out.push(s);
                            }
                            sub += 1;
                            cur = Some(Subpath {
                                what: format!("{name}, subpath {sub}"),
                                start: map(p),
                                segs: Vec::new(),
                                closed: false,
                            });
                        }
                        PathSegment::LineTo(p) => {
                            if let Some(s) = cur.as_mut() {
                                s.segs.push(Seg::Line(map(p)));
                            }
                        }
                        PathSegment::QuadTo(a, b) => {
                            if let Some(s) = cur.as_mut() {
                                s.segs.push(Seg::Quad(map(a), map(b)));
                            }
                        }
                        PathSegment::CubicTo(a, b, c) => {
                            if let Some(s) = cur.as_mut() {
                                s.segs.push(Seg::Cubic(map(a), map(b), map(c)));
                            }
                        }
                        PathSegment::Close => {
                            if let Some(mut s) = cur.take() {
                                s.closed = true;
                                out.push(s);
                            }
                        }
                    }
                }
                if let Some(s) = cur.take() {
                    out.push(s);
                }
            }
            // Images and text (text is not enabled) carry no outline.
            _ => {}
        }
    }
}

/// The total turn of a control polygon: a bound on the turn of its Bézier curve.
fn turn(ctrl: &[DVec2]) -> f64 {
    let legs: Vec<DVec2> = ctrl
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|l| l.length_squared() > 0.0)
        .collect();
    legs.windows(2).map(|w| w[0].angle_to(w[1]).abs()).sum()
}

/// The subpath as a polyline: chords within `tol` of the curves, each turning by at most
/// [`MAX_TURN`].
/// The subpath flattened, with the first vertex of each of its segments (a line, a Bézier:
/// the pieces of the outline).
fn flatten(s: &Subpath, tol: f64) -> (Vec<DVec2>, Vec<DVec2>) {
    let mut v = vec![s.start];
    let mut last = s.start;
    let mut starts = Vec::with_capacity(s.segs.len());
    for seg in &s.segs {
        starts.push(last);
        match *seg {
            Seg::Line(p) => {
                v.push(p);
                last = p;
            }
            Seg::Quad(c, p) => {
                let dd = (last - 2.0 * c + p).length();
                let n = ((dd / (4.0 * tol)).sqrt().ceil() as usize)
                    .max((turn(&[last, c, p]) / MAX_TURN).ceil() as usize)
                    .clamp(1, 10_000);
                for k in 1..=n {
                    let t = k as f64 / n as f64;
                    let u = 1.0 - t;
                    v.push(last * (u * u) + c * (2.0 * u * t) + p * (t * t));
                }
                last = p;
            }
            Seg::Cubic(c1, c2, p) => {
                let dd = (last - 2.0 * c1 + c2)
                    .length()
                    .max((c1 - 2.0 * c2 + p).length());
                let n = ((0.75 * dd / tol).sqrt().ceil() as usize)
                    .max((turn(&[last, c1, c2, p]) / MAX_TURN).ceil() as usize)
                    .clamp(1, 10_000);
                for k in 1..=n {
                    let t = k as f64 / n as f64;
                    let u = 1.0 - t;
                    v.push(
                        last * (u * u * u)
                            + c1 * (3.0 * u * u * t)
                            + c2 * (3.0 * u * t * t)
                            + p * (t * t * t),
                    );
                }
                last = p;
            }
        }
    }
    // The closing line (Z, or the implicit one) is a piece of its own.
    if last != s.start {
        starts.push(last);
    }
    (v, starts)
}

/// The closed outlines of an SVG document, in `options.unit` ([`super::Unit::Source`]: user
/// units after the viewBox, that is CSS pixels), not yet checked.
pub fn outlines(text: &str, options: &ImportOptions) -> Result<Vec<Outline>, ImportError> {
    outlines_and_pieces(text, options).map(|(o, _)| o)
}

/// [`outlines`] with the first vertex of each original piece of each outline.
fn outlines_and_pieces(
    text: &str,
    options: &ImportOptions,
) -> Result<(Vec<Outline>, Vec<Vec<DVec2>>), ImportError> {
    let tree =
        usvg::Tree::from_str(text, &usvg::Options::default()).map_err(|e| ImportError::Syntax {
            message: format!("not a usable SVG document: {e}"),
        })?;
    let mut subs = Vec::new();
    let height = f64::from(tree.size().height());
    collect(tree.root(), &mut subs, &mut 0, height);
    let scale = options.unit.millimetres().map_or(1.0, |mm| MM_PER_PX / mm);
    let extent = subs
        .iter()
        .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), s| {
            (lo.min(s.start), hi.max(s.start))
        });
    let mut extent = extent;
    for s in &subs {
        for seg in &s.segs {
            let p = match seg {
                Seg::Line(p) | Seg::Quad(_, p) | Seg::Cubic(_, _, p) => *p,
            };
            extent = (extent.0.min(p), extent.1.max(p));
        }
    }
    let tol = source_tolerance(options, scale, extent);
    let mut out = Vec::new();
    let mut pieces = Vec::new();
    for s in &subs {
        let (v, starts) = flatten(s, tol);
        let (first, last) = (v[0], v[v.len() - 1]);
        // f32 coordinates: ends within a few ulps of each other close the path.
        let close_eps = 1e-5 * (extent.1 - extent.0).length().max(f64::MIN_POSITIVE);
        if !s.closed && (first - last).length() > close_eps {
            return Err(ImportError::Outline {
                what: s.what.clone(),
                message: format!(
                    "the path is open: it starts at ({:.6}, {:.6}) and ends at ({:.6}, {:.6}); close it (Z) to use it as a boundary",
                    first.x * scale,
                    first.y * scale,
                    last.x * scale,
                    last.y * scale
                ),
            });
        }
        out.push(
            Outline::Polygon {
                what: s.what.clone(),
                vertices: v,
            }
            .scaled(scale),
        );
        pieces.push(starts.into_iter().map(|p| p * scale).collect());
    }
    Ok((out, pieces))
}

/// Imports an SVG document as a drawing ([`super::to_drawing`]).
pub fn read(text: &str, options: &ImportOptions) -> Result<Drawing, ImportError> {
    let (outlines, pieces) = outlines_and_pieces(text, options)?;
    super::to_drawing_with_pieces(outlines, &pieces)
}
