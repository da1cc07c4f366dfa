//! BVH build and scene preparation: a million random spheres (the field of
//! `scripts/bench-scale.sh`), built again and again in one process (warm memory, so this is the
//! build's own cost; a fresh process also pays its page faults).
//!
//! `cargo bench --features bench --bench bvh`: spheres per second for the build alone, then
//! criterion's figures for the build and for the whole preparation.

#[path = "common/mod.rs"]
mod common;

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use rayq::render::bvh::{Aabb, Bvh};

fn bench(c: &mut Criterion) {
    let n = 1_000_000;
    let text = common::sphere_field(n);
    let (_, compiled) = rayq::compile_str("field.scene", &text);
    let scene = compiled.scene.expect("the generated field compiles");
    let boxes: Vec<Aabb> = scene
        .spheres
        .iter()
        .map(|s| Aabb::of_sphere(s.center.as_vec3(), s.radius as f32))
        .collect();
    let start = Instant::now();
    black_box(Bvh::build(&boxes).unwrap());
    let secs = start.elapsed().as_secs_f64();
    println!(
        "build: {n} spheres in {secs:.3} s, {:.1} M spheres/s",
        n as f64 / secs / 1e6
    );
    let mut group = c.benchmark_group("1,000,000 random spheres");
    group.sample_size(10);
    group.bench_function("bvh build", |b| {
        b.iter(|| Bvh::build(black_box(&boxes)).unwrap())
    });
    group.bench_function("prepare", |b| {
        b.iter(|| rayq::render::prepare(black_box(&scene)).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
