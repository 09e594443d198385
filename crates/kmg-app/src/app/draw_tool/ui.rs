//! The drawing tool's UI: the toolbar, the left panel (formula, primitives, typed
//! coordinates, boundary names), the mouse and keys of the viewport (turned into queued
//! [`DrawAction`]s) and the overlay drawn over the mesh.

use egui::{Color32, Pos2, Stroke};
use kmg_core::DVec2;
use kmg_core::drawing::{Primitive, PrimitiveShape};

use super::*;

impl StudioApp {
    /// The top toolbar: the mode, the tools, the grid, snapping and the cursor's (x, y).
    pub(crate) fn draw_toolbar_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let mode = self.drawing.mode;
            for (m, l) in [
                (Mode::Mesh, "Mesh mode"),
                (Mode::Draw, "Draw mode"),
                (Mode::Boundary, "Boundary mode"),
                (Mode::Measure, "Measure"),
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
            if mode == Mode::Measure {
                ui.separator();
                let text = measure_text(&self.drawing.measure).unwrap_or_else(|| {
                    "click two points (a third: the angle at the second)".to_owned()
                });
                ui.label(text);
            }
            ui.separator();
            let armed = self.viewport.zoom_box.is_some();
            if ui
                .selectable_label(armed, "Zoom box")
                .on_hover_text("Z: drag a rectangle to show it")
                .clicked()
            {
                self.push(Action::ArmZoomBox);
            }
            if ui
                .button("Zoom to selection")
                .on_hover_text("G: the selected primitive or segments")
                .clicked()
            {
                self.push(Action::ZoomToSelection);
            }
            if ui
                .button("Zoom to worst")
                .on_hover_text("W: the triangle of the lowest quality")
                .clicked()
            {
                self.push(Action::ZoomToWorst);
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
            ui.separator();
            ui.label(format!("Array of {}", p.label));
            let (mut rows, mut cols, mut dx, mut dy) = self.drawing.array;
            egui::Grid::new("array fields").show(ui, |ui| {
                ui.label("rows");
                ui.add(egui::DragValue::new(&mut rows).range(1..=MAX_ARRAY));
                ui.label("columns");
                ui.add(egui::DragValue::new(&mut cols).range(1..=MAX_ARRAY));
                ui.end_row();
                ui.label("dx");
                ui.add(egui::DragValue::new(&mut dx).speed(0.01).max_decimals(6));
                ui.label("dy");
                ui.add(egui::DragValue::new(&mut dy).speed(0.01).max_decimals(6));
                ui.end_row();
            });
            self.drawing.array = (rows, cols, dx, dy);
            if ui.button("Make array").clicked() {
                self.push(Action::Draw(DrawAction::Array {
                    rows,
                    cols,
                    spacing: [dx, dy],
                }));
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
            self.viewport.pan(response.drag_delta());
        }
        let world = pos.map(|p| self.viewport.view.world_from_screen(p));
        self.drawing.cursor = world.filter(|_| response.hovered()).map(|w| self.snap(w));
        let Some(w) = world else { return };
        let typing = ui.ctx().memory(|m| m.focused().is_some());
        if self.drawing.mode == Mode::Measure {
            if response.clicked() {
                // Snapped to the primitives' vertices, not to the grid.
                let scale = self.viewport.view.scale;
                let mut st = self.drawing.clone();
                st.snap_grid = false;
                let p = st.snap(w, scale, self.drawing());
                self.push(Action::Draw(DrawAction::Measure(p)));
            }
            if !typing && ui.input(|i| i.key_pressed(egui::Key::Escape)) {
                self.push(Action::Draw(DrawAction::Escape));
            }
            return;
        }
        if self.drawing.mode == Mode::Boundary {
            if response.clicked() {
                self.push(Action::Draw(DrawAction::SelectSegment {
                    at: w,
                    add: shift,
                }));
            }
            return;
        }
        // A press and its release can come in one frame (a quick click at a low frame
        // rate): both are handled, so that no rubber band is left armed.
        // The edits are queued (handled at the frame's end by `act`, in order).
        let press = pressed && response.hovered();
        if press {
            self.push(Action::Draw(DrawAction::Press(w)));
        }
        if released && (self.drawing.pressed || press) {
            self.push(Action::Draw(DrawAction::Release(w)));
        } else if self.drawing.pressed && !pressed {
            self.push(Action::Draw(DrawAction::Drag(w)));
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
                self.push(Action::Draw(DrawAction::Backspace));
            }
            if esc {
                self.push(Action::Draw(DrawAction::Escape));
            }
            if del && self.drawing.selected.is_some() && self.drawing.polygon.is_empty() {
                self.push(Action::Draw(DrawAction::Delete));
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
                self.push(Action::Draw(DrawAction::Copy));
            }
            if paste {
                self.push(Action::Draw(DrawAction::Paste));
            }
            if dup {
                self.push(Action::Draw(DrawAction::Duplicate));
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
        if mode == Mode::Measure {
            self.measure_overlay_ui(painter);
            return;
        }
        let rect = painter.clip_rect();
        let view = self.viewport.view;
        let to = |v: DVec2| -> Pos2 { view.screen_from_world(v) };
        if mode == Mode::Draw && self.drawing.snap_grid {
            let g = self.drawing.grid;
            let px = g * self.viewport.view.scale;
            if px >= 8.0 {
                let a = self.viewport.view.world_from_screen(rect.left_bottom());
                let b = self.viewport.view.world_from_screen(rect.right_top());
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

    /// The Measure mode's points, the legs between them and the readout by the last point.
    fn measure_overlay_ui(&self, painter: &egui::Painter) {
        let pts = &self.drawing.measure;
        if pts.is_empty() {
            return;
        }
        let v = &self.viewport.view;
        let ink = Color32::from_rgb(200, 0, 120);
        let s: Vec<Pos2> = pts.iter().map(|p| v.screen_from_world(*p)).collect();
        painter.add(egui::Shape::line(s.clone(), Stroke::new(2.0, ink)));
        for (i, p) in s.iter().enumerate() {
            painter.circle_filled(*p, 4.0, ink);
            painter.text(
                *p + egui::vec2(6.0, -6.0),
                egui::Align2::LEFT_BOTTOM,
                format!("{}", i + 1),
                egui::FontId::proportional(13.0),
                ink,
            );
        }
        if let Some(t) = measure_text(pts)
            && let Some(last) = s.last()
        {
            let font = egui::FontId::proportional(13.0);
            let galley = painter.layout(t, font, Color32::WHITE, 420.0);
            // By the last point, kept inside the viewport.
            let clip = painter.clip_rect().shrink(6.0);
            let size = galley.size();
            let mut at = *last + egui::vec2(12.0, 8.0);
            at.x = at.x.min(clip.right() - size.x).max(clip.left());
            at.y = at.y.min(clip.bottom() - size.y - 20.0).max(clip.top());
            let bg = egui::Rect::from_min_size(at, size).expand(4.0);
            painter.rect_filled(bg, 3.0, Color32::from_black_alpha(200));
            painter.galley(at, galley, Color32::WHITE);
        }
    }
}
