//! Draw and Boundary modes: primitives drawn with the mouse (rectangle from a corner or the
//! centre, square, circle, ellipse, polygon), snapping to a grid and to vertices, handles to
//! move, resize and rotate (the mesh follows live through `Mesher::set_geometry`), the set
//! formula, typed coordinates, and the boundary segments named by tag.
//!
//! Every change goes through [`StudioApp::act`] as an [`Action::Draw`]; each drawing edit is one
//! undo step ([`Command::SetDrawing`]), a whole handle drag included.

use std::collections::BTreeMap;

use egui::{Color32, Pos2, Stroke};
use kmg_core::DVec2;
use kmg_core::drawing::{Drawing, DrawingError, Primitive, PrimitiveShape};
use kmg_core::geometry::Distance;

use super::*;

/// What the viewport's mouse does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The mesh: fixed points, pan (part 2).
    Mesh,
    /// Drawing primitives.
    Draw,
    /// Selecting and naming boundary segments.
    Boundary,
}

/// The drawing tool of the Draw mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tool {
    /// Select a primitive; drag it or its handles.
    Select,
    /// A rectangle dragged from a corner to the opposite one.
    Rectangle,
    /// A rectangle dragged from its centre to a corner.
    RectangleCentre,
    /// A square dragged from a corner.
    Square,
    /// A circle dragged from its centre.
    Circle,
    /// An ellipse dragged from its centre to the corner of its box.
    Ellipse,
    /// A polygon: click the vertices, close on the first; Backspace removes the last.
    Polygon,
}

impl Tool {
    /// All tools, in toolbar order.
    pub const ALL: [Tool; 7] = [
        Tool::Select,
        Tool::Rectangle,
        Tool::RectangleCentre,
        Tool::Square,
        Tool::Circle,
        Tool::Ellipse,
        Tool::Polygon,
    ];

    /// The toolbar label.
    pub fn label(self) -> &'static str {
        match self {
            Tool::Select => "Select",
            Tool::Rectangle => "Rectangle",
            Tool::RectangleCentre => "Rectangle (centre)",
            Tool::Square => "Square",
            Tool::Circle => "Circle",
            Tool::Ellipse => "Ellipse",
            Tool::Polygon => "Polygon",
        }
    }
}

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

/// A drawing edit of [`Action::Draw`].
#[derive(Clone, Debug, PartialEq)]
pub enum DrawAction {
    /// Switch the viewport's mode.
    SetMode(Mode),
    /// Pick a tool.
    SetTool(Tool),
    /// The grid spacing (> 0).
    SetGrid(f64),
    /// Snap to the grid.
    SetSnapGrid(bool),
    /// Snap to the vertices and centres of the primitives.
    SetSnapVertices(bool),
    /// The primary button went down at this world point.
    Press(DVec2),
    /// The pointer moved (button down) to this world point.
    Drag(DVec2),
    /// The primary button went up here.
    Release(DVec2),
    /// Backspace: the polygon's last vertex goes.
    Backspace,
    /// Escape: the primitive being drawn is dropped.
    Escape,
    /// Select a primitive by label (`None`: none).
    Select(Option<String>),
    /// Delete the selected primitive.
    Delete,
    /// Apply the set formula (empty: the union of all).
    SetFormula(String),
    /// Replace a primitive (typed coordinates), found by its label.
    Replace(Primitive),
    /// Select the boundary segment nearest to this world point (`add`: Shift held, toggles).
    SelectSegment {
        /// Where.
        at: DVec2,
        /// Add to (or take from) the selection.
        add: bool,
    },
    /// Name the selected boundary segments.
    NameSelection(String),
    /// Ctrl+C: the selected primitive to the studio's clipboard.
    Copy,
    /// Ctrl+V: a copy of the clipboard's primitive, a grid step right and down, under a new
    /// label (selected).
    Paste,
    /// Ctrl+D: Copy then Paste of the selected primitive.
    Duplicate,
}

/// A handle being dragged.
#[derive(Clone, Debug, PartialEq)]
struct ShapeDrag {
    label: String,
    handle: Handle,
    start: DVec2,
    origin: Drawing,
    current: Option<Drawing>,
}

/// The state of the Draw and Boundary modes.
#[derive(Clone, Debug)]
pub struct DrawState {
    /// The viewport's mode.
    pub mode: Mode,
    /// The tool.
    pub tool: Tool,
    /// Grid spacing.
    pub grid: f64,
    /// Snap to the grid.
    pub snap_grid: bool,
    /// Snap to vertices.
    pub snap_vertices: bool,
    /// The selected primitive's label.
    pub selected: Option<String>,
    /// The snapped cursor in world coordinates (shown always).
    pub cursor: Option<DVec2>,
    /// The set formula as typed.
    pub formula_text: String,
    /// Why the typed formula was refused.
    pub formula_error: Option<String>,
    /// The selected boundary segments.
    pub segments: Vec<SideKey>,
    /// The name field of the Boundary mode.
    pub name_text: String,
    rubber: Option<(DVec2, DVec2)>,
    polygon: Vec<DVec2>,
    clipboard: Option<Primitive>,
    drag: Option<ShapeDrag>,
    pressed: bool,
    boundary: (u64, Vec<([DVec2; 2], SideKey)>),
}

