//! Screenshots of the Draw and Boundary modes in the real window (run under Xvfb), and the
//! frame times of a live drag:
//!
//! ```sh
//! xvfb-run -a -s "-screen 0 1600x1000x24" cargo run -p kmg-app --example draw_shots -- OUT_DIR
//! ```
//!
//! It draws a rectangle minus two circles, a polygon in progress (snapped to the rectangle's
//! corner and the grid), drags a circle for 90 frames while the mesher runs, names the
//! boundary, and writes `draw-polygon.png`, `draw-drag.png`, `draw-boundary.png` to OUT_DIR.

use kmg_app::shots::{ShotQueue, ShotScript, out_dir, run_shots};
use std::time::Instant;

use kmg_app::app::draw_tool::{DrawAction, Mode, Tool};
use kmg_app::{Action, StudioApp, args::AppConfig};
use kmg_core::DVec2;

struct Shots {
    app: StudioApp,
    phase: usize,
    wait: usize,
    drag_frame: usize,
    frame_ms: Vec<f64>,
    last: Option<Instant>,
    iterations: (usize, usize),
    shots: ShotQueue,
    done: bool,
}

const DRAG_FRAMES: usize = 90;

impl Shots {
    fn d(&mut self, a: DrawAction) {
        self.app.act(Action::Draw(a));
    }

    fn ready(&self) -> bool {
        let s = self.app.session();
        !s.building() && s.has_mesh() && !self.app.busy()
    }

    fn shot(&mut self, ctx: &egui::Context, name: &str) {
        self.shots.request(ctx, name);
    }

    fn script(&mut self, ctx: &egui::Context) {
        let p = |x: f64, y: f64| DVec2::new(x, y);
        if self.wait > 0 {
            self.wait -= 1;
            return;
        }
        match self.phase {
            0 if self.ready() => {
                self.d(DrawAction::SetMode(Mode::Draw));
                self.d(DrawAction::SetTool(Tool::Rectangle));
                self.d(DrawAction::Press(p(0.0, 0.0)));
                self.d(DrawAction::Drag(p(1.0, 0.5)));
                self.d(DrawAction::Release(p(2.0, 1.0)));
                self.phase = 1;
                self.wait = 5;
            }
            1 if self.ready() => {
                self.d(DrawAction::SetTool(Tool::Circle));
                for (c, r) in [((0.6, 0.5), 0.2), ((1.4, 0.5), 0.2)] {
                    self.d(DrawAction::Press(p(c.0, c.1)));
                    self.d(DrawAction::Release(p(c.0 + r, c.1)));
                }
                self.d(DrawAction::SetFormula("R1 - C1 - C2".into()));
                self.phase = 2;
                self.wait = 5;
            }
            2 if self.ready() => {
                self.app.act(Action::Step(40));
                self.phase = 3;
                self.wait = 5;
            }
            3 if self.ready() => {
                // A polygon in progress: its first vertex snapped to R1's corner, the others
                // to the grid.
                self.d(DrawAction::SetTool(Tool::Polygon));
                for v in [(0.004, 0.996), (0.31, 0.72), (0.19, 0.26), (-0.28, 0.43)] {
                    self.d(DrawAction::Press(p(v.0, v.1)));
                    self.d(DrawAction::Release(p(v.0, v.1)));
                }
                self.phase = 4;
                self.wait = 3;
            }
            4 => {
                self.shot(ctx, "draw-polygon.png");
                self.phase = 5;
                self.wait = 3;
            }
            5 => {
                self.d(DrawAction::Escape);
                self.d(DrawAction::SetTool(Tool::Select));
                self.d(DrawAction::Press(p(0.6, 0.5)));
                self.app.act(Action::TogglePlay);
                self.iterations.0 = self.app.session().iteration();
                self.phase = 6;
                self.last = None;
            }
            6 => {
                let now = Instant::now();
                if let Some(l) = self.last {
                    self.frame_ms
                        .push(now.duration_since(l).as_secs_f64() * 1e3);
                }
                self.last = Some(now);
                let t = self.drag_frame as f64 / DRAG_FRAMES as f64;
                self.d(DrawAction::Drag(p(0.6 + 0.3 * t, 0.5 + 0.15 * t)));
                self.drag_frame += 1;
                if self.drag_frame == 60 {
                    self.shot(ctx, "draw-drag.png");
                }
                if self.drag_frame > DRAG_FRAMES {
                    self.d(DrawAction::Release(p(0.9, 0.65)));
                    self.iterations.1 = self.app.session().iteration();
                    self.app.act(Action::TogglePlay);
                    self.phase = 7;
                }
            }
            7 if self.ready() => {
                self.app.act(Action::Step(30));
                self.phase = 8;
                self.wait = 3;
            }
            8 if self.ready() => {
                self.d(DrawAction::SetMode(Mode::Boundary));
                let names: [(&[(f64, f64)], &str); 4] = [
                    (&[(1.0, 1.0)], "inlet"),
                    (&[(1.0, 0.0)], "outlet"),
                    (&[(0.0, 0.5), (2.0, 0.5)], "wall"),
                    (&[(0.9, 0.85), (1.4, 0.7)], "hole"),
                ];
                for (points, name) in names {
                    for (k, q) in points.iter().enumerate() {
                        self.d(DrawAction::SelectSegment {
                            at: p(q.0, q.1),
                            add: k > 0,
                        });
                    }
                    self.d(DrawAction::NameSelection(name.into()));
                }
                self.d(DrawAction::SelectSegment {
                    at: p(1.0, 1.0),
                    add: false,
                });
                self.phase = 9;
                self.wait = 5;
            }
            9 if self.ready() => {
                self.app.act(Action::Step(60));
                self.phase = 10;
                self.wait = 5;
            }
            10 if self.ready() => {
                self.shot(ctx, "draw-boundary.png");
                self.phase = 11;
            }
            11 if self.shots.is_empty() => {
                self.report();
                self.done = true;
                // Nothing to save: no unsaved-changes question holds the window open.
                self.app.session_mut().mark_saved();
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            _ => {}
        }
    }

    fn report(&self) {
        let mut v = self.frame_ms.clone();
        v.sort_by(f64::total_cmp);
        if v.is_empty() {
            return;
        }
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
        println!(
            "drag: {} frames, frame time mean {mean:.1} ms, median {:.1} ms, p95 {:.1} ms, max {:.1} ms; \
             {} mesher iterations during the drag",
            v.len(),
            q(0.5),
            q(0.95),
            q(1.0),
            self.iterations.1 - self.iterations.0
        );
    }
}

impl ShotScript for Shots {
    fn app(&mut self) -> &mut StudioApp {
        &mut self.app
    }
    fn shots(&mut self) -> &mut ShotQueue {
        &mut self.shots
    }
    fn done(&self) -> bool {
        self.done
    }
    fn script(&mut self, ctx: &egui::Context) {
        Shots::script(self, ctx);
    }
}

fn main() {
    let out = out_dir();
    let config = AppConfig {
        example: "disc".into(),
        restore: false,
        ..AppConfig::default()
    };
    run_shots(
        "KMG Studio — drawing",
        [1400.0, 900.0],
        config,
        move |app| Shots {
            app,
            phase: 0,
            wait: 0,
            drag_frame: 0,
            frame_ms: Vec::new(),
            last: None,
            iterations: (0, 0),
            shots: ShotQueue::new(out),
            done: false,
        },
    );
}
