//! Eric Haines' Neutral File Format (NFF.TXT, with the Standard Procedural Databases) read into a
//! [`Scene`].
//!
//! The mapping, which `docs/language.md` states for users:
//! - `v` / `from` / `at` / `up` / `angle` / `resolution`: the camera and the image size. NFF's
//!   `angle` spans the centres of the edge pixels, so rayq's field of view, which spans the
//!   image's edges, is `2·atan(tan(angle/2) · h/(h − 1))`. `hither` is read and not used.
//! - `b r g b`: the background. NFF has no ambient light: the global ambient is 0.
//! - `l x y z [r g b]`: a point light without attenuation, of colour (default white) times
//!   1/√(number of lights), as the SPD's own POV-Ray output does.
//! - `f r g b Kd Ks Shine T ior` (until the next `f`): diffuse `Kd·colour`; specular and
//!   reflectivity both `Ks` (NFF has one coefficient for both); shininess `4·Shine`, since a
//!   Blinn-Phong lobe `(N·H)^(4n)` approximates the Phong lobe `(R·V)^n` (the half vector is
//!   about half as far from N as R is from V); transparency `T`; index of refraction `ior`.
//! - `s x y z r`: a sphere. `p n` and its `n` vertices: the infinite plane through the polygon
//!   (Newell's normal), with a warning, as the SPD's rule 11 asks such a change to be reported.
//! - `c` (cones, cylinders) and `pp` (patches) are not modelled: an error at the primitive.

use glam::DVec3;

use crate::diag::{Code, Diag};
use crate::limits::MAX_COORDINATE;
use crate::scene::{
    Camera, DEFAULT_SETTINGS, Light, LightKind, Material, Plane, RenderSettings, Scene, Sphere,
};
use crate::source::Span;

/// An NFF file that cannot be read: where, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NffError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// The bytes it concerns (the word, or the end of the file).
    pub span: Span,
    /// A primitive rayq does not model (`c`, `pp`), rather than a malformed file.
    pub unsupported: bool,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for NffError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}: {}", self.line, self.column, self.message)
    }
}

impl std::error::Error for NffError {}

impl NffError {
    /// The error as a diagnostic, rendered as every other one is.
    pub fn diag(&self) -> Diag {
        if self.unsupported {
            Diag::error(Code::NffUnsupported, self.message.clone())
                .with_label(self.span, "not modelled")
                .with_help("rayq models spheres and planes; remove it or replace it with spheres")
        } else {
            Diag::error(Code::NffMalformed, self.message.clone())
                .with_label(self.span, "here")
                .with_help("NFF.TXT (Haines, the Standard Procedural Databases) gives the format")
        }
    }
}

/// A change the mapping made that the file's author should know of, at the line it concerns.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NffWarning {
    /// 1-based line.
    pub line: usize,
    /// The primitive it concerns.
    pub span: Span,
    /// What was changed.
    pub message: String,
}

impl NffWarning {
    /// The warning as a diagnostic.
    pub fn diag(&self) -> Diag {
        Diag::warning(Code::NffPolygonAsPlane, self.message.clone())
            .with_label(self.span, "this polygon")
            .with_help("the SPD's rule 11 asks for this change to be reported with the image")
    }
}

/// A scene read from NFF, with the warnings of its mapping.
#[derive(Clone, Debug)]
pub struct Nff {
    /// The scene.
    pub scene: Scene,
    /// Changes the mapping made (polygons become planes).
    pub warnings: Vec<NffWarning>,
}

/// One whitespace-separated word and where it starts.
#[derive(Clone, Copy)]
struct Word<'a> {
    text: &'a str,
    line: usize,
    column: usize,
    /// Byte offset in the file.
    start: usize,
}

impl Word<'_> {
    fn span(&self) -> Span {
        Span::new(self.start, self.start + self.text.len())
    }
}

struct Words<'a> {
    words: std::vec::IntoIter<Word<'a>>,
    /// Where the text ends (line, column, byte), for "expected … at the end".
    end: (usize, usize, usize),
}

impl<'a> Words<'a> {
    fn new(text: &'a str) -> Self {
        let mut words = Vec::new();
        let mut end = (1, 1, 0);
        let mut line_start = 0;
        for (i, line) in text.split_inclusive('\n').enumerate() {
            let content = line.trim_end_matches(['\n', '\r']);
            let code = content.split('#').next().unwrap_or("");
            let mut column = 1;
            let mut at = 0;
            let mut rest = code;
            while let Some(skip) = rest.find(|c: char| !c.is_whitespace()) {
                column += rest[..skip].chars().count();
                at += skip;
                rest = &rest[skip..];
                let len = rest.find(char::is_whitespace).unwrap_or(rest.len());
                words.push(Word {
                    text: &rest[..len],
                    line: i + 1,
                    column,
                    start: line_start + at,
                });
                column += rest[..len].chars().count();
                at += len;
                rest = &rest[len..];
            }
            end = (
                i + 1,
                content.chars().count() + 1,
                line_start + content.len(),
            );
            line_start += line.len();
        }
        Words {
            words: words.into_iter(),
            end,
        }
    }

