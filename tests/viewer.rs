//! The viewer driven headlessly with egui_kittest: the real app, its panels and its input.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use eframe::egui::{Key, Modifiers, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use rayq::CompileOptions;
use rayq::diag::Style;
use rayq::viewer::ViewerApp;

/// Two mirror spheres over a grey floor, reflecting a red sphere behind the camera; 64×48.
const SCENE: &str = "render { width: 64, height: 48, max_depth: 4 }
camera { eye: (0, 2, -8), look_at: (0, 1, 0), fov: 40 }
light point { position: (4, 8, -6) }
material mirror { diffuse: rgb(0.1), reflectivity: 0.9 }
material red { diffuse: rgb(0.9, 0.1, 0.1) }
plane { normal: (0, 1, 0), offset: 0 }
sphere { center: (-1.1, 1, 0), radius: 1, material: mirror }
sphere { center: (1.1, 1, 0), radius: 1, material: mirror }
sphere { center: (0, 1.5, -11), radius: 0.6, material: red }
";

/// A fresh folder holding `scene.scene` with `text`; the folder goes when the guard is dropped.
fn scene_file(test: &str, text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::Builder::new()
        .prefix(&format!("rayq-viewer-{test}-"))
        .tempdir()
        .unwrap();
    let path = dir.path().join("scene.scene");
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

fn harness(path: &Path) -> Harness<'static, ViewerApp> {
    let output = path.with_file_name("out.png");
    let app = ViewerApp::new(
        path.to_owned(),
        CompileOptions::default(),
        output,
        Style::Plain,
    );
    Harness::builder()
        .with_size(Vec2::new(900.0, 640.0))
        .build_ui_state(|ui, app: &mut ViewerApp| app.show(ui), app)
}

