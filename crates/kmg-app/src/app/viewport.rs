//! The viewport: the mesh layer, the camera, mouse edits and hover.

use std::sync::Arc;

use egui::{Pos2, Sense};
use kmg_core::DVec2;

use super::*;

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
        self.viewport_rect = rect;
        self.view.rect = rect;
        // A resized window is fitted again unless the view was panned or zoomed since.
        if self.auto_fit && rect.size() != self.fitted_size {
            self.needs_fit = true;
        }
        if self.needs_fit
            && !self.session.building()
            && let Some(bbox) = self.session.bbox()
        {
            // Keep the legend's strip free when there is room.
            let top = if rect.height() > 500.0 {
                crate::legend::LEGEND_HEIGHT + 16.0
            } else {
                0.0
            };
            self.view.fit_below(bbox, top);
            self.needs_fit = false;
            self.auto_fit = true;
            self.fitted_size = rect.size();
        }
        if self.drawing.mode == draw_tool::Mode::Mesh {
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
                    self.view.zoom_about(p, factor);
                    self.auto_fit = false;
                }
            }
        }
        let ppp = ui.ctx().pixels_per_point();
        self.refresh_layer(ppp);
        let edge_px = self.layer.mean_edge * self.view.scale;
        self.frame_draw = FrameDraw::of(&self.layer, self.layers, edge_px);

        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, egui::Color32::from_gray(236));
        if self.has_gpu {
            let origin = self.layer.origin;
            let w = f64::from(rect.width().max(1.0));
            let h = f64::from(rect.height().max(1.0));
            let uniform = ViewUniform {
                center_scale: [
                    (self.view.center.x - origin.x) as f32,
                    (self.view.center.y - origin.y) as f32,
                    (2.0 * self.view.scale / w) as f32,
                    (2.0 * self.view.scale / h) as f32,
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
        let world = self.view.world_from_screen(pos);
        self.session
            .fixed_near(world, f64::from(GRAB_RADIUS) / self.view.scale)
    }

    /// Mouse edits of the viewport: drag a fixed point (or pan), double-click adds a fixed
    /// point (or fits, outside the domain), right-click removes one.
    pub(crate) fn edit_ui(&mut self, ui: &egui::Ui, response: &egui::Response) {
        if response.drag_started_by(egui::PointerButton::Primary) {
            let origin = ui.input(|i| i.pointer.press_origin());
            if let Some(p) = origin.and_then(|o| self.fixed_under(o)) {
                self.act(Action::GrabFixed(p));
            }
        }
        if self.drag.is_some() {
            if let Some(pos) = response.interact_pointer_pos() {
                let w = self.view.world_from_screen(pos);
                self.act(Action::DragFixed(w));
            }
            if !response.dragged() {
                self.act(Action::DropFixed);
            }
        } else if response.dragged() {
            self.view.pan(response.drag_delta());
            self.auto_fit = false;
        }
        let click_pos = ui.input(|i| i.pointer.interact_pos());

        if response.double_clicked()
            && let Some(pos) = click_pos
        {
            let w = self.view.world_from_screen(pos);
            self.act(Action::DoubleClick(w));
        }
        if response.secondary_clicked()
            && let Some(pos) = click_pos
            && let Some(p) = self.fixed_under(pos)
        {
            self.act(Action::Session(Command::RemoveFixed(p)));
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
        for [a, b] in &self.outline.1 {
            painter.line_segment(
                [
                    self.view.screen_from_world(*a),
                    self.view.screen_from_world(*b),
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
            .outline
            .0
            .as_ref()
            .is_some_and(|(g, b)| Arc::ptr_eq(g, &geometry) && *b == bbox);
        if !same {
            let contour = zero_contour(geometry.as_ref(), bbox, 200);
            self.outline = (Some((geometry, bbox)), contour);
        }
    }

    /// The domain's outline as the viewport draws it before the first triangles.
    pub fn domain_outline(&mut self) -> &[[DVec2; 2]] {
        if let (Some(geometry), Some(bbox)) = (self.session.geometry(), self.session.bbox()) {
            self.refresh_outline(geometry, bbox);
        }
        &self.outline.1
    }

    /// The dragged point's handle, and the hint when the pointer is outside the domain.
    pub(crate) fn drag_ui(&self, painter: &egui::Painter) {
        use egui::{Color32, FontId, Stroke};
        let Some(d) = &self.drag else {
            return;
        };
        let at = self.view.screen_from_world(d.current);
        painter.circle_stroke(at, GRAB_RADIUS + 3.0, Stroke::new(2.5, Color32::BLACK));
        if d.refused.is_some() {
            let ptr = self.view.screen_from_world(d.pointer);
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
        let pos = if response.dragged() || (self.script.is_some() && self.drag.is_none()) {
            None
        } else {
            response.hover_pos()
        };
        let Some(pos) = pos else {
            self.hover = None;
            self.hover_key = None;
            return;
        };
        let key = (pos, self.session.version());
        if self.hover_key != Some(key) {
            self.hover_key = Some(key);
            self.hover = self.session.shown().and_then(|m| {
                let world: DVec2 = self.view.world_from_screen(pos);
                let radius = 6.0 / self.view.scale;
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
        let w = self.view.world_from_screen(pos);
        let at = format!("(x, y) = ({:.4}, {:.4})", w.x, w.y);
        let text = match self.hover {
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
}