    fn next(&mut self) -> Option<Word<'a>> {
        self.words.next()
    }

    fn error_at_end(&self, message: String) -> NffError {
        NffError {
            line: self.end.0,
            column: self.end.1,
            span: Span::at(self.end.2),
            unsupported: false,
            message,
        }
    }

    /// The next word as a finite number of at most [`MAX_COORDINATE`] in size, for `what`.
    fn number(&mut self, what: &str) -> Result<f64, NffError> {
        let Some(w) = self.next() else {
            return Err(self.error_at_end(format!("expected {what}, found the end of the file")));
        };
        match w.text.parse::<f64>() {
            Ok(x) if x.is_finite() && x.abs() <= MAX_COORDINATE => Ok(x),
            Ok(_) => Err(at(
                w,
                format!("{what} `{}` is beyond ±{MAX_COORDINATE:e}", w.text),
            )),
            Err(_) => Err(at(w, format!("expected {what}, found `{}`", w.text))),
        }
    }

    fn vector(&mut self, what: &str) -> Result<DVec3, NffError> {
        Ok(DVec3::new(
            self.number(what)?,
            self.number(what)?,
            self.number(what)?,
        ))
    }

    /// The next word, which must be `keyword` (the view's fixed lines).
    fn keyword(&mut self, keyword: &str) -> Result<(), NffError> {
        match self.next() {
            Some(w) if w.text == keyword => Ok(()),
            Some(w) => Err(at(
                w,
                format!("expected `{keyword}` in the view (`v`), found `{}`", w.text),
            )),
            None => Err(self.error_at_end(format!(
                "expected `{keyword}` in the view (`v`), found the end of the file"
            ))),
        }
    }
}

fn at(w: Word<'_>, message: String) -> NffError {
    NffError {
        line: w.line,
        column: w.column,
        span: w.span(),
        unsupported: false,
        message,
    }
}

fn unsupported(w: Word<'_>, message: &str) -> NffError {
    NffError {
        unsupported: true,
        ..at(w, message.to_owned())
    }
}

/// The largest image side the view may ask for (the renderer's own limit).
const MAX_SIDE: f64 = crate::limits::MAX_DIMENSION as f64;

