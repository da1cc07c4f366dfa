//! The queue renderer's scene: the [`Scene`] translated in f64 so the eye is the origin, then
//! stored in f32, with spheres in BVH order as structure-of-arrays.
//!
//! Camera-relative coordinates (pbrt-v4's "camera-world" rendering space) make a scene 1e7 units
//! from the origin render like the same scene at the origin: f32 rounds positions to ulp(|x|),
//! and after the translation |x| is the distance from the eye, not from the world origin.

use glam::{DVec3, Vec3, Vec4};
use rayon::prelude::*;

use super::bvh::{Aabb, Bvh, GROUP, HOLE};
use super::camera::PinholeCamera;
use super::film::{OutOfMemory, try_buffer};
use super::light::{Exponent, PreparedLight};
use super::media::MediaStack;
use super::spawn::Spawn;
use super::sphere::{self, GroupRay, SphereGroup};
use crate::scene::{LightKind, Material, Scene, Sphere};

/// A material in f32.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedMaterial {
    /// `GL_AMBIENT`.
    pub ambient: Vec3,
    /// `GL_DIFFUSE`.
    pub diffuse: Vec3,
    /// `GL_SPECULAR`.
    pub specular: Vec3,
    /// `GL_EMISSION`.
    pub emission: Vec3,
    /// `GL_SHININESS`.
    pub shininess: Exponent,
    /// Mirror weight.
    pub reflectivity: f32,
    /// Transmission weight.
    pub transparency: f32,
    /// Index of refraction.
    pub ior: f32,
}

impl From<&Material> for PreparedMaterial {
    fn from(m: &Material) -> Self {
        PreparedMaterial {
            ambient: m.ambient.as_vec3(),
            diffuse: m.diffuse.as_vec3(),
            specular: m.specular.as_vec3(),
            emission: m.emission.as_vec3(),
            shininess: Exponent::new(m.shininess as f32),
            reflectivity: m.reflectivity as f32,
            transparency: m.transparency as f32,
            ior: m.ior as f32,
        }
    }
}

/// Spheres as structure-of-arrays, in BVH leaf order: each leaf is a group of [`GROUP`] slots
/// starting at a multiple of `GROUP`, padded with empty slots (radius 0, the default material;
/// the traversal never tests them).
///
/// The groups are the only copy of the geometry: the exact test of a candidate reads its
/// centre and radius from the cache line that the four-lane filter just loaded, and a million
/// spheres take 16 MB less than with a second, per-slot array beside them.
#[derive(Clone, Debug, Default)]
pub struct Spheres {
    /// Material index (always valid).
    pub material: Vec<u32>,
    /// The spheres four to a SIMD group: `groups[k]` holds slots `GROUP·k..GROUP·(k + 1)`.
    pub groups: Vec<SphereGroup>,
}

impl Spheres {
    /// Slots, padding included: sphere object ids are `0..len()`.
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.material.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.material.is_empty()
    }

    /// Centre and radius of sphere `i`, in f32: one bounds check, lanes read as arrays (a
    /// vector indexed by a variable lane goes through a jump table).
    #[inline(always)]
    fn slot(&self, i: usize) -> (Vec3, f32) {
        let g = &self.groups[i / GROUP];
        let k = i % GROUP;
        let lane = |v: &Vec4| AsRef::<[f32; 4]>::as_ref(v)[k];
        (Vec3::new(lane(&g.cx), lane(&g.cy), lane(&g.cz)), lane(&g.r))
    }

    /// Centre of sphere `i`, in f64.
    #[inline(always)]
    pub fn center(&self, i: usize) -> DVec3 {
        self.slot(i).0.as_dvec3()
    }

    /// Centre and radius of sphere `i`, in f64.
    #[inline(always)]
    pub fn center_radius(&self, i: usize) -> (DVec3, f64) {
        let (c, r) = self.slot(i);
        (c.as_dvec3(), r.into())
    }

    /// The slots of the leaf `first..first + count` whose sphere the ray may meet, by the
    /// four-lane f32 filter ([`sphere::candidates`]), in order.
    #[inline(always)]
    pub fn candidates(&self, ray: &GroupRay, first: usize, count: usize) -> Lanes {
        Lanes {
            first,
            mask: sphere::candidates(ray, &self.groups[first / GROUP]) & ((1u32 << count) - 1),
        }
    }

    /// Radius of sphere `i`.
    #[inline(always)]
    pub fn radius(&self, i: usize) -> f32 {
        self.slot(i).1
    }
}

