//! What both fuzz targets run; `tests/robust.rs` replays the checked-in crashers through the
//! same steps.

use rayq::source::Source;
use rayq::{CompileOptions, compile};

/// Limits low enough that one input takes milliseconds, not seconds.
fn options() -> CompileOptions {
    let mut options = CompileOptions::default();
    options.limits.max_objects = 10_000;
    options.limits.max_iterations = 10_000;
    options.limits.max_lights = 100;
    options.limits.max_planes = 100;
    options.limits.max_steps = 1_000_000;
    options.limits.max_materials = 1_000;
    options
}

/// Checks `data` as a scene file.
pub fn check(data: &[u8]) -> Option<rayq::scene::Scene> {
    let source = Source::from_bytes("fuzz.scene", data.to_vec()).ok()?;
    compile(&source, &options()).scene
}

/// Checks `data` and renders what it makes at 8×6 pixels.
pub fn render(data: &[u8]) {
    let Some(mut scene) = check(data) else {
        return;
    };
    scene.settings.width = scene.settings.width.min(8);
    scene.settings.height = scene.settings.height.min(6);
    scene.settings.samples = scene.settings.samples.min(2);
    let options = rayq::render::RenderOptions {
        threads: Some(1),
        ..rayq::render::RenderOptions::default()
    };
    let image = rayq::render::render_image(&scene, &options).expect("a valid scene renders");
    assert!(image.rgb.iter().all(|v| !v.is_nan()));
}
