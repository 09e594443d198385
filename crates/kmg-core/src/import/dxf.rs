//! ASCII DXF outlines: `LINE`, `ARC`, `CIRCLE`, `LWPOLYLINE` and `POLYLINE` (with bulges) of
//! the `ENTITIES` section. Closed polylines and circles are outlines as they are; lines, arcs
//! and open polylines are chained end to end (ends within 1e-6 of the drawing's size) into
//! closed outlines. The unit comes from the header's `$INSUNITS`. Splines, ellipses and block
//! references are refused by name (explode or convert them first); text, dimensions, hatches
//! and other annotations are skipped.

use glam::DVec2;

use super::{ImportError, ImportOptions, Outline, arc_points, source_tolerance, to_drawing};
use crate::drawing::Drawing;

/// One group: its line in the file (of the code), the code and the value.
struct Group {
    line: usize,
    code: i32,
    value: String,
}

fn groups(text: &str) -> Result<Vec<Group>, ImportError> {
    if text.starts_with("AutoCAD Binary DXF") {
        return Err(ImportError::Syntax {
            message: "binary DXF is not supported; save the drawing as ASCII DXF".into(),
        });
    }
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::with_capacity(lines.len() / 2);
    let mut i = 0;
    while i + 1 < lines.len() {
        let c = lines[i].trim();
        if c.is_empty() && i + 1 == lines.len() - 1 && lines[i + 1].trim().is_empty() {
            break;
        }
        let code: i32 = c.parse().map_err(|_| ImportError::Syntax {
            message: format!("line {}: expected a DXF group code, found {c:?}", i + 1),
        })?;
        out.push(Group {
            line: i + 1,
            code,
            value: lines[i + 1].trim().to_owned(),
        });
        i += 2;
    }
    Ok(out)
}

/// An entity: its type, the line of its `0` group and its groups.
struct Entity<'a> {
    kind: &'a str,
    line: usize,
    groups: &'a [Group],
}

impl Entity<'_> {
    fn what(&self) -> String {
        format!("{} at line {}", self.kind, self.line)
    }

    fn num(&self, g: &Group) -> Result<f64, ImportError> {
        let v: f64 = g.value.parse().map_err(|_| ImportError::Syntax {
            message: format!(
                "line {}: {}: group {} must be a number, found {:?}",
                g.line + 1,
                self.what(),
                g.code,
                g.value
            ),
        })?;
        if !v.is_finite() {
            return Err(ImportError::Syntax {
                message: format!(
                    "line {}: {}: the number is not finite",
                    g.line + 1,
                    self.what()
                ),
            });
        }
        Ok(v)
    }

    /// The value of the first group `code`, or an error naming it.
    fn get(&self, code: i32) -> Result<f64, ImportError> {
        let g = self
            .groups
            .iter()
            .find(|g| g.code == code)
            .ok_or_else(|| ImportError::Syntax {
                message: format!("{}: group {code} is missing", self.what()),
            })?;
        self.num(g)
    }

    fn get_or(&self, code: i32, default: f64) -> Result<f64, ImportError> {
        match self.groups.iter().find(|g| g.code == code) {
            Some(g) => self.num(g),
            None => Ok(default),
        }
    }

    /// Whether the entity's extrusion direction is (0, 0, -1): its x is mirrored.
    fn mirrored(&self) -> Result<bool, ImportError> {
        Ok(self.get_or(230, 1.0)? < 0.0)
    }
}

/// A vertex of a polyline and the bulge of the segment that starts there.
#[derive(Clone, Copy)]
struct Vertex {
    p: DVec2,
    bulge: f64,
}

/// A polyline's points with its arcs flattened (`closed`: the last vertex joins the first).
fn polyline_points(v: &[Vertex], closed: bool, tol: f64) -> Vec<DVec2> {
    let mut out = Vec::new();
    if v.is_empty() {
        return out;
    }
    out.push(v[0].p);
    let n = v.len();
    let segs = if closed { n } else { n - 1 };
    for i in 0..segs {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if a.bulge == 0.0 || (b.p - a.p).length() == 0.0 {
            out.push(b.p);
            continue;
        }
        let theta = 4.0 * a.bulge.atan();
        let chord = b.p - a.p;
        let s = (1.0 - a.bulge * a.bulge) / (4.0 * a.bulge);
        let center = (a.p + b.p) * 0.5 + chord.perp() * s;
        let r = (a.p - center).length();
        let a0 = (a.p - center).to_angle();
        let mut pts = arc_points(center, r, a0, theta, tol);
        // The arc ends exactly at the next vertex.
        if let Some(last) = pts.last_mut() {
            *last = b.p;
        }
        out.extend(pts);
    }
    if closed {
        out.pop();
    }
    out
}

/// A piece to chain: points and where it comes from.
struct Piece {
    what: String,
    pts: Vec<DVec2>,
}

