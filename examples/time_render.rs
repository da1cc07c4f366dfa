//! Times the render phase of model1 and model2 at 1920×1080 (min of N runs, so a busy machine
//! disturbs it less than a mean):
//! `cargo run --release --example time_render [threads] [runs] [queue_capacity] [out_dir]`;
//! with `out_dir`, also times writing each image there as PNG.

use std::time::Instant;

use rayq::render::{Film, RenderOptions, render};

#[path = "../tests/scenes.rs"]
#[allow(dead_code)]
mod scenes;

fn main() {
    let mut args = std::env::args().skip(1);
    let threads = args.next().and_then(|a| a.parse().ok());
    let runs: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(5);
    let mut options = RenderOptions {
        threads,
        ..RenderOptions::default()
    };
    if let Some(capacity) = args.next().and_then(|a| a.parse().ok()) {
        options.queue_capacity = capacity;
    }
    let out_dir = args.next().map(std::path::PathBuf::from);
    let cancel = std::sync::atomic::AtomicBool::new(false);
    for (name, mut scene) in [
        ("model1", scenes::model1(1920, 1080)),
        ("model2", scenes::model2(1920, 1080)),
    ] {
        scene.settings.max_depth = 5;
        let film = Film::for_scene(&scene);
        let mut best = f64::INFINITY;
        let mut stats = None;
        for _ in 0..runs {
            let start = Instant::now();
            stats = Some(render(&scene, &options, &film, &cancel, &|_| {}).unwrap());
            best = best.min(start.elapsed().as_secs_f64());
        }
        let rays = stats.unwrap().total();
        if let Some(dir) = &out_dir {
            let start = Instant::now();
            rayq::render::output::write_image(&film.to_image(), &dir.join(format!("{name}.png")))
                .unwrap();
            println!(
                "{name}: PNG written in {:.1} ms",
                start.elapsed().as_secs_f64() * 1e3
            );
        }
        println!(
            "{name}: min {:.1} ms over {runs} runs, {rays} rays, {:.1} Mrays/s",
            best * 1e3,
            rays as f64 / best / 1e6
        );
    }
}
