//! Generated scenes for benchmarks (shared by the benches and `examples/gen_spheres.rs`).

/// A scene of `n` spheres with 8 materials and 3 lights, about 91 bytes per sphere (9.1 MB for
/// 100,000), the same for every call (a fixed xorshift sequence, no entropy).
#[allow(dead_code)]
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

/// The SPD sphereflake ("balls", Haines' Standard Procedural Databases) of size `size`: its
/// spheres in the order the SPD's `balls` program writes them, centre and radius. A sphere of
/// radius r has 9 children of radius r/3 touching it, turned so that the set's axis is the
/// direction from the parent; `1 + 9 + … + 9^size` spheres.
#[allow(dead_code)]
pub fn sphereflake(size: u32) -> Vec<([f64; 3], f64)> {
    // The 9 directions of a set: three around (1, 1, 2)/√6, turned by 120° twice about z (the
    // SPD's `create_objset`).
    let d = std::f64::consts::FRAC_1_SQRT_2;
    let tilt = rotation(normalize([1.0, -1.0, 0.0]), (2.0 / 6f64.sqrt()).asin());
    let trio = [[d, d, 0.0], [d, 0.0, -d], [0.0, d, -d]].map(|v| apply(&tilt, v));
    let mut set = Vec::new();
    for k in 0..3 {
        let turn = rotation(
            [0.0, 0.0, 1.0],
            f64::from(k) * 2.0 * std::f64::consts::PI / 3.0,
        );
        set.extend(trio.iter().map(|&v| apply(&turn, v)));
    }
    let mut out = Vec::new();
    flake(&set, [0.0; 3], 0.5, [0.0, 0.0, 1.0], size, &mut out);
    out
}

fn flake(
    set: &[[f64; 3]],
    c: [f64; 3],
    r: f64,
    dir: [f64; 3],
    depth: u32,
    out: &mut Vec<([f64; 3], f64)>,
) {
    out.push((c, r));
    if depth == 0 {
        return;
    }
    // The rotation taking z to `dir` about their common perpendicular; along or opposite z (to
    // rounding: the perpendicular of a direction 1e-17 off z is noise), none or a half turn
    // about y, which is what the SPD's files hold.
    let axis = [-dir[1], dir[0], 0.0];
    let s = (axis[0] * axis[0] + axis[1] * axis[1]).sqrt();
    let m = if s > 1e-12 {
        rotation([axis[0] / s, axis[1] / s, 0.0], s.atan2(dir[2]))
    } else if dir[2] > 0.0 {
        rotation([0.0, 0.0, 1.0], 0.0)
    } else {
        rotation([0.0, 1.0, 0.0], std::f64::consts::PI)
    };
    let child = r / 3.0;
    for &v in set {
        let d = apply(&m, v);
        let cc = [0, 1, 2].map(|i| c[i] + d[i] * (r + child));
        flake(set, cc, child, d, depth - 1, out);
    }
}

fn normalize(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|x| x / l)
}

/// The rotation by `angle` about the unit `axis` (Rodrigues' formula, as a matrix).
fn rotation([x, y, z]: [f64; 3], angle: f64) -> [[f64; 3]; 3] {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ]
}

fn apply(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    m.map(|row| row[0] * v[0] + row[1] * v[1] + row[2] * v[2])
}

/// A number as C's `printf("%g")` writes it (6 significant digits, trailing zeros dropped),
/// as the SPD's programs write every number.
#[allow(dead_code)]
pub fn g6(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let e = format!("{x:.5e}");
    let (mantissa, exp) = e.split_once('e').expect("exponent form");
    let exp: i32 = exp.parse().expect("an exponent");
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if !(-4..6).contains(&exp) {
        format!(
            "{}e{}{:02}",
            trim(mantissa.to_string()),
            if exp < 0 { '-' } else { '+' },
            exp.abs()
        )
    } else {
        trim(format!("{x:.*}", (5 - exp).max(0) as usize))
    }
}

/// The SPD sphereflake of `size` in NFF, as the SPD's `balls` program writes it (its view,
/// lights, floor and surfaces; `assets/spd/balls4.nff` is size 4).
#[allow(dead_code)]
pub fn sphereflake_nff(size: u32) -> String {
    sphereflake_text(size, SPD_BALLS_NFF_HEAD, |[x, y, z, r]| {
        format!("s {x} {y} {z} {r}\n")
    })
}

/// The same scene in POV-Ray 3's language, as the SPD's `balls -r 1` writes it.
#[allow(dead_code)]
pub fn sphereflake_pov(size: u32) -> String {
    sphereflake_text(size, SPD_BALLS_POV_HEAD, |[x, y, z, r]| {
        format!("sphere {{ <{x}, {y}, {z}>, {r}  texture {{ txt002 }} }}\n\n")
    })
}

/// `head`, then one line per sphere from its centre and radius printed as the SPD prints them.
#[allow(dead_code)]
fn sphereflake_text(size: u32, head: &str, sphere: impl Fn([String; 4]) -> String) -> String {
    let mut out = String::from(head);
    for (c, r) in sphereflake(size) {
        out.push_str(&sphere([g6(c[0]), g6(c[1]), g6(c[2]), g6(r)]));
    }
    out
}

/// What the SPD's `balls` writes before the spheres, in NFF (public domain).
const SPD_BALLS_NFF_HEAD: &str = "b 0.078 0.361 0.753\nv\nfrom 2.1 1.3 1.7\nat 0 0 0\nup 0 0 1\nangle 45\nhither 0.01\nresolution 512 512\nl 4 3 2\nl 1 -4 4\nl -3 1 5\nf 1 0.75 0.33 0.8 0 100000 0 1\np 4\n12 12 -0.5\n-12 12 -0.5\n-12 -12 -0.5\n12 -12 -0.5\nf 1 0.9 0.7 0.5 0.5 3.0827 0 1\n";

/// What the SPD's `balls -r 1` writes before the spheres, for POV-Ray 3 (public domain).
const SPD_BALLS_POV_HEAD: &str = r#"// POV-Ray 3 scene file
background { color red 0.078 green 0.361 blue 0.753 }

camera {
    location <2.1, 1.3, 1.7>
    direction <-0.700389, -0.433574, -0.566982>
    right     <-0.436046, 0.704383, -0>
    up        <-0.399372, -0.24723, 0.682401>
} // camera

light_source {
    <4, 3, 2> color red 0.57735 green 0.57735 blue 0.57735
} // light

light_source {
    <1, -4, 4> color red 0.57735 green 0.57735 blue 0.57735
} // light

light_source {
    <-3, 1, 5> color red 0.57735 green 0.57735 blue 0.57735
} // light

#declare txt001 = texture {
    pigment {
        color red 1 green 0.75 blue 0.33
    } // pigment
    // normal { bumps, ripples, etc. }
    finish {
        ambient 0.2
        diffuse 0.8
    } // finish
} // texture txt001

object {
    triangle {
        <12, 12, -0.5>,
        <-12, -12, -0.5>,
        <12, -12, -0.5>
    } // tri
    texture { txt001 }
} // object

object {
    triangle {
        <12, 12, -0.5>,
        <-12, 12, -0.5>,
        <-12, -12, -0.5>
    } // tri
    texture { txt001 }
} // object

#declare txt002 = texture {
    pigment {
        color red 1 green 0.9 blue 0.7
    } // pigment
    // normal { bumps, ripples, etc. }
    finish {
        ambient 0
        diffuse 0.5
        phong 0.5  phong_size 3.0827
        reflection 0.5
    } // finish
} // texture txt002

"#;
