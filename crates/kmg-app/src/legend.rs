//! The legend drawn over the viewport: the colour bar of q, q_min, the hatched swatch, the
//! medial axis.

/// Height of the legend box, in points.
pub const LEGEND_HEIGHT: f32 = 104.0;

/// Draws the legend in the top-left corner of `rect`; `medial_axis`: whether the medial axis is
/// drawn (it gets a line of the legend).
pub fn draw(painter: &egui::Painter, rect: egui::Rect, q_min: f64, medial_axis: bool) {
    use egui::{Color32, FontId, Rect, Stroke, pos2, vec2};
    let origin = rect.min + vec2(12.0, 12.0);
    let bar = Rect::from_min_size(origin + vec2(8.0, 22.0), vec2(170.0, 14.0));
    let bg = Rect::from_min_size(origin, vec2(186.0, LEGEND_HEIGHT));
    painter.rect_filled(bg, 4.0, Color32::from_white_alpha(225));
    painter.text(
        origin + vec2(8.0, 4.0),
        egui::Align2::LEFT_TOP,
        "triangle quality q",
        FontId::proportional(13.0),
        Color32::BLACK,
    );
    let mut mesh = egui::Mesh::default();
    let n = 32;
    for i in 0..=n {
        let t = f64::from(i) / f64::from(n);
        let x = bar.left() + bar.width() * t as f32;
        let c = crate::colormap::viridis_color(t);
        mesh.colored_vertex(pos2(x, bar.top()), c);
        mesh.colored_vertex(pos2(x, bar.bottom()), c);
        if i > 0 {
            let k = 2 * i;
            mesh.add_triangle(k - 2, k - 1, k);
            mesh.add_triangle(k - 1, k + 1, k);
        }
    }
    painter.add(mesh);
    let xq = bar.left() + bar.width() * q_min as f32;
    painter.line_segment(
        [pos2(xq, bar.top() - 3.0), pos2(xq, bar.bottom() + 3.0)],
        Stroke::new(2.0, crate::colormap::BAD_RED),
    );
    for (t, label) in [(0.0, "0"), (0.5, "0.5"), (1.0, "1")] {
        painter.text(
            pos2(bar.left() + bar.width() * t, bar.bottom() + 2.0),
            egui::Align2::CENTER_TOP,
            label,
            FontId::proportional(11.0),
            Color32::BLACK,
        );
    }
    // The hatched swatch for q < q_min, drawn like the shader's stripes.
    let sw = Rect::from_min_size(pos2(bar.left(), bar.bottom() + 18.0), vec2(26.0, 14.0));
    painter.rect_filled(sw, 0.0, Color32::from_rgb(255, 217, 217));
    let clip = painter.with_clip_rect(sw);
    let mut x = sw.left() - sw.height();
    while x < sw.right() {
        clip.line_segment(
            [pos2(x, sw.bottom()), pos2(x + sw.height(), sw.top())],
            Stroke::new(3.0, crate::colormap::BAD_RED),
        );
        x += 7.0;
    }
    painter.text(
        pos2(sw.right() + 6.0, sw.center().y),
        egui::Align2::LEFT_CENTER,
        format!("q < q_min = {q_min:.2}"),
        FontId::proportional(12.0),
        Color32::BLACK,
    );
    if medial_axis {
        let c = pos2(bar.left() + 13.0, sw.bottom() + 12.0);
        painter.circle(
            c,
            3.0,
            crate::gpu_mesh::MEDIAL_COLOR,
            Stroke::new(1.0, Color32::BLACK),
        );
        painter.text(
            pos2(sw.right() + 6.0, c.y),
            egui::Align2::LEFT_CENTER,
            "medial axis",
            FontId::proportional(12.0),
            Color32::BLACK,
        );
    }
}
