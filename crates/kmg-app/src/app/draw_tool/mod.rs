//! Draw and Boundary modes: primitives drawn with the mouse (rectangle from a corner or the
//! centre, square, circle, ellipse, polygon), snapping to a grid and to vertices, handles to
//! move, resize and rotate (the mesh follows live through `Mesher::set_geometry`), the set
//! formula, typed coordinates, and the boundary segments named by tag.
//!
//! Every change goes through [`StudioApp::act`] as an [`Action::Draw`]; each drawing edit is one
//! undo step ([`Command::SetDrawing`]), a whole handle drag included.

use std::collections::BTreeMap;

use egui::Color32;
use kmg_core::DVec2;
use kmg_core::drawing::{Drawing, DrawingError, Primitive, PrimitiveShape};
use kmg_core::geometry::Distance;

use super::*;

pub mod geometry;
mod ui;

pub use geometry::{
    Handle, MAX_ARRAY, SideKey, array_copies, coordinate_text, drag_handle, formula_without,
    handles, measure_text, nearest_side, outline, rubber_shape, seg_dist, side_name, side_of,
};

/// What the viewport's mouse does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The mesh: fixed points, pan (part 2).
    Mesh,
    /// Drawing primitives.
    Draw,
    /// Selecting and naming boundary segments.
    Boundary,
    /// Measuring: clicked points, their distance and angle.
    Measure,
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
    /// An array of the selected primitive: `rows` × `cols` copies (the primitive itself the
    /// first), `spacing` apart in x and y, labelled and joined to the formula as a paste is;
    /// one undo step.
    Array {
        /// Copies along y.
        rows: usize,
        /// Copies along x.
        cols: usize,
        /// The offsets between neighbours, in x and in y.
        spacing: [f64; 2],
    },
    /// Measure mode: a clicked point (the fourth starts again).
    Measure(DVec2),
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
    /// The Measure mode's points (at most three).
    pub measure: Vec<DVec2>,
    /// The array fields of the drawing panel: rows, columns, spacing in x and y.
    pub array: (usize, usize, f64, f64),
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
            measure: Vec::new(),
            array: (2, 2, 0.5, 0.5),
            rubber: None,
            polygon: Vec::new(),
            clipboard: None,
            drag: None,
            pressed: false,
            boundary: (u64::MAX, Vec::new()),
        }
    }
}

impl DrawState {
    /// `w` snapped: to the nearest vertex or centre of `drawing`'s primitives (or of the
    /// polygon being drawn) within the grab radius at `scale` pixels per unit, else to the
    /// grid, else as it is.
    pub fn snap(&self, w: DVec2, scale: f64, drawing: Option<&Drawing>) -> DVec2 {
        if self.snap_vertices {
            let r = f64::from(GRAB_RADIUS) / scale.max(1e-300);
            let mut best: Option<(DVec2, f64)> = None;
            let mut consider = |v: DVec2| {
                let l = (v - w).length();
                if l <= r && best.is_none_or(|b| l < b.1) {
                    best = Some((v, l));
                }
            };
            if let Some(d) = drawing {
                for p in &d.primitives {
                    p.vertices().into_iter().for_each(&mut consider);
                    consider(DVec2::from(p.shape.center()));
                }
            }
            self.polygon.iter().copied().for_each(&mut consider);
            if let Some((v, _)) = best {
                return v;
            }
        }
        if self.snap_grid && self.grid.is_finite() && self.grid > 0.0 {
            let g = self.grid;
            return DVec2::new((w.x / g).round() * g, (w.y / g).round() * g);
        }
        w
    }

    /// Drops what is being drawn or dragged (another mode, another tool).
    fn drop_gesture(&mut self) {
        self.rubber = None;
        self.polygon.clear();
        self.drag = None;
        self.pressed = false;
    }

    /// Whether a primary press is being followed (a rubber band, a polygon click, a drag).
    pub fn pressed(&self) -> bool {
        self.pressed
    }

    /// Whether a polygon is being drawn.
    pub fn drawing_polygon(&self) -> bool {
        !self.polygon.is_empty()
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
        let first = self.drawing().is_none_or(|d| d.primitives.is_empty());
        match self.command(command, false) {
            Ok(()) => {
                self.drawing.formula_error = None;
                if first {
                    self.viewport.needs_fit = true;
                    self.run.pending_steps = 0;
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

    /// File ▸ New drawing: an empty drawing in Draw mode, untitled; no mesh until the first
    /// primitive (which gets an h0 proposed from its size). One undo step.
    pub(crate) fn new_drawing(&mut self) {
        if self.commit_command(Command::SetDrawing(Box::new(Drawing::new(Vec::new())))) {
            self.files.scene_path = None;
            self.drawing.selected = None;
            self.drawing.segments.clear();
            self.drawing.formula_text.clear();
            self.drawing.mode = Mode::Draw;
            if self.drawing.tool == Tool::Select {
                self.drawing.tool = Tool::Rectangle;
            }
            self.note("new empty drawing: pick a shape and drag in the viewport");
        }
    }

    /// [`DrawAction::Array`] of the selected primitive.
    fn make_array(&mut self, rows: usize, cols: usize, spacing: [f64; 2]) {
        let (Some(label), Some(d)) = (self.drawing.selected.clone(), self.drawing()) else {
            self.note("select a primitive to make an array of it");
            return;
        };
        let Some(p) = d.primitive(&label).cloned() else {
            return;
        };
        let mut d = d.clone();
        match array_copies(&p, rows, cols, spacing) {
            Ok(copies) => {
                let n = copies.len();
                for mut q in copies {
                    let l = d.next_label(&q.shape);
                    if !d.formula.trim().is_empty() {
                        d.formula = format!("{} + {l}", d.formula.trim());
                    }
                    q.label = l;
                    d.primitives.push(q);
                }
                if self.commit_drawing(d) {
                    self.note(format!("array of {label}: {rows} × {cols} ({n} copies)"));
                }
            }
            Err(e) => self.fail(e),
        }
    }

    /// Whether a handle of the drawing is being dragged.
    pub(crate) fn drawing_dragged(&self) -> bool {
        self.drawing.drag.is_some()
    }

    fn snap(&self, w: DVec2) -> DVec2 {
        self.drawing
            .snap(w, self.viewport.view.scale, self.drawing())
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
                    self.files.scene_path = None;
                    self.viewport.needs_fit = true;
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
        let grab = f64::from(GRAB_RADIUS) / self.viewport.view.scale.max(1e-300);
        match a {
            DrawAction::SetMode(m) => {
                self.drawing.mode = m;
                self.drawing.drop_gesture();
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
                self.drawing.measure.clear();
            }
            DrawAction::Measure(p) => {
                if self.drawing.measure.len() >= 3 {
                    self.drawing.measure.clear();
                }
                // The toolbar and the overlay say what it measures.
                self.drawing.measure.push(p);
            }
            DrawAction::Array {
                rows,
                cols,
                spacing,
            } => self.make_array(rows, cols, spacing),
            DrawAction::Select(l) => self.drawing.selected = l,
            DrawAction::Delete => {
                let (Some(label), Some(d)) = (self.drawing.selected.clone(), self.drawing()) else {
                    self.note("select a primitive to delete");
                    return;
                };
                let mut d = d.clone();
                d.primitives.retain(|p| p.label != label);
                // The last one leaves an empty drawing (no mesh until the next primitive).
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
