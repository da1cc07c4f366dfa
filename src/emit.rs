//! Writes a [`Scene`] as scene-language text that reads back to the same scene: every setting,
//! the camera, the materials (named `m0`, `m1`, … by index) and every object, one item a line.
//! `rayq check --dump scene` prints it; it is also how imported scenes are written out.

use std::fmt::Write as _;

use glam::DVec3;

use crate::scene::{Epsilon, LightKind, Scene};

/// The scene as text.
pub fn scene_text(scene: &Scene) -> String {
    let mut out = String::new();
    let s = &scene.settings;
    let epsilon = match s.epsilon {
        Epsilon::Auto => "auto".to_string(),
        Epsilon::Fixed(e) => number(e),
    };
    let _ = writeln!(
        out,
        "render {{ width: {}, height: {}, samples: {}, adaptive: {}, max_depth: {}, cutoff: {}, epsilon: {epsilon}, background: {}, ambient: {}, lighting: {}, shadows: {}, reflections: {}, refractions: {} }}",
        s.width,
        s.height,
        s.samples,
        number(s.adaptive),
        s.max_depth,
        number(s.cutoff),
        color(s.background),
        color(s.ambient),
        s.lighting,
        s.shadows,
        s.reflections,
        s.refractions
    );
    let c = &scene.camera;
    let _ = writeln!(
        out,
        "camera {{ eye: {}, look_at: {}, up: {}, fov: {} }}",
        vector(c.eye),
        vector(c.look_at),
        vector(c.up),
        number(c.fov)
    );
    for (i, m) in scene.materials.iter().enumerate() {
        let _ = writeln!(
            out,
            "material m{i} {{ ambient: {}, diffuse: {}, specular: {}, emission: {}, shininess: {}, reflectivity: {}, transparency: {}, ior: {} }}",
            color(m.ambient),
            color(m.diffuse),
            color(m.specular),
            color(m.emission),
            number(m.shininess),
            number(m.reflectivity),
            number(m.transparency),
            number(m.ior)
        );
    }
    for l in &scene.lights {
        let intensities = format!(
            "ambient: {}, diffuse: {}, specular: {}",
            color(l.ambient),
            color(l.diffuse),
            color(l.specular)
        );
        let _ = match &l.kind {
            LightKind::Point {
                position,
                attenuation,
            } => writeln!(
                out,
                "light point {{ position: {}, {intensities}, attenuation: {} }}",
                vector(*position),
                vector(*attenuation)
            ),
            LightKind::Spot {
                position,
                direction,
                cutoff,
                exponent,
                attenuation,
            } => writeln!(
                out,
                "light spot {{ position: {}, direction: {}, cutoff: {}, exponent: {}, {intensities}, attenuation: {} }}",
                vector(*position),
                vector(*direction),
                number(*cutoff),
                number(*exponent),
                vector(*attenuation)
            ),
            LightKind::Directional { direction } => writeln!(
                out,
                "light directional {{ direction: {}, {intensities} }}",
                vector(*direction)
            ),
        };
    }
    for p in &scene.planes {
        let _ = writeln!(
            out,
            "plane {{ normal: {}, offset: {}, material: m{} }}",
            vector(p.normal),
            number(p.offset),
            p.material
        );
    }
    for sp in &scene.spheres {
        let _ = writeln!(
            out,
            "sphere {{ center: {}, radius: {}, material: m{} }}",
            vector(sp.center),
            number(sp.radius),
            sp.material
        );
    }
    out
}

/// A number that reads back to the same bits: the shortest round-trip digits (Rust's float
/// formatting), in exponent form when very large or small, the sign of zero kept.
pub fn number(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-4..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// `(x, y, z)`
pub fn vector(v: DVec3) -> String {
    format!("({}, {}, {})", number(v.x), number(v.y), number(v.z))
}

/// `rgb(v)` for a grey, else `rgb(r, g, b)`.
pub fn color(c: DVec3) -> String {
    if c.x.to_bits() == c.y.to_bits() && c.y.to_bits() == c.z.to_bits() {
        format!("rgb({})", number(c.x))
    } else {
        format!("rgb({}, {}, {})", number(c.x), number(c.y), number(c.z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_back_exactly() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -2.5,
            1.0 / 3.0,
            1.0 / 255.0,
            1e-300,
            4.9e-324,
            1e300,
            f64::MAX,
            -123456.789,
            0.1 + 0.2,
        ] {
            let text = number(x);
            let (digits, negative) = match text.strip_prefix('-') {
                Some(rest) => (rest, true),
                None => (text.as_str(), false),
            };
            let back = crate::syntax::lexer::parse_number(digits);
            let back = if negative { -back } else { back };
            assert_eq!(back.to_bits(), x.to_bits(), "{x} as {text}");
        }
    }
}
