//! The panels around the viewport: run controls, settings, plots and statistics. They only read
//! the session and push [`Action`]s; [`StudioApp::act`] carries them out.

use egui::{Color32, RichText};
use egui_plot::{Bar, BarChart, HLine, Line, Plot, PlotPoints, Points, VLine};
use kmg_core::{ForceLaw, examples};

use crate::app::{Action, RunMode, StudioApp};
use crate::colormap::{BAD_RED, viridis_color};
use crate::session::{Command, SizeChoice};

/// `1234567` as "1 234 567".
pub fn group_digits(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push('\u{202f}');
        }
        out.push(c);
    }
    out
}

impl StudioApp {
    /// "≈ N nodes expected" for the h0 in the field: the core's estimate
    /// ([`kmg_core::size::estimate()`]: `∫ 2/(√3 L²) dA` with the edge lengths `L` the scene asks
    /// for, its size objects and a drawing's local sizes included) of the scene as it would be
    /// meshed at that h0. Computed again only when the running geometry (a new one each
    /// restart: every edit of the domain or the size) or an h0 changes.
    pub fn node_estimate_text(&mut self) -> String {
        let h0 = self.draft_h0;
        let settings = self.session().settings();
        let key = (
            self.session().geometry(),
            h0.to_bits(),
            settings.h0.to_bits(),
        );
        let same = self.estimate.as_ref().is_some_and(|((g, a, b), _)| {
            (*a, *b) == (key.1, key.2)
                && match (g, &key.0) {
                    (Some(x), Some(y)) => std::sync::Arc::ptr_eq(x, y),
                    (None, None) => true,
                    _ => false,
                }
        });
        if !same {
            let mut file = settings.scene_file();
            file.h0 = h0;
            let nodes = file
                .to_scene()
                .ok()
                .and_then(|scene| kmg_core::size::estimate(&scene).ok())
                .map(|e| e.nodes);
            self.estimate = Some((key, nodes));
        }
        match self.estimate.as_ref().and_then(|e| e.1) {
            Some(nodes) if nodes.is_finite() => {
                format!("≈ {} nodes expected", group_digits(nodes.round() as u64))
            }
            _ => "– nodes expected".to_owned(),
        }
    }

