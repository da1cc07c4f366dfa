//! The reference renderer: the test oracle. Recursive Whitted tracing in f64, no queues, no
//! tiles, no BVH, and its own naive intersection code; the same equation and semantics as the
//! queue renderer (cutoff, depth, media stack, toggles, sample positions). Obviously correct
//! rather than fast.
//!
//! It avoids self-intersection without any offset, by geometry: a secondary ray starts exactly
//! at the hit point and knows the object it leaves. A ray leaving a plane never meets it again; a
//! ray leaving a sphere outwards never meets it again, and one going inwards meets it only at
//! the far root. (A small relative offset would not do: near-grazing hits, where the textbook
//! root loses precision, would re-hit their own sphere.)

use glam::DVec3;

use super::camera::PinholeCamera;
use super::media::MAX_MEDIA;
use crate::scene::{LightKind, Material, Scene};

/// A linear f64 RGB image.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major from the top-left.
    pub rgb: Vec<DVec3>,
}

impl ReferenceImage {
    /// The pixel at `(x, y)`.
    pub fn pixel(&self, x: u32, y: u32) -> DVec3 {
        self.rgb[y as usize * self.width as usize + x as usize]
    }
}

/// Light rays stop at this fraction of the distance to a positional light, as in the queue
/// renderer (`spawn::SHADOW_T_FACTOR`).
const SHADOW_T_FACTOR: f64 = 1.0 - 1.0 / 65536.0;

/// Renders `scene` with the reference renderer: the average of each pixel's samples.
pub fn render(scene: &Scene) -> ReferenceImage {
    let s = &scene.settings;
    let camera = PinholeCamera::new(&scene.camera, s.width, s.height);
    let tracer = Tracer { scene };
    let eye_media = tracer.media_at(scene.camera.eye);
    let samples = s.samples.max(1);
    let mut rgb = Vec::with_capacity(s.width as usize * s.height as usize);
    for y in 0..s.height {
        for x in 0..s.width {
            let mut sum = DVec3::ZERO;
            for k in 0..samples {
                let d = camera.direction(x, y, k);
                sum += tracer.trace(
                    scene.camera.eye,
                    d,
                    None,
                    DVec3::ONE,
                    Level::EYE,
                    &eye_media,
                );
            }
            rgb.push(sum / f64::from(samples));
        }
    }
    ReferenceImage {
        width: s.width,
        height: s.height,
        rgb,
    }
}

struct Tracer<'a> {
    scene: &'a Scene,
}

/// A hit: object id (spheres, then planes), point, outward normal.
struct Hit {
    object: usize,
    p: DVec3,
    n: DVec3,
}

