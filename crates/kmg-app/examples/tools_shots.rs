//! A screenshot of the editor's tools in the real window (run under Xvfb):
//!
//! ```sh
//! xvfb-run -a -s "-screen 0 1600x1000x24" cargo run -p kmg-app --example tools_shots -- OUT_DIR
//! ```
//!
//! It opens `assets/scenes/plate-drawn.ron`, runs it to convergence, measures from the hole
//! C1's centre to R1's corner (2, 0) and on to (2, 1) in Measure mode, and writes
//! `tools-measure-axes.png` (the axes with their tick labels, the measure and its readout) to
//! OUT_DIR.

use std::path::PathBuf;

use kmg_app::app::draw_tool::{DrawAction, Mode};
use kmg_app::shots::{ShotQueue, ShotScript, out_dir, run_shots};
use kmg_app::{Action, StudioApp, args::AppConfig};
use kmg_core::DVec2;

struct Shots {
    app: StudioApp,
    phase: usize,
    wait: usize,
    shots: ShotQueue,
    done: bool,
}

impl Shots {
    fn ready(&self) -> bool {
        let s = self.app.session();
        !s.building() && s.has_mesh() && !self.app.busy()
    }

    fn script(&mut self, ctx: &egui::Context) {
        if self.wait > 0 {
            self.wait -= 1;
            return;
        }
        match self.phase {
            0 if self.ready() => {
                self.app.act(Action::RunToConvergence);
                self.phase = 1;
                self.wait = 5;
            }
            1 if self.ready() => {
                let app = &mut self.app;
                app.act(Action::Draw(DrawAction::SetMode(Mode::Measure)));
                for p in [(0.6, 0.5), (2.0, 0.0), (2.0, 1.0)] {
                    app.act(Action::Draw(DrawAction::Measure(DVec2::new(p.0, p.1))));
                }
                self.phase = 2;
                self.wait = 10;
            }
            2 => {
                self.shots.request(ctx, "tools-measure-axes.png");
                self.phase = 3;
            }
            3 if self.shots.is_empty() => {
                self.done = true;
                self.app.session_mut().mark_saved();
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            _ => {}
        }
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
    let scene =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/plate-drawn.ron");
    let config = AppConfig {
        scene: Some(scene),
        restore: false,
        ..AppConfig::default()
    };
    run_shots("KMG Studio — tools", [1500.0, 950.0], config, move |app| {
        Shots {
            app,
            phase: 0,
            wait: 0,
            shots: ShotQueue::new(out),
            done: false,
        }
    });
}