    pub(crate) fn controls_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            // Run to convergence is stopped by the same button as Play.
            let playing = self.run_mode() != RunMode::Paused;
            // One width for both labels, so that the toolbar does not shift.
            let play = egui::Button::new(if playing { "Pause" } else { "Play" })
                .min_size(egui::vec2(52.0, 0.0));
            if ui.add(play).on_hover_text("Space").clicked() {
                self.push(Action::TogglePlay);
            }
            if ui.button("Step").on_hover_text("S or →").clicked() {
                self.push(Action::Step(1));
            }
            if ui.button("Step ×10").clicked() {
                self.push(Action::Step(10));
            }
            if ui.button("Run to convergence").clicked() {
                self.push(Action::RunToConvergence);
            }
            if ui.button("Reset").on_hover_text("R").clicked() {
                self.push(Action::Session(Command::Reset));
            }
            if ui.button("Fit").on_hover_text("F").clicked() {
                self.push(Action::Fit);
            }
            ui.separator();
            ui.add_enabled(
                !self.run.max_speed,
                egui::Slider::new(&mut self.run.speed, 1.0..=1000.0)
                    .logarithmic(true)
                    .suffix(" steps/s")
                    .text("speed"),
            );
            ui.checkbox(&mut self.run.max_speed, "max");
            if let Some(p) = self.session().progress() {
                ui.separator();
                let secs = p.started.elapsed().as_secs_f32();
                let bar = match p.fraction {
                    Some(f) => egui::ProgressBar::new(f).show_percentage(),
                    None => egui::ProgressBar::new((secs * 0.5).fract()).animate(true),
                };
                ui.add(bar.desired_width(160.0))
                    .on_hover_text(format!("{} ({secs:.1} s)", p.what));
                ui.label(format!("{} ({secs:.1} s)", p.what));
                if ui.button("Cancel").clicked() {
                    self.push(Action::Cancel);
                }
                // The bar moves at the busy frame rate (`busy_frame_delay`), not faster.
                ui.ctx()
                    .request_repaint_after(crate::app::progress_frame_for(crate::app::cores()));
            }
        });
    }

    pub(crate) fn status_ui(&mut self, ui: &mut egui::Ui) {
        // Wrapped: a long error is read in full, not cut at the window's edge.
        ui.horizontal_wrapped(|ui| {
            ui.label(format!(
                "Iteration {}: {}",
                self.session().iteration(),
                self.session().last_event_text()
            ));
            if let Some(e) = self.session().error() {
                ui.separator();
                ui.add(egui::Label::new(RichText::new(e.to_string()).color(BAD_RED)).wrap());
            }
            if let Some(m) = self.message() {
                ui.separator();
                let (text, error) = (m.0.to_owned(), m.1);
                ui.add(
                    egui::Label::new(if error {
                        RichText::new(text).color(BAD_RED)
                    } else {
                        RichText::new(text)
                    })
                    .wrap(),
                );
            }
        });
    }

    pub(crate) fn settings_ui(&mut self, ui: &mut egui::Ui) {
        let settings = self.session().settings().clone();
        ui.heading("Domain");
        // A typed d(x, y) or a drawing replaces the example's domain: no entry is then the
        // domain meshed.
        let own_domain = settings.distance.is_some() || settings.is_drawing();
        for ex in examples::EXAMPLES {
            let selected = settings.example == ex.name && !own_domain;
            if ui
                .selectable_label(selected, ex.name)
                .on_hover_text(format!("{}\npaper: {}", ex.description(), ex.paper))
                .clicked()
                && !selected
            {
                // Like File ▸ New: asks about unsaved changes, and is undoable.
                self.push(Action::New(ex.name.to_owned()));
            }
        }
        ui.separator();
        ui.heading("Parameters");
        egui::Grid::new("params").num_columns(2).show(ui, |ui| {
            let label = ui.label("h0");
            // Any positive h0 (the memory check refuses what is too fine); the drag speed
            // follows its size.
            let speed = (self.draft_h0.abs() * 0.005).max(1e-9);
            let r = ui
                .add(
                    egui::DragValue::new(&mut self.draft_h0)
                        .range(f64::MIN_POSITIVE..=f64::MAX)
                        .speed(speed)
                        .max_decimals(6),
                )
                .labelled_by(label.id);
            if (r.changed() && !r.dragged()) || r.drag_stopped() {
                let h0 = self.draft_h0;
                if h0 != settings.h0 {
                    self.push(Action::Session(Command::SetH0(h0)));
                }
            }
            ui.end_row();
            ui.label("");
            ui.label(RichText::new(self.node_estimate_text()).weak())
                .on_hover_text("∫ 2/(√3 h²) dA over the domain, for the h0 in the field");
            ui.end_row();

            let label = ui.label("seed");
            let r = ui
                .add(egui::DragValue::new(&mut self.drafts.draft_seed).range(0..=u64::MAX))
                .labelled_by(label.id);
            if ((r.changed() && !r.dragged()) || r.drag_stopped())
                && self.drafts.draft_seed != settings.seed
            {
                self.push(Action::Session(Command::SetSeed(self.drafts.draft_seed)));
            }
            ui.end_row();
        });
        let mut q = settings.q_min;
        let r = ui.add(
            egui::Slider::new(&mut q, 0.0..=0.95)
                .step_by(0.01)
                .text("q_min"),
        );
        if r.changed() {
            // Hundredths exactly (the slider's steps), so 0.7 is 0.7.
            let q = (q * 100.0).round() / 100.0;
            if q != settings.q_min {
                self.push(live(&r, Command::SetQMin(q)));
            }
        }
        ui.label("Size function");
        for choice in [
            SizeChoice::Example,
            SizeChoice::Uniform,
            SizeChoice::Geometric,
        ] {
            let label = if choice == SizeChoice::Uniform && settings.has_local_sizes() {
                "the drawing's local sizes"
            } else {
                choice.label()
            };
            if ui.radio(settings.size == choice, label).clicked() && settings.size != choice {
                self.push(Action::Session(Command::SetSize(choice)));
            }
        }
        ui.add_enabled_ui(settings.is_geometric(), |ui| {
            let mut alpha = settings.alpha;
            let r = ui.add(egui::Slider::new(&mut alpha, 0.05..=2.0).text("α"));
            if r.changed() && alpha != settings.alpha {
                self.push(live(&r, Command::SetAlpha(alpha)));
            }
        });

        ui.label("Force law");
        for (force, label) in [
            (ForceLaw::BossenHeckbert, "Bossen–Heckbert"),
            (ForceLaw::PerssonStrang, "Persson–Strang"),
        ] {
            if ui.radio(settings.force == force, label).clicked() && settings.force != force {
                self.push(Action::Session(Command::SetForce(force)));
            }
        }
        ui.separator();
        ui.heading("Refinement");
        ui.add(egui::Slider::new(&mut self.run.refine_levels, 1..=6).text("levels"));
        let refined = self.session().refined().map(|r| r.levels);
        ui.horizontal(|ui| {
            if ui
                .button("Refine")
                .on_hover_text("split every triangle into four, this many times")
                .clicked()
            {
                self.push(Action::Session(Command::Refine(self.run.refine_levels)));
            }
            if refined.is_some() && ui.button("Unrefine").clicked() {
                self.push(Action::Session(Command::Refine(0)));
            }
        });
        if let Some(levels) = refined {
            ui.label(format!("showing the mesh refined {levels}×"));
        }
        ui.separator();
        ui.heading("Show");
        ui.checkbox(&mut self.layers.edges, "Edges");
        ui.checkbox(&mut self.layers.nodes, "Nodes");
        ui.checkbox(&mut self.layers.fixed, "Fixed points");
        ui.checkbox(&mut self.layers.boundary, "Boundary");
        ui.checkbox(&mut self.viewport.axes, "Axes");
        let has_ma = !self.session().medial_axis().is_empty();
        ui.checkbox(&mut self.layers.medial_axis, "Medial axis")
            .on_hover_text(if has_ma {
                "the approximate medial axis of the geometry-based size function"
            } else {
                "only the geometry-based size function has a medial axis"
            });
        ui.separator();
        ui.heading("Typed functions");
        ui.label("d(x, y): replaces the domain (empty: the scene's own)");
        let r = ui.add(
            egui::TextEdit::multiline(&mut self.drafts.d_text)
                .hint_text("max(abs(x), abs(y)) - 1")
                .desired_rows(3)
                .code_editor()
                .desired_width(f32::INFINITY),
        );
        if self.typed_edit(&r, true) {
            self.push(Action::Session(Command::SetDistance(
                self.drafts.d_text.clone(),
            )));
        }
        if let Some(e) = self.distance_error() {
            ui.label(RichText::new(format!("d: {e}")).color(BAD_RED));
        }
        ui.label("h(x, y): replaces the size function (may use d)");
        let r = ui.add(
            egui::TextEdit::multiline(&mut self.drafts.h_text)
                .hint_text("1 + 2*abs(d)")
                .desired_rows(2)
                .code_editor()
                .desired_width(f32::INFINITY),
        );
        if self.typed_edit(&r, false) {
            self.push(Action::Session(Command::SetSizeExpr(
                self.drafts.h_text.clone(),
            )));
        }
        if let Some(e) = self.size_error() {
            ui.label(RichText::new(format!("h: {e}")).color(BAD_RED));
        }
        ui.horizontal(|ui| {
            egui::ComboBox::from_label("apply")
                .selected_text(match self.drafts.apply_after {
                    None => "on Enter".to_owned(),
                    Some(s) => format!("{s:.1} s after typing"),
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut self.drafts.apply_after, None, "on Enter");
                    for s in [0.5, 1.0, 2.0] {
                        ui.selectable_value(
                            &mut self.drafts.apply_after,
                            Some(s),
                            format!("{s:.1} s after typing"),
                        );
                    }
                })
                .response
                .on_hover_text("Enter or Ctrl+Enter applies; Shift+Enter is a new line");
        });
        let mut keep = settings.keep_fixed;
        if ui
            .checkbox(&mut keep, "keep fixed points in a new typed domain")
            .changed()
        {
            self.push(Action::Session(Command::SetKeepFixed(keep)));
        }
        ui.separator();
        self.bbox_ui(ui, &settings);
        if let Some(e) = self.session().error() {
            ui.separator();
            ui.label(RichText::new(e.to_string()).color(BAD_RED));
        }
    }

    /// Whether a typed field's text is to be applied now: Enter or Ctrl+Enter in it (the
    /// newline the multi-line editor typed is taken out again; Shift+Enter keeps it), or the
    /// chosen pause after the last keystroke.
    fn typed_edit(&mut self, r: &egui::Response, distance: bool) -> bool {
        let text = if distance {
            &mut self.drafts.d_text
        } else {
            &mut self.drafts.h_text
        };
        let now = r.ctx.input(|i| i.time);
        let enter = r.has_focus()
            && r.ctx.input(|i| {
                i.events.iter().any(|e| {
                    matches!(
                        e,
                        egui::Event::Key {
                            key: egui::Key::Enter,
                            pressed: true,
                            modifiers,
                            ..
                        } if !modifiers.shift
                    )
                })
            });
        if enter {
            // The editor inserted a newline at the cursor: an expression has none.
            *text = text.replace(['\n', '\r'], " ").trim().to_owned();
            self.drafts.typed_at = None;
            return true;
        }
        if r.changed() {
            self.drafts.typed(distance, now);
        }
        if self.drafts.due(distance, now) {
            return true;
        }
        if self.drafts.waiting(distance) {
            r.ctx
                .request_repaint_after(std::time::Duration::from_millis(100));
        }
        false
    }

    /// The bounding box: shown, editable, fitted to the domain; a warning when the domain
    /// runs out of it.
    fn bbox_ui(&mut self, ui: &mut egui::Ui, settings: &crate::session::Settings) {
        ui.heading("Bounding box");
        let b = settings.bbox();
        let current = [b.min[0], b.max[0], b.min[1], b.max[1]];
        // A draft made from another box (a restart, an undo) starts again from this one.
        let mut draft = match self.drafts.bbox_draft {
            Some((from, d)) if from == current => d,
            _ => current,
        };
        let mut done = false;
        egui::Grid::new("bbox").num_columns(4).show(ui, |ui| {
            for (k, name) in ["x from", "x to", "y from", "y to"].into_iter().enumerate() {
                let label = ui.label(name);
                let r = ui
                    .add(
                        egui::DragValue::new(&mut draft[k])
                            .speed(0.01)
                            .max_decimals(4),
                    )
                    .labelled_by(label.id);
                done |= (r.changed() && !r.dragged()) || r.drag_stopped() || r.lost_focus();
                if k % 2 == 1 {
                    ui.end_row();
                }
            }
        });
        self.drafts.bbox_draft = Some((current, draft));
        if done && draft != current {
            let bbox = kmg_core::BBox::new([draft[0], draft[2]], [draft[1], draft[3]]);
            self.push(Action::Session(Command::SetBBox(Some(bbox))));
            self.drafts.bbox_draft = None;
        }
        if ui
            .button("Fit box to domain")
            .on_hover_text(
                "from the geometry tree where it is known, else searched for d > 0 all round",
            )
            .clicked()
        {
            self.push(Action::FitBox);
            self.drafts.bbox_draft = None;
        }
        if let Some(p) = self.session().domain_leaves_box() {
            ui.label(
                RichText::new(format!(
                    "⚠ the domain runs out of the box at ({:.3}, {:.3}): the mesh is cut off \
                     there (Fit box to domain)",
                    p.x, p.y
                ))
                .color(BAD_RED),
            );
        }
    }

    pub(crate) fn plots_ui(&mut self, ui: &mut egui::Ui) {
        self.histogram_ui(ui);
        ui.separator();
        self.convergence_ui(ui);
        ui.separator();
        self.stats_ui(ui);
    }

    fn histogram_ui(&mut self, ui: &mut egui::Ui) {
        let n = self.session().qualities().len();
        let q_min = self.session().settings().q_min;
        let below = self.session().count_below_q_min();
        ui.heading("Quality histogram");
        let text = format!("{below} of {n} triangles below q_min = {q_min:.2}");
        ui.label(if below > 0 {
            RichText::new(text).color(BAD_RED)
        } else {
            RichText::new(text)
        });
        let hist = self.session().histogram();
        let w = hist.bin_width();
        let bars: Vec<Bar> = hist
            .counts
            .iter()
            .enumerate()
            .map(|(i, &c)| {
                let x = hist.bin_start(i) + 0.5 * w;
                let fill = if x < q_min { BAD_RED } else { viridis_color(x) };
                Bar::new(x, c as f64).width(w * 0.95).fill(fill)
            })
            .collect();
        Plot::new("q histogram")
            .height(170.0)
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .allow_boxed_zoom(false)
            .include_x(0.0)
            .include_x(1.0)
            .include_y(0.0)
            .x_axis_label("q")
            .show(ui, |p| {
                p.bar_chart(BarChart::new("triangles", bars));
                p.vline(VLine::new("q_min", q_min).color(BAD_RED).width(2.0));
            });
    }

    fn convergence_ui(&mut self, ui: &mut egui::Ui) {
        let history = self.session().history();
        let epsp = self.session().stop_tolerance();
        ui.heading("Convergence");
        ui.label("tolp per iteration (log scale); orange dots: retriangulations");
        let mut moved = Vec::new();
        let mut retri = Vec::new();
        for h in history {
            if let Some(t) = h.tolp.filter(|t| *t > 0.0 && t.is_finite()) {
                let p = [h.iteration as f64, t.log10()];
                moved.push(p);
                if h.retriangulated {
                    retri.push(p);
                }
            }
        }
        let n_retri = retri.len();
        Plot::new("convergence")
            .height(170.0)
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .allow_boxed_zoom(false)
            .include_y(epsp.log10() - 0.5)
            .include_x(0.0)
            .x_axis_label("iteration")
            .y_axis_formatter(|mark, _range| {
                // Only whole powers of ten get a label.
                if (mark.value - mark.value.round()).abs() < 1e-9 {
                    format!("1e{:.0}", mark.value)
                } else {
                    String::new()
                }
            })
            .show(ui, |p| {
                p.line(
                    Line::new("tolp", PlotPoints::from(moved))
                        .color(Color32::from_rgb(40, 90, 200)),
                );
                p.points(
                    Points::new("retriangulation", PlotPoints::from(retri))
                        .radius(2.5)
                        .color(Color32::from_rgb(255, 140, 0)),
                );
                p.hline(HLine::new("epsp", epsp.log10()).color(BAD_RED).width(1.5));
            });
        ui.label(format!(
            "{n_retri} retriangulations shown; red line: the stopping tolerance {epsp}"
        ));
    }

    fn stats_ui(&mut self, ui: &mut egui::Ui) {
        let s = self.session();
        let nodes = s.shown().map_or(0, |m| m.points.len());
        let triangles = s.qualities().len();
        let stats = s.quality_stats();
        let retri = s.retriangulations();
        ui.heading("Statistics");
        let rows = [
            ("nodes", nodes.to_string()),
            ("triangles", triangles.to_string()),
            ("iteration", s.iteration().to_string()),
            ("retriangulations", retri.to_string()),
            (
                "q_min",
                if triangles > 0 {
                    format!("{:.4}", stats.q_min)
                } else {
                    "–".to_owned()
                },
            ),
            (
                "q_mean",
                if triangles > 0 {
                    format!("{:.4}", stats.q_mean)
                } else {
                    "–".to_owned()
                },
            ),
            (
                "converged",
                if s.converged() { "yes" } else { "no" }.to_owned(),
            ),
            (
                "refined",
                s.refined()
                    .map_or("no".to_owned(), |r| format!("{} levels", r.levels)),
            ),
            ("ms per step", format!("{:.2}", s.step_ms())),
            ("frames per second", format!("{:.0}", self.fps())),
        ];
        egui::Grid::new("stats")
            .num_columns(2)
            .striped(true)
            .show(ui, |ui| {
                for (k, v) in rows {
                    ui.label(k);
                    ui.label(v);
                    ui.end_row();
                }
            });
    }
}

/// A slider's edit: coalesced with the previous one while the slider is being dragged.
fn live(r: &egui::Response, command: Command) -> Action {
    if r.dragged() && !r.drag_started() {
        Action::Live(command)
    } else {
        Action::Session(command)
    }
}
