//! The eframe application: panels and input over the plain state of the other modules.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use eframe::egui::{
    self, Color32, ColorImage, DragValue, Key, Modifiers, PointerButton, Rect, RichText, Sense,
    TextureHandle, TextureOptions, Vec2, pos2,
};

use super::camera_control::CameraController;
use super::job::JobControl;
use super::reload::{Loaded, Problem, SceneFile, Watcher};
use super::state::{Scale, Settings};
use crate::CompileOptions;
use crate::diag::Style;
use crate::limits::{MAX_DEPTH, MAX_SAMPLES, MAX_VIEW_DIMENSION};
use crate::render::RenderOptions;
use crate::render::output::write_image;
use crate::scene::{Camera, RenderSettings};

/// Orbit speed: radians per point of mouse drag. A drag across a 600-point view turns the
/// camera about one and a half turns, which felt right on a laptop touchpad and a mouse.
const ORBIT_PER_POINT: f64 = 0.01;

/// Zoom per point of wheel scroll: e^(−0.002 · 50) ≈ 0.9 per wheel notch (egui scrolls 50
/// points a notch).
const ZOOM_PER_POINT: f64 = 0.002;

/// Fly speed: the distance to the look-at point per second.
const FLY_PER_SECOND: f64 = 1.0;

/// How often the file's modification time is checked besides the change notifications.
const POLL_EVERY: Duration = Duration::from_millis(250);

/// What identifies the frame a job renders: a change to any part restarts the job.
#[derive(Clone, Debug, PartialEq)]
struct FrameKey {
    generation: u64,
    settings: RenderSettings,
    camera: Camera,
}

/// The viewer: a scene file, the settings and camera over it, and the render of the two.
pub struct ViewerApp {
    file: SceneFile,
    watcher: Option<Watcher>,
    /// The render settings of the file's scene as last loaded, to tell whether a reload
    /// changed them (then the panel takes the file's values).
    file_settings: Option<RenderSettings>,
    settings: Settings,
    controller: Option<CameraController>,
    job: JobControl,
    rendered: Option<FrameKey>,
    texture: Option<TextureHandle>,
    /// The 8-bit preview last uploaded, with its size.
    preview: Option<([usize; 2], Vec<u8>)>,
    shown_updates: u64,
    /// Whether the preview is stretched to fill the view (otherwise shown at actual pixels).
    pub stretch: bool,
    output: PathBuf,
    style: Style,
    /// The last save or copy, for the status line.
    message: String,
    last_poll: Instant,
    /// The window's context, once the first frame has run; render and watcher threads use it
    /// to wake the window.
    waker: Arc<OnceLock<egui::Context>>,
}

impl ViewerApp {
    /// Opens `path` (diagnostics go to standard error drawn with `style`); `output` is where
    /// Save PNG writes. A file with errors still opens, showing its diagnostics.
    pub fn new(path: PathBuf, options: CompileOptions, output: PathBuf, style: Style) -> Self {
        let waker: Arc<OnceLock<egui::Context>> = Arc::new(OnceLock::new());
        let wake = {
            let waker = Arc::clone(&waker);
            move || {
                if let Some(ctx) = waker.get() {
                    ctx.request_repaint();
                }
            }
        };
        let watcher = match Watcher::new(&path, wake.clone()) {
            Ok(w) => Some(w),
            Err(e) => {
                eprintln!("warning: {e}; checking the file's time instead");
                None
            }
        };
        let mut app = ViewerApp {
            file: SceneFile::new(path, options),
            watcher,
            file_settings: None,
            settings: Settings::from_render(&RenderSettings::default()),
            controller: None,
            job: JobControl::new(RenderOptions::default(), Arc::new(wake)),
            rendered: None,
            texture: None,
            preview: None,
            shown_updates: u64::MAX,
            stretch: true,
            output,
            style,
            message: String::new(),
            last_poll: Instant::now(),
            waker,
        };
        app.reload();
        app
    }

