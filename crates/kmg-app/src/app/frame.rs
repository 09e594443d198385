//! The `eframe::App` implementation: `logic()` (keys, dialogs, stepping, script) then `ui()`.

use std::time::Duration;

use super::*;

impl eframe::App for StudioApp {
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        self.clock.tick();
        if self.ctx.is_none() {
            self.ctx = Some(ctx.clone());
        }
        if self.ctx_waker_set.is_none() {
            let repaint = ctx.clone();
            self.session.set_waker(move || repaint.request_repaint());
            self.ctx_waker_set = Some(());
        }
        self.session.set_pixels_per_point(ctx.pixels_per_point());
        self.session.poll();
        self.poll_exports();
        self.shortcuts(ctx);
        self.poll_dialog();
        self.poll_png(ctx);
        if self.script.is_none()
            && !self.files.quit
            && self.session.dirty()
            && ctx.input(|i| i.viewport().close_requested())
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.files.confirm = Some(Action::Quit);
        }
        let title = format!(
            "KMG Studio — {}{}",
            self.files.scene_path.as_deref().map_or_else(
                || self.session.settings().example.clone(),
                |p| p.display().to_string()
            ),
            if self.session.dirty() { " •" } else { "" }
        );
        if title != self.files.title {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.files.title = title;
        }
        if self.files.dialog.is_some() || self.files.png.is_some() {
            ctx.request_repaint_after(Duration::from_millis(50));
        }
        self.advance();
        self.script_logic(ctx);
        if self.busy() {
            self.request_frame(ctx);
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        let recent: Vec<String> = self
            .files
            .recent
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        storage.set_string(KEY_RECENT, recent.join("\n"));
        if self.session.is_empty() {
            // An empty drawing is no scene: the last one stored stays.
            return;
        }
        storage.set_string(KEY_SCENE, self.session.scene_file().to_ron());
        storage.set_string(KEY_NAME, self.session.settings().example.clone());
        storage.set_string(
            KEY_PATH,
            self.files
                .scene_path
                .as_deref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
        );
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        egui::Panel::top("menu bar").show(ui, |ui| self.menu_ui(ui));
        egui::Panel::top("run controls").show(ui, |ui| self.controls_ui(ui));
        egui::Panel::top("draw toolbar").show(ui, |ui| self.draw_toolbar_ui(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_ui(ui));
        let drawing_modes = matches!(
            self.drawing.mode,
            draw_tool::Mode::Draw | draw_tool::Mode::Boundary
        );
        if drawing_modes {
            egui::Panel::left("drawing")
                .resizable(true)
                .default_size(230.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| self.drawing_panel_ui(ui));
                });
        }
        egui::Panel::left("settings")
            .resizable(true)
            .default_size(240.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.settings_ui(ui));
            });
        // In Draw and Boundary modes a narrow window leaves the viewport the plots' room (the
        // drawing and the settings panels take the left).
        let narrow = ui.ctx().content_rect().width() < 1300.0;
        let plots = !drawing_modes || !narrow;
        if plots {
            egui::Panel::right("plots")
                .resizable(true)
                .default_size(330.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| self.plots_ui(ui));
                });
        }
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| self.viewport_ui(ui));
        self.windows_ui(ui.ctx());
        self.in_app_dialog_ui(ui.ctx());
        self.flush_actions();
        if self.busy() {
            self.request_frame(ui.ctx());
        }
        // A held mesher starts once the window has shown its first frames: egui's start-up
        // pass (fonts) and the pass after it, which egui asks for at once.
        if self.session.held() {
            if ui.ctx().cumulative_pass_nr() >= 1 {
                self.session.release();
            } else {
                ui.ctx().request_repaint();
            }
        }
        self.clock.end_work();
    }
}

impl StudioApp {
    /// The next frame while busy, after [`busy_frame_delay`] (the worker wakes the window
    /// for edits, the first progress record and the end).
    fn request_frame(&self, ctx: &egui::Context) {
        let flat_out = self.run.flat_out();
        let delay = busy_frame_delay(
            flat_out,
            self.session.progress().is_some(),
            self.viewport.drag.is_some(),
            super::cores(),
        );
        ctx.request_repaint_after(delay);
    }
}
