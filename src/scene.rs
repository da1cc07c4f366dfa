//! The render-ready scene: what lowering produces and the renderers consume, and every default.
//!
//! Everything here is evaluated, resolved and valid by construction: numbers are f64, materials
//! are referred to by index, there are no names and no source spans. The renderer decides its own
//! precision (the queue renderer translates to camera-relative f32; the reference stays in f64).
//!
//! The defaults are the constants below, the one place that says what an unset property means:
//! the checker's block declarations, the documentation test and the viewer read them from here.

use glam::DVec3;

/// A linear RGB triple. Components are non-negative; values above 1 are allowed (HDR).
pub type Rgb = DVec3;

/// A complete scene ready to render.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// How to render: resolution, sampling, depth, cutoff, toggles.
    pub settings: RenderSettings,
    /// The pinhole camera.
    pub camera: Camera,
    /// All materials; objects refer to them by index. Never empty when objects exist.
    pub materials: Vec<Material>,
    /// All spheres.
    pub spheres: Vec<Sphere>,
    /// All planes.
    pub planes: Vec<Plane>,
    /// All lights.
    pub lights: Vec<Light>,
}

impl Scene {
    /// A fingerprint of everything that decides the pixels: an XXH3-128 hash. Settings, camera,
    /// materials and lights go in their debug form, which prints every field and every number
    /// exactly (Rust prints floats in their shortest round-trip form); spheres and planes, which
    /// may be millions, by their bits. Every struct is destructured in full, so a field added
    /// later fails to compile here until it is hashed. Parts of a frame merge only if their
    /// fingerprints agree.
    pub fn fingerprint(&self) -> u128 {
        struct Hashing(xxhash_rust::xxh3::Xxh3);
        impl std::fmt::Write for Hashing {
            fn write_str(&mut self, s: &str) -> std::fmt::Result {
                self.0.update(s.as_bytes());
                Ok(())
            }
        }
        let Scene {
            settings,
            camera,
            materials,
            spheres,
            planes,
            lights,
        } = self;
        let mut hashing = Hashing(xxhash_rust::xxh3::Xxh3::new());
        // Writing into the hasher cannot fail.
        let _ = std::fmt::Write::write_fmt(
            &mut hashing,
            format_args!("{settings:?}{camera:?}{materials:?}{lights:?}"),
        );
        let h = &mut hashing.0;
        hash_spheres(h, spheres);
        // The count between the lists, so that no sphere can pass for a plane.
        h.update(&(spheres.len() as u64).to_le_bytes());
        for Plane {
            normal,
            offset,
            material,
        } in planes
        {
            hash_object(h, [normal.x, normal.y, normal.z, *offset], *material);
        }
        h.digest128()
    }

    /// A fingerprint of the spheres alone (centres, radii, materials), which decide the BVH:
    /// scenes that differ only in camera, lights or settings share it.
    pub fn spheres_fingerprint(&self) -> u128 {
        let mut h = xxhash_rust::xxh3::Xxh3::new();
        hash_spheres(&mut h, &self.spheres);
        h.digest128()
    }
}

/// Each object's numbers in one update: 36 bytes, f64 bits then the material index.
fn hash_object(h: &mut xxhash_rust::xxh3::Xxh3, numbers: [f64; 4], material: u32) {
    let mut bytes = [0u8; 36];
    for (chunk, x) in bytes.chunks_exact_mut(8).zip(numbers) {
        chunk.copy_from_slice(&x.to_bits().to_le_bytes());
    }
    bytes[32..].copy_from_slice(&material.to_le_bytes());
    h.update(&bytes);
}

fn hash_spheres(h: &mut xxhash_rust::xxh3::Xxh3, spheres: &[Sphere]) {
    for Sphere {
        center,
        radius,
        material,
    } in spheres
    {
        hash_object(h, [center.x, center.y, center.z, *radius], *material);
    }
}