fn scale_for(insunits: Option<i64>, options: &ImportOptions) -> Result<f64, ImportError> {
    let Some(target) = options.unit.millimetres() else {
        return Ok(1.0);
    };
    let mm = match insunits {
        Some(1) => 25.4,
        Some(2) => 304.8,
        Some(4) => 1.0,
        Some(5) => 10.0,
        Some(6) => 1000.0,
        Some(7) => 1_000_000.0,
        other => {
            return Err(ImportError::Syntax {
                message: format!(
                    "the DXF file does not give a length unit ($INSUNITS is {}); import it in its own units (Unit::Source)",
                    other.map_or_else(|| "missing".to_owned(), |u| u.to_string())
                ),
            });
        }
    };
    Ok(mm / target)
}

/// The closed outlines of an ASCII DXF file, in `options.unit`, not yet checked.
pub fn outlines(text: &str, options: &ImportOptions) -> Result<Vec<Outline>, ImportError> {
    let gs = groups(text)?;
    // Sections.
    let mut insunits = None;
    let mut entities: Vec<Entity<'_>> = Vec::new();
    let mut i = 0;
    let mut section = String::new();
    while i < gs.len() {
        let g = &gs[i];
        if g.code == 0 && g.value == "SECTION" {
            section = gs
                .get(i + 1)
                .filter(|n| n.code == 2)
                .map(|n| n.value.clone())
                .unwrap_or_default();
            i += 2;
            continue;
        }
        if g.code == 0 && g.value == "ENDSEC" {
            section.clear();
            i += 1;
            continue;
        }
        if section == "HEADER" && g.code == 9 && g.value == "$INSUNITS" {
            if let Some(v) = gs.get(i + 1) {
                insunits = v.value.parse::<i64>().ok();
            }
            i += 2;
            continue;
        }
        if section == "ENTITIES" && g.code == 0 {
            let start = i;
            i += 1;
            while i < gs.len() && gs[i].code != 0 {
                i += 1;
            }
            entities.push(Entity {
                kind: gs[start].value.as_str(),
                line: gs[start].line,
                groups: &gs[start + 1..i],
            });
            continue;
        }
        i += 1;
    }
    let scale = scale_for(insunits, options)?;
    // A first pass for the extent (the default tolerance).
    let mut lo = DVec2::INFINITY;
    let mut hi = DVec2::NEG_INFINITY;
    for e in &entities {
        for g in e.groups {
            if matches!(g.code, 10 | 11)
                && let Ok(x) = g.value.parse::<f64>()
            {
                lo.x = lo.x.min(x);
                hi.x = hi.x.max(x);
            }
            if matches!(g.code, 20 | 21)
                && let Ok(y) = g.value.parse::<f64>()
            {
                lo.y = lo.y.min(y);
                hi.y = hi.y.max(y);
            }
            if g.code == 40
                && let Ok(r) = g.value.parse::<f64>()
                && r.is_finite()
            {
                // Circles and arcs reach r beyond their centre.
                lo -= DVec2::splat(r.abs());
                hi += DVec2::splat(r.abs());
            }
        }
    }
    let tol = source_tolerance(options, scale, (lo, hi));
    let diag = (hi - lo).length();
    let join_eps = if diag.is_finite() && diag > 0.0 {
        1e-6 * diag
    } else {
        1e-9
    };
    let mut out = Vec::new();
    let mut pieces: Vec<Piece> = Vec::new();
    let mut k = 0;
    while k < entities.len() {
        let e = &entities[k];
        k += 1;
        let mirror = |p: DVec2, m: bool| if m { DVec2::new(-p.x, p.y) } else { p };
        match e.kind {
            "LINE" => {
                let a = DVec2::new(e.get(10)?, e.get(20)?);
                let b = DVec2::new(e.get(11)?, e.get(21)?);
                pieces.push(Piece {
                    what: e.what(),
                    pts: vec![a, b],
                });
            }
            "CIRCLE" => {
                let m = e.mirrored()?;
                let c = mirror(DVec2::new(e.get(10)?, e.get(20)?), m);
                let r = e.get(40)?;
                if r <= 0.0 {
                    return Err(ImportError::Outline {
                        what: e.what(),
                        message: format!("the radius must be positive, got {r}"),
                    });
                }
                out.push(Outline::Circle {
                    what: e.what(),
                    center: c,
                    radius: r,
                });
            }
            "ARC" => {
                let m = e.mirrored()?;
                let c = DVec2::new(e.get(10)?, e.get(20)?);
                let r = e.get(40)?;
                if r <= 0.0 {
                    return Err(ImportError::Outline {
                        what: e.what(),
                        message: format!("the radius must be positive, got {r}"),
                    });
                }
                let a0 = e.get(50)?.to_radians();
                let a1 = e.get(51)?.to_radians();
                let mut sweep = (a1 - a0).rem_euclid(std::f64::consts::TAU);
                if sweep == 0.0 {
                    sweep = std::f64::consts::TAU;
                }
                let mut pts = vec![c + DVec2::from_angle(a0) * r];
                pts.extend(arc_points(c, r, a0, sweep, tol));
                let pts = pts.into_iter().map(|p| mirror(p, m)).collect();
                pieces.push(Piece {
                    what: e.what(),
                    pts,
                });
            }
            "LWPOLYLINE" => {
                let m = e.mirrored()?;
                let closed = (e.get_or(70, 0.0)? as i64) & 1 == 1;
                let mut v: Vec<Vertex> = Vec::new();
                for g in e.groups {
                    match g.code {
                        10 => v.push(Vertex {
                            p: DVec2::new(e.num(g)?, 0.0),
                            bulge: 0.0,
                        }),
                        20 => {
                            if let Some(last) = v.last_mut() {
                                last.p.y = e.num(g)?;
                            }
                        }
                        42 => {
                            if let Some(last) = v.last_mut() {
                                last.bulge = e.num(g)?;
                            }
                        }
                        _ => {}
                    }
                }
                let v: Vec<Vertex> = v
                    .into_iter()
                    .map(|x| Vertex {
                        p: mirror(x.p, m),
                        bulge: if m { -x.bulge } else { x.bulge },
                    })
                    .collect();
                polyline(e.what(), &v, closed, tol, &mut out, &mut pieces)?;
            }
            "POLYLINE" => {
                let closed = (e.get_or(70, 0.0)? as i64) & 1 == 1;
                let m = e.mirrored()?;
                let mut v = Vec::new();
                while k < entities.len() && entities[k].kind == "VERTEX" {
                    let ve = &entities[k];
                    v.push(Vertex {
                        p: mirror(DVec2::new(ve.get(10)?, ve.get(20)?), m),
                        bulge: ve.get_or(42, 0.0)? * if m { -1.0 } else { 1.0 },
                    });
                    k += 1;
                }
                if k < entities.len() && entities[k].kind == "SEQEND" {
                    k += 1;
                }
                polyline(e.what(), &v, closed, tol, &mut out, &mut pieces)?;
            }
            "SPLINE" | "ELLIPSE" | "INSERT" | "HELIX" => {
                return Err(ImportError::Outline {
                    what: e.what(),
                    message: format!(
                        "{} entities are not supported (LINE, LWPOLYLINE, POLYLINE, ARC and CIRCLE are); {}",
                        e.kind,
                        if e.kind == "INSERT" {
                            "explode the block reference"
                        } else {
                            "convert it to a polyline"
                        }
                    ),
                });
            }
            // Annotations and anything else without an outline.
            _ => {}
        }
    }
    out.extend(chain(pieces, join_eps)?);
    if scale != 1.0 {
        out = out.into_iter().map(|o| o.scaled(scale)).collect();
    }
    Ok(out)
}

