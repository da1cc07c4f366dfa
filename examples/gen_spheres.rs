//! Writes the benchmark's generated scene: `cargo run --release --example gen_spheres -- 100000`;
//! with `--pov` after the count, its POV-Ray 3.7 twin (the same spheres and numbers).

#[path = "../benches/common/mod.rs"]
mod common;

fn main() {
    let mut args = std::env::args().skip(1);
    let n = args.next().and_then(|a| a.parse().ok()).unwrap_or(100_000);
    if args.next().as_deref() == Some("--pov") {
        print!("{}", common::sphere_field_pov(n));
    } else {
        print!("{}", common::sphere_field(n));
    }
}
