//! The viewport: the mesh layer, the camera, mouse edits and hover.

use std::sync::Arc;

use egui::{Pos2, Sense};
use kmg_core::DVec2;

use super::*;

/// The viewport's state: the camera, the rectangle it draws in, fitting, what the pointer is
/// over, the fixed point being dragged and the outline drawn before the first triangles.
pub struct ViewState {
    /// The camera.
    pub(crate) view: View,
    /// Fit the view to the domain at the next frame.
    pub(crate) needs_fit: bool,
    /// Fit again when the window is resized (until the view is panned or zoomed).
    pub(crate) auto_fit: bool,
    pub(crate) fitted_size: egui::Vec2,
    /// The viewport's rectangle, in points.
    pub(crate) rect: egui::Rect,
    pub(crate) hover: Option<Hover>,
    pub(crate) hover_key: Option<(Pos2, u64)>,
    /// The fixed point being dragged.
    pub(crate) drag: Option<FixedDrag>,
    /// The outline drawn before the first triangles, with the domain it is of.
    pub(crate) outline: OutlineCache,
    /// Axes with tick labels along the viewport's bottom and left edges.
    pub axes: bool,
    /// The zoom box: armed (`Some(None)`), or being dragged from one world corner to the
    /// other (`Some(Some(..))`).
    pub(crate) zoom_box: Option<Option<(DVec2, DVec2)>>,
}

impl Default for ViewState {
    fn default() -> Self {
        Self {
            view: View::default(),
            needs_fit: true,
            auto_fit: true,
            fitted_size: egui::Vec2::ZERO,
            rect: egui::Rect::NOTHING,
            hover: None,
            hover_key: None,
            drag: None,
            outline: (None, Vec::new()),
            zoom_box: None,
            axes: true,
        }
    }
}

impl ViewState {
    /// Pans by a screen delta (the view is no longer fitted on resize).
    pub(crate) fn pan(&mut self, delta: egui::Vec2) {
        self.view.pan(delta);
        self.auto_fit = false;
    }

    /// Zooms by `factor` about the screen point `at`.
    pub(crate) fn zoom_about(&mut self, at: Pos2, factor: f64) {
        self.view.zoom_about(at, factor);
        self.auto_fit = false;
    }

    /// Shows the world rectangle with corners `a` and `b` (and a `margin` fraction around it)
    /// as large as the viewport allows; `false` (nothing changes) for a rectangle of no size.
    pub(crate) fn zoom_to(&mut self, a: DVec2, b: DVec2, margin: f64) -> bool {
        let (lo, hi) = (a.min(b), a.max(b));
        let size = hi - lo;
        if !(size.max_element() > 0.0 && size.is_finite()) {
            return false;
        }
        // A segment or a point-like box: square around its longest side.
        let half = 0.5 * size.max(DVec2::splat(1e-3 * size.max_element())) * (1.0 + margin);
        let c = 0.5 * (lo + hi);
        self.view.fit_below(
            kmg_core::BBox::new((c - half).into(), (c + half).into()),
            0.0,
        );
        self.needs_fit = false;
        self.auto_fit = false;
        true
    }

    /// Shows the world box `bbox` in the viewport `rect`, the top `top` points kept free.
    pub(crate) fn fit_to(&mut self, rect: egui::Rect, bbox: kmg_core::BBox, top: f32) {
        self.view.rect = rect;
        self.view.fit_below(bbox, top);
        self.needs_fit = false;
        self.auto_fit = true;
        self.fitted_size = rect.size();
    }
}

impl StudioApp {
    pub(crate) fn refresh_layer(&mut self, ppp: f32) {
        let version = self.session.version();
        if self.layer_key == (version, ppp.to_bits()) {
            return;
        }
        // The worker builds the buffers with each snapshot; a new pixel density (rare) is
        // built here once.
        let built = self.session.layer();
        self.layer = if self.session.shown().is_none() || self.session.pixels_per_point() == ppp {
            built
        } else {
            Arc::new(match self.session.shown() {
                Some(shown) => MeshLayer::build(shown, crate::gpu_mesh::next_version(), ppp),
                None => MeshLayer::default(),
            })
        };
        self.layer_key = (version, ppp.to_bits());
    }