/// Reads NFF text. Memory is bounded by the text: every sphere, plane, light or material takes
/// at least one word.
pub fn read(text: &str) -> Result<Nff, NffError> {
    let mut words = Words::new(text);
    let mut settings = RenderSettings {
        ambient: DVec3::ZERO,
        ..DEFAULT_SETTINGS
    };
    let mut camera = Camera::default();
    let mut materials: Vec<Material> = Vec::new();
    let mut current: Option<u32> = None;
    let mut spheres = Vec::new();
    let mut planes = Vec::new();
    let mut lights: Vec<(DVec3, DVec3)> = Vec::new();
    let mut warnings = Vec::new();
    // Objects before any `f` get NFF's implied white diffuse surface.
    let material = |materials: &mut Vec<Material>, current: &mut Option<u32>| {
        *current.get_or_insert_with(|| {
            materials.push(nff_material([1.0; 3], 1.0, 0.0, 0.0, 0.0, 1.0));
            (materials.len() - 1) as u32
        })
    };
    while let Some(w) = words.next() {
        match w.text {
            "v" => {
                words.keyword("from")?;
                let eye = words.vector("a `from` coordinate")?;
                words.keyword("at")?;
                let look_at = words.vector("an `at` coordinate")?;
                words.keyword("up")?;
                let up = words.vector("an `up` coordinate")?;
                words.keyword("angle")?;
                let angle = words.number("the view angle in degrees")?;
                words.keyword("hither")?;
                words.number("the hither distance")?;
                words.keyword("resolution")?;
                let width = words.number("the horizontal resolution")?;
                let height = words.number("the vertical resolution")?;
                if angle <= 0.0 || angle >= 180.0 {
                    return Err(at(
                        w,
                        format!("the view angle {angle} is not between 0 and 180 degrees"),
                    ));
                }
                for side in [width, height] {
                    if side.fract() != 0.0 || !(1.0..=MAX_SIDE).contains(&side) {
                        return Err(at(
                            w,
                            format!(
                                "the resolution {side} is not a whole number from 1 to {MAX_SIDE}"
                            ),
                        ));
                    }
                }
                if (look_at - eye).length() == 0.0 || (look_at - eye).cross(up).length() == 0.0 {
                    return Err(at(
                        w,
                        "the view's `up` is parallel to its line of sight (or `at` is `from`)"
                            .into(),
                    ));
                }
                settings.width = width as u32;
                settings.height = height as u32;
                let half = (angle.to_radians() / 2.0).tan();
                let edge = if height > 1.0 {
                    half * height / (height - 1.0)
                } else {
                    half
                };
                camera = Camera {
                    eye,
                    look_at,
                    up,
                    fov: 2.0 * edge.atan().to_degrees(),
                };
            }
            "b" => {
                settings.background = words.vector("a background colour channel")?;
            }
            "l" => {
                let position = words.vector("a light coordinate")?;
                // An optional colour: three more numbers on the same line.
                let line = w.line;
                let mut colour = DVec3::ONE;
                let rest: Vec<Word<'_>> = words.words.as_slice().iter().take(3).copied().collect();
                if rest.len() == 3 && rest.iter().all(|r| r.line == line) {
                    colour = words.vector("a light colour channel")?;
                }
                lights.push((position, colour));
            }
            "f" => {
                let colour = words.vector("a surface colour channel")?;
                let kd = words.number("the diffuse coefficient Kd")?;
                let ks = words.number("the specular coefficient Ks")?;
                let shine = words.number("the Phong exponent Shine")?;
                let t = words.number("the transmittance T")?;
                let ior = words.number("the index of refraction")?;
                if !(0.0..=1.0).contains(&ks) || !(0.0..=1.0).contains(&t) {
                    return Err(at(w, format!("Ks {ks} and T {t} must be from 0 to 1")));
                }
                if ior <= 0.0 || shine < 0.0 {
                    return Err(at(
                        w,
                        format!(
                            "the index of refraction {ior} must be positive and Shine {shine} not negative"
                        ),
                    ));
                }
                let m = nff_material(colour.to_array(), kd, ks, shine, t, ior);
                current = Some(match materials.iter().position(|x| *x == m) {
                    Some(i) => i as u32,
                    None => {
                        materials.push(m);
                        (materials.len() - 1) as u32
                    }
                });
            }
            "s" => {
                let center = words.vector("a sphere centre coordinate")?;
                let radius = words.number("the sphere radius")?;
                if radius <= 0.0 {
                    return Err(at(w, format!("the sphere radius {radius} is not positive")));
                }
                spheres.push(Sphere {
                    center,
                    radius,
                    material: material(&mut materials, &mut current),
                });
            }
            "p" => {
                let n = words.number("the polygon's vertex count")?;
                if n.fract() != 0.0 || n < 3.0 {
                    return Err(at(
                        w,
                        format!("a polygon needs 3 or more vertices, found {n}"),
                    ));
                }
                // Newell's method: the normal of a planar polygon from its vertices in order.
                let (mut normal, mut sum) = (DVec3::ZERO, DVec3::ZERO);
                let first = words.vector("a vertex coordinate")?;
                let mut prev = first;
                sum += first;
                for _ in 1..n as u64 {
                    let v = words.vector("a vertex coordinate")?;
                    normal += newell(prev, v);
                    sum += v;
                    prev = v;
                }
                normal += newell(prev, first);
                let Some(unit) = normal.try_normalize() else {
                    return Err(at(w, "the polygon has no area, so no plane".into()));
                };
                let centroid = sum / n;
                planes.push(Plane {
                    normal: unit,
                    offset: unit.dot(centroid),
                    material: material(&mut materials, &mut current),
                });
                warnings.push(NffWarning {
                    line: w.line,
                    span: w.span(),
                    message: format!(
                        "the polygon of {n} vertices became the infinite plane through it: rayq \
                         models no polygons"
                    ),
                });
            }
            "c" => {
                return Err(unsupported(
                    w,
                    "cones and cylinders (`c`) are not modelled in rayq",
                ));
            }
            "pp" => {
                return Err(unsupported(
                    w,
                    "polygonal patches (`pp`) are not modelled in rayq",
                ));
            }
            other => {
                return Err(at(
                    w,
                    format!(
                        "`{other}` is not an NFF primitive: expected v, b, l, f, s, p, c or pp"
                    ),
                ));
            }
        }
    }
    let intensity = 1.0 / (lights.len().max(1) as f64).sqrt();
    let lights = lights
        .into_iter()
        .map(|(position, colour)| Light {
            kind: LightKind::Point {
                position,
                attenuation: DVec3::X,
            },
            ambient: DVec3::ZERO,
            diffuse: colour * intensity,
            specular: colour * intensity,
        })
        .collect();
    Ok(Nff {
        scene: Scene {
            settings,
            camera,
            materials,
            spheres,
            planes,
            lights,
        },
        warnings,
    })
}

