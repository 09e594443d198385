//! Frame-time measurements: frame intervals and the app's own time per frame.

use std::collections::VecDeque;
use std::time::Instant;

/// Frame-time measurements.
#[derive(Clone, Debug, Default)]
pub struct FrameClock {
    last: Option<Instant>,
    recent: VecDeque<f64>,
    /// Every frame interval recorded since the last [`FrameClock::mark`], in seconds.
    pub recorded: Vec<f64>,
    work_start: Option<Instant>,
    /// The app's own time (logic + ui) of every frame since the last mark, in seconds (the
    /// first frame of all is in [`FrameClock::first_frame`]).
    pub work: Vec<f64>,
    first_frame: Option<f64>,
}

impl FrameClock {
    pub(crate) fn tick(&mut self) {
        let now = Instant::now();
        if let Some(last) = self.last {
            let dt = (now - last).as_secs_f64();
            self.recent.push_back(dt);
            if self.recent.len() > 60 {
                self.recent.pop_front();
            }
            self.recorded.push(dt);
        }
        self.last = Some(now);
        self.work_start = Some(now);
    }
    pub(crate) fn end_work(&mut self) {
        if let Some(t) = self.work_start.take() {
            let w = t.elapsed().as_secs_f64();
            // The very first frame is egui's start-up (fonts, atlas): kept apart.
            if self.first_frame.is_none() {
                self.first_frame = Some(w);
            } else {
                self.work.push(w);
            }
        }
    }
    /// The app time of the very first frame (egui's start-up), in seconds.
    pub fn first_frame(&self) -> Option<f64> {
        self.first_frame
    }
    /// Frames per second over the last 60 frames (0 before two frames).
    pub fn fps(&self) -> f64 {
        let sum: f64 = self.recent.iter().sum();
        if sum > 0.0 {
            self.recent.len() as f64 / sum
        } else {
            0.0
        }
    }
    /// Starts a new recording; returns the previous frame intervals and app times.
    pub fn mark(&mut self) -> (Vec<f64>, Vec<f64>) {
        (
            std::mem::take(&mut self.recorded),
            std::mem::take(&mut self.work),
        )
    }
}

/// Frame intervals and app times in words: frames, mean fps, the slowest frame, and the app's
/// own milliseconds per frame (logic + ui, without the rasterizer).
pub fn frame_summary((dts, work): &(Vec<f64>, Vec<f64>)) -> String {
    let sum: f64 = dts.iter().sum();
    let worst = dts.iter().copied().fold(0.0, f64::max);
    let mean = if sum > 0.0 {
        dts.len() as f64 / sum
    } else {
        0.0
    };
    let min = if worst > 0.0 { 1.0 / worst } else { 0.0 };
    let wsum: f64 = work.iter().sum();
    let wmean = if work.is_empty() {
        0.0
    } else {
        1e3 * wsum / work.len() as f64
    };
    let wmax = 1e3 * work.iter().copied().fold(0.0, f64::max);
    format!(
        "{} frames, mean {mean:.1} fps, slowest frame {min:.1} fps; app time per frame mean {wmean:.1} ms, max {wmax:.1} ms",
        dts.len()
    )
}