    pub(crate) fn viewport_ui(&mut self, ui: &mut egui::Ui) {
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
        self.viewport.rect = rect;
        self.viewport.view.rect = rect;
        // A resized window is fitted again unless the view was panned or zoomed since.
        if self.viewport.auto_fit && rect.size() != self.viewport.fitted_size {
            self.viewport.needs_fit = true;
        }
        if self.viewport.needs_fit
            && !self.session.building()
            && let Some(bbox) = self.session.bbox()
        {
            // Keep the legend's strip free when there is room.
            let top = if rect.height() > 500.0 {
                crate::legend::LEGEND_HEIGHT + 16.0
            } else {
                0.0
            };
            self.viewport.fit_to(rect, bbox, top);
        }
        if self.viewport.zoom_box.is_some() {
            self.zoom_box_input_ui(ui, &response);
        } else if self.drawing.mode == draw_tool::Mode::Mesh {
            self.edit_ui(ui, &response);
        } else {
            self.draw_input_ui(ui, &response);
        }
        if response.hovered() {
            let (scroll, zoom, pointer) = ui.input(|i| {
                (
                    i.smooth_scroll_delta.y,
                    i.zoom_delta(),
                    i.pointer.hover_pos(),
                )
            });
            if let Some(p) = pointer {
                let factor = f64::from(zoom) * (f64::from(scroll) * 0.002).exp();
                if factor != 1.0 {
                    self.viewport.zoom_about(p, factor);
                }
            }
        }
        let ppp = ui.ctx().pixels_per_point();
        self.refresh_layer(ppp);
        let edge_px = self.layer.mean_edge * self.viewport.view.scale;
        self.frame_draw = FrameDraw::of(&self.layer, self.layers, edge_px);

        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, egui::Color32::from_gray(236));
        if self.has_gpu {
            let origin = self.layer.origin;
            let w = f64::from(rect.width().max(1.0));
            let h = f64::from(rect.height().max(1.0));
            let uniform = ViewUniform {
                center_scale: [
                    (self.viewport.view.center.x - origin.x) as f32,
                    (self.viewport.view.center.y - origin.y) as f32,
                    (2.0 * self.viewport.view.scale / w) as f32,
                    (2.0 * self.viewport.view.scale / h) as f32,
                ],
                viewport: [
                    rect.width() * ppp,
                    rect.height() * ppp,
                    self.session.settings().q_min as f32,
                    self.frame_draw.edge_alpha,
                ],
                flags: [0; 4],
            };
            painter.add(egui_wgpu::Callback::new_paint_callback(
                rect,
                ViewportCallback {
                    layer: self.layer.clone(),
                    uniform,
                    draw: self.frame_draw,
                    counters: self.counters.clone(),
                },
            ));
        } else {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "no GPU renderer",
                egui::FontId::proportional(14.0),
                egui::Color32::GRAY,
            );
        }
        self.outline_ui(&painter);
        self.draw_overlay_ui(&painter);
        if self.viewport.axes {
            self.axes_ui(&painter);
        }
        self.zoom_box_ui(&painter);
        if let Some(hint) = self.canvas_hint() {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                hint,
                egui::FontId::proportional(16.0),
                egui::Color32::from_gray(70),
            );
        }
        crate::legend::draw(
            &painter,
            rect,
            self.session.settings().q_min,
            self.frame_draw.medial_axis_points > 0,
        );
        self.hover_ui(ui, &response, &painter);
        self.drag_ui(&painter);
    }

    /// The fixed point within grab reach of a screen position.
    pub(crate) fn fixed_under(&self, pos: Pos2) -> Option<DVec2> {
        let world = self.viewport.view.world_from_screen(pos);
        self.session
            .fixed_near(world, f64::from(GRAB_RADIUS) / self.viewport.view.scale)
    }

    /// Mouse edits of the viewport: drag a fixed point (or pan), double-click adds a fixed
    /// point (or fits, outside the domain), right-click removes one.
    pub(crate) fn edit_ui(&mut self, ui: &egui::Ui, response: &egui::Response) {
        // Edits are queued (handled at the frame's end by `act`, as every other action);
        // only the camera moves here.
        let mut grabbed = self.viewport.drag.is_some();
        if response.drag_started_by(egui::PointerButton::Primary) {
            let origin = ui.input(|i| i.pointer.press_origin());
            if let Some(p) = origin.and_then(|o| self.fixed_under(o)) {
                self.push(Action::GrabFixed(p));
                grabbed = true;
            }
        }
        if grabbed {
            if let Some(pos) = response.interact_pointer_pos() {
                let w = self.viewport.view.world_from_screen(pos);
                self.push(Action::DragFixed(w));
            }
            if !response.dragged() {
                self.push(Action::DropFixed);
            }
        } else if response.dragged() {
            self.viewport.pan(response.drag_delta());
        }
        let click_pos = ui.input(|i| i.pointer.interact_pos());

        if response.double_clicked()
            && let Some(pos) = click_pos
        {
            let w = self.viewport.view.world_from_screen(pos);
            self.push(Action::DoubleClick(w));
        }
        if response.secondary_clicked()
            && let Some(pos) = click_pos
            && let Some(p) = self.fixed_under(pos)
        {
            self.push(Action::Session(Command::RemoveFixed(p)));
        }
    }

    /// The domain's outline (the zero contour of d) while there are no triangles yet.
    pub(crate) fn outline_ui(&mut self, painter: &egui::Painter) {
        let (Some(geometry), Some(bbox)) = (self.session.geometry(), self.session.bbox()) else {
            return;
        };
        if self.session.shown().is_none_or(|s| !s.triangles.is_empty()) {
            return;
        }
        self.refresh_outline(geometry, bbox);
        let stroke = egui::Stroke::new(1.5, egui::Color32::from_rgb(30, 60, 160));
        for [a, b] in &self.viewport.outline.1 {
            painter.line_segment(
                [
                    self.viewport.view.screen_from_world(*a),
                    self.viewport.view.screen_from_world(*b),
                ],
                stroke,
            );
        }
    }

    /// The zero contour of the running domain, kept while the domain (the very geometry the
    /// running mesher has, and its box) is the same: a restart counter moves before the new
    /// mesher is there, so it cannot be the key.
    fn refresh_outline(&mut self, geometry: Arc<dyn kmg_core::Distance>, bbox: kmg_core::BBox) {
        let same = self
            .viewport
            .outline
            .0
            .as_ref()
            .is_some_and(|(g, b)| Arc::ptr_eq(g, &geometry) && *b == bbox);
        if !same {
            let contour = zero_contour(geometry.as_ref(), bbox, 200);
            self.viewport.outline = (Some((geometry, bbox)), contour);
        }
    }

    /// The domain's outline as the viewport draws it before the first triangles.
    pub fn domain_outline(&mut self) -> &[[DVec2; 2]] {
        if let (Some(geometry), Some(bbox)) = (self.session.geometry(), self.session.bbox()) {
            self.refresh_outline(geometry, bbox);
        }
        &self.viewport.outline.1
    }

    /// The dragged point's handle, and the hint when the pointer is outside the domain.
    pub(crate) fn drag_ui(&self, painter: &egui::Painter) {
        use egui::{Color32, FontId, Stroke};
        let Some(d) = &self.viewport.drag else {
            return;
        };
        let at = self.viewport.view.screen_from_world(d.current);
        painter.circle_stroke(at, GRAB_RADIUS + 3.0, Stroke::new(2.5, Color32::BLACK));
        if d.refused.is_some() {
            let ptr = self.viewport.view.screen_from_world(d.pointer);
            painter.line_segment([at, ptr], Stroke::new(1.5, crate::colormap::BAD_RED));
            painter.circle_stroke(ptr, GRAB_RADIUS, Stroke::new(2.0, crate::colormap::BAD_RED));
            let text = "outside the domain: the fixed point stays at its last place inside";
            let galley =
                painter.layout_no_wrap(text.to_owned(), FontId::proportional(13.0), Color32::WHITE);
            let pos = ptr + egui::vec2(14.0, -26.0);
            let bg = egui::Rect::from_min_size(pos, galley.size()).expand(4.0);
            painter.rect_filled(bg, 3.0, crate::colormap::BAD_RED);
            painter.galley(pos, galley, Color32::WHITE);
        }
    }

    pub(crate) fn hover_ui(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        painter: &egui::Painter,
    ) {
        // No hover in a scripted start: the pointer of a virtual display sits anywhere.
        let pos = if response.dragged() || (self.script.is_some() && self.viewport.drag.is_none()) {
            None
        } else {
            response.hover_pos()
        };
        let Some(pos) = pos else {
            self.viewport.hover = None;
            self.viewport.hover_key = None;
            return;
        };
        let key = (pos, self.session.version());
        if self.viewport.hover_key != Some(key) {
            self.viewport.hover_key = Some(key);
            self.viewport.hover = self.session.shown().and_then(|m| {
                let world: DVec2 = self.viewport.view.world_from_screen(pos);
                let radius = 6.0 / self.viewport.view.scale;
                if let Some(i) = pick_node(m.points, world, radius) {
                    return Some(Hover::Node {
                        index: i,
                        fixed: i < m.n_fixed,
                    });
                }
                let k = pick_triangle(m.points, m.triangles, world)?;
                let q = m.qualities.get(k).copied()?;
                Some(Hover::Triangle { index: k, q })
            });
        }
        let w = self.viewport.view.world_from_screen(pos);
        let at = format!("(x, y) = ({:.4}, {:.4})", w.x, w.y);
        let text = match self.viewport.hover {
            Some(Hover::Node { index, fixed: true }) => format!("fixed point, node {index}\n{at}"),
            Some(Hover::Node { index, .. }) => format!("node {index}\n{at}"),
            Some(Hover::Triangle { index, q }) => format!("triangle {index}: q = {q:.3}\n{at}"),
            None => at,
        };
        let font = egui::FontId::proportional(13.0);
        let galley = ui
            .painter()
            .layout(text, font, egui::Color32::WHITE, f32::INFINITY);
        let at = pos + egui::vec2(14.0, 10.0);
        let bg = egui::Rect::from_min_size(at, galley.size()).expand(4.0);
        painter.rect_filled(bg, 3.0, egui::Color32::from_black_alpha(200));
        painter.galley(at, galley, egui::Color32::WHITE);
    }

    /// What the canvas says when there is nothing to show (the empty drawing).
    pub fn canvas_hint(&self) -> Option<&'static str> {
        self.session.is_empty().then_some(
            "Empty drawing: pick a shape in the toolbar and drag here to draw it \
             (the mesh follows)",
        )
    }

    /// The zoom box's mouse: press at one corner, release at the other; Escape disarms.
    fn zoom_box_input_ui(&mut self, ui: &egui::Ui, response: &egui::Response) {
        let (pressed, released, pos, esc) = ui.input(|i| {
            (
                i.pointer.primary_pressed(),
                i.pointer.primary_released(),
                i.pointer.latest_pos(),
                i.key_pressed(egui::Key::Escape),
            )
        });
        if esc {
            self.viewport.zoom_box = None;
            return;
        }
        let Some(pos) = pos else { return };
        let w = self.viewport.view.world_from_screen(pos);
        let mut corners = self.viewport.zoom_box.flatten();
        if corners.is_none() && pressed && response.hovered() {
            corners = Some((w, w));
        }
        if let Some((a, _)) = corners {
            corners = Some((a, w));
            if released {
                self.push(Action::ZoomBox(a, w));
            }
        }
        self.viewport.zoom_box = Some(corners);
    }

    /// The zoom box being dragged.
    fn zoom_box_ui(&self, painter: &egui::Painter) {
        if let Some(Some((a, b))) = self.viewport.zoom_box {
            let v = &self.viewport.view;
            let r = egui::Rect::from_two_pos(v.screen_from_world(a), v.screen_from_world(b));
            painter.rect_filled(
                r,
                0.0,
                egui::Color32::from_rgba_unmultiplied(40, 90, 200, 30),
            );
            painter.rect_stroke(
                r,
                0.0,
                egui::Stroke::new(1.5, egui::Color32::from_rgb(40, 90, 200)),
                egui::StrokeKind::Middle,
            );
        }
    }

    /// The x ticks (along the bottom) and y ticks (along the left) the axes show: the step
    /// and the values, round numbers about 90 (x) and 60 (y) points apart at least.
    pub fn axis_ticks(&self) -> [(f64, Vec<f64>); 2] {
        let v = &self.viewport.view;
        let r = v.rect;
        let lo = v.world_from_screen(r.left_bottom());
        let hi = v.world_from_screen(r.right_top());
        [
            crate::view::axis_ticks(lo.x, hi.x, v.scale, 90.0),
            crate::view::axis_ticks(lo.y, hi.y, v.scale, 60.0),
        ]
    }

    /// The axes: tick marks and labels along the bottom (x) and the left (y) edges.
    fn axes_ui(&self, painter: &egui::Painter) {
        use egui::{Align2, Color32, FontId, Stroke};
        let v = &self.viewport.view;
        let r = painter.clip_rect().intersect(v.rect);
        let [(sx, xs), (sy, ys)] = self.axis_ticks();
        let stroke = Stroke::new(1.0, Color32::from_gray(60));
        let font = FontId::monospace(11.0);
        let ink = Color32::from_gray(40);
        let band = Color32::from_white_alpha(190);
        // The legend's strip, top left, when the viewport shows it.
        let legend_bottom = if r.height() > 500.0 {
            r.top() + crate::legend::LEGEND_HEIGHT + 16.0
        } else {
            r.top()
        };
        let label = |at: Pos2, align: Align2, text: String| {
            let galley = painter.layout_no_wrap(text, font.clone(), ink);
            let rect = align.anchor_size(at, galley.size());
            painter.rect_filled(rect.expand(1.5), 2.0, band);
            painter.galley(rect.min, galley, ink);
        };
        for x in xs {
            let px = v.screen_from_world(DVec2::new(x, 0.0)).x;
            if px < r.left() + 40.0 || px > r.right() - 20.0 {
                continue;
            }
            painter.line_segment(
                [egui::pos2(px, r.bottom()), egui::pos2(px, r.bottom() - 6.0)],
                stroke,
            );
            label(
                egui::pos2(px, r.bottom() - 7.0),
                Align2::CENTER_BOTTOM,
                crate::view::tick_label(x, sx),
            );
        }
        for y in ys {
            let py = v.screen_from_world(DVec2::new(0.0, y)).y;
            if py > r.bottom() - 20.0 || py < legend_bottom {
                continue;
            }
            painter.line_segment(
                [egui::pos2(r.left(), py), egui::pos2(r.left() + 6.0, py)],
                stroke,
            );
            label(
                egui::pos2(r.left() + 8.0, py),
                Align2::LEFT_CENTER,
                crate::view::tick_label(y, sy),
            );
        }
    }

    /// The triangle of the lowest quality shown, with its quality.
    pub fn worst_triangle(&self) -> Option<(usize, f64)> {
        let shown = self.session.shown()?;
        shown
            .qualities
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, q)| q.is_finite())
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Zooms to the worst triangle (it then spans about a fifth of the view).
    pub(crate) fn zoom_to_worst(&mut self) {
        let Some((k, q)) = self.worst_triangle() else {
            self.note("no triangles to zoom to");
            return;
        };
        let corners = self.session.shown().and_then(|m| {
            let t = m.triangles.get(k)?;
            let p: Vec<DVec2> = t
                .iter()
                .filter_map(|&i| m.points.get(i as usize).copied())
                .collect();
            (p.len() == 3).then(|| {
                let lo = p[0].min(p[1]).min(p[2]);
                let hi = p[0].max(p[1]).max(p[2]);
                (lo, hi)
            })
        });
        if let Some((lo, hi)) = corners
            && self.viewport.zoom_to(lo, hi, 4.0)
        {
            self.note(format!("worst triangle {k}: q = {q:.3}"));
        }
    }

    /// Zooms to the selected primitive (or the selected boundary segments), else to the
    /// dragged or hovered fixed point.
    pub(crate) fn zoom_to_selection(&mut self) {
        let d = self.drawing();
        let primitive = self
            .drawing
            .selected
            .as_ref()
            .and_then(|l| d?.primitive(l))
            .map(|p| p.bbox());
        let box_of = |b: kmg_core::BBox| (DVec2::from(b.min), DVec2::from(b.max));
        let target = if let Some(b) = primitive {
            Some((box_of(b), 0.15))
        } else if !self.drawing.segments.is_empty() {
            let keys = self.drawing.segments.clone();
            let pts: Vec<DVec2> = self
                .boundary_segments()
                .iter()
                .filter(|(_, k)| keys.contains(k))
                .flat_map(|(s, _)| *s)
                .collect();
            pts.iter()
                .copied()
                .reduce(DVec2::min)
                .zip(pts.iter().copied().reduce(DVec2::max))
                .map(|c| (c, 0.15))
        } else {
            let fixed = self.viewport.drag.as_ref().map(|d| d.current).or_else(|| {
                match self.viewport.hover {
                    Some(Hover::Node { index, fixed: true }) => {
                        self.session.fixed_points().get(index).copied()
                    }
                    _ => None,
                }
            });
            fixed.map(|p| {
                let r = 5.0 * self.layer.mean_edge.max(1e-9);
                ((p - DVec2::splat(r), p + DVec2::splat(r)), 0.0)
            })
        };
        match target {
            Some(((a, b), margin)) => {
                self.viewport.zoom_to(a, b, margin);
            }
            None => self.note("select a primitive or boundary segments to zoom to"),
        }
    }
}