/// Render settings: the scene's `render { }` block with defaults filled in; CLI flags override it.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels, at least 1.
    pub width: u32,
    /// Image height in pixels, at least 1.
    pub height: u32,
    /// Anti-aliasing samples per pixel, at least 1: the most any pixel gets when
    /// [`RenderSettings::adaptive`] is on, every pixel's count when it is off.
    pub samples: u32,
    /// Adaptive supersampling threshold in [0, 1]: a pixel gets more samples only where its
    /// samples, or its neighbours' centres, differ by more than this (`render/adaptive.rs`);
    /// 0 samples every pixel `samples` times.
    pub adaptive: f64,
    /// Bounces after the eye ray (eye rays have depth 0).
    pub max_depth: u32,
    /// Rays whose largest weight component falls below this are not traced (0 turns it off).
    pub cutoff: f64,
    /// Secondary-ray origin offset.
    pub epsilon: Epsilon,
    /// Colour of rays that hit nothing.
    pub background: Rgb,
    /// Global ambient light, as OpenGL's `GL_LIGHT_MODEL_AMBIENT`.
    pub ambient: Rgb,
    /// Local lighting (light rays); off means each hit adds its diffuse colour.
    pub lighting: bool,
    /// Whether light rays can be blocked.
    pub shadows: bool,
    /// Whether reflection rays are traced.
    pub reflections: bool,
    /// Whether refraction rays are traced.
    pub refractions: bool,
}

/// The documented defaults of the `render { }` block (docs/language.md).
pub const DEFAULT_SETTINGS: RenderSettings = RenderSettings {
    width: 800,
    height: 600,
    samples: 1,
    adaptive: 0.0,
    max_depth: 5,
    cutoff: 1.0 / 255.0,
    epsilon: Epsilon::Auto,
    background: DVec3::ZERO,
    ambient: DVec3::splat(0.2),
    lighting: true,
    shadows: true,
    reflections: true,
    refractions: true,
};

impl Default for RenderSettings {
    fn default() -> Self {
        DEFAULT_SETTINGS
    }
}

/// The fixed epsilon offered where `auto` is switched off (the viewer's panel): small against
/// scenes of unit scale, large against f32 rounding there.
pub const FIXED_EPSILON: f64 = 1e-4;

/// How far secondary rays start from the surface they leave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Epsilon {
    /// A bound derived from the floating-point error of each hit point (scale invariant).
    Auto,
    /// A fixed distance along the surface normal, in scene units (finite, non-negative).
    Fixed(f64),
}

/// A right-handed pinhole camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: DVec3,
    /// The point the camera looks at; never equal to `eye`.
    pub look_at: DVec3,
    /// Up hint; never parallel to the view direction.
    pub up: DVec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov: f64,
}

/// The camera used when a scene has none (documented in docs/language.md), and the default of
/// `up` and `fov`.
pub const DEFAULT_CAMERA: Camera = Camera {
    eye: DVec3::new(0.0, 0.0, -10.0),
    look_at: DVec3::ZERO,
    up: DVec3::Y,
    fov: 45.0,
};

impl Default for Camera {
    fn default() -> Self {
        DEFAULT_CAMERA
    }
}

/// An OpenGL-style Phong material plus reflection and refraction.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Reflects ambient light (`GL_AMBIENT`).
    pub ambient: Rgb,
    /// Reflects diffuse light (`GL_DIFFUSE`).
    pub diffuse: Rgb,
    /// Reflects specular light (`GL_SPECULAR`).
    pub specular: Rgb,
    /// Emitted colour (`GL_EMISSION`).
    pub emission: Rgb,
    /// Specular exponent (`GL_SHININESS`), non-negative; not capped at 128 as OpenGL does.
    pub shininess: f64,
    /// Weight of the mirror ray, in [0, 1].
    pub reflectivity: f64,
    /// Weight of the transmitted ray and factor on light rays passing through, in [0, 1].
    pub transparency: f64,
    /// Index of refraction, positive.
    pub ior: f64,
}

/// OpenGL's default material (ambient 0.2, diffuse 0.8, no specular, no emission), opaque, not
/// reflective, ior 1: what an object without `material` gets, and every property's default.
pub const DEFAULT_MATERIAL: Material = Material {
    ambient: DVec3::splat(0.2),
    diffuse: DVec3::splat(0.8),
    specular: DVec3::ZERO,
    emission: DVec3::ZERO,
    shininess: 0.0,
    reflectivity: 0.0,
    transparency: 0.0,
    ior: 1.0,
};

impl Default for Material {
    fn default() -> Self {
        DEFAULT_MATERIAL
    }
}

/// A sphere.
#[derive(Clone, Debug, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: DVec3,
    /// Radius, positive and finite.
    pub radius: f64,
    /// Index into [`Scene::materials`].
    pub material: u32,
}

/// An infinite plane: the points `p` with `normal · p = offset`.
///
/// The normal points to the outside; transparent planes bound a half-space medium on the side
/// opposite the normal.
#[derive(Clone, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal.
    pub normal: DVec3,
    /// Signed distance of the plane from the origin along `normal`.
    pub offset: f64,
    /// Index into [`Scene::materials`].
    pub material: u32,
}

