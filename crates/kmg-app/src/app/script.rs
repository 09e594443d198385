//! The scripted start: steps, refinement, pan/zoom frames, the screenshot and the report.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use super::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ScriptPhase {
    Stepping,
    Settling(u32),
    PanZoom(usize),
    WaitingForScreenshot,
    Done,
}

/// The outcome of a scripted start, read by `main` after the window closed.
#[derive(Clone, Debug, Default)]
pub struct ScriptOutcome {
    /// What went wrong, if anything (the process then exits non-zero).
    pub error: Option<String>,
    /// Lines to print (the report, the viewport rectangle of the screenshot).
    pub lines: Vec<String>,
    /// Whether the script reached its end.
    pub finished: bool,
}

pub(crate) struct ScriptRunner {
    pub(crate) script: Script,
    pub(crate) phase: ScriptPhase,
    pub(crate) shot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    pub(crate) outcome: Arc<Mutex<ScriptOutcome>>,
    pub(crate) uploads_before: u64,
    /// When the first scripted frame ran.
    pub(crate) started: Option<Instant>,
    /// When the scripted refinement was asked for.
    pub(crate) refine_started: Option<Instant>,
    /// What asked for each frame while stepping: `file:line reason` → passes (egui's
    /// `repaint_causes` of the pass before), for the report.
    pub(crate) causes: std::collections::BTreeMap<String, usize>,
}

