//! `rayq view`: the interactive viewer, with live reload while authoring.
//!
//! The state is plain Rust, testable without a window: [`state`] (the panel's settings),
//! [`camera_control`] (orbit, zoom, pan, fly), [`job`] (the background render, cancelled and
//! restarted on any change) and [`reload`] (the scene file, its last good scene and a watcher).
//! [`app`] draws it with egui and turns input into calls on it.

pub mod app;
pub mod camera_control;
pub mod job;
pub mod reload;
pub mod state;

use std::path::PathBuf;

use eframe::egui;

pub use app::ViewerApp;

use crate::CompileOptions;
use crate::diag::Style;

/// Opens the viewer window on `path` and returns when it is closed.
pub fn run(
    path: PathBuf,
    options: CompileOptions,
    output: PathBuf,
    style: Style,
) -> Result<(), String> {
    let title = format!("rayq view {}", path.display());
    let app = ViewerApp::new(path, options, output, style);
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title(title.clone())
            .with_inner_size([1180.0, 720.0]),
        ..eframe::NativeOptions::default()
    };
    eframe::run_native(&title, native, Box::new(|_cc| Ok(Box::new(app))))
        .map_err(|e| format!("cannot open the viewer window: {e}"))
}
