//! Screenshots of the editor's trust fixes in the real window (run under Xvfb):
//!
//! ```sh
//! xvfb-run -a -s "-screen 0 1600x1000x24" cargo run -p kmg-app --example trust_shots -- OUT_DIR
//! xvfb-run -a -s "-screen 0 1600x1000x24" cargo run -p kmg-app --example trust_shots -- OUT_DIR small
//! ```
//!
//! The first run draws the 2 × 1 plate minus two holes, runs it to convergence, drags the
//! left hole by its body (no button pressed after: the mesh converges again on its own) and
//! writes `plate-after-drag.png`; then it imports a 12-tooth gear (an SVG of lines and arcs
//! with a round bore) and writes `gear-boundary.png` in Boundary mode. The second (`small`)
//! opens a 1024 × 700 window in Draw mode and writes `draw-1024x700.png`.

use kmg_app::shots::{ShotQueue, ShotScript, out_dir, run_shots};
use std::path::PathBuf;

use kmg_app::app::draw_tool::{DrawAction, Mode, Tool};
use kmg_app::{Action, StudioApp, args::AppConfig};
use kmg_core::DVec2;

struct Shots {
    app: StudioApp,
    out: PathBuf,
    small: bool,
    phase: usize,
    wait: usize,
    shots: ShotQueue,
    done: bool,
}

/// A gear of 12 teeth on a 40 × 40 mm page: root radius 15, tip radius 19, the teeth made of
/// lines and arcs, a bore of radius 5.
fn gear_svg() -> String {
    let c = 20.0;
    let (root, tip) = (15.0f64, 19.0f64);
    let n = 12;
    let pitch = std::f64::consts::TAU / n as f64;
    let at = |r: f64, a: f64| (c + r * a.cos(), c + r * a.sin());
    let mut d = String::new();
    for k in 0..n {
        let a0 = k as f64 * pitch;
        let (a1, a2, a3) = (a0 + 0.25 * pitch, a0 + 0.35 * pitch, a0 + 0.65 * pitch);
        let a4 = a0 + 0.75 * pitch;
        let p0 = at(root, a0);
        if k == 0 {
            d += &format!("M {:.4} {:.4} ", p0.0, p0.1);
        }
        let p1 = at(root, a1);
        d += &format!("A {root} {root} 0 0 1 {:.4} {:.4} ", p1.0, p1.1);
        let p2 = at(tip, a2);
        d += &format!("L {:.4} {:.4} ", p2.0, p2.1);
        let p3 = at(tip, a3);
        d += &format!("A {tip} {tip} 0 0 1 {:.4} {:.4} ", p3.0, p3.1);
        let p4 = at(root, a4);
        d += &format!("L {:.4} {:.4} ", p4.0, p4.1);
        let p5 = at(root, a0 + pitch);
        d += &format!("A {root} {root} 0 0 1 {:.4} {:.4} ", p5.0, p5.1);
    }
    d += "Z";
    format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="40mm" height="40mm" viewBox="0 0 40 40">
  <path id="gear" d="{d}"/>
  <circle id="bore" cx="20" cy="20" r="5"/>
</svg>"#
    )
}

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

    fn state(&self, what: &str) {
        let s = self.app.session();
        println!(
            "{what}: iteration {}, converged {}, {} nodes, q_min {:.3}, {}",
            s.iteration(),
            s.converged(),
            s.node_count(),
            s.quality_stats().q_min,
            s.last_event_text()
        );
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
                self.d(DrawAction::Press(p(-1.0, -0.5)));
                self.d(DrawAction::Release(p(1.0, 0.5)));
                self.d(DrawAction::SetTool(Tool::Circle));
                for c in [-0.5, 0.5] {
                    self.d(DrawAction::Press(p(c, 0.0)));
                    self.d(DrawAction::Release(p(c + 0.2, 0.0)));
                }
                self.d(DrawAction::SetFormula("R1 - C1 - C2".into()));
                self.app.act(Action::RunToConvergence);
                self.phase = 1;
                self.wait = 5;
            }
            1 if self.ready() => {
                self.state("the plate");
                if self.small {
                    self.d(DrawAction::Select(Some("C1".into())));
                    self.phase = 10;
                    self.wait = 5;
                    return;
                }
                // Drag C1 by its body on the converged mesh, then nothing pressed.
                self.d(DrawAction::SetTool(Tool::Select));
                self.d(DrawAction::Press(p(-0.5, 0.0)));
                for k in 1..=5 {
                    let t = k as f64 / 5.0;
                    self.d(DrawAction::Drag(p(-0.5 + 0.15 * t, 0.15 * t)));
                }
                self.d(DrawAction::Release(p(-0.35, 0.15)));
                self.phase = 2;
                self.wait = 5;
            }
            2 if self.ready() => {
                self.state("after the drag");
                self.d(DrawAction::SetMode(Mode::Mesh));
                self.phase = 3;
                self.wait = 5;
            }
            3 => {
                self.shot(ctx, "plate-after-drag.png");
                self.phase = 4;
                self.wait = 3;
            }
            4 => {
                let file = self.out.join("gear.svg");
                if let Err(e) = std::fs::write(&file, gear_svg()) {
                    eprintln!("cannot write {}: {e}", file.display());
                }
                // Nothing to keep: no unsaved-changes question.
                self.app.session_mut().mark_saved();
                self.app.act(Action::ImportPath(file));
                self.phase = 5;
                self.wait = 5;
            }
            5 if self.ready() => {
                self.state("the gear");
                self.d(DrawAction::SetMode(Mode::Boundary));
                let names: Vec<String> = self
                    .app
                    .boundary_legend()
                    .into_iter()
                    .map(|(n, _)| n)
                    .collect();
                println!("gear boundary names: {names:?}");
                self.phase = 6;
                self.wait = 5;
            }
            6 => {
                self.shot(ctx, "gear-boundary.png");
                self.phase = 11;
            }
            10 => {
                self.shot(ctx, "draw-1024x700.png");
                println!("viewport: {:?}", self.app.view().rect);
                self.phase = 11;
            }
            11 if self.shots.is_empty() => {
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
    let small = std::env::args().nth(2).is_some_and(|a| a == "small");
    let size = if small {
        [1024.0, 700.0]
    } else {
        [1400.0, 900.0]
    };
    let config = AppConfig {
        example: "disc".into(),
        restore: false,
        ..AppConfig::default()
    };
    run_shots("KMG Studio — trust", size, config, move |app| Shots {
        app,
        out: out.clone(),
        small,
        phase: 0,
        wait: 0,
        shots: ShotQueue::new(out),
        done: false,
    });
}
