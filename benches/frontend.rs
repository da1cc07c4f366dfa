//! Front-end throughput: lex + parse + check + lower of a generated 100,000-sphere scene.
//!
//! `cargo bench --features bench --bench frontend`

mod common;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayq::source::Source;
use rayq::{CompileOptions, compile};

fn frontend(c: &mut Criterion) {
    let text = common::sphere_field(100_000);
    let source = Source::new("field.scene", text.clone());
    let mut group = c.benchmark_group("frontend");
    group.throughput(Throughput::Bytes(text.len() as u64));
    group.sample_size(20);
    group.bench_function("compile_100k_spheres", |b| {
        b.iter(|| {
            let compiled = compile(&source, &CompileOptions::default());
            assert!(compiled.scene.is_some());
            compiled
        })
    });
    group.finish();
}

criterion_group!(benches, frontend);
criterion_main!(benches);
