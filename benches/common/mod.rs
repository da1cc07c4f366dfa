//! Generated scenes for benchmarks (shared by the benches and `examples/gen_spheres.rs`).

/// A scene of `n` spheres with 8 materials and 3 lights, about 120 bytes per sphere, the same
/// for every call (a fixed xorshift sequence, no entropy).
pub fn sphere_field(n: usize) -> String {
    let mut out = String::with_capacity(n * 128 + 1024);
    out.push_str("// generated: a field of spheres\n");
    out.push_str("render { width: 640, height: 360, background: rgb(0.05, 0.05, 0.1) }\n");
    out.push_str("camera { eye: (0, 300, -900), look_at: (0, 0, 0), fov: 40 }\n");
    out.push_str("light point { position: (500, 800, -500), diffuse: rgb(0.8) }\n");
    out.push_str("light point { position: (-600, 400, -300), diffuse: rgb(0.4, 0.4, 0.5) }\n");
    out.push_str("light directional { direction: (0.2, -1, 0.3), diffuse: rgb(0.2) }\n");
    for m in 0..8 {
        let t = m as f64 / 7.0;
        out.push_str(&format!(
            "material mat_{m} {{ diffuse: rgb({:.3}, 0.5, {:.3}), specular: rgb(0.5), shininess: 40, reflectivity: {:.2} }}\n",
            t,
            1.0 - t,
            0.1 * m as f64
        ));
    }
    out.push_str("plane { normal: (0, 1, 0), offset: -60, material: mat_0 }\n");
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        // xorshift64*: enough spread for a benchmark, and reproducible.
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..n {
        let x = next() * 2000.0 - 1000.0;
        let y = next() * 120.0 - 60.0;
        let z = next() * 2000.0 - 1000.0;
        let r = 0.5 + next() * 4.5;
        out.push_str(&format!(
            "sphere {{ center: ({x:.6}, {y:.6}, {z:.6}), radius: {r:.6}, material: mat_{} }}\n",
            i % 8
        ));
    }
    out
}
