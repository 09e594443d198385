//! The viewport's camera: an explicit `screen_from_world` transform (y up in the world, down on
//! the screen), pan, zoom about a point and fit.

use egui::{Pos2, Rect, Vec2, pos2};
use kmg_core::{BBox, DVec2};

/// A 2-d camera: the world point at the centre of the viewport and the pixels (points) per
/// world unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// World point shown at the centre of [`View::rect`].
    pub center: DVec2,
    /// Screen points per world unit.
    pub scale: f64,
    /// The viewport rectangle on the screen, in points.
    pub rect: Rect,
}

impl Default for View {
    fn default() -> Self {
        Self {
            center: DVec2::ZERO,
            scale: 100.0,
            rect: Rect::from_min_size(Pos2::ZERO, Vec2::splat(100.0)),
        }
    }
}

/// Zoom limits, in screen points per world unit.
const MIN_SCALE: f64 = 1e-3;
const MAX_SCALE: f64 = 1e9;

impl View {
    /// The screen position of a world point.
    pub fn screen_from_world(&self, p: DVec2) -> Pos2 {
        let c = self.rect.center();
        pos2(
            c.x + ((p.x - self.center.x) * self.scale) as f32,
            c.y - ((p.y - self.center.y) * self.scale) as f32,
        )
    }

    /// The world point under a screen position.
    pub fn world_from_screen(&self, s: Pos2) -> DVec2 {
        let c = self.rect.center();
        DVec2::new(
            self.center.x + f64::from(s.x - c.x) / self.scale,
            self.center.y - f64::from(s.y - c.y) / self.scale,
        )
    }

    /// Moves the picture by `delta` screen points (a drag).
    pub fn pan(&mut self, delta: Vec2) {
        self.center.x -= f64::from(delta.x) / self.scale;
        self.center.y += f64::from(delta.y) / self.scale;
    }

    /// Multiplies the scale by `factor`, keeping the world point under `anchor` where it is.
    pub fn zoom_about(&mut self, anchor: Pos2, factor: f64) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        let before = self.world_from_screen(anchor);
        self.scale = (self.scale * factor).clamp(MIN_SCALE, MAX_SCALE);
        let after = self.world_from_screen(anchor);
        self.center += before - after;
    }

    /// Shows all of `bbox` with a small margin.
    pub fn fit(&mut self, bbox: BBox) {
        self.fit_below(bbox, 0.0);
    }

    /// Shows all of `bbox` in the part of the viewport below its top `top` points (where an
    /// overlay such as the legend sits).
    pub fn fit_below(&mut self, bbox: BBox, top: f32) {
        let top = top.clamp(0.0, 0.5 * self.rect.height());
        let inner = Rect::from_min_max(self.rect.min + Vec2::new(0.0, top), self.rect.max);
        let size = bbox.size();
        let w = f64::from(inner.width().max(1.0));
        let h = f64::from(inner.height().max(1.0));
        let sx = if size.x > 0.0 { w / size.x } else { 1.0 };
        let sy = if size.y > 0.0 { h / size.y } else { 1.0 };
        let scale = 0.92 * sx.min(sy);
        if scale.is_finite() && scale > 0.0 {
            self.scale = scale.clamp(MIN_SCALE, MAX_SCALE);
        }
        let mid = DVec2::new(
            0.5 * (bbox.min[0] + bbox.max[0]),
            0.5 * (bbox.min[1] + bbox.max[1]),
        );
        // Put the box's middle at the middle of `inner`.
        let shift = inner.center() - self.rect.center();
        self.center = mid - DVec2::new(f64::from(shift.x), -f64::from(shift.y)) / self.scale;
    }
}

/// Axis ticks of the world interval `[lo, hi]` seen at `scale` screen points per unit: the
/// step, the smallest of 1, 2 or 5 × 10^k that is at least `min_px` points wide, and its
/// multiples inside the interval (none when the interval or the scale is not usable, at most
/// 1 000).
pub fn axis_ticks(lo: f64, hi: f64, scale: f64, min_px: f64) -> (f64, Vec<f64>) {
    if !(lo.is_finite() && hi.is_finite() && hi > lo && scale > 0.0 && min_px > 0.0) {
        return (0.0, Vec::new());
    }
    let least = min_px / scale;
    let mut step = 10f64.powf(least.log10().floor());
    for m in [1.0, 2.0, 5.0, 10.0] {
        if m * step >= least * (1.0 - 1e-12) {
            step *= m;
            break;
        }
    }
    let (a, b) = ((lo / step).ceil(), (hi / step).floor());
    if !(b - a < 1000.0) {
        return (step, Vec::new());
    }
    let ticks = (a as i64..=b as i64)
        .map(|k| {
            let v = k as f64 * step;
            // No "-0".
            if v == 0.0 { 0.0 } else { v }
        })
        .collect();
    (step, ticks)
}