/// A plane `normal·p = offset`, camera-relative, in f32.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedPlane {
    /// Unit normal (to f32 precision).
    pub normal: Vec3,
    /// Offset after moving the eye to the origin.
    pub offset: f32,
    /// Material index (always valid).
    pub material: u32,
}

/// The render-ready scene of the queue renderer.
#[derive(Clone, Debug)]
pub struct PreparedScene {
    /// Spheres in BVH order.
    pub spheres: Spheres,
    /// The hierarchy over [`PreparedScene::spheres`].
    pub bvh: Bvh,
    /// Planes.
    pub planes: Vec<PreparedPlane>,
    /// Materials; the last is a default for out-of-range indices.
    pub materials: Vec<PreparedMaterial>,
    /// Lights.
    pub lights: Vec<PreparedLight>,
    /// Colour of escaping rays.
    pub background: Vec3,
    /// Global ambient light.
    pub ambient: Vec3,
    /// Transparent objects containing the eye, outermost first.
    pub eye_media: MediaStack,
    /// The camera (directions only; the eye is the origin).
    pub camera: PinholeCamera,
    /// Weight cutoff.
    pub cutoff: f32,
    /// Bounces after the eye ray.
    pub max_depth: u32,
    /// Secondary-ray origin rule.
    pub spawn: Spawn,
    /// Lighting toggle.
    pub lighting: bool,
    /// Shadows toggle.
    pub shadows: bool,
    /// Reflections toggle.
    pub reflections: bool,
    /// Refractions toggle.
    pub refractions: bool,
    /// The frame's width and height in pixels.
    pub frame: (u32, u32),
    /// Samples per pixel (at least 1); with adaptive sampling, the most a pixel gets.
    pub samples: u32,
    /// Adaptive sampling threshold (`adaptive.rs`); 0 samples every pixel alike.
    pub adaptive: f32,
    /// The spheres' fingerprint, where [`PreparedScene::try_reusing`] made it, so that the next
    /// call can tell whether the tree fits.
    tree_key: Option<u128>,
}

impl PreparedScene {
    /// Translates `scene` so the eye is the origin (in f64), converts to f32 and builds the BVH.
    ///
    /// # Panics
    /// When memory for it cannot be had; [`PreparedScene::try_new`] says so instead.
    pub fn new(scene: &Scene) -> Self {
        PreparedScene::try_new(scene).expect("memory for the prepared scene")
    }

    /// [`PreparedScene::new`], or [`OutOfMemory`]: every buffer whose size is the sphere count
    /// is reserved fallibly (planes and lights are bounded by their limits).
    pub fn try_new(scene: &Scene) -> Result<Self, OutOfMemory> {
        PreparedScene::try_with_tree(scene, PreparedScene::build_tree(scene)?)
    }

    /// [`PreparedScene::try_new`], reusing `previous`'s tree when its spheres were the same
    /// (as after a camera move in the viewer): a refit, linear in the spheres, instead of a
    /// build. The result is the same, bit for bit, as [`PreparedScene::try_new`]'s.
    pub fn try_reusing(
        scene: &Scene,
        previous: Option<&PreparedScene>,
    ) -> Result<Self, OutOfMemory> {
        let key = scene.spheres_fingerprint();
        let tree = match previous {
            Some(p) if p.tree_key == Some(key) => p.bvh.try_clone()?,
            _ => PreparedScene::build_tree(scene)?,
        };
        let mut prepared = PreparedScene::try_with_tree(scene, tree)?;
        prepared.tree_key = Some(key);
        Ok(prepared)
    }

