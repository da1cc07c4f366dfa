//! Render-phase benchmark: the bundled `scenes/model1.scene` and `scenes/model2.scene` (the
//! workload of POV-Ray's peers in ../shared/peers), at 1920×1080, 1 sample, depth 5 (issue 3).
//!
//! `cargo bench --features bench --bench render` prints Mrays/s from one timed render per scene,
//! then lets criterion measure the render phase (scene preparation included, PNG writing
//! excluded), with the best instructions the processor has and with baseline x86-64 ones (the
//! tracer's two copies, `render/isa.rs`). All cores; `RAYON_NUM_THREADS` does not apply (the renderer makes its own pool).

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use rayq::render::{Film, Isa, RenderOptions, render};
use rayq::scene::Scene;

/// The bundled scene file `name`, compiled.
fn bundled(name: &str) -> Scene {
    let path = format!("{}/scenes/{name}.scene", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("the bundled scene");
    let (_, compiled) = rayq::compile_str(&path, &text);
    compiled.scene.expect("the bundled scene compiles")
}

fn full_hd(mut scene: Scene) -> Scene {
    scene.settings.width = 1920;
    scene.settings.height = 1080;
    scene.settings.samples = 1;
    scene.settings.max_depth = 5;
    scene
}

fn bench(c: &mut Criterion) {
    let options = RenderOptions::default();
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let mut group = c.benchmark_group("render 1920x1080");
    group.sample_size(10);
    for (name, scene) in [
        ("model1", full_hd(bundled("model1"))),
        ("model2", full_hd(bundled("model2"))),
    ] {
        let film = Film::for_scene(&scene);
        let start = Instant::now();
        let stats = render(&scene, &options, &film, &cancel, &|_| {}).unwrap();
        let secs = start.elapsed().as_secs_f64();
        println!(
            "{name}: {:.3} s, {} rays ({} eye, {} reflection, {} refraction, {} light, {} blocked), {:.1} Mrays/s",
            secs,
            stats.total(),
            stats.eye,
            stats.reflection,
            stats.refraction,
            stats.light,
            stats.blocked,
            stats.total() as f64 / secs / 1e6
        );
        group.bench_function(name, |b| {
            b.iter(|| render(black_box(&scene), &options, &film, &cancel, &|_| {}).unwrap())
        });
        // The baseline copy of the tracer's loop, for the AVX2 copy's gain (`render/isa.rs`):
        // the same image, in baseline x86-64 instructions.
        let baseline = RenderOptions {
            isa: Isa::Baseline,
            ..RenderOptions::default()
        };
        group.bench_function(format!("{name} baseline"), |b| {
            b.iter(|| render(black_box(&scene), &baseline, &film, &cancel, &|_| {}).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