    /// Re-reads the scene file, printing its diagnostics on standard error. A good scene
    /// replaces the last one; the viewer's camera and settings stay unless the file's own
    /// camera or render settings changed.
    pub fn reload(&mut self) {
        let outcome = self.file.load(self.style);
        if outcome == Loaded::Unchanged {
            return;
        }
        eprint!("{}", self.file.report());
        if outcome != Loaded::Scene {
            eprintln!(
                "{}: errors; showing the last good scene",
                self.file.path().display()
            );
            return;
        }
        let Some(scene) = self.file.scene() else {
            return;
        };
        match &mut self.controller {
            Some(c) => {
                c.set_home(scene.camera.clone());
            }
            None => self.controller = Some(CameraController::new(scene.camera.clone())),
        }
        if self.file_settings.as_ref() != Some(&scene.settings) {
            let kept = (self.settings.scale, self.settings.rays_per_update);
            self.settings = Settings::from_render(&scene.settings);
            if self.file_settings.is_some() {
                (self.settings.scale, self.settings.rays_per_update) = kept;
            }
            self.file_settings = Some(scene.settings.clone());
        }
    }

    /// The panel's settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The panel's settings, to change them as the panel would.
    pub fn settings_mut(&mut self) -> &mut Settings {
        &mut self.settings
    }

    /// The camera controller, once a scene has loaded.
    pub fn controller(&self) -> Option<&CameraController> {
        self.controller.as_ref()
    }

    /// The camera controller, to move the camera as the mouse would.
    pub fn controller_mut(&mut self) -> Option<&mut CameraController> {
        self.controller.as_mut()
    }

    /// The diagnostics of the latest read of the file.
    pub fn problems(&self) -> &[Problem] {
        self.file.problems()
    }

    /// The scene file and its last good scene.
    pub fn file(&self) -> &SceneFile {
        &self.file
    }

    /// The render job control.
    pub fn job(&self) -> &JobControl {
        &self.job
    }

    /// The 8-bit RGB preview on screen and its `[width, height]`.
    pub fn preview(&self) -> Option<([usize; 2], &[u8])> {
        self.preview.as_ref().map(|(s, p)| (*s, p.as_slice()))
    }

    /// Whether the frame on screen is complete: the job for the current settings and camera
    /// finished and its last publication is on screen.
    pub fn is_settled(&self) -> bool {
        self.rendered.is_some()
            && self.rendered == self.frame_key()
            && self.job.status().is_some_and(|s| s.is_complete())
            && self.shown_updates == self.job.updates()
    }

    /// Writes the current image to the output path (PNG by its extension), atomically.
    pub fn save(&mut self) {
        let Some(film) = self.job.film() else {
            self.message = "nothing to save yet".into();
            return;
        };
        self.message = match write_image(film.as_ref(), &self.output) {
            Ok(()) => format!("saved {}", self.output.display()),
            Err(e) => format!("error: {e}"),
        };
        eprintln!("{}", self.message);
    }

    /// Prints the current camera as a `camera { … }` block on standard output and puts it on
    /// the clipboard.
    pub fn copy_camera(&mut self, ctx: &egui::Context) {
        if let Some(c) = &self.controller {
            let block = c.to_block();
            println!("{block}");
            ctx.copy_text(block);
            self.message = "camera copied and printed".into();
        }
    }

    /// The frame the current settings and camera ask for.
    fn frame_key(&self) -> Option<FrameKey> {
        let scene = self.file.scene()?;
        Some(FrameKey {
            generation: self.file.generation(),
            settings: self.settings.to_render(&scene.settings),
            camera: self.controller.as_ref()?.camera().clone(),
        })
    }

    /// Restarts the render if the frame asked for is not the one being rendered.
    fn restart_if_changed(&mut self) {
        let key = self.frame_key();
        if key.is_none() || key == self.rendered {
            return;
        }
        if let (Some(scene), Some(c)) = (self.file.scene(), &self.controller) {
            let scene = self.settings.apply(scene, c.camera());
            self.job.start(scene, self.settings.rays_per_update);
        }
        self.rendered = key;
    }

    /// Checks the file for changes: notifications, and the modification time now and then.
    fn poll_file(&mut self) {
        let notified = self.watcher.as_ref().is_some_and(|w| w.changed());
        let polled = if self.last_poll.elapsed() >= POLL_EVERY {
            self.last_poll = Instant::now();
            self.file.stamp_changed()
        } else {
            false
        };
        if notified || polled {
            self.reload();
        }
    }

