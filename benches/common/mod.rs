//! Generated scenes for benchmarks (shared by the benches and `examples/gen_spheres.rs`).

/// A scene of `n` spheres with 8 materials and 3 lights, about 91 bytes per sphere (9.1 MB for
/// 100,000), the same for every call (a fixed xorshift sequence, no entropy).
pub fn sphere_field(n: usize) -> String {
    field(n, false)
}

/// The same scene in POV-Ray 3.7's language (the same spheres, numbers and materials as
/// textures), for timing POV-Ray's parser side by side: `scripts/bench-frontend-vs-povray.sh`.
#[allow(dead_code)]
pub fn sphere_field_pov(n: usize) -> String {
    field(n, true)
}

fn field(n: usize, pov: bool) -> String {
    let mut out = String::with_capacity(n * 128 + 1024);
    if pov {
        out.push_str("// generated: a field of spheres (POV-Ray 3.7)\n");
        out.push_str("#version 3.7;\nglobal_settings { assumed_gamma 1 }\n");
        out.push_str("background { rgb <0.05, 0.05, 0.1> }\n");
        out.push_str("camera { location <0, 300, -900> look_at <0, 0, 0> angle 40 }\n");
        out.push_str("light_source { <500, 800, -500> rgb 0.8 }\n");
        out.push_str("light_source { <-600, 400, -300> rgb <0.4, 0.4, 0.5> }\n");
        out.push_str("light_source { <-0.2, 1, -0.3> * 100000 rgb 0.2 parallel point_at 0 }\n");
    } else {
        out.push_str("// generated: a field of spheres\n");
        out.push_str("render { width: 640, height: 360, background: rgb(0.05, 0.05, 0.1) }\n");
        out.push_str("camera { eye: (0, 300, -900), look_at: (0, 0, 0), fov: 40 }\n");
        out.push_str("light point { position: (500, 800, -500), diffuse: rgb(0.8) }\n");
        out.push_str("light point { position: (-600, 400, -300), diffuse: rgb(0.4, 0.4, 0.5) }\n");
        out.push_str("light directional { direction: (0.2, -1, 0.3), diffuse: rgb(0.2) }\n");
    }
    for m in 0..8 {
        let t = m as f64 / 7.0;
        let (r, b, reflection) = (t, 1.0 - t, 0.1 * m as f64);
        out.push_str(&if pov {
            format!(
                "#declare mat_{m} = texture {{ pigment {{ rgb <{r:.3}, 0.5, {b:.3}> }} finish {{ diffuse 1 specular 0.5 roughness 0.025 reflection {reflection:.2} }} }}\n"
            )
        } else {
            format!(
                "material mat_{m} {{ diffuse: rgb({r:.3}, 0.5, {b:.3}), specular: rgb(0.5), shininess: 40, reflectivity: {reflection:.2} }}\n"
            )
        });
    }
    out.push_str(if pov {
        "plane { y, -60 texture { mat_0 } }\n"
    } else {
        "plane { normal: (0, 1, 0), offset: -60, material: mat_0 }\n"
    });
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
        let m = i % 8;
        out.push_str(&if pov {
            format!("sphere {{ <{x:.6}, {y:.6}, {z:.6}>, {r:.6} texture {{ mat_{m} }} }}\n")
        } else {
            format!(
                "sphere {{ center: ({x:.6}, {y:.6}, {z:.6}), radius: {r:.6}, material: mat_{m} }}\n"
            )
        });
    }
    out
}
