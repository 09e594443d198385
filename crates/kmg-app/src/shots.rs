//! What the screenshot examples share: screenshots asked of the window and written once they
//! arrive ([`ShotQueue`]), and a real window running the studio with a script beside it
//! ([`run_shots`] with a [`ShotScript`]).

use std::path::PathBuf;

use crate::{AppConfig, StudioApp};

/// Where a requested screenshot arrives.
type Slot = std::sync::Arc<std::sync::Mutex<Option<std::sync::Arc<egui::ColorImage>>>>;

/// Screenshots asked of the window and written as PNGs into a folder once they arrive.
#[derive(Default)]
pub struct ShotQueue {
    out: PathBuf,
    pending: Vec<(String, Slot)>,
}

impl ShotQueue {
    /// A queue writing into `out`.
    pub fn new(out: PathBuf) -> Self {
        Self {
            out,
            pending: Vec::new(),
        }
    }

    /// Asks the window for a screenshot, to be written as `name`.
    pub fn request(&mut self, ctx: &egui::Context, name: &str) {
        let slot: Slot = Default::default();
        let s2 = slot.clone();
        let repaint = ctx.clone();
        ctx.request_screenshot(move |image| {
            if let Ok(mut s) = s2.lock() {
                *s = Some(image);
            }
            repaint.request_repaint();
        });
        self.pending.push((name.to_owned(), slot));
    }

    /// Writes the screenshots that arrived (said on stdout, failures on stderr).
    pub fn save_arrived(&mut self) {
        let out = self.out.clone();
        self.pending.retain(|(name, slot)| {
            let Some(image) = slot.lock().ok().and_then(|mut s| s.take()) else {
                return true;
            };
            let path = out.join(name);
            match crate::png_out::save_png(&path, &image) {
                Ok(()) => println!("screenshot: {}", path.display()),
                Err(e) => eprintln!("cannot save {}: {e}", path.display()),
            }
            false
        });
    }

    /// Whether every requested screenshot was written.
    pub fn is_empty(&self) -> bool {
        self.pending.is_empty()
    }
}

/// A script run beside the studio in a real window, one step a frame.
pub trait ShotScript {
    /// The studio it drives.
    fn app(&mut self) -> &mut StudioApp;
    /// Its screenshots.
    fn shots(&mut self) -> &mut ShotQueue;
    /// Whether the script is over (the window closes itself then).
    fn done(&self) -> bool;
    /// One frame of the script, after the studio's `logic()`.
    fn script(&mut self, ctx: &egui::Context);
}

struct Window<S>(S);

impl<S: ShotScript> eframe::App for Window<S> {
    fn logic(&mut self, ctx: &egui::Context, frame: &mut eframe::Frame) {
        eframe::App::logic(self.0.app(), ctx, frame);
        self.0.shots().save_arrived();
        if !self.0.done() {
            self.0.script(ctx);
        }
        ctx.request_repaint();
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        eframe::App::ui(self.0.app(), ui, frame);
    }
}

/// Opens a `size` window titled `title` with the studio on `config`, `make` building the
/// script around it, and runs until the script closes it; exits with status 1 when the
/// window cannot open.
pub fn run_shots<S: ShotScript + 'static>(
    title: &str,
    size: [f32; 2],
    config: AppConfig,
    make: impl FnOnce(StudioApp) -> S + 'static,
) {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title(title)
            .with_inner_size(size),
        ..Default::default()
    };
    let result = eframe::run_native(
        title,
        options,
        Box::new(move |cc| Ok(Box::new(Window(make(StudioApp::new(cc, config)))))),
    );
    if let Err(e) = result {
        eprintln!("cannot open the window: {e}");
        std::process::exit(1);
    }
}

/// The output folder the examples take as their first argument (`.` without one), made.
pub fn out_dir() -> PathBuf {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    let _ = std::fs::create_dir_all(&out);
    out
}
