//! Times the viewer's response to a camera move at 640×360 (model1, or the scene file named):
//! the time to the first preview and to the full frame, through the viewer's own job control
//! (the same calls the window makes). Also a move while a frame is in flight (cancel plus
//! restart). `cargo run --release --example view_timing [runs] [FILE.scene]`; prints min and
//! median, asserts nothing.

use std::sync::Arc;
use std::time::{Duration, Instant};

use rayq::render::RenderOptions;
use rayq::source::Source;
use rayq::viewer::camera_control::CameraController;
use rayq::viewer::job::JobControl;
use rayq::viewer::state::{Scale, Settings};

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20);
    let path = std::env::args()
        .nth(2)
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/model1.scene").to_owned());
    let name = std::path::Path::new(&path)
        .file_name()
        .map_or_else(|| path.clone(), |n| n.to_string_lossy().into_owned());
    let text = std::fs::read_to_string(&path).expect("the scene file is readable");
    let compiled = rayq::compile(&Source::new(name.clone(), text), &Default::default());
    let scene = compiled.scene.expect("the scene compiles");
    let mut settings = Settings::from_render(&scene.settings);
    settings.width = 640;
    settings.height = 360;
    settings.scale = Scale::Full;
    let mut camera = CameraController::new(scene.camera.clone());
    let mut jobs = JobControl::new(RenderOptions::default(), Arc::new(|| {}));

    // Warm up: one whole frame.
    jobs.start(
        settings.apply(&scene, camera.camera()),
        settings.rays_per_update,
    );
    jobs.wait(Duration::from_secs(60));

    for in_flight in [false, true] {
        let (mut first, mut full, mut rays) = (Vec::new(), Vec::new(), 0);
        for _ in 0..runs {
            if in_flight {
                // A frame in progress when the camera moves.
                jobs.start(
                    settings.apply(&scene, camera.camera()),
                    settings.rays_per_update,
                );
                std::thread::sleep(Duration::from_millis(5));
            }
            camera.orbit(0.02, 0.0);
            let start = Instant::now();
            // Cancel first (as `start` would) so that the cancelled job's last publication
            // is not taken for the new frame's first.
            jobs.cancel();
            let seen = jobs.updates();
            jobs.start(
                settings.apply(&scene, camera.camera()),
                settings.rays_per_update,
            );
            // Poll as a window would, without taking a core from the renderer.
            while jobs.updates() == seen {
                std::thread::sleep(Duration::from_micros(200));
            }
            first.push(start.elapsed());
            jobs.wait(Duration::from_secs(60));
            full.push(start.elapsed());
            let status = jobs.status().expect("a job ran");
            assert!(status.is_complete(), "{status:?}");
            rays = status.rays_done;
        }
        first.sort();
        full.sort();
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        println!(
            "{name} 640x360, camera move{}: first preview min {:.1} ms median {:.1} ms; \
             full frame min {:.1} ms median {:.1} ms ({runs} runs, {rays} rays)",
            if in_flight { " during a frame" } else { "" },
            ms(first[0]),
            ms(first[runs / 2]),
            ms(full[0]),
            ms(full[runs / 2]),
        );
    }
}