impl Tracer<'_> {
    fn material(&self, object: usize) -> Material {
        let ns = self.scene.spheres.len();
        let m = if object < ns {
            self.scene.spheres[object].material
        } else {
            self.scene.planes[object - ns].material
        };
        self.scene
            .materials
            .get(m as usize)
            .cloned()
            .unwrap_or_default()
    }

    /// Textbook roots `−b ± √(b² − c)` of a unit-direction ray against a sphere.
    fn sphere_roots(o: DVec3, d: DVec3, center: DVec3, r: f64) -> Option<(f64, f64)> {
        let f = o - center;
        let b = f.dot(d);
        let c = f.dot(f) - r * r;
        let disc = b * b - c;
        if !(disc >= 0.0) {
            return None;
        }
        let s = disc.sqrt();
        Some((-b - s, -b + s))
    }

    /// `t = (offset − n·o)/(n·d)`, or `None` for a parallel ray.
    fn plane_t(o: DVec3, d: DVec3, n: DVec3, offset: f64) -> Option<f64> {
        let denom = n.dot(d);
        if denom == 0.0 {
            return None;
        }
        Some((offset - n.dot(o)) / denom)
    }

    /// Every surface crossing of the ray in `(0, t_max)`: `(t, object)`, several per sphere.
    /// `from` is the object the ray starts on (see the module comment).
    fn crossings(&self, o: DVec3, d: DVec3, t_max: f64, from: Option<usize>) -> Vec<(f64, usize)> {
        let mut out = Vec::new();
        let inside = |t: f64| t > 0.0 && t < t_max;
        for (i, s) in self.scene.spheres.iter().enumerate() {
            if let Some((t0, t1)) = Self::sphere_roots(o, d, s.center, s.radius) {
                if from == Some(i) {
                    // Inwards (towards the centre): only the exit; outwards: nothing.
                    if d.dot(o - s.center) < 0.0 && inside(t1) {
                        out.push((t1, i));
                    }
                    continue;
                }
                out.extend([t0, t1].into_iter().filter(|&t| inside(t)).map(|t| (t, i)));
            }
        }
        let ns = self.scene.spheres.len();
        for (j, p) in self.scene.planes.iter().enumerate() {
            if from == Some(ns + j) {
                continue;
            }
            if let Some(t) = Self::plane_t(o, d, p.normal, p.offset).filter(|&t| inside(t)) {
                out.push((t, ns + j));
            }
        }
        out
    }

    fn nearest(&self, o: DVec3, d: DVec3, from: Option<usize>) -> Option<Hit> {
        if !(o.is_finite() && d.is_finite()) {
            return None;
        }
        let (t, object) = self
            .crossings(o, d, f64::INFINITY, from)
            .into_iter()
            .min_by(|a, b| a.0.total_cmp(&b.0))?;
        let p = o + t * d;
        let ns = self.scene.spheres.len();
        let n = if object < ns {
            let s = &self.scene.spheres[object];
            (p - s.center) / s.radius
        } else {
            self.scene.planes[object - ns].normal
        };
        Some(Hit { object, p, n })
    }

    /// The transparent objects containing `point`, outermost first (planes, then spheres by
    /// decreasing radius), the innermost [`MAX_MEDIA`] kept.
    fn media_at(&self, point: DVec3) -> Vec<usize> {
        let ns = self.scene.spheres.len();
        let mut stack: Vec<usize> = Vec::new();
        for (j, p) in self.scene.planes.iter().enumerate() {
            if self.material(ns + j).transparency > 0.0 && p.normal.dot(point) < p.offset {
                stack.push(ns + j);
            }
        }
        let mut spheres: Vec<usize> = (0..ns)
            .filter(|&i| {
                let s = &self.scene.spheres[i];
                self.material(i).transparency > 0.0
                    && (point - s.center).length_squared() < s.radius * s.radius
            })
            .collect();
        spheres.sort_by(|&a, &b| {
            let (ra, rb) = (self.scene.spheres[a].radius, self.scene.spheres[b].radius);
            rb.total_cmp(&ra).then(a.cmp(&b))
        });
        stack.extend(spheres);
        let excess = stack.len().saturating_sub(MAX_MEDIA);
        stack.drain(..excess);
        stack
    }

    fn ior(&self, media: &[usize]) -> f64 {
        media.last().map_or(1.0, |&id| self.material(id).ior)
    }

    /// The colour a ray of weight `w` adds to its pixel, its descendants included.
    fn trace(
        &self,
        o: DVec3,
        d: DVec3,
        from: Option<usize>,
        w: DVec3,
        level: Level,
        media: &[usize],
    ) -> DVec3 {
        let Level { depth, budget } = level;
        let s = &self.scene.settings;
        let Some(hit) = self.nearest(o, d, from) else {
            return w * s.background;
        };
        let m = self.material(hit.object);
        let entering = d.dot(hit.n) < 0.0;
        let n_f = if entering { hit.n } else { -hit.n };
        let mut color = if s.lighting {
            w * self.local(&hit, d, n_f, &m, w)
        } else {
            w * m.diffuse
        };
        if depth >= s.max_depth {
            return color;
        }
        let passes = |w: DVec3| w.max_element() > 0.0 && w.max_element() >= s.cutoff;
        let wanted = [
            s.reflections && m.reflectivity > 0.0 && passes(w * m.reflectivity),
            s.refractions && m.transparency > 0.0 && passes(w * m.transparency),
        ];
        // The same per-sample ray budget as the renderer's (`budget.rs`).
        let [b_reflect, b_refract] = super::budget::split(budget, wanted);
        if wanted[0] && b_reflect > 0 {
            let r = d - 2.0 * d.dot(n_f) * n_f;
            color += self.trace(
                hit.p,
                r,
                Some(hit.object),
                w * m.reflectivity,
                Level {
                    depth: depth + 1,
                    budget: b_reflect,
                },
                media,
            );
        }
        if wanted[1] && b_refract > 0 {
            let mut inner = media.to_vec();
            let (n1, n2) = if entering {
                let n1 = self.ior(&inner);
                if inner.len() == MAX_MEDIA {
                    inner.remove(0);
                }
                inner.push(hit.object);
                (n1, m.ior)
            } else {
                let n1 = if inner.contains(&hit.object) {
                    self.ior(&inner)
                } else {
                    m.ior
                };
                if let Some(k) = inner.iter().rposition(|&x| x == hit.object) {
                    inner.remove(k);
                }
                (n1, self.ior(&inner))
            };
            // Snell's law in vector form (pbrt-v4 `Refract`): k < 0 is total internal reflection.
            let eta = n1 / n2;
            let cos_i = -d.dot(n_f);
            let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
            let (dir, next) = if k < 0.0 {
                (d - 2.0 * d.dot(n_f) * n_f, media.to_vec())
            } else {
                (
                    (eta * d + (eta * cos_i - k.sqrt()) * n_f).normalize(),
                    inner,
                )
            };
            let wt = w * m.transparency;
            color += self.trace(
                hit.p,
                dir,
                Some(hit.object),
                wt,
                Level {
                    depth: depth + 1,
                    budget: b_refract,
                },
                &next,
            );
        }
        color
    }

    /// Emission, ambient and every light's OpenGL term at a hit, before the ray's weight
    /// (the weight is only used for the light rays' cutoff).
    fn local(&self, hit: &Hit, d: DVec3, n_f: DVec3, m: &Material, w: DVec3) -> DVec3 {
        let s = &self.scene.settings;
        let mut c = m.emission + s.ambient * m.ambient;
        let v = -d;
        for light in &self.scene.lights {
            // OpenGL 2.1 §2.14.1: attenuation, spot factor; directional lights have neither.
            let (l, position, factor) = match light.kind {
                LightKind::Directional { direction } => (-direction.normalize(), None, 1.0),
                LightKind::Point {
                    position,
                    attenuation: a,
                } => {
                    let dist = (position - hit.p).length();
                    let att = 1.0 / (a.x + a.y * dist + a.z * dist * dist);
                    ((position - hit.p) / dist, Some(position), att)
                }
                LightKind::Spot {
                    position,
                    direction,
                    cutoff,
                    exponent,
                    attenuation: a,
                } => {
                    let dist = (position - hit.p).length();
                    let l = (position - hit.p) / dist;
                    let att = 1.0 / (a.x + a.y * dist + a.z * dist * dist);
                    let cos_a = (-l).dot(direction);
                    let spot = if cutoff == 180.0 {
                        1.0
                    } else if cos_a < cutoff.to_radians().cos() {
                        0.0
                    } else {
                        cos_a.max(0.0).powf(exponent)
                    };
                    (l, Some(position), att * spot)
                }
            };
            c += factor * light.ambient * m.ambient;
            let nl = n_f.dot(l);
            if !(nl > 0.0 && factor > 0.0) {
                continue;
            }
            let h = (l + v).normalize();
            let nh = n_f.dot(h).max(0.0);
            let lit =
                nl * light.diffuse * m.diffuse + nh.powf(m.shininess) * light.specular * m.specular;
            let t = if s.shadows {
                let t_max =
                    position.map_or(f64::INFINITY, |q| (q - hit.p).length() * SHADOW_T_FACTOR);
                self.transmission(hit.p, l, t_max, hit.object, w.max_element())
            } else {
                1.0
            };
            c += factor * t * lit;
        }
        c
    }

    /// Light ray transmission: each object crossed multiplies by its transparency once; opaque
    /// objects and transmission below the cutoff give 0.
    fn transmission(&self, o: DVec3, d: DVec3, t_max: f64, from: usize, w_max: f64) -> f64 {
        let mut objects: Vec<usize> = self
            .crossings(o, d, t_max, Some(from))
            .into_iter()
            .map(|c| c.1)
            .collect();
        objects.sort_unstable();
        objects.dedup();
        let mut t = 1.0;
        for id in objects {
            let tr = self.material(id).transparency;
            if !(tr > 0.0) {
                return 0.0;
            }
            t *= tr;
            if t * w_max < self.scene.settings.cutoff {
                return 0.0;
            }
        }
        t
    }
}

/// Where a ray stands in its sample's tree: its depth, and the object rays it and its
/// descendants may still trace (`budget.rs`).
#[derive(Clone, Copy, Debug)]
struct Level {
    depth: u32,
    budget: u32,
}

impl Level {
    const EYE: Level = Level {
        depth: 0,
        budget: super::budget::RAYS_PER_SAMPLE,
    };
}