    /// The BVH's shape over the scene's spheres. It is built on boxes relative to the centre
    /// of the sphere centres' bounds, not to the eye, so that it does not depend on the camera
    /// and a camera move only refits it; [`PreparedScene::try_with_tree`] then sets its boxes
    /// camera-relative.
    ///
    /// A sphere whose centre or radius is not a number, or so large that its box would leave
    /// f32's range, is left out of the tree and never drawn (no checked scene has one: the
    /// checker bounds every coordinate). The build's unions of boxes are exact only for
    /// numbers, and a NaN would let the tree depend on how its work was split over threads.
    fn build_tree(scene: &Scene) -> Result<Bvh, OutOfMemory> {
        // Within this, a box relative to the origin below (the middle of such centres) stays
        // below f32::MAX: |centre − origin| + radius ≤ 3/4 of it.
        const REACH: f64 = f32::MAX as f64 / 4.0;
        let drawn = |sp: &Sphere| {
            sp.center.is_finite()
                && sp.radius.is_finite()
                && sp.center.abs().max_element() + sp.radius.abs() <= REACH
        };
        let (lo, hi, count) = scene.spheres.iter().filter(|sp| drawn(sp)).fold(
            (
                DVec3::splat(f64::INFINITY),
                DVec3::splat(f64::NEG_INFINITY),
                0,
            ),
            |(lo, hi, count), sp| (lo.min(sp.center), hi.max(sp.center), count + 1),
        );
        let origin = if lo.cmple(hi).all() {
            0.5 * lo + 0.5 * hi
        } else {
            DVec3::ZERO
        };
        let sphere_box =
            |sp: &Sphere| Aabb::of_sphere((sp.center - origin).as_vec3(), sp.radius as f32);
        // Exact copies of a sphere (same centre, radius and material) are drawn once.
        let key = |i: u32| {
            let sp = &scene.spheres[i as usize];
            let c = sp.center.to_array().map(f64::to_bits);
            (c, sp.radius.to_bits(), sp.material)
        };
        if count == scene.spheres.len() {
            let boxes: Vec<Aabb> = try_buffer(scene.spheres.len(), |v| {
                v.par_extend(scene.spheres.par_iter().map(sphere_box))
            })?;
            return Bvh::build_keyed(&boxes, key);
        }
        // The tree over the spheres drawn, its order then naming them by their index in the
        // scene.
        let ids: Vec<u32> = try_buffer(scene.spheres.len(), |v| {
            v.extend((0..scene.spheres.len() as u32).filter(|&i| drawn(&scene.spheres[i as usize])))
        })?;
        let boxes: Vec<Aabb> = try_buffer(ids.len(), |v| {
            v.extend(ids.iter().map(|&i| sphere_box(&scene.spheres[i as usize])))
        })?;
        let mut bvh = Bvh::build_keyed(&boxes, |k| key(ids[k as usize]))?;
        for slot in bvh.order.iter_mut().filter(|slot| **slot != HOLE) {
            *slot = ids[*slot as usize];
        }
        Ok(bvh)
    }

    /// Translates `scene` so the eye is the origin (in f64), converts to f32 and fits `bvh`, a
    /// tree [`PreparedScene::build_tree`] built for the same spheres, to it.
    fn try_with_tree(scene: &Scene, mut bvh: Bvh) -> Result<Self, OutOfMemory> {
        let eye = scene.camera.eye;
        let s = &scene.settings;
        let mut materials: Vec<PreparedMaterial> =
            scene.materials.iter().map(PreparedMaterial::from).collect();
        materials.push(PreparedMaterial::from(&Material::default()));
        let default_material = (materials.len() - 1) as u32;
        let material = |m: u32| {
            if (m as usize) < scene.materials.len() {
                m
            } else {
                default_material
            }
        };

        // Spheres: camera-relative centres, BVH order, four slots a group. A gather in BVH
        // order, so a miss in the cache a slot: on all threads (each group is its own, so the
        // result is the same for any count; the capacity is reserved).
        let slot = |i: u32| {
            if i == HOLE {
                ([0.0; 4], default_material)
            } else {
                let sp = &scene.spheres[i as usize];
                let c = (sp.center - eye).as_vec3();
                ([c.x, c.y, c.z, sp.radius as f32], material(sp.material))
            }
        };
        let mut spheres = Spheres {
            material: try_buffer(bvh.order.len(), |_| {})?,
            groups: try_buffer(bvh.order.len() / GROUP, |_| {})?,
        };
        spheres
            .material
            .par_extend(bvh.order.par_iter().map(|&i| slot(i).1));
        spheres
            .groups
            .par_extend(bvh.order.par_chunks_exact(GROUP).map(|ids| {
                let g = [0, 1, 2, 3].map(|k| slot(ids[k]).0);
                let lane = |k: usize| Vec4::new(g[0][k], g[1][k], g[2][k], g[3][k]);
                SphereGroup {
                    cx: lane(0),
                    cy: lane(1),
                    cz: lane(2),
                    r: lane(3),
                }
            }));
        bvh.refit(|slot| {
            let (c, r) = spheres.slot(slot);
            Aabb::of_sphere(c, r)
        });

        let planes: Vec<PreparedPlane> = scene
            .planes
            .iter()
            .map(|p| PreparedPlane {
                normal: p.normal.as_vec3(),
                offset: (p.offset - p.normal.dot(eye)) as f32,
                material: material(p.material),
            })
            .collect();

        let lights = scene
            .lights
            .iter()
            .map(|l| {
                let (position, directional, attenuation, spot_axis, cos_cutoff, exponent) =
                    match l.kind {
                        LightKind::Point {
                            position,
                            attenuation,
                        } => (position - eye, false, attenuation, DVec3::Z, None, 0.0),
                        LightKind::Spot {
                            position,
                            direction,
                            cutoff,
                            exponent,
                            attenuation,
                        } => {
                            let cos = (cutoff != 180.0).then(|| cutoff.to_radians().cos() as f32);
                            (position - eye, false, attenuation, direction, cos, exponent)
                        }
                        LightKind::Directional { direction } => {
                            (-direction.normalize(), true, DVec3::X, DVec3::Z, None, 0.0)
                        }
                    };
                PreparedLight {
                    position: position.as_vec3(),
                    directional,
                    attenuation: attenuation.as_vec3(),
                    constant_attenuation: PreparedLight::constant_attenuation(
                        attenuation.as_vec3(),
                    ),
                    spot_axis: spot_axis.as_vec3(),
                    spot_cos_cutoff: cos_cutoff,
                    spot_exponent: Exponent::new(exponent as f32),
                    ambient: l.ambient.as_vec3(),
                    diffuse: l.diffuse.as_vec3(),
                    specular: l.specular.as_vec3(),
                    has_ambient: l.ambient.as_vec3() != Vec3::ZERO,
                    has_specular: l.specular.as_vec3() != Vec3::ZERO,
                }
            })
            .collect();

        let mut prepared = PreparedScene {
            spheres,
            bvh,
            planes,
            materials,
            lights,
            background: s.background.as_vec3(),
            ambient: s.ambient.as_vec3(),
            eye_media: MediaStack::EMPTY,
            camera: PinholeCamera::new(&scene.camera, s.width, s.height),
            cutoff: s.cutoff as f32,
            max_depth: s.max_depth,
            spawn: s.epsilon.into(),
            lighting: s.lighting,
            shadows: s.shadows,
            reflections: s.reflections,
            refractions: s.refractions,
            frame: (s.width, s.height),
            samples: s.samples.max(1),
            // A positive threshold stays positive in f32, so it still turns adaptive sampling on.
            adaptive: if s.adaptive > 0.0 {
                (s.adaptive as f32).max(f32::MIN_POSITIVE)
            } else {
                0.0
            },
            tree_key: None,
        };
        prepared.eye_media = prepared.media_at_eye();
        Ok(prepared)
    }