/// A light source with OpenGL's ambient, diffuse and specular intensities.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Where the light is and how it spreads.
    pub kind: LightKind,
    /// Ambient intensity (`GL_AMBIENT` of the light), unshadowed.
    pub ambient: Rgb,
    /// Diffuse intensity.
    pub diffuse: Rgb,
    /// Specular intensity.
    pub specular: Rgb,
}

impl Light {
    /// Default position of point and spot lights.
    pub const POSITION: DVec3 = DVec3::ZERO;
    /// Default ambient intensity (OpenGL's, for every light).
    pub const AMBIENT: DVec3 = DVec3::ZERO;
    /// Default diffuse intensity: white, as OpenGL gives `GL_LIGHT0` (here every light).
    pub const DIFFUSE: DVec3 = DVec3::ONE;
    /// Default specular intensity: white, as for `GL_LIGHT0`.
    pub const SPECULAR: DVec3 = DVec3::ONE;
    /// Default attenuation `(kc, kl, kq)`: no fall-off.
    pub const ATTENUATION: DVec3 = DVec3::X;
    /// Default direction of spot and directional lights: OpenGL's spot direction (0, 0, -1).
    pub const DIRECTION: DVec3 = DVec3::NEG_Z;
    /// Default spot cutoff: 180, no cone (OpenGL's rule).
    pub const CUTOFF: f64 = 180.0;
    /// Default spot exponent.
    pub const EXPONENT: f64 = 0.0;
}

/// The three kinds of light.
#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    /// A point light radiating in all directions.
    Point {
        /// Position.
        position: DVec3,
        /// Constant, linear and quadratic attenuation `(kc, kl, kq)`; not all zero, none negative.
        attenuation: DVec3,
    },
    /// A spot light: a point light limited to a cone.
    Spot {
        /// Position.
        position: DVec3,
        /// Unit axis of the cone.
        direction: DVec3,
        /// Half-angle of the cone in degrees, in [0, 90], or exactly 180 (no cone).
        cutoff: f64,
        /// Spot exponent, non-negative.
        exponent: f64,
        /// Constant, linear and quadratic attenuation `(kc, kl, kq)`.
        attenuation: DVec3,
    },
    /// A light infinitely far away, shining along `direction`.
    Directional {
        /// Unit direction the light travels in.
        direction: DVec3,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Any change that can change a pixel changes the fingerprint: one ulp of a radius, a
    /// material index, a material's colour, a setting, a light, the camera; the same scene
    /// built again does not.
    #[test]
    fn the_fingerprint_follows_every_value() {
        let scene = || Scene {
            settings: RenderSettings::default(),
            camera: Camera::default(),
            materials: vec![Material::default()],
            spheres: vec![Sphere {
                center: DVec3::new(0.0, 1.0, 2.0),
                radius: 1.0,
                material: 0,
            }],
            planes: vec![Plane {
                normal: DVec3::Y,
                offset: 0.0,
                material: 0,
            }],
            lights: Vec::new(),
        };
        let base = scene().fingerprint();
        assert_eq!(scene().fingerprint(), base);
        let changes: [fn(&mut Scene); 7] = [
            |s| s.spheres[0].radius = f64::from_bits(1.0f64.to_bits() + 1),
            |s| s.planes[0].material = 1,
            |s| s.materials[0].diffuse.x += 0.25,
            |s| s.settings.samples = 2,
            |s| s.settings.shadows = false,
            |s| s.camera.fov = 50.0,
            |s| {
                s.lights.push(Light {
                    kind: LightKind::Directional {
                        direction: Light::DIRECTION,
                    },
                    ambient: Light::AMBIENT,
                    diffuse: Light::DIFFUSE,
                    specular: Light::SPECULAR,
                })
            },
        ];
        for (i, change) in changes.iter().enumerate() {
            let mut s = scene();
            change(&mut s);
            assert_ne!(s.fingerprint(), base, "change {i}");
        }
        // A sphere's numbers moved into the plane list are another scene.
        let mut moved = scene();
        moved.spheres.clear();
        moved.planes.insert(
            0,
            Plane {
                normal: DVec3::new(0.0, 1.0, 2.0),
                offset: 1.0,
                material: 0,
            },
        );
        assert_ne!(moved.fingerprint(), base);
    }
}