    /// Uploads the film to the texture when the renderer has published since the last upload.
    fn update_preview(&mut self, ctx: &egui::Context) {
        let updates = self.job.updates();
        if updates == self.shown_updates {
            return;
        }
        let Some(film) = self.job.film() else {
            return;
        };
        self.shown_updates = updates;
        let size = [film.width() as usize, film.height() as usize];
        let rgb = film.to_rgb8();
        let image = ColorImage::from_rgb(size, &rgb);
        match &mut self.texture {
            Some(t) => t.set(image, TextureOptions::NEAREST),
            None => {
                self.texture = Some(ctx.load_texture("preview", image, TextureOptions::NEAREST))
            }
        }
        self.preview = Some((size, rgb));
    }

    /// Keyboard: fly, reset, save. Skipped while a text field has the keyboard.
    fn keys(&mut self, ctx: &egui::Context) {
        if ctx.input_mut(|i| i.consume_key(Modifiers::COMMAND, Key::S)) {
            self.save();
        }
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (dt, held, reset) = ctx.input(|i| {
            let on = |keys: &[Key]| {
                keys.iter().any(|&k| i.key_down(k) || i.key_pressed(k)) && !i.modifiers.command
            };
            let axis = |plus: &[Key], minus: &[Key]| {
                f64::from(u8::from(on(plus))) - f64::from(u8::from(on(minus)))
            };
            let held = [
                axis(&[Key::W, Key::ArrowUp], &[Key::S, Key::ArrowDown]),
                axis(&[Key::D, Key::ArrowRight], &[Key::A, Key::ArrowLeft]),
                axis(&[Key::E], &[Key::Q]),
            ];
            // A frame's time, bounded so that a stall does not fling the camera away.
            (
                f64::from(i.stable_dt).clamp(1.0 / 60.0, 0.1),
                held,
                i.key_pressed(Key::R),
            )
        });
        let Some(c) = &mut self.controller else {
            return;
        };
        if reset {
            c.reset();
        }
        if held.iter().any(|&v| v != 0.0) {
            let step = FLY_PER_SECOND * dt;
            c.fly(held[0] * step, held[1] * step, held[2] * step);
            ctx.request_repaint();
        }
    }

    /// Draws the whole window and handles its input.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let _ = self.waker.set(ctx.clone());
        self.poll_file();
        self.keys(&ctx);

        egui::Panel::bottom("status").show(ui, |ui| self.status_panel(ui));
        egui::Panel::left("raytracer").show(ui, |ui| self.raytracer_panel(ui));
        egui::Panel::right("preview").show(ui, |ui| self.preview_panel(ui));
        egui::CentralPanel::default().show(ui, |ui| self.view(ui));

