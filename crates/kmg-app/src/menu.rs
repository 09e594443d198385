//! The menu bar (File, Edit, Help) and the windows it opens: Export mesh…, Keyboard shortcuts,
//! and the question about unsaved changes.

use egui::RichText;
use kmg_core::{Format, examples};

use crate::app::{Action, DialogPurpose, Question, SHORTCUTS, StudioApp};
use crate::colormap::BAD_RED;
use crate::export::MAX_EXPORT_REFINE;

impl StudioApp {
    pub(crate) fn menu_ui(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            let file = ui.menu_button("File", |ui| {
                ui.menu_button("New from example", |ui| {
                    for ex in examples::EXAMPLES {
                        if ui.button(ex.name).on_hover_text(ex.description()).clicked() {
                            self.push(Action::New(ex.name.to_owned()));
                            ui.close();
                        }
                    }
                    if !self.bundled_scenes().is_empty() {
                        ui.separator();
                        ui.label(RichText::new("assets/scenes/").weak());
                        for path in self.bundled_scenes().to_vec() {
                            let name = crate::files::stem(&path);
                            if ui.button(format!("{name}.ron")).clicked() {
                                self.push(Action::OpenPath(path));
                                ui.close();
                            }
                        }
                    }
                });
                let item = |ui: &mut egui::Ui, text: &str, key: &str| {
                    ui.add(egui::Button::new(text).shortcut_text(key)).clicked()
                };
                if item(ui, "New drawing", "Ctrl+N") {
                    self.push(Action::NewDrawing);
                    ui.close();
                }
                if item(ui, "Open scene…", "Ctrl+O") {
                    self.push(Action::OpenScene);
                    ui.close();
                }
                if item(ui, "Import outline…", "SVG, DXF") {
                    self.push(Action::ImportOutline);
                    ui.close();
                }
                if item(ui, "Save scene", "Ctrl+S") {
                    self.push(Action::SaveScene);
                    ui.close();
                }
                if item(ui, "Save scene as…", "Ctrl+Shift+S") {
                    self.push(Action::SaveSceneAs);
                    ui.close();
                }
                ui.menu_button("Recent scenes", |ui| {
                    if self.recent().is_empty() {
                        ui.label(RichText::new("none yet").weak());
                    }
                    for path in self.recent().to_vec() {
                        if ui.button(path.display().to_string()).clicked() {
                            self.push(Action::OpenPath(path));
                            ui.close();
                        }
                    }
                });
                ui.separator();
                if item(ui, "Export mesh…", "Ctrl+E") {
                    self.push(Action::ShowExport);
                    ui.close();
                }
                ui.menu_button("Export picture", |ui| {
                    if ui.button("PNG of the viewport…").clicked() {
                        self.push(Action::ExportPng);
                        ui.close();
                    }
                    if ui.button("SVG of the mesh…").clicked() {
                        self.push(Action::ExportSvg);
                        ui.close();
                    }
                });
                ui.separator();
                if item(ui, "Quit", "Ctrl+Q") {
                    self.push(Action::Quit);
                    ui.close();
                }
            });
            self.files.file_menu_rect = file.response.rect;
            ui.menu_button("Edit", |ui| {
                let undo = self.session().undo_label();
                let redo = self.session().redo_label();
                let undo_text = undo.map_or_else(|| "Undo".to_owned(), |l| format!("Undo {l}"));
                let redo_text = redo.map_or_else(|| "Redo".to_owned(), |l| format!("Redo {l}"));
                if ui
                    .add_enabled(
                        undo.is_some(),
                        egui::Button::new(undo_text).shortcut_text("Ctrl+Z"),
                    )
                    .clicked()
                {
                    self.push(Action::Undo);
                    ui.close();
                }
                if ui
                    .add_enabled(
                        redo.is_some(),
                        egui::Button::new(redo_text).shortcut_text("Ctrl+Shift+Z"),
                    )
                    .clicked()
                {
                    self.push(Action::Redo);
                    ui.close();
                }
            });
            ui.menu_button("Help", |ui| {
                if ui
                    .add(egui::Button::new("Keyboard shortcuts").shortcut_text("F1"))
                    .clicked()
                {
                    self.push(Action::ShowShortcuts);
                    ui.close();
                }
            });
            if let Some((text, error)) = self.message() {
                ui.separator();
                let text = text.to_owned();
                // Cut to the bar's width here; the status line below wraps it in full.
                ui.add(
                    egui::Label::new(if error {
                        RichText::new(text.clone()).color(BAD_RED)
                    } else {
                        RichText::new(text.clone())
                    })
                    .truncate(),
                )
                .on_hover_text(text);
            }
        });
    }

    pub(crate) fn windows_ui(&mut self, ctx: &egui::Context) {
        if self.files.show_export {
            let mut open = true;
            egui::Window::new("Export mesh")
                .open(&mut open)
                .resizable(false)
                .collapsible(false)
                .show(ctx, |ui| {
                    egui::ComboBox::from_label("file type")
                        .selected_text(self.files.export.format.name())
                        .show_ui(ui, |ui| {
                            for f in Format::ALL {
                                ui.selectable_value(
                                    &mut self.files.export.format,
                                    f,
                                    format!("{} (.{})", f.name(), f.extension()),
                                );
                            }
                        });
                    ui.add(
                        egui::Slider::new(&mut self.files.export.refine, 0..=MAX_EXPORT_REFINE)
                            .text("refine levels"),
                    );
                    ui.horizontal(|ui| {
                        ui.label("element order");
                        ui.radio_value(&mut self.files.export.order, 1, "3-node");
                        ui.radio_value(&mut self.files.export.order, 2, "6-node");
                    });
                    ui.add_enabled(
                        self.files.export.order == 2,
                        egui::Checkbox::new(
                            &mut self.files.export.curved,
                            "curved boundary midpoints",
                        ),
                    );
                    ui.label(
                        RichText::new("the file's extension picks the type when it names one")
                            .weak(),
                    );
                    if ui.button("Export…").clicked() {
                        self.push(Action::ExportMesh);
                        self.files.show_export = false;
                    }
                });
            if !open {
                self.files.show_export = false;
            }
        }
        if self.files.show_shortcuts {
            let mut open = true;
            egui::Window::new("Keyboard shortcuts")
                .open(&mut open)
                .resizable(false)
                .collapsible(false)
                .show(ctx, |ui| {
                    egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
                        for (key, what) in SHORTCUTS {
                            ui.label(RichText::new(*key).strong());
                            ui.label(*what);
                            ui.end_row();
                        }
                    });
                });
            if !open {
                self.files.show_shortcuts = false;
            }
        }
        if let Some(q) = self.files.question.clone() {
            egui::Modal::new(egui::Id::unique("question before writing")).show(
                ctx,
                |ui| match &q {
                    Question::Unconverged(action) => {
                        ui.heading("The mesh is not converged");
                        ui.label(format!(
                            "Iteration {}: {}. Its triangles may be poor or the boundary \
                             not yet followed.",
                            self.session().iteration(),
                            self.session().last_event_text()
                        ));
                        ui.horizontal(|ui| {
                            if ui.button("Run to convergence").clicked() {
                                self.files.question = None;
                                self.push(Action::RunToConvergence);
                            }
                            if ui.button("Export anyway").clicked() {
                                self.files.question = None;
                                let purpose = if *action == Action::ExportSvg {
                                    DialogPurpose::ExportSvg
                                } else {
                                    DialogPurpose::ExportMesh
                                };
                                self.start_dialog(purpose);
                            }
                            if ui.button("Cancel").clicked() {
                                self.files.question = None;
                            }
                        });
                    }
                    Question::Replace(purpose, path) => {
                        ui.heading("Replace the file?");
                        ui.label(format!("{} exists already.", path.display()));
                        ui.horizontal(|ui| {
                            if ui.button("Replace").clicked() {
                                self.files.question = None;
                                self.write_answer(purpose.clone(), path.clone());
                            }
                            if ui.button("Cancel").clicked() {
                                self.files.question = None;
                            }
                        });
                    }
                },
            );
        }
        if let Some(action) = self.files.confirm.clone() {
            egui::Modal::new(egui::Id::unique("unsaved changes")).show(ctx, |ui| {
                ui.heading("Unsaved changes");
                ui.label("The scene has changes that are not saved.");
                ui.horizontal(|ui| {
                    let save = if self.scene_path().is_some() {
                        "Save"
                    } else {
                        "Save as…"
                    };
                    if ui.button(save).clicked() {
                        self.files.confirm = None;
                        self.save_then(action.clone());
                    }
                    if ui.button("Discard changes").clicked() {
                        self.files.confirm = None;
                        self.discard_then(action.clone());
                    }
                    if ui.button("Cancel").clicked() {
                        self.files.confirm = None;
                    }
                });
            });
        }
    }
}
