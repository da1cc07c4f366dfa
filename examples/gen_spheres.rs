//! Writes the benchmark's generated scene: `cargo run --release --example gen_spheres -- 100000`.

#[path = "../benches/common/mod.rs"]
mod common;

fn main() {
    let n = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    print!("{}", common::sphere_field(n));
}
