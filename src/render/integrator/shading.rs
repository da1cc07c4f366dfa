//! What an object ray does at its hit (verbs 3–5 of the integrator: the immediate colour,
//! one light ray per light, the reflection and refraction rays), and the light queue's walk
//! (verb 6).

use glam::Vec3;

use super::{LightRay, ObjectRay, Worker};
use crate::render::media::MediaStack;
use crate::render::optics::{reflect, refract};
use crate::render::prepared::PreparedMaterial;
use crate::render::queries::{NO_OBJECT, Shadow, Walk};
use crate::render::shafts::ShadowRay;
use crate::render::spawn::{SHADOW_T_FACTOR, spawn_origin};
use crate::render::sphere::SurfacePoint;

impl Worker<'_> {
    /// Whether a child ray of weight `w` is worth tracing: its largest component is positive
    /// and at least the cutoff.
    #[inline]
    fn passes(&self, w: Vec3) -> bool {
        let m = w.max_element();
        m > 0.0 && m >= self.scene.cutoff
    }

    /// Object ray: nearest hit, immediate colour, light rays, children.
    #[inline(always)]
    pub(super) fn trace_object(&mut self, ray: ObjectRay) {
        self.count_ray();
        let scene = self.scene;
        // Eye rays (all from this tile) start from the tile's cut where it has one.
        let walk = if ray.depth == 0 && self.eye_cut_made {
            Walk::Cut(&self.eye_cut, &mut self.stack)
        } else {
            Walk::Tree(&mut self.stack)
        };
        let Some(hit) = scene.closest_hit_by(ray.o, ray.d, walk) else {
            self.sums.add(ray.pixel, ray.w * scene.background);
            return;
        };
        let sp = scene.surface_point(ray.o, ray.d, hit);
        let m = scene.material(hit.object);
        let entering = ray.d.dot(sp.n) < 0.0;
        // The shading normal faces the incoming ray.
        let n_f = if entering { sp.n } else { -sp.n };
        // One origin on the incoming side serves the light rays and the reflection ray: both
        // leave on the side n_f faces (pbrt-v4's offset depends on the direction only through
        // that side).
        let outside = spawn_origin(scene.spawn, sp.p, sp.error, n_f, n_f);
        if scene.lighting {
            // A light ray leaves on the side n_f faces. A plane is never crossed again from
            // there, nor a sphere left outwards (both are convex); a sphere left inwards is.
            let leaving = if scene.is_plane(hit.object) || entering {
                hit.object
            } else {
                NO_OBJECT
            };
            self.shade(&ray, &sp, outside, n_f, m, leaving);
        } else {
            self.sums.add(ray.pixel, ray.w * m.diffuse);
        }
        if u32::from(ray.depth) >= scene.max_depth {
            return;
        }
        let w_reflect = ray.w * m.reflectivity;
        let w_refract = ray.w * m.transparency;
        let reflects = scene.reflections && m.reflectivity > 0.0;
        let refracts = scene.refractions && m.transparency > 0.0;
        let wanted = [
            reflects && self.passes(w_reflect),
            refracts && self.passes(w_refract),
        ];
        self.stats.cut_off += u64::from(reflects && !wanted[0]) + u64::from(refracts && !wanted[1]);
        let [b_reflect, b_refract] = crate::render::budget::split(u32::from(ray.budget), wanted);
        if wanted[0] {
            if b_reflect > 0 {
                let d = reflect(ray.d, n_f);
                self.push_child(ObjectRay {
                    o: outside,
                    d,
                    w: w_reflect,
                    pixel: ray.pixel,
                    depth: ray.depth + 1,
                    budget: b_reflect as u16,
                    media: ray.media,
                });
                self.stats.reflection += 1;
            } else {
                self.stats.over_budget += 1;
            }
        }
        if wanted[1] {
            if b_refract > 0 {
                let (d, media) = self.refraction(&ray, hit.object, entering, n_f, m);
                self.push_child(ObjectRay {
                    o: spawn_origin(scene.spawn, sp.p, sp.error, n_f, d),
                    d,
                    w: w_refract,
                    pixel: ray.pixel,
                    depth: ray.depth + 1,
                    budget: b_refract as u16,
                    media,
                });
                self.stats.refraction += 1;
            } else {
                self.stats.over_budget += 1;
            }
        }
    }

    /// Immediate colour plus one light ray per light in front of the surface.
    #[inline(always)]
    fn shade(
        &mut self,
        ray: &ObjectRay,
        sp: &SurfacePoint,
        outside: Vec3,
        n_f: Vec3,
        m: &PreparedMaterial,
        leaving: u32,
    ) {
        let scene = self.scene;
        let v = -ray.d;
        let mut immediate = m.emission + scene.ambient * m.ambient;
        let w_max = ray.w.max_element();
        let specular = m.specular != Vec3::ZERO;
        for (index, light) in scene.lights.iter().enumerate() {
            let ls = light.sample(sp.p);
            // Lights have no ambient part unless the scene gives one (OpenGL's default).
            if light.has_ambient {
                immediate += ls.factor * light.ambient * m.ambient;
            }
            let nl = n_f.dot(ls.l);
            // A light behind the surface, or outside its spot cone, adds nothing.
            if !(nl > 0.0 && ls.factor > 0.0) {
                continue;
            }
            let mut lit = nl * light.diffuse * m.diffuse;
            // Blinn-Phong with a local viewer: H = normalize(L + V). Skipped when it is exactly
            // zero anyway (model1's floor has no specular colour).
            if specular && light.has_specular {
                let h = (ls.l + v).normalize();
                let nh = n_f.dot(h).max(0.0);
                lit += m.shininess.raise(nh) * light.specular * m.specular;
            }
            let contribution = ray.w * (ls.factor * lit);
            self.stats.light += 1;
            if !scene.shadows {
                // Never blocked: the light ray arrives without being walked.
                self.count_ray();
                self.sums.add(ray.pixel, contribution);
                continue;
            }
            // The direction and distance from the hit point serve for the offset origin too: the
            // offset is orders of magnitude below the 2^-16 relative margin before the light.
            self.push_light(LightRay {
                o: outside,
                d: ls.l,
                t_max: ls.distance * SHADOW_T_FACTOR,
                w_max,
                leaving,
                contribution,
                pixel: ray.pixel,
                light: index as u32,
                from_eye: ray.depth == 0,
            });
        }
        self.sums.add(ray.pixel, ray.w * immediate);
    }

    /// The transmitted direction and media stack: Snell's law with `n1/n2` from the media stack;
    /// total internal reflection sends the ray along the mirror direction, staying inside.
    #[inline(always)]
    fn refraction(
        &self,
        ray: &ObjectRay,
        object: u32,
        entering: bool,
        n_f: Vec3,
        m: &PreparedMaterial,
    ) -> (Vec3, MediaStack) {
        let ior_of = |s: &MediaStack| s.top().map_or(1.0, |id| self.scene.material(id).ior);
        let mut media = ray.media;
        let (n1, n2) = if entering {
            let n1 = ior_of(&media);
            media.push(object);
            (n1, m.ior)
        } else {
            // Leaving: the ray travels in the innermost medium if it knows it is inside this
            // object, else (an inconsistent stack) in the object itself.
            let n1 = if media.as_slice().contains(&object) {
                ior_of(&media)
            } else {
                m.ior
            };
            media.remove(object);
            (n1, ior_of(&media))
        };
        match refract(ray.d, n_f, n1 / n2) {
            Some(t) => (t, media),
            None => (reflect(ray.d, n_f), ray.media),
        }
    }

    #[inline(always)]
    fn push_child(&mut self, ray: ObjectRay) {
        if let Err(ray) = self.objects.push(ray) {
            self.spill.push(ray);
        }
    }

    #[inline(always)]
    fn push_light(&mut self, ray: LightRay) {
        if let Err(ray) = self.lights.push(ray) {
            self.drain_lights();
            // Cannot fail: the queue is empty now.
            let _ = self.lights.push(ray);
        }
    }

    /// Traces every waiting light ray (light rays spawn nothing), in batches that share their
    /// shafts (`shafts.rs`).
    #[inline(always)]
    pub(super) fn drain_lights(&mut self) {
        let scene = self.scene;
        let (stack, sums, stats) = (&mut self.stack, &mut self.sums, &mut self.stats);
        let (blockers, shafts) = (&mut self.blockers, &mut self.shafts);
        let mut traced = 0u64;
        // In place, in queue order: each ray is read where it lies rather than moved out first.
        self.lights.drain_runs(
            crate::render::shafts::BATCH,
            #[inline(always)]
            |batch| {
                shafts.prepare(
                    scene,
                    batch
                        .iter()
                        .filter(|ray| ray.from_eye)
                        .map(|ray| ShadowRay {
                            light: ray.light,
                            o: ray.o,
                            d: ray.d,
                            t_max: ray.t_max,
                        }),
                );
                for ray in batch {
                    traced += 1;
                    let blocker = &mut blockers[ray.light as usize];
                    let cut = if ray.from_eye {
                        shafts.cut(ray.light)
                    } else {
                        None
                    };
                    let walk = match cut {
                        Some(cut) => Walk::Cut(cut, &mut *stack),
                        None => Walk::Tree(&mut *stack),
                    };
                    let (o, d, t_max, w_max) = (ray.o, ray.d, ray.t_max, ray.w_max);
                    match scene.transmittance_by(o, d, t_max, w_max, ray.leaving, walk, blocker) {
                        Shadow::Clear(t) => sums.add(ray.pixel, t * ray.contribution),
                        Shadow::Blocked => stats.blocked += 1,
                    }
                }
            },
        );
        self.unreported += traced;
        self.since_progress += traced;
    }
}
