//! Measures how far hit points land from a huge sphere's surface (radius 1e6, the eye one unit
//! above it: hard case 4) with the three ways of solving that issue 4 weighs: the Ray Tracing
//! Gems ch. 7 form in f32, the same form in f64 from the f32 inputs, and f64 plus re-projection
//! onto the sphere (what the renderer does). `cargo run --release --example measure_reproject`
//!
//! Measured 2026-12-13: f32 1.6e-2 mean from the surface; f64 1.6e-8; f64 + re-projection 9.3e-11.

use glam::Vec3;
/// Prints mean and worst distance from the surface for each method.
fn main() {
    let c32 = Vec3::new(0.0, -1e6, 0.0);
    let r32 = 1e6f32;
    let (c, r) = (c32.as_dvec3(), r32 as f64);
    let mut worst = [0f64; 3];
    let mut sum = [0f64; 3];
    let mut n = 0;
    for iy in 0..200 {
        for ix in 0..200 {
            let dir =
                Vec3::new(ix as f32 / 100.0 - 1.0, -0.05 - iy as f32 / 400.0, 1.0).normalize();
            let o = Vec3::new(0.0, 1.0, 0.0);
            // (a) RTG form in f32 throughout.
            let f = o - c32;
            let b = f.dot(dir);
            let perp = f - b * dir;
            let disc = r32 * r32 - perp.dot(perp);
            if disc < 0.0 {
                continue;
            }
            let cc = f.dot(f) - r32 * r32;
            let q = -(b + disc.sqrt().copysign(b));
            let t32 = (cc / q).min(q);
            let pa = o + t32 * dir;
            // (b) f64 solve from the f32 inputs, point rounded to f32.
            let (o64, d64) = (o.as_dvec3(), dir.as_dvec3());
            let (t0, _) = rayq::render::sphere::roots(o64, d64, c, r).unwrap();
            let pb = (o64 + t0 * d64).as_vec3();
            // (c) f64 solve and re-projection.
            let pc = rayq::render::sphere::surface_point(o64, d64, t0, c, r).p;
            for (k, p) in [pa, pb, pc].iter().enumerate() {
                let off = ((p.as_dvec3() - c).length() - r).abs();
                worst[k] = worst[k].max(off);
                sum[k] += off;
            }
            n += 1;
        }
    }
    for (k, name) in ["f32 RTG form", "f64 solve", "f64 solve + re-projection"]
        .iter()
        .enumerate()
    {
        println!(
            "{name}: mean {:.3e}, worst {:.3e} from the surface over {n} rays",
            sum[k] / n as f64,
            worst[k]
        );
    }
}