    /// The transparent objects containing the eye (the origin), outermost first: planes whose
    /// back half-space holds it, then spheres by decreasing radius (ties by id). The tests are
    /// the intersection code's own: `c = f·f − r² < 0` in f64 from the f32 data.
    fn media_at_eye(&self) -> MediaStack {
        let ns = self.spheres.len();
        let mut inside: Vec<(f32, u32)> = Vec::new();
        let mut stack = MediaStack::EMPTY;
        for (j, p) in self.planes.iter().enumerate() {
            if self.materials[p.material as usize].transparency > 0.0 && p.offset > 0.0 {
                stack.push((ns + j) as u32);
            }
        }
        for i in 0..ns {
            let m = self.materials[self.spheres.material[i] as usize];
            let (c, r) = self.spheres.center_radius(i);
            let f = -c;
            if m.transparency > 0.0 && f.dot(f) - r * r < 0.0 {
                inside.push((self.spheres.radius(i), i as u32));
            }
        }
        inside.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        for (_, i) in inside {
            stack.push(i);
        }
        stack
    }

    /// Whether object `id` is a plane (ids run over the sphere slots, then the planes).
    #[inline]
    pub fn is_plane(&self, id: u32) -> bool {
        id as usize >= self.spheres.len()
    }

    /// The material of object `id`.
    #[inline]
    pub fn material(&self, id: u32) -> &PreparedMaterial {
        let ns = self.spheres.len();
        let m = if (id as usize) < ns {
            self.spheres.material[id as usize]
        } else {
            self.planes[id as usize - ns].material
        };
        &self.materials[m as usize]
    }
}

/// Slots of a group, from a lane mask: see [`Spheres::candidates`].
pub struct Lanes {
    first: usize,
    mask: u32,
}

impl Iterator for Lanes {
    type Item = usize;

    #[inline(always)]
    fn next(&mut self) -> Option<usize> {
        if self.mask == 0 {
            return None;
        }
        let lane = self.mask.trailing_zeros() as usize;
        self.mask &= self.mask - 1;
        Some(self.first + lane)
    }
}