/// Steps until `done` holds (the app renders in the background, so frames are stepped one at a
/// time with a short sleep, never `run()`); panics after a generous time.
fn step_until(h: &mut Harness<'_, ViewerApp>, what: &str, done: impl Fn(&ViewerApp) -> bool) {
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        h.step();
        if done(h.state()) {
            return;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn settle(h: &mut Harness<'_, ViewerApp>) {
    step_until(h, "the frame to finish", ViewerApp::is_settled);
}

fn preview(h: &Harness<'_, ViewerApp>) -> ([usize; 2], Vec<u8>) {
    let (size, rgb) = h.state().preview().expect("a preview is on screen");
    (size, rgb.to_vec())
}

#[test]
fn toggling_reflections_changes_the_mirrors() {
    let (_dir, path) = scene_file("reflections", SCENE);
    let mut h = harness(&path);
    settle(&mut h);
    let (size, with) = preview(&h);
    assert_eq!(size, [64, 48]);
    assert!(h.state().settings().reflections);

    h.get_by_label("Reflections").click();
    step_until(&mut h, "the toggle", |app| !app.settings().reflections);
    settle(&mut h);
    let (_, without) = preview(&h);

    // The mirrors fill the middle of the left and right halves (they reflect the floor and
    // the red sphere behind the camera); the sky in the top corner has no mirror.
    let changed = |x0: usize, x1: usize| {
        (0..48)
            .flat_map(|y| (x0..x1).map(move |x| 3 * (y * 64 + x)))
            .filter(|&i| with[i..i + 3] != without[i..i + 3])
            .count()
    };
    assert!(
        changed(0, 32) > 50,
        "left mirror: {} pixels changed",
        changed(0, 32)
    );
    assert!(
        changed(32, 64) > 50,
        "right mirror: {} pixels changed",
        changed(32, 64)
    );
    let at = |rgb: &[u8], x: usize, y: usize| rgb[3 * (y * 64 + x)..3 * (y * 64 + x) + 3].to_vec();
    assert_eq!(at(&with, 1, 1), at(&without, 1, 1), "background");
}

#[test]
fn a_key_press_moves_the_camera() {
    let (_dir, path) = scene_file("keys", SCENE);
    let mut h = harness(&path);
    h.run_steps(2);
    let before = h.state().controller().unwrap().camera().clone();
    h.key_press(Key::W);
    step_until(&mut h, "the move", |app| {
        app.controller().unwrap().is_moved()
    });
    let after = h.state().controller().unwrap().camera().clone();
    assert!(
        after.eye.distance(before.look_at) < before.eye.distance(before.look_at),
        "W flies forward: {before:?} → {after:?}"
    );
    settle(&mut h);

    h.key_press(Key::R);
    h.run_steps(2);
    assert_eq!(h.state().controller().unwrap().camera(), &before);
}

#[test]
fn a_broken_file_shows_a_diagnostic_and_keeps_the_image() {
    let (_dir, path) = scene_file("broken", SCENE);
    let mut h = harness(&path);
    settle(&mut h);
    let image = preview(&h);

    std::fs::write(&path, SCENE.replace("radius: 0.6", "radius: ")).unwrap();
    step_until(&mut h, "the diagnostic", |app| !app.problems().is_empty());
    h.run_steps(3);
    // Shown in the window with its line and column.
    assert!(h.query_by_label_contains("scene.scene:9:").is_some());
    assert!(h.state().problems()[0].is_error);
    assert_eq!(h.state().problems()[0].line, 9);
    // The last good scene stays on screen (compared without printing kilobytes on failure).
    assert!(preview(&h) == image, "the image changed");
    assert_eq!(h.state().file().scene().unwrap().spheres.len(), 3);

    // Fixing the file resumes rendering, with the new scene.
    std::fs::write(&path, SCENE.replace("offset: 0", "offset: -0.5")).unwrap();
    step_until(&mut h, "the fixed scene", |app| {
        app.file().generation() == 2
    });
    settle(&mut h);
    assert!(h.state().problems().is_empty());
    assert_eq!(h.state().file().scene().unwrap().planes[0].offset, -0.5);
    assert!(preview(&h) != image, "the fixed scene is on screen");
}

#[test]
fn a_camera_moved_in_the_viewer_is_kept_across_reloads() {
    let (_dir, path) = scene_file("keep-camera", SCENE);
    let mut h = harness(&path);
    h.run_steps(1);
    h.state_mut().controller_mut().unwrap().orbit(0.5, 0.1);
    let moved = h.state().controller().unwrap().camera().clone();

    // A change elsewhere in the file keeps the viewer's camera.
    std::fs::write(&path, SCENE.replace("radius: 0.6", "radius: 0.5")).unwrap();
    step_until(&mut h, "the reload", |app| app.file().generation() == 2);
    assert_eq!(h.state().controller().unwrap().camera(), &moved);

    // A change to the file's camera moves the view to it.
    std::fs::write(&path, SCENE.replace("fov: 40", "fov: 30")).unwrap();
    step_until(&mut h, "the second reload", |app| {
        app.file().generation() == 3
    });
    assert_eq!(h.state().controller().unwrap().camera().fov, 30.0);
    assert!(!h.state().controller().unwrap().is_moved());
}

#[test]
fn the_scale_control_changes_the_render_size() {
    let (_dir, path) = scene_file("scale", SCENE);
    let mut h = harness(&path);
    settle(&mut h);
    assert_eq!(preview(&h).0, [64, 48]);
    h.get_by_label("¼").click();
    step_until(&mut h, "the scale", |app| {
        app.settings().render_size() == (16, 12)
    });
    settle(&mut h);
    assert_eq!(preview(&h).0, [16, 12]);
    h.get_by_label("½").click();
    step_until(&mut h, "the scale", |app| {
        app.settings().render_size() == (32, 24)
    });
    settle(&mut h);
    assert_eq!(preview(&h).0, [32, 24]);
}

#[test]
fn ctrl_s_saves_a_png() {
    let (_dir, path) = scene_file("save", SCENE);
    let out = path.with_file_name("out.png");
    let _ = std::fs::remove_file(&out);
    let mut h = harness(&path);
    settle(&mut h);
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run_steps(1);
    let bytes = std::fs::read(&out).expect("the image was written");
    assert_eq!(&bytes[1..4], b"PNG");
}

#[test]
fn view_of_a_missing_file_is_a_usage_error() {
    let mut out = Vec::new();
    let mut err = Vec::new();
    let mut io = rayq::cli::Io {
        stdin: &mut std::io::empty(),
        stdout: &mut out,
        stderr: &mut err,
        style: Style::Plain,
        terminal: false,
    };
    let args = ["rayq", "view", "/nonexistent/rayq/missing.scene"];
    let status = rayq::cli::run(args.into_iter().map(Into::into), &mut io);
    assert_eq!(status, rayq::cli::EXIT_USAGE);
    let err = String::from_utf8(err).unwrap();
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn view_without_a_display_says_so_and_exits_2() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rayq"))
        .args([
            "view",
            concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/model1.scene"),
        ])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot open the viewer window"), "{err}");
}

#[test]
fn dragging_the_image_orbits_around_the_look_at_point() {
    use eframe::egui::{Event, PointerButton, pos2};
    let (_dir, path) = scene_file("drag", SCENE);
    let mut h = harness(&path);
    h.run_steps(2);
    let before = h.state().controller().unwrap().camera().clone();
    // The centre of the window is inside the image, between the two side panels.
    let button = |pos, pressed| Event::PointerButton {
        pos,
        button: PointerButton::Primary,
        pressed,
        modifiers: Modifiers::NONE,
    };
    h.event(Event::PointerMoved(pos2(450.0, 300.0)));
    h.event(button(pos2(450.0, 300.0), true));
    h.step();
    for x in [470.0, 490.0, 510.0] {
        h.event(Event::PointerMoved(pos2(x, 300.0)));
        h.step();
    }
    h.event(button(pos2(510.0, 300.0), false));
    h.run_steps(2);
    let after = h.state().controller().unwrap().camera().clone();
    assert_ne!(after.eye, before.eye);
    assert_eq!(after.look_at, before.look_at);
    let d = |c: &rayq::scene::Camera| c.eye.distance(c.look_at);
    assert!((d(&after) - d(&before)).abs() < 1e-9 * d(&before));
}

/// The Raytracer panel has the threshold, the file's value fills it, and the settled preview
/// is the adaptive image `rayq render` makes of the same scene.
#[test]
fn the_viewer_renders_adaptively() {
    let text = SCENE.replace("max_depth: 4", "max_depth: 4, samples: 16, adaptive: 0.05");
    let (_dir, path) = scene_file("adaptive", &text);
    let mut h = harness(&path);
    settle(&mut h);
    assert_eq!(h.state().settings().adaptive, 0.05);
    let _ = h.get_by_label("Adaptive");
    let (_, shown) = preview(&h);
    let (_, compiled) = rayq::compile_str("scene.scene", &text);
    let scene = compiled.scene.unwrap();
    let image =
        rayq::render::render_image(&scene, &rayq::render::RenderOptions::default()).unwrap();
    assert!(shown == image.to_rgb8());
    // Not the uniform image: the threshold left flat pixels at one sample.
    let mut uniform = scene.clone();
    uniform.settings.adaptive = 0.0;
    let uniform = rayq::render::render_image(&uniform, &rayq::render::RenderOptions::default());
    assert!(shown != uniform.unwrap().to_rgb8());
}