/// One term of Newell's sum for the edge `a → b`.
fn newell(a: DVec3, b: DVec3) -> DVec3 {
    DVec3::new(
        (a.y - b.y) * (a.z + b.z),
        (a.z - b.z) * (a.x + b.x),
        (a.x - b.x) * (a.y + b.y),
    )
}

/// The material of an `f` line (the mapping in the module's comment).
fn nff_material(colour: [f64; 3], kd: f64, ks: f64, shine: f64, t: f64, ior: f64) -> Material {
    Material {
        ambient: DVec3::ZERO,
        diffuse: DVec3::from_array(colour) * kd,
        specular: DVec3::splat(ks),
        emission: DVec3::ZERO,
        shininess: 4.0 * shine,
        reflectivity: ks,
        transparency: t,
        ior,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "# two spheres over a square\n\
        v\nfrom 0 -10 2\nat 0 0 0\nup 0 0 1\nangle 40\nhither 1\nresolution 64 48\n\
        b 0.1 0.2 0.3\n\
        l 5 -5 5\nl -5 -5 5 0.5 0.5 1\n\
        f 1 0.5 0 0.8 0.2 10 0 1\n\
        p 4\n4 4 -1\n-4 4 -1\n-4 -4 -1\n4 -4 -1\n\
        f 1 1 1 0.5 0.5 3 0.25 1.5\n\
        s 0 0 0 1\ns 2 0 0 0.5 # a comment\n";

    #[test]
    fn reads_every_primitive_by_the_mapping() {
        let nff = read(SMALL).unwrap();
        let s = &nff.scene;
        assert_eq!((s.settings.width, s.settings.height), (64, 48));
        assert_eq!(s.settings.background, DVec3::new(0.1, 0.2, 0.3));
        assert_eq!(s.settings.ambient, DVec3::ZERO);
        // 40° between the centres of rows 0 and 47: tan(20°)·48/47 to the image's edges.
        let fov = 2.0 * (20f64.to_radians().tan() * 48.0 / 47.0).atan().to_degrees();
        assert!((s.camera.fov - fov).abs() < 1e-12 && s.camera.fov > 40.0);
        assert_eq!(s.camera.up, DVec3::Z);
        // Two lights: each 1/√2, the second coloured.
        let k = 1.0 / 2f64.sqrt();
        assert_eq!(s.lights[0].diffuse, DVec3::splat(k));
        assert_eq!(s.lights[1].specular, DVec3::new(0.5, 0.5, 1.0) * k);
        // The square at z = −1, wound counter-clockwise seen from above: normal +z.
        assert_eq!(s.planes.len(), 1);
        assert_eq!(s.planes[0].normal, DVec3::Z);
        assert_eq!(s.planes[0].offset, -1.0);
        assert_eq!(nff.warnings.len(), 1);
        assert_eq!(nff.warnings[0].line, 13);
        let floor = &s.materials[s.planes[0].material as usize];
        assert_eq!(floor.diffuse, DVec3::new(0.8, 0.4, 0.0));
        assert_eq!((floor.reflectivity, floor.shininess), (0.2, 40.0));
        assert_eq!(s.spheres.len(), 2);
        let glass = &s.materials[s.spheres[1].material as usize];
        assert_eq!(glass.specular, DVec3::splat(0.5));
        assert_eq!((glass.transparency, glass.ior), (0.25, 1.5));
        assert_eq!(s.spheres[1].radius, 0.5);
    }

    #[test]
    fn errors_say_where_and_what() {
        let err = |text: &str| read(text).unwrap_err().to_string();
        assert_eq!(
            err("s 0 0 0 1\nc 0 0 0 1\n0 0 1 1\n"),
            "2:1: cones and cylinders (`c`) are not modelled in rayq"
        );
        assert_eq!(
            err("  pp 3\n"),
            "1:3: polygonal patches (`pp`) are not modelled in rayq"
        );
        assert_eq!(
            err("s 0 0 x 1"),
            "1:7: expected a sphere centre coordinate, found `x`"
        );
        assert_eq!(
            err("s 0 0 0"),
            "1:8: expected the sphere radius, found the end of the file"
        );
        assert_eq!(
            err("s 0 0 0 -1"),
            "1:1: the sphere radius -1 is not positive"
        );
        assert_eq!(
            err("q 1"),
            "1:1: `q` is not an NFF primitive: expected v, b, l, f, s, p, c or pp"
        );
        assert_eq!(
            err("p 3\n0 0 0\n1 1 1\n2 2 2\n"),
            "1:1: the polygon has no area, so no plane"
        );
        assert_eq!(
            err("s 1e300 0 0 1"),
            "1:3: a sphere centre coordinate `1e300` is beyond ±1e18"
        );
        assert!(err("v\nfrom 0 0 0\nat 1 0 0\nup 1 0 0\n").starts_with("4:"));
    }
}
