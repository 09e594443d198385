//! `kmg-studio`: opens the studio window; see `kmg_app::args::USAGE`.

use std::process::ExitCode;

use kmg_app::{StudioApp, args};

fn main() -> ExitCode {
    let config = match args::parse(std::env::args().skip(1)) {
        Ok(c) => c,
        Err(args::ArgsError::Help) => {
            println!("{}", args::USAGE);
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("kmg-studio: {e}");
            return ExitCode::from(2);
        }
    };
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("KMG Studio")
            .with_inner_size([1400.0, 900.0]),
        ..Default::default()
    };
    let mut options = options;
    if config.no_vsync {
        options.wgpu_options.surface.present_mode = egui_wgpu::wgpu::PresentMode::AutoNoVsync;
    }
    let outcome = std::sync::Arc::new(std::sync::Mutex::new(None));
    let slot = outcome.clone();
    let result = eframe::run_native(
        "KMG Studio",
        options,
        Box::new(move |cc| {
            if let Some(rs) = &cc.wgpu_render_state {
                let info = rs.adapter.get_info();
                eprintln!("kmg-studio: adapter {} ({:?})", info.name, info.backend);
            }
            let app = StudioApp::new(cc, config);
            if let Ok(mut s) = slot.lock() {
                *s = app.script_outcome();
            }
            Ok(Box::new(app))
        }),
    );
    if let Err(e) = result {
        eprintln!("kmg-studio: cannot open the window: {e}");
        return ExitCode::FAILURE;
    }
    let shared = outcome.lock().ok().and_then(|s| s.clone());
    if let Some(shared) = shared {
        let Ok(o) = shared.lock() else {
            return ExitCode::FAILURE;
        };
        for line in &o.lines {
            println!("{line}");
        }
        if let Some(e) = &o.error {
            eprintln!("kmg-studio: {e}");
            return ExitCode::FAILURE;
        }
        if !o.finished {
            eprintln!("kmg-studio: the window closed before the script finished");
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}