impl StudioApp {
    pub(crate) fn script_logic(&mut self, ctx: &egui::Context) {
        let busy = self.busy();
        let uploads = self
            .counters
            .uploads
            .load(std::sync::atomic::Ordering::Relaxed);
        let nodes = self.session.node_count();
        let Some(run) = &mut self.script else {
            return;
        };
        if run.phase == ScriptPhase::Stepping {
            for c in ctx.repaint_causes() {
                let file = c.file.rsplit(['/', '\\']).next().unwrap_or(c.file);
                *run.causes
                    .entry(format!("{file}:{} {}", c.line, c.reason).trim().to_owned())
                    .or_default() += 1;
            }
            // The mesher runs flat out on its thread (or a helper refines): the window
            // looks as `busy_frame_delay` says.
            let progress = self.session.progress().is_some();
            ctx.request_repaint_after(crate::app::busy_frame_delay(
                true,
                progress,
                false,
                crate::app::cores(),
            ));
        } else {
            ctx.request_repaint();
        }
        if let Some(e) = self.distance_failure.take() {
            run.fail(format!("--distance: {e}"));
        }
        match run.phase {
            ScriptPhase::Stepping => {
                if let Some(e) = self.session.error() {
                    run.fail(format!("the mesher failed: {e}"));
                    run.phase = ScriptPhase::Done;
                } else if !busy {
                    let started = *run.started.get_or_insert_with(Instant::now);
                    match run.refine_started {
                        None => {
                            let summary = frame_summary(&self.clock.mark());
                            let w = self.session.worker_times();
                            let causes: Vec<String> = std::mem::take(&mut run.causes)
                                .into_iter()
                                .map(|(c, n)| format!("{c} ×{n}"))
                                .collect();
                            run.line(format!(
                                "repaints asked for while stepping: {}",
                                causes.join("; ")
                            ));
                            run.line(format!(
                                "worker: {} steps in {:.0} ms, {} snapshots in {:.0} ms",
                                w.steps, w.step_ms, w.snapshots, w.snapshot_ms
                            ));
                            run.line(format!(
                                "smoothing: {} iterations, {nodes} nodes, {:.2} ms per step, \
                                 the worker's time from Step 0 to the end {:.0} ms, seen by the \
                                 window after {:.0} ms (converged: {}), {summary} \
                                 (first frame, egui's start-up, apart: {:.0} ms)",
                                self.session.iteration(),
                                self.session.step_ms(),
                                self.session.run_ms().unwrap_or(f64::NAN),
                                started.elapsed().as_secs_f64() * 1e3,
                                self.session.converged(),
                                1e3 * self.clock.first_frame().unwrap_or(0.0)
                            ));
                            if run.script.refine > 0 {
                                let levels = run.script.refine;
                                run.refine_started = Some(Instant::now());
                                if let Err(e) = self.session.apply(Command::Refine(levels)) {
                                    run.fail(format!("refinement failed: {e}"));
                                    run.phase = ScriptPhase::Done;
                                }
                                return;
                            }
                        }
                        Some(t) => {
                            let summary = frame_summary(&self.clock.mark());
                            run.line(format!(
                                "refined {}x in {:.0} ms (on the worker): {} triangles, {summary}",
                                run.script.refine,
                                t.elapsed().as_secs_f64() * 1e3,
                                self.session.qualities().len()
                            ));
                            match self.session.refined() {
                                None => run.fail("the refined mesh is not shown".to_owned()),
                                Some(r) => run.line(format!(
                                    "refinement helper: refine {:.0} ms, then the check {:.0} ms \
                                     beside the qualities and buffers {:.0} ms",
                                    r.times_ms[0], r.times_ms[1], r.times_ms[2]
                                )),
                            }
                        }
                    }
                    run.phase = ScriptPhase::Settling(if run.script.file_dialog { 8 } else { 3 });
                    self.viewport.needs_fit = true;
                    if run.script.file_dialog {
                        self.files.dialogs = Arc::new(crate::files::NoDialogs(
                            "--file-dialog: the studio's own dialog, as in a session without an \
                             XDG desktop portal"
                                .to_owned(),
                        ));
                        self.actions.push(Action::SaveSceneAs);
                    }
                } else {
                    run.started.get_or_insert_with(Instant::now);
                }
            }
            ScriptPhase::Settling(n) => {
                if n > 0 {
                    run.phase = ScriptPhase::Settling(n - 1);
                } else if run.script.pan_zoom_frames > 0 {
                    run.uploads_before = uploads;
                    self.clock.mark();
                    run.phase = ScriptPhase::PanZoom(0);
                } else {
                    run.phase = ScriptPhase::WaitingForScreenshot;
                    run.request_shot(ctx);
                }
            }
            ScriptPhase::PanZoom(i) => {
                let total = run.script.pan_zoom_frames;
                if i < total {
                    // Zoom in for the first half and out for the second, panning all along.
                    let factor = if i < total / 2 { 1.03 } else { 1.0 / 1.03 };
                    let anchor = self.viewport.view.rect.center() + egui::vec2(40.0, -25.0);
                    self.viewport.view.zoom_about(anchor, factor);
                    self.viewport.view.pan(egui::vec2(2.0, 1.0));
                    run.phase = ScriptPhase::PanZoom(i + 1);
                } else {
                    let summary = frame_summary(&self.clock.mark());
                    let tris = self.layer.triangles.len() / 3;
                    run.line(format!(
                        "pan/zoom: {tris} triangles, {summary}, GPU mesh uploads during pan/zoom: \
                         {}",
                        uploads - run.uploads_before
                    ));
                    run.phase = ScriptPhase::WaitingForScreenshot;
                    run.request_shot(ctx);
                }
            }
            ScriptPhase::WaitingForScreenshot => {
                if run.script.screenshot.is_none() {
                    run.phase = ScriptPhase::Done;
                } else if let Some(image) = run.shot.lock().ok().and_then(|mut s| s.take()) {
                    if let Some(path) = run.script.screenshot.clone() {
                        match crate::png_out::save_png(&path, &image) {
                            Ok(()) => run.line(format!("screenshot: {}", path.display())),
                            Err(e) => run.fail(format!("cannot save {}: {e}", path.display())),
                        }
                    }
                    let ppp = image.width() as f32 / ctx.content_rect().width().max(1.0);
                    let r = self.viewport.rect;
                    run.line(format!(
                        "viewport_px={},{},{},{}",
                        (r.min.x * ppp).round(),
                        (r.min.y * ppp).round(),
                        (r.max.x * ppp).round(),
                        (r.max.y * ppp).round()
                    ));
                    run.phase = ScriptPhase::Done;
                }
            }
            ScriptPhase::Done => return,
        }
        if run.phase == ScriptPhase::Done {
            if let Ok(mut o) = run.outcome.lock() {
                o.finished = true;
                if run.script.report {
                    o.lines.push(format!(
                        "gpu: {} mesh uploads, {} frames painted",
                        uploads,
                        self.counters
                            .frames
                            .load(std::sync::atomic::Ordering::Relaxed)
                    ));
                }
            }
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }
}

impl ScriptRunner {
    pub(crate) fn line(&self, s: String) {
        if let Ok(mut o) = self.outcome.lock() {
            o.lines.push(s);
        }
    }
    pub(crate) fn fail(&self, e: String) {
        if let Ok(mut o) = self.outcome.lock() {
            o.error.get_or_insert(e);
        }
    }
    pub(crate) fn request_shot(&self, ctx: &egui::Context) {
        if self.script.screenshot.is_some() {
            let slot = self.shot.clone();
            let repaint = ctx.clone();
            ctx.request_screenshot(move |image| {
                if let Ok(mut s) = slot.lock() {
                    *s = Some(image);
                }
                repaint.request_repaint();
            });
        }
    }
}
