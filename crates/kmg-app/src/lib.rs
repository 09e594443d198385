//! # kmg-app — KMG Studio
//!
//! A desktop studio in which a person watches Algorithm 1 of KMG2D work, iteration by iteration:
//! triangles coloured by quality, the histogram of q, the convergence of tolp, the medial axis.
//!
//! The state and the panels live here so that tests drive the whole app with
//! `egui_kittest`; `main.rs` only parses the command line and opens the window.
//!
//! - [`session`] — the one place where the studio talks to the mesher ([`session::Command`]).
//! - [`app`] — [`StudioApp`]: the frame loop (`logic()` steps within a time budget, `ui()` draws).
//! - `panels` — run controls, settings, plots and statistics.
//! - [`view`] — the camera with its `screen_from_world` transform.
//! - [`files`] — file dialogs behind a trait, their filters, the bundled scenes.
//! - [`export`] — Export mesh… and SVG on the core's output pipeline, typed [`export::ExportError`].
//! - `menu` — the menu bar and its windows (Export mesh…, shortcuts, unsaved changes).
//! - [`gpu_mesh`] — a leaf: the shown mesh ([`gpu_mesh::Shown`]), its CPU-side vertex and
//!   instance buffers, per-frame draw counts, picking.
//! - [`render`] — wgpu pipelines and the egui paint callback; WGSL in `shaders/`.
//! - `legend` — the colour-bar legend over the viewport; [`png_out`] — the PNG writer;
//!   [`shots`] — what the screenshot examples share.
//! - [`colormap`] — the viridis-like colour map.
//! - [`args`] — the command line of `kmg-studio`.

pub mod app;
pub mod args;
pub mod colormap;
pub mod export;
pub mod files;
pub mod gpu_mesh;
mod legend;
mod menu;
mod panels;
pub mod png_out;
pub mod render;
pub mod session;
pub mod shots;
pub mod view;

pub use app::{Action, DialogPurpose, FixedDrag, Hover, RunMode, SHORTCUTS, StudioApp};
pub use args::AppConfig;
pub use session::HISTOGRAM_BINS;