impl Default for DrawState {
    fn default() -> Self {
        Self {
            mode: Mode::Mesh,
            tool: Tool::Rectangle,
            grid: 0.1,
            snap_grid: true,
            snap_vertices: true,
            selected: None,
            cursor: None,
            formula_text: String::new(),
            formula_error: None,
            segments: Vec::new(),
            name_text: String::new(),
            rubber: None,
            polygon: Vec::new(),
            clipboard: None,
            drag: None,
            pressed: false,
            boundary: (u64::MAX, Vec::new()),
        }
    }
}

const PALETTE: [Color32; 10] = [
    Color32::from_rgb(31, 119, 180),
    Color32::from_rgb(255, 127, 14),
    Color32::from_rgb(44, 160, 44),
    Color32::from_rgb(214, 39, 40),
    Color32::from_rgb(148, 103, 189),
    Color32::from_rgb(140, 86, 75),
    Color32::from_rgb(227, 119, 194),
    Color32::from_rgb(127, 127, 127),
    Color32::from_rgb(188, 189, 34),
    Color32::from_rgb(23, 190, 207),
];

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

impl StudioApp {
    /// The drawing being edited (`None` when the scene is not a drawing).
    pub fn drawing(&self) -> Option<&Drawing> {
        let s = self.session.settings();
        if s.is_drawing() {
            s.file.drawing.as_ref()
        } else {
            None
        }
    }

    /// The Draw / Boundary modes' state.
    pub fn draw_state(&self) -> &DrawState {
        &self.drawing
    }

    /// The Draw / Boundary modes' state, to change (the name field, say).
    pub fn draw_state_mut(&mut self) -> &mut DrawState {
        &mut self.drawing
    }

    /// Applies a new drawing as one undo step; refusals show in the formula's place and the
    /// status line.
    fn commit_drawing(&mut self, d: Drawing) -> bool {
        self.commit_command(Command::SetDrawing(Box::new(d)))
    }

    /// [`StudioApp::commit_drawing`] with the command that carries the drawing (through
    /// [`StudioApp::command`]: the h0 field follows, the mesh runs to convergence).
    fn commit_command(&mut self, command: Command) -> bool {
        let first = self.drawing().is_none();
        match self.command(command, false) {
            Ok(()) => {
                self.drawing.formula_error = None;
                if first {
                    self.needs_fit = true;
                    self.pending_steps = 0;
                }
                if let Some(d) = self.drawing() {
                    self.drawing.formula_text = d.formula.clone();
                }
                true
            }
            Err(e) => {
                self.fail(format!("drawing refused: {e}"));
                false
            }
        }
    }

    /// Whether a handle of the drawing is being dragged.
    pub(crate) fn drawing_dragged(&self) -> bool {
        self.drawing.drag.is_some()
    }

    fn snap(&self, w: DVec2) -> DVec2 {
        let st = &self.drawing;
        if st.snap_vertices {
            let r = f64::from(GRAB_RADIUS) / self.view.scale.max(1e-300);
            let mut best: Option<(DVec2, f64)> = None;
            let mut consider = |v: DVec2| {
                let l = (v - w).length();
                if l <= r && best.is_none_or(|b| l < b.1) {
                    best = Some((v, l));
                }
            };
            if let Some(d) = self.drawing() {
                for p in &d.primitives {
                    p.vertices().into_iter().for_each(&mut consider);
                    consider(DVec2::from(p.shape.center()));
                }
            }
            st.polygon.iter().copied().for_each(&mut consider);
            if let Some((v, _)) = best {
                return v;
            }
        }
        if st.snap_grid && st.grid.is_finite() && st.grid > 0.0 {
            let g = st.grid;
            return DVec2::new((w.x / g).round() * g, (w.y / g).round() * g);
        }
        w
    }

    fn add_primitive(&mut self, shape: PrimitiveShape) {
        self.add_whole_primitive(Primitive::new("new", shape));
    }

    /// Adds `p` under the drawing's next label for its kind (joined to a set formula by `+`),
    /// selected, as one undo step.
    fn add_whole_primitive(&mut self, mut p: Primitive) {
        let mut d = self
            .drawing()
            .cloned()
            .unwrap_or_else(|| Drawing::new(Vec::new()));
        let label = d.next_label(&p.shape);
        if !d.formula.trim().is_empty() {
            d.formula = format!("{} + {label}", d.formula.trim());
        }
        p.label = label.clone();
        d.primitives.push(p);
        if self.commit_drawing(d) {
            self.drawing.selected = Some(label.clone());
            self.note(format!("drew {label}"));
        }
    }