/// A tick value as the axes write it: as many decimals as the step needs.
pub fn tick_label(v: f64, step: f64) -> String {
    let decimals = if step > 0.0 {
        (-step.log10().floor()).max(0.0) as usize
    } else {
        0
    };
    let v = if v.abs() < 0.5 * step { 0.0 } else { v };
    format!("{v:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_ticks_are_round_steps_inside_the_interval() {
        // 100 points per unit, 60 points at least: a step of 1.
        let (step, t) = axis_ticks(-0.3, 2.7, 100.0, 60.0);
        assert_eq!(step, 1.0);
        assert_eq!(t, vec![0.0, 1.0, 2.0]);
        // 1000 points per unit, 60 points: 0.06 → 0.1.
        let (step, t) = axis_ticks(0.0, 0.35, 1000.0, 60.0);
        assert!((step - 0.1).abs() < 1e-15);
        assert_eq!(t.len(), 4);
        // 0.025 → 0.05; 0.15 → 0.2.
        assert!((axis_ticks(0.0, 1.0, 2400.0, 60.0).0 - 0.05).abs() < 1e-15);
        assert!((axis_ticks(0.0, 1.0, 400.0, 60.0).0 - 0.2).abs() < 1e-15);
        assert_eq!(axis_ticks(1.0, 1.0, 100.0, 60.0).1, Vec::<f64>::new());
        assert_eq!(axis_ticks(0.0, f64::NAN, 100.0, 60.0).1, Vec::<f64>::new());
        assert_eq!(tick_label(0.30000000000000004, 0.1), "0.3");
        assert_eq!(tick_label(-1e-17, 0.05), "0.00");
        assert_eq!(tick_label(20.0, 10.0), "20");
    }

    fn view() -> View {
        View {
            center: DVec2::new(1.0, 2.0),
            scale: 50.0,
            rect: Rect::from_min_size(pos2(10.0, 20.0), Vec2::new(400.0, 300.0)),
        }
    }

    #[test]
    fn transforms_are_inverse_and_y_points_up() {
        let v = view();
        let p = DVec2::new(1.5, 2.25);
        let s = v.screen_from_world(p);
        assert!((v.world_from_screen(s) - p).length() < 1e-5);
        assert_eq!(v.screen_from_world(v.center), v.rect.center());
        // Up in the world is up on the screen (smaller y).
        assert!(v.screen_from_world(DVec2::new(1.0, 3.0)).y < v.rect.center().y);
        assert!((s.x - (210.0 + 25.0)).abs() < 1e-4);
    }

    #[test]
    fn zoom_keeps_the_anchor_and_pan_moves_by_the_drag() {
        let mut v = view();
        let anchor = pos2(300.0, 100.0);
        let w = v.world_from_screen(anchor);
        v.zoom_about(anchor, 3.0);
        assert!((v.scale - 150.0).abs() < 1e-9);
        assert!((v.world_from_screen(anchor) - w).length() < 1e-6);
        v.zoom_about(anchor, f64::NAN);
        assert!((v.scale - 150.0).abs() < 1e-9);
        let p = DVec2::new(0.3, 0.7);
        let before = v.screen_from_world(p);
        v.pan(Vec2::new(12.0, -7.0));
        let after = v.screen_from_world(p);
        assert!((after - before - Vec2::new(12.0, -7.0)).length() < 1e-3);
    }

    #[test]
    fn fit_below_keeps_the_top_free() {
        let mut v = view();
        let bb = BBox::new([-1.0, -1.0], [1.0, 1.0]);
        v.fit_below(bb, 100.0);
        let top = v.rect.top() + 100.0;
        for p in [[-1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [1.0, -1.0]] {
            let s = v.screen_from_world(DVec2::new(p[0], p[1]));
            assert!(v.rect.contains(s) && s.y >= top, "{p:?} -> {s:?}");
        }
    }

    #[test]
    fn fit_shows_the_whole_box() {
        let mut v = view();
        let bb = BBox::new([-1.0, -2.0], [2.0, 2.0]);
        v.fit(bb);
        for p in [[-1.0, -2.0], [2.0, 2.0], [-1.0, 2.0], [2.0, -2.0]] {
            let s = v.screen_from_world(DVec2::new(p[0], p[1]));
            assert!(v.rect.contains(s), "{p:?} -> {s:?}");
        }
    }
}