fn polyline(
    what: String,
    v: &[Vertex],
    closed: bool,
    tol: f64,
    out: &mut Vec<Outline>,
    pieces: &mut Vec<Piece>,
) -> Result<(), ImportError> {
    if v.len() < 2 {
        return Err(ImportError::Outline {
            what,
            message: format!("the polyline has {} vertices", v.len()),
        });
    }
    let pts = polyline_points(v, closed, tol);
    if closed {
        out.push(Outline::Polygon {
            what,
            vertices: pts,
        });
    } else {
        pieces.push(Piece { what, pts });
    }
    Ok(())
}

/// Joins pieces end to end into closed outlines.
fn chain(pieces: Vec<Piece>, eps: f64) -> Result<Vec<Outline>, ImportError> {
    let mut used = vec![false; pieces.len()];
    let mut out = Vec::new();
    for s in 0..pieces.len() {
        if used[s] {
            continue;
        }
        used[s] = true;
        let mut pts = pieces[s].pts.clone();
        let mut whats = vec![pieces[s].what.clone()];
        loop {
            let (first, last) = (pts[0], pts[pts.len() - 1]);
            if pts.len() > 2 && (first - last).length() <= eps {
                pts.pop();
                break;
            }
            let next = (0..pieces.len()).find_map(|j| {
                if used[j] {
                    return None;
                }
                let p = &pieces[j].pts;
                if (p[0] - last).length() <= eps {
                    Some((j, false))
                } else if (p[p.len() - 1] - last).length() <= eps {
                    Some((j, true))
                } else {
                    None
                }
            });
            let Some((j, reversed)) = next else {
                return Err(ImportError::Outline {
                    what: describe(&whats),
                    message: format!(
                        "the outline is open: it ends at ({:.6}, {:.6}), where no other line or arc starts, {:.6} away from its start ({:.6}, {:.6})",
                        last.x,
                        last.y,
                        (last - first).length(),
                        first.x,
                        first.y
                    ),
                });
            };
            used[j] = true;
            whats.push(pieces[j].what.clone());
            let mut p = pieces[j].pts.clone();
            if reversed {
                p.reverse();
            }
            pts.extend_from_slice(&p[1..]);
        }
        out.push(Outline::Polygon {
            what: describe(&whats),
            vertices: pts,
        });
    }
    Ok(out)
}

fn describe(whats: &[String]) -> String {
    if whats.len() <= 3 {
        format!("the outline of {}", whats.join(", "))
    } else {
        format!(
            "the outline of {}, ... ({} entities)",
            whats[..3].join(", "),
            whats.len()
        )
    }
}

/// Imports an ASCII DXF file as a drawing ([`super::to_drawing`]).
pub fn read(text: &str, options: &ImportOptions) -> Result<Drawing, ImportError> {
    to_drawing(outlines(text, options)?)
}