    /// File ▸ Import outline: the SVG or DXF outline, in millimetres, becomes the drawing (one
    /// undo step);
    /// what cannot be used (an open path, a self-crossing outline) is said in the status line.
    pub(crate) fn import_outline(&mut self, path: &std::path::Path) {
        // Millimetres: an SVG's own units are CSS pixels.
        let options = kmg_core::import::ImportOptions::default()
            .with_unit(kmg_core::import::Unit::Millimetre);
        match kmg_core::import::load(path, &options) {
            Ok(d) => {
                let n = d.primitives.len();
                // A fresh, untitled scene named after the file: the old one's size choices,
                // h0 and description are not the outline's.
                let name = crate::files::stem(path);
                if self.commit_command(Command::ImportDrawing(Box::new(d), name)) {
                    self.scene_path = None;
                    self.needs_fit = true;
                    self.drawing.selected = None;
                    self.drawing.segments.clear();
                    if self.drawing.mode == Mode::Mesh {
                        self.drawing.mode = Mode::Draw;
                    }
                    self.note(format!("imported {n} outline(s) from {}", path.display()));
                }
            }
            Err(e) => self.fail(format!("cannot import {}: {e}", path.display())),
        }
    }

    /// Handles one [`DrawAction`] (from [`StudioApp::act`]).
    pub(crate) fn draw_act(&mut self, a: DrawAction) {
        let grab = f64::from(GRAB_RADIUS) / self.view.scale.max(1e-300);
        match a {
            DrawAction::SetMode(m) => {
                self.drawing.mode = m;
                self.drawing.rubber = None;
                self.drawing.polygon.clear();
                self.drawing.drag = None;
                self.drawing.pressed = false;
                if let Some(d) = self.drawing() {
                    self.drawing.formula_text = d.formula.clone();
                }
            }
            DrawAction::SetTool(t) => {
                self.drawing.tool = t;
                self.drawing.polygon.clear();
                self.drawing.rubber = None;
            }
            DrawAction::SetGrid(g) => {
                if g.is_finite() && g > 0.0 {
                    self.drawing.grid = g;
                } else {
                    self.fail(format!("grid spacing {g}: must be a positive number"));
                }
            }
            DrawAction::SetSnapGrid(b) => self.drawing.snap_grid = b,
            DrawAction::SetSnapVertices(b) => self.drawing.snap_vertices = b,
            DrawAction::Press(w) => {
                self.drawing.pressed = true;
                let s = self.snap(w);
                match self.drawing.tool {
                    Tool::Select => self.grab(w, grab),
                    Tool::Polygon => {
                        let poly = &mut self.drawing.polygon;
                        if poly.len() >= 3 && (poly[0] - s).length() <= grab {
                            let vertices = poly.iter().map(|v| [v.x, v.y]).collect();
                            poly.clear();
                            self.add_primitive(PrimitiveShape::Polygon { vertices });
                        } else if poly.last() != Some(&s) {
                            poly.push(s);
                        }
                    }
                    _ => self.drawing.rubber = Some((s, s)),
                }
            }
            DrawAction::Drag(w) => {
                let s = self.snap(w);
                if let Some((a, _)) = self.drawing.rubber {
                    self.drawing.rubber = Some((a, s));
                }
                self.drag_to(s);
            }
            DrawAction::Release(w) => {
                self.drawing.pressed = false;
                let s = self.snap(w);
                if let Some((a, _)) = self.drawing.rubber.take() {
                    match rubber_shape(self.drawing.tool, a, s) {
                        Some(shape) => self.add_primitive(shape),
                        None => self.note("drag to draw: the shape was too small"),
                    }
                }
                self.drag_to(s);
                if let Some(drag) = self.drawing.drag.take()
                    && let Some(current) = drag.current
                    && current != drag.origin
                {
                    // One undo step for the whole drag; the mesh runs on to convergence.
                    self.session.record(Edit {
                        forward: Command::SetDrawing(Box::new(current)),
                        inverse: Command::SetDrawing(Box::new(drag.origin)),
                    });
                    self.follow();
                }
            }
            DrawAction::Backspace => {
                self.drawing.polygon.pop();
            }
            DrawAction::Escape => {
                self.drawing.polygon.clear();
                self.drawing.rubber = None;
            }
            DrawAction::Select(l) => self.drawing.selected = l,
            DrawAction::Delete => {
                let (Some(label), Some(d)) = (self.drawing.selected.clone(), self.drawing()) else {
                    self.note("select a primitive to delete");
                    return;
                };
                let mut d = d.clone();
                d.primitives.retain(|p| p.label != label);
                if d.primitives.is_empty() {
                    self.fail("a drawing keeps at least one primitive");
                    return;
                }
                // The deleted label leaves the formula; the rest of it stays.
                let formula = formula_without(&d.formula, &label, &d.labels());
                d.formula = formula;
                if self.commit_drawing(d) {
                    self.drawing.selected = None;
                    self.note(format!("deleted {label}"));
                }
            }
            DrawAction::SetFormula(text) => {
                let Some(d) = self.drawing() else {
                    self.drawing.formula_error = Some("draw a primitive first".into());
                    return;
                };
                let mut d = d.clone();
                d.formula = text.trim().to_owned();
                self.drawing.formula_text = text;
                if let Err(e) = d.parsed_formula() {
                    self.drawing.formula_error = Some(match e {
                        DrawingError::Formula { error, .. } => error.to_string(),
                        other => other.to_string(),
                    });
                    return;
                }
                if !self.commit_drawing(d) {
                    self.drawing.formula_error = self
                        .session
                        .error()
                        .map(|e| e.to_string())
                        .or_else(|| self.message().map(|(m, _)| m.to_owned()));
                }
            }
            DrawAction::Replace(p) => {
                let Some(d) = self.drawing() else { return };
                let mut d = d.clone();
                let Some(slot) = d.primitives.iter_mut().find(|q| q.label == p.label) else {
                    return;
                };
                if *slot == p {
                    return;
                }
                *slot = p;
                self.commit_drawing(d);
            }
            DrawAction::SelectSegment { at, add } => {
                self.refresh_boundary();
                let r = 1.5 * grab;
                let hit = self
                    .drawing
                    .boundary
                    .1
                    .iter()
                    .map(|(s, k)| (seg_dist(*s, at), k))
                    .filter(|(l, _)| *l <= r)
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(_, k)| k.clone());
                let sel = &mut self.drawing.segments;
                match (hit, add) {
                    (Some(k), true) => {
                        if let Some(i) = sel.iter().position(|x| *x == k) {
                            sel.remove(i);
                        } else {
                            sel.push(k);
                        }
                    }
                    (Some(k), false) => *sel = vec![k],
                    (None, false) => sel.clear(),
                    (None, true) => {}
                }
            }
            DrawAction::Copy => {
                let p = self
                    .drawing
                    .selected
                    .as_ref()
                    .and_then(|l| self.drawing()?.primitive(l))
                    .cloned();
                match p {
                    Some(p) => {
                        self.note(format!("copied {}", p.label));
                        self.drawing.clipboard = Some(p);
                    }
                    None => self.note("select a primitive to copy"),
                }
            }
            DrawAction::Paste => {
                let Some(p) = self.drawing.clipboard.clone() else {
                    self.note("nothing to paste: copy a primitive first (Ctrl+C)");
                    return;
                };
                let g = self.drawing.grid;
                let step = DVec2::new(g, -g);
                let Some(mut q) = drag_handle(&p, Handle::Move, DVec2::ZERO, step) else {
                    return;
                };
                // The copy gets its own names (those of the label).
                q.name.clear();
                q.sides.clear();
                self.add_whole_primitive(q.clone());
                // The next paste lands a step further.
                self.drawing.clipboard = Some(q);
            }
            DrawAction::Duplicate => {
                self.draw_act(DrawAction::Copy);
                if self.drawing.clipboard.is_some() {
                    self.draw_act(DrawAction::Paste);
                }
            }
            DrawAction::NameSelection(name) => {
                let name = name.trim().to_owned();
                if name.is_empty() || name.contains('"') {
                    self.fail("a boundary name is a non-empty text without quotes");
                    return;
                }
                let Some(d) = self.drawing() else { return };
                if self.drawing.segments.is_empty() {
                    self.note("click boundary segments first (Shift-click adds)");
                    return;
                }
                let mut d = d.clone();
                for (label, side) in &self.drawing.segments {
                    if let Some(p) = d.primitives.iter_mut().find(|p| &p.label == label) {
                        match side {
                            Some(i) => {
                                // Every side of the piece (an imported arc, say).
                                for j in p.piece_sides(*i) {
                                    p.sides.insert(j, name.clone());
                                }
                            }
                            None => p.name = name.clone(),
                        }
                    }
                }
                if self.commit_command(Command::RenameDrawing(Box::new(d))) {
                    self.note(format!(
                        "named {} segment(s) {name:?}",
                        self.drawing.segments.len()
                    ));
                }
            }
        }
    }

    /// Select-tool press: a handle of the selected primitive, else the topmost primitive
    /// under the pointer (dragged by its body), else nothing.
    fn grab(&mut self, w: DVec2, grab: f64) {
        let Some(d) = self.drawing().cloned() else {
            return;
        };
        let sel = self.drawing.selected.as_ref().and_then(|l| d.primitive(l));
        let handle = sel.and_then(|p| {
            handles(p)
                .into_iter()
                .filter(|(h, _)| *h != Handle::Move)
                .map(|(h, at)| (h, (at - w).length()))
                .filter(|(_, l)| *l <= grab)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(h, _)| (p.label.clone(), h))
        });
        let picked = handle.or_else(|| {
            d.primitives
                .iter()
                .rev()
                .find(|p| p.to_shape().distance(w) <= grab * 0.5)
                .map(|p| (p.label.clone(), Handle::Move))
        });
        match picked {
            Some((label, handle)) => {
                self.drawing.selected = Some(label.clone());
                let start = if handle == Handle::Move {
                    self.snap(w)
                } else {
                    w
                };
                self.drawing.drag = Some(ShapeDrag {
                    label,
                    handle,
                    start,
                    origin: d,
                    current: None,
                });
            }
            None => self.drawing.selected = None,
        }
    }

    /// A handle drag to `to`: the new drawing goes to the mesher live (not recorded).
    fn drag_to(&mut self, to: DVec2) {
        let Some(drag) = self.drawing.drag.as_ref() else {
            return;
        };
        let Some(p) = drag.origin.primitive(&drag.label) else {
            return;
        };
        let Some(q) = drag_handle(p, drag.handle, drag.start, to) else {
            return;
        };
        let mut d = drag.origin.clone();
        if let Some(slot) = d.primitives.iter_mut().find(|x| x.label == q.label) {
            *slot = q;
        }
        let shown = drag.current.as_ref().unwrap_or(&drag.origin);
        if *shown == d {
            return;
        }
        match self
            .session
            .apply_unrecorded(Command::DragDrawing(Box::new(d.clone())))
        {
            Ok(()) => {
                if let Some(drag) = self.drawing.drag.as_mut() {
                    drag.current = Some(d);
                }
            }
            Err(e) => self.fail(format!("not there: {e}")),
        }
    }

    /// The boundary edges of the shown mesh with the primitive side each belongs to.
    fn refresh_boundary(&mut self) {
        let version = self.session.version();
        if self.drawing.boundary.0 == version {
            return;
        }
        let mut out = Vec::new();
        if let (Some(shown), Some(d)) = (self.session.shown(), self.drawing()) {
            let mut count: BTreeMap<(u32, u32), u32> = BTreeMap::new();
            for t in shown.triangles {
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    *count.entry((a.min(b), a.max(b))).or_default() += 1;
                }
            }
            for ((a, b), n) in count {
                if n != 1 {
                    continue;
                }
                let (Some(&pa), Some(&pb)) =
                    (shown.points.get(a as usize), shown.points.get(b as usize))
                else {
                    continue;
                };
                if let Some(k) = side_of(d, 0.5 * (pa + pb)) {
                    out.push(([pa, pb], k));
                }
            }
        }
        self.drawing.boundary = (version, out);
    }

    /// The shown mesh's boundary edges with the primitive side each belongs to (what the
    /// Boundary mode colours and picks).
    pub fn boundary_segments(&mut self) -> &[([DVec2; 2], SideKey)] {
        self.refresh_boundary();
        &self.drawing.boundary.1
    }

    /// The boundary names in use and their colours (the Boundary mode's legend).
    pub fn boundary_legend(&self) -> Vec<(String, Color32)> {
        let Some(d) = self.drawing() else {
            return Vec::new();
        };
        let mut names: Vec<String> = d.primitives.iter().flat_map(|p| p.leaf_names()).collect();
        names.sort();
        names.dedup();
        names
            .into_iter()
            .enumerate()
            .map(|(i, n)| (n, PALETTE[i % PALETTE.len()]))
            .collect()
    }

    /// The top toolbar: the mode, the tools, the grid, snapping and the cursor's (x, y).
    pub(crate) fn draw_toolbar_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let mode = self.drawing.mode;
            for (m, l) in [
                (Mode::Mesh, "Mesh mode"),
                (Mode::Draw, "Draw mode"),
                (Mode::Boundary, "Boundary mode"),
            ] {
                if ui.selectable_label(mode == m, l).clicked() && mode != m {
                    self.push(Action::Draw(DrawAction::SetMode(m)));
                }
            }
            ui.separator();
            if mode == Mode::Draw {
                for t in Tool::ALL {
                    if ui
                        .selectable_label(self.drawing.tool == t, t.label())
                        .clicked()
                    {
                        self.push(Action::Draw(DrawAction::SetTool(t)));
                    }
                }
                ui.separator();
                let mut g = self.drawing.snap_grid;
                if ui.checkbox(&mut g, "grid").changed() {
                    self.push(Action::Draw(DrawAction::SetSnapGrid(g)));
                }
                let mut spacing = self.drawing.grid;
                if ui
                    .add(
                        egui::DragValue::new(&mut spacing)
                            .speed(0.01)
                            .range(1e-6..=1e6),
                    )
                    .on_hover_text("grid spacing")
                    .changed()
                {
                    self.push(Action::Draw(DrawAction::SetGrid(spacing)));
                }
                let mut v = self.drawing.snap_vertices;
                if ui.checkbox(&mut v, "snap to vertices").changed() {
                    self.push(Action::Draw(DrawAction::SetSnapVertices(v)));
                }
                if ui.button("Delete").clicked() {
                    self.push(Action::Draw(DrawAction::Delete));
                }
                ui.separator();
            }
            if mode != Mode::Mesh {
                let text = match self.drawing.cursor {
                    Some(c) => format!(
                        "(x, y) = ({}, {})",
                        coordinate_text(c.x),
                        coordinate_text(c.y)
                    ),
                    None => "(x, y) = –".to_owned(),
                };
                ui.monospace(text);
            }
        });
    }

    /// The left panel of the Draw / Boundary modes: the formula with its error, the
    /// primitives, the typed coordinates of the selected one, the boundary names.
    pub(crate) fn drawing_panel_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Drawing");
        let Some(d) = self.drawing().cloned() else {
            ui.label("Draw a primitive: the drawing replaces the scene's domain.");
            return;
        };
        ui.label("Set formula (+ union, * intersection, − difference):");
        let r = ui.add(
            egui::TextEdit::singleline(&mut self.drawing.formula_text)
                .hint_text("union of all")
                .desired_width(f32::INFINITY),
        );
        let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        if enter || ui.button("Apply formula").clicked() {
            let t = self.drawing.formula_text.clone();
            self.push(Action::Draw(DrawAction::SetFormula(t)));
        }
        if let Some(e) = &self.drawing.formula_error {
            ui.colored_label(crate::colormap::BAD_RED, e);
        }
        ui.separator();
        ui.label("Primitives:");
        // A list of its own height: the typed coordinates below stay where they are as it
        // grows.
        egui::ScrollArea::vertical()
            .id_salt("primitives list")
            .max_height(140.0)
            .min_scrolled_height(140.0)
            .auto_shrink([false, false])
            .show(ui, |ui| {
                for p in &d.primitives {
                    let sel = self.drawing.selected.as_deref() == Some(p.label.as_str());
                    if ui.selectable_label(sel, &p.label).clicked() {
                        self.push(Action::Draw(DrawAction::Select(Some(p.label.clone()))));
                    }
                }
            });
        if let Some(p) = self.drawing.selected.as_ref().and_then(|l| d.primitive(l)) {
            ui.separator();
            ui.label(format!("{} — typed coordinates", p.label));
            let mut q = p.clone();
            egui::Grid::new("primitive fields").show(ui, |ui| {
                let field = |ui: &mut egui::Ui, name: &str, v: &mut f64| {
                    ui.label(name);
                    ui.add(egui::DragValue::new(v).speed(0.01).max_decimals(6));
                    ui.end_row();
                };
                match &mut q.shape {
                    PrimitiveShape::Rectangle { min, max } => {
                        field(ui, "x min", &mut min[0]);
                        field(ui, "y min", &mut min[1]);
                        field(ui, "x max", &mut max[0]);
                        field(ui, "y max", &mut max[1]);
                    }
                    PrimitiveShape::Square { min, side } => {
                        field(ui, "x min", &mut min[0]);
                        field(ui, "y min", &mut min[1]);
                        field(ui, "side", side);
                    }
                    PrimitiveShape::Circle { center, radius } => {
                        field(ui, "x", &mut center[0]);
                        field(ui, "y", &mut center[1]);
                        field(ui, "radius", radius);
                    }
                    PrimitiveShape::Ellipse { center, radii } => {
                        field(ui, "x", &mut center[0]);
                        field(ui, "y", &mut center[1]);
                        field(ui, "a", &mut radii[0]);
                        field(ui, "b", &mut radii[1]);
                    }
                    PrimitiveShape::Polygon { vertices } => {
                        for (i, v) in vertices.iter_mut().enumerate() {
                            field(ui, &format!("x{i}"), &mut v[0]);
                            field(ui, &format!("y{i}"), &mut v[1]);
                        }
                    }
                }
                let mut deg = q.angle.to_degrees();
                field(ui, "angle °", &mut deg);
                q.angle = deg.to_radians();
            });
            if q != *p && q.check_fields() {
                self.push(Action::Draw(DrawAction::Replace(q)));
            }
        }
        if self.drawing.mode == Mode::Boundary {
            ui.separator();
            ui.label("Boundary names (click a segment, Shift-click adds):");
            for (n, c) in self.boundary_legend() {
                ui.horizontal(|ui| {
                    let (r, _) =
                        ui.allocate_exact_size(egui::vec2(18.0, 10.0), egui::Sense::hover());
                    ui.painter().rect_filled(r, 2.0, c);
                    ui.label(n);
                });
            }
            let sel: Vec<String> = self
                .drawing
                .segments
                .iter()
                .map(|k| match k.1 {
                    Some(i) => format!("{} side {i}", k.0),
                    None => k.0.clone(),
                })
                .collect();
            ui.label(if sel.is_empty() {
                "selected: none".to_owned()
            } else {
                format!("selected: {}", sel.join(", "))
            });
            ui.horizontal(|ui| {
                let label = ui.label("Boundary name");
                let r = ui
                    .add(
                        egui::TextEdit::singleline(&mut self.drawing.name_text)
                            .hint_text("name")
                            .desired_width(120.0),
                    )
                    .labelled_by(label.id);
                let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
                if ui.button("Name").clicked() || enter {
                    let n = self.drawing.name_text.clone();
                    self.push(Action::Draw(DrawAction::NameSelection(n)));
                }
            });
        }
    }

    /// The mouse in the Draw and Boundary modes (secondary or middle drag pans).
    pub(crate) fn draw_input_ui(&mut self, ui: &egui::Ui, response: &egui::Response) {
        let (pressed, released, pos, shift) = ui.input(|i| {
            (
                i.pointer.primary_pressed(),
                i.pointer.primary_released(),
                i.pointer.latest_pos(),
                i.modifiers.shift
                    || i.events.iter().any(|e| {
                        matches!(e, egui::Event::PointerButton { modifiers, .. } if modifiers.shift)
                    }),
            )
        });
        if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
        {
            self.view.pan(response.drag_delta());
            self.auto_fit = false;
        }
        let world = pos.map(|p| self.view.world_from_screen(p));
        self.drawing.cursor = world.filter(|_| response.hovered()).map(|w| self.snap(w));
        let Some(w) = world else { return };
        let typing = ui.ctx().memory(|m| m.focused().is_some());
        if self.drawing.mode == Mode::Boundary {
            if response.clicked() {
                self.act(Action::Draw(DrawAction::SelectSegment {
                    at: w,
                    add: shift,
                }));
            }
            return;
        }
        // A press and its release can come in one frame (a quick click at a low frame
        // rate): both are handled, so that no rubber band is left armed.
        if pressed && response.hovered() {
            self.act(Action::Draw(DrawAction::Press(w)));
        }
        if released && self.drawing.pressed {
            self.act(Action::Draw(DrawAction::Release(w)));
        } else if self.drawing.pressed && !pressed {
            self.act(Action::Draw(DrawAction::Drag(w)));
        }
        if !typing {
            let (back, esc, del) = ui.input(|i| {
                (
                    i.key_pressed(egui::Key::Backspace),
                    i.key_pressed(egui::Key::Escape),
                    i.key_pressed(egui::Key::Delete),
                )
            });
            if back {
                self.act(Action::Draw(DrawAction::Backspace));
            }
            if esc {
                self.act(Action::Draw(DrawAction::Escape));
            }
            if del && self.drawing.selected.is_some() && self.drawing.polygon.is_empty() {
                self.act(Action::Draw(DrawAction::Delete));
            }
            // Ctrl+C / Ctrl+V arrive as the Copy and Paste events of the platform (as keys
            // in some integrations); Ctrl+D as a key.
            let (copy, paste, dup) = ui.ctx().input_mut(|i| {
                let key = |i: &mut egui::InputState, k| {
                    i.consume_shortcut(&egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, k))
                };
                let copy =
                    key(i, egui::Key::C) || i.events.iter().any(|e| matches!(e, egui::Event::Copy));
                let paste = key(i, egui::Key::V)
                    || i.events.iter().any(|e| matches!(e, egui::Event::Paste(_)));
                (copy, paste, key(i, egui::Key::D))
            });
            if copy {
                self.act(Action::Draw(DrawAction::Copy));
            }
            if paste {
                self.act(Action::Draw(DrawAction::Paste));
            }
            if dup {
                self.act(Action::Draw(DrawAction::Duplicate));
            }
        }
    }

    /// The drawing over the mesh: the grid, the primitives with their labels, the selected
    /// one's handles, the shape being drawn; in Boundary mode the boundary coloured by name.
    pub(crate) fn draw_overlay_ui(&mut self, painter: &egui::Painter) {
        let mode = self.drawing.mode;
        if mode == Mode::Mesh {
            return;
        }
        let rect = painter.clip_rect();
        let view = self.view;
        let to = |v: DVec2| -> Pos2 { view.screen_from_world(v) };
        if mode == Mode::Draw && self.drawing.snap_grid {
            let g = self.drawing.grid;
            let px = g * self.view.scale;
            if px >= 8.0 {
                let a = self.view.world_from_screen(rect.left_bottom());
                let b = self.view.world_from_screen(rect.right_top());
                let stroke = Stroke::new(1.0, Color32::from_black_alpha(22));
                let (x0, x1) = ((a.x / g).floor() as i64, (b.x / g).ceil() as i64);
                let (y0, y1) = ((a.y / g).floor() as i64, (b.y / g).ceil() as i64);
                if (x1 - x0) < 2000 && (y1 - y0) < 2000 {
                    for i in x0..=x1 {
                        let x = to(DVec2::new(i as f64 * g, 0.0)).x;
                        painter.vline(x, rect.y_range(), stroke);
                    }
                    for j in y0..=y1 {
                        let y = to(DVec2::new(0.0, j as f64 * g)).y;
                        painter.hline(rect.x_range(), y, stroke);
                    }
                }
            }
        }
        let d = self.drawing().cloned();
        if mode == Mode::Boundary {
            self.refresh_boundary();
            if let Some(d) = &d {
                let legend = self.boundary_legend();
                for (seg, key) in &self.drawing.boundary.1 {
                    let name = side_name(d, key);
                    let c = legend
                        .iter()
                        .find(|(n, _)| *n == name)
                        .map_or(Color32::BLACK, |x| x.1);
                    let sel = self.drawing.segments.contains(key);
                    if sel {
                        painter.line_segment(
                            [to(seg[0]), to(seg[1])],
                            Stroke::new(7.0, Color32::BLACK),
                        );
                    }
                    painter.line_segment([to(seg[0]), to(seg[1])], Stroke::new(4.0, c));
                }
                // The legend, top right.
                let font = egui::FontId::proportional(13.0);
                let mut y = rect.top() + 8.0;
                for (n, c) in &legend {
                    let x = rect.right() - 160.0;
                    painter.rect_filled(
                        egui::Rect::from_min_size(Pos2::new(x, y + 3.0), egui::vec2(18.0, 8.0)),
                        2.0,
                        *c,
                    );
                    painter.text(
                        Pos2::new(x + 24.0, y),
                        egui::Align2::LEFT_TOP,
                        n,
                        font.clone(),
                        Color32::BLACK,
                    );
                    y += 16.0;
                }
            }
            return;
        }
        if let Some(d) = &d {
            for p in &d.primitives {
                let sel = self.drawing.selected.as_deref() == Some(p.label.as_str());
                let colour = if sel {
                    Color32::from_rgb(230, 120, 0)
                } else {
                    Color32::from_rgb(20, 40, 140)
                };
                let pts: Vec<Pos2> = outline(p).into_iter().map(to).collect();
                painter.add(egui::Shape::closed_line(
                    pts,
                    Stroke::new(if sel { 2.5 } else { 1.5 }, colour),
                ));
                painter.text(
                    to(DVec2::from(p.shape.center())),
                    egui::Align2::CENTER_CENTER,
                    &p.label,
                    egui::FontId::proportional(15.0),
                    colour,
                );
                if sel {
                    for (h, at) in handles(p) {
                        let at = to(at);
                        match h {
                            Handle::Move => {}
                            Handle::Rotate => {
                                painter.circle_filled(at, 5.0, Color32::from_rgb(0, 150, 80));
                            }
                            _ => {
                                painter.rect_filled(
                                    egui::Rect::from_center_size(at, egui::vec2(9.0, 9.0)),
                                    1.0,
                                    colour,
                                );
                            }
                        }
                    }
                }
            }
        }
        let preview = Stroke::new(1.5, Color32::from_rgb(200, 0, 120));
        if let Some((a, b)) = self.drawing.rubber
            && let Some(shape) = rubber_shape(self.drawing.tool, a, b)
        {
            let pts: Vec<Pos2> = outline(&Primitive::new("new", shape))
                .into_iter()
                .map(to)
                .collect();
            painter.add(egui::Shape::closed_line(pts, preview));
        }
        let poly = &self.drawing.polygon;
        if !poly.is_empty() {
            let mut pts: Vec<Pos2> = poly.iter().map(|v| to(*v)).collect();
            if let Some(c) = self.drawing.cursor {
                pts.push(to(c));
            }
            painter.add(egui::Shape::line(pts, preview));
            painter.circle_stroke(to(poly[0]), GRAB_RADIUS, preview);
        }
        if let Some(c) = self.drawing.cursor {
            let c = to(c);
            let s = Stroke::new(1.0, Color32::from_rgb(200, 0, 120));
            painter.line_segment([c - egui::vec2(6.0, 0.0), c + egui::vec2(6.0, 0.0)], s);
            painter.line_segment([c - egui::vec2(0.0, 6.0), c + egui::vec2(0.0, 6.0)], s);
        }
    }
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

fn seg_dist(s: [DVec2; 2], x: DVec2) -> f64 {
    let ab = s[1] - s[0];
    let t = ((x - s[0]).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
    (s[0] + t * ab - x).length()
}

trait CheckFields {
    fn check_fields(&self) -> bool;
}

impl CheckFields for Primitive {
    /// Whether typed values make a primitive the drawing accepts (positive sizes).
    fn check_fields(&self) -> bool {
        let mut d = Drawing::new(vec![self.clone()]);
        d.formula.clear();
        d.check().is_ok()
    }
}