        self.restart_if_changed();
        self.update_preview(&ctx);
        if !self.job.is_idle() {
            // The render threads wake the window on each publication; this keeps the status
            // line's clock moving between them.
            ctx.request_repaint_after(Duration::from_millis(100));
        }
        if self.watcher.is_none() {
            ctx.request_repaint_after(POLL_EVERY);
        }
    }

    fn status_panel(&mut self, ui: &mut egui::Ui) {
        for p in self.file.problems() {
            let color = if p.is_error {
                Color32::from_rgb(230, 90, 80)
            } else {
                Color32::from_rgb(220, 180, 60)
            };
            ui.label(RichText::new(&p.text).monospace().color(color));
        }
        ui.horizontal(|ui| {
            let (w, h) = self.settings.render_size();
            let line = self.job.status().map(|s| s.line()).unwrap_or_default();
            ui.label(format!("{w}×{h} · {line}"));
            if !self.message.is_empty() {
                ui.separator();
                ui.label(&self.message);
            }
        });
    }

    fn raytracer_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Raytracer");
        let s = &mut self.settings;
        egui::Grid::new("resolution").num_columns(2).show(ui, |ui| {
            row(
                ui,
                "Width",
                DragValue::new(&mut s.width).range(1..=MAX_VIEW_DIMENSION),
            );
            row(
                ui,
                "Height",
                DragValue::new(&mut s.height).range(1..=MAX_VIEW_DIMENSION),
            );
        });
        ui.horizontal(|ui| {
            ui.label("Scale");
            for scale in Scale::ALL {
                ui.selectable_value(&mut s.scale, scale, scale.label());
            }
        });
        ui.separator();
        ui.checkbox(&mut s.lighting, "Lighting");
        ui.checkbox(&mut s.shadows, "Shadows");
        ui.checkbox(&mut s.reflections, "Reflections");
        ui.checkbox(&mut s.refractions, "Refractions");
        ui.separator();
        egui::Grid::new("parameters").num_columns(2).show(ui, |ui| {
            let label = ui.label("Epsilon");
            ui.horizontal(|ui| {
                ui.checkbox(&mut s.epsilon_auto, "auto");
                ui.add_enabled(
                    !s.epsilon_auto,
                    DragValue::new(&mut s.epsilon)
                        .range(0.0..=1.0)
                        .speed(1e-5)
                        .max_decimals(6),
                )
                .labelled_by(label.id);
            });
            ui.end_row();
            let cutoff = DragValue::new(&mut s.cutoff)
                .range(0.0..=1.0)
                .speed(1e-4)
                .max_decimals(5);
            row(ui, "Cutoff", cutoff);
            row(
                ui,
                "Max depth",
                DragValue::new(&mut s.max_depth).range(0..=MAX_DEPTH),
            );
            row(
                ui,
                "Samples",
                DragValue::new(&mut s.samples).range(1..=MAX_SAMPLES),
            );
            // 0 is uniform sampling; above it, pixels get more samples only where colours
            // differ by more than the threshold (up to Samples).
            let adaptive = DragValue::new(&mut s.adaptive)
                .range(0.0..=1.0)
                .speed(1e-3)
                .max_decimals(3);
            row(ui, "Adaptive", adaptive);
            let rays = DragValue::new(&mut s.rays_per_update)
                .range(1..=1u64 << 24)
                .speed(256);
            row(ui, "Rays per update", rays);
        });
    }

    fn preview_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Preview");
        ui.radio_value(&mut self.stretch, false, "Actual pixels");
        ui.radio_value(&mut self.stretch, true, "Stretch to fill");
        ui.separator();
        if ui.button("Save PNG").on_hover_text("Ctrl+S").clicked() {
            self.save();
        }
        if ui.button("Reset camera").on_hover_text("R").clicked()
            && let Some(c) = &mut self.controller
        {
            c.reset();
        }
        if ui.button("Copy camera").clicked() {
            let ctx = ui.ctx().clone();
            self.copy_camera(&ctx);
        }
        if let Some(c) = &self.controller {
            ui.label(RichText::new(c.to_block()).monospace().small());
        }
        ui.separator();
        ui.label(
            "Drag: orbit\nRight or middle drag: pan\nWheel: zoom\nWASD or arrows: fly\n\
             Q/E: down/up\nR: reset camera\nCtrl+S: save",
        );
    }

    /// The image, and the mouse over it.
    fn view(&mut self, ui: &mut egui::Ui) {
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
        let mut image_rect = rect;
        if let Some(texture) = &self.texture {
            let [w, h] = texture.size();
            let pixels = Vec2::new(w as f32, h as f32);
            let size = if self.stretch {
                let s = (rect.width() / pixels.x).min(rect.height() / pixels.y);
                pixels * s.max(0.0)
            } else {
                pixels / ui.ctx().pixels_per_point()
            };
            image_rect = Rect::from_center_size(rect.center(), size);
            let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
            ui.painter_at(rect)
                .image(texture.id(), image_rect, uv, Color32::WHITE);
        } else if self.file.scene().is_none() {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "no scene yet: fix the errors below",
                egui::FontId::proportional(16.0),
                ui.visuals().text_color(),
            );
        }
        let Some(c) = &mut self.controller else {
            return;
        };
        let d = response.drag_delta();
        if response.dragged_by(PointerButton::Primary) && d != Vec2::ZERO {
            c.orbit(
                -f64::from(d.x) * ORBIT_PER_POINT,
                f64::from(d.y) * ORBIT_PER_POINT,
            );
        }
        if (response.dragged_by(PointerButton::Secondary)
            || response.dragged_by(PointerButton::Middle))
            && d != Vec2::ZERO
        {
            let h = f64::from(image_rect.height().max(1.0));
            c.pan(-f64::from(d.x) / h, f64::from(d.y) / h);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                c.zoom((-f64::from(scroll) * ZOOM_PER_POINT).exp());
            }
        }
    }
}

/// A grid row: a label and the widget it names (for screen readers and UI tests).
fn row(ui: &mut egui::Ui, label: &str, widget: impl egui::Widget) {
    let label = ui.label(label);
    ui.add(widget).labelled_by(label.id);
    ui.end_row();
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}
