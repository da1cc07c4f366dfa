//! The scene's ray queries: the nearest hit of an object ray and its surface point, and the
//! transmission of a light ray, each over the leaves that a [`Walk`] finds.

use glam::{Vec3, Vec3A};

use super::bvh::{BoxRay, Bvh, Cut, TraversalStack, Visit, round_up_f32};
use super::plane;
use super::prepared::PreparedScene;
use super::sphere::{self, GroupRay, SurfacePoint};

/// The nearest hit of a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter.
    pub t: f64,
    /// Object id: spheres `0..n` in BVH order, then planes.
    pub object: u32,
}

/// What became of a light ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shadow {
    /// It arrived with this transmission.
    Clear(f32),
    /// An opaque object, or transmission below the cutoff, stopped it.
    Blocked,
}

impl PreparedScene {
    /// The nearest hit with `t > 0`; rays with NaN or infinite components miss.
    pub fn closest_hit(&self, o: Vec3, d: Vec3) -> Option<Hit> {
        self.closest_hit_with(o, d, &mut TraversalStack::default())
    }

    /// [`PreparedScene::closest_hit`] with a caller-kept traversal stack.
    #[inline(always)]
    pub fn closest_hit_with(&self, o: Vec3, d: Vec3, stack: &mut TraversalStack) -> Option<Hit> {
        self.closest_hit_by(o, d, Walk::Tree(stack))
    }

    /// The nearest hit, the leaves found by `walk`: the least `t`, a plane before a sphere at
    /// the same `t` (planes are tested first) and of two spheres the lower slot, so that the
    /// answer is the same in any order of visiting the leaves — a frustum's cut
    /// ([`Bvh::gather_frustum`]) gives the tree's hit.
    #[inline(always)]
    pub fn closest_hit_by(&self, o: Vec3, d: Vec3, walk: Walk<'_>) -> Option<Hit> {
        if !finite_ray(o, d) {
            return None;
        }
        let (o64, d64) = (o.as_dvec3(), d.as_dvec3());
        let ns = self.spheres.len();
        let mut best: Option<Hit> = None;
        let mut t_max = f64::INFINITY;
        for (j, p) in self.planes.iter().enumerate() {
            if let Some(t) = plane::hit(o64, d64, p.normal.as_dvec3(), p.offset.into(), t_max) {
                t_max = t;
                best = Some(Hit {
                    t,
                    object: (ns + j) as u32,
                });
            }
        }
        // The lowest sphere slot that may still win a tie at `t_max`: none while a plane holds it.
        let mut tie_below = if best.is_some() { 0 } else { u32::MAX };
        let s = &self.spheres;
        let ray = BoxRay::new(o, d);
        let group_ray = GroupRay::new(o, d);
        walk.visit_nearest(
            &self.bvh,
            &ray,
            round_up_f32(t_max),
            // Inlined into the walk: as a call, the leaf test would reload the ray from memory and
            // the walk would spill its registers around it.
            #[inline(always)]
            |first, count| {
                for i in s.candidates(&group_ray, first, count) {
                    let (c, r) = s.center_radius(i);
                    if let Some(t) = sphere::nearest_within(o64, d64, c, r, t_max)
                        && (t < t_max || (i as u32) < tie_below)
                    {
                        t_max = t;
                        tie_below = i as u32;
                        best = Some(Hit {
                            t,
                            object: i as u32,
                        });
                    }
                }
                // Boxes are tested in f32: round the limit up so a closer hit is never pruned.
                Visit::Continue(round_up_f32(t_max))
            },
        );
        best
    }

    /// The surface point of a hit found by [`PreparedScene::closest_hit`].
    #[inline(always)]
    pub fn surface_point(&self, o: Vec3, d: Vec3, hit: Hit) -> SurfacePoint {
        let (o64, d64) = (o.as_dvec3(), d.as_dvec3());
        let ns = self.spheres.len();
        let i = hit.object as usize;
        if i < ns {
            let (c, r) = self.spheres.center_radius(i);
            sphere::surface_point(o64, d64, hit.t, c, r)
        } else {
            let p = &self.planes[i - ns];
            plane::surface_point(o64, d64, hit.t, p.normal.as_dvec3(), p.offset.into())
        }
    }

    /// Walks a light ray over `(0, t_max)`: each object whose surface it crosses multiplies the
    /// transmission by its transparency once; an opaque object, or `T · w_max < cutoff` after a
    /// crossing, blocks it.
    pub fn transmittance(&self, o: Vec3, d: Vec3, t_max: f32, w_max: f32) -> Shadow {
        let mut no_blocker = NO_OBJECT;
        self.transmittance_with(
            o,
            d,
            t_max,
            w_max,
            NO_OBJECT,
            &mut TraversalStack::default(),
            &mut no_blocker,
        )
    }

    /// [`PreparedScene::transmittance`] with a caller-kept traversal stack, not testing the
    /// object `leaving` (or [`NO_OBJECT`]): one the ray leaves on the side it cannot cross back
    /// through, which the caller knows from convexity (a plane, or a sphere left outwards).
    ///
    /// `blocker` is a shadow cache (Haines and Greenberg 1986, "The Light Buffer"; POV-Ray's
    /// per-light "last object blocked" test): an opaque sphere that blocked an earlier ray
    /// toward the same light, tested first, since neighbouring rays tend to meet the same
    /// blocker. It changes no result: an opaque crossing blocks the ray whichever is found first,
    /// and the walk finds every crossing. The walk leaves its opaque blocker there; a miss clears it.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn transmittance_with(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        w_max: f32,
        leaving: u32,
        stack: &mut TraversalStack,
        blocker: &mut u32,
    ) -> Shadow {
        self.transmittance_by(o, d, t_max, w_max, leaving, Walk::Tree(stack), blocker)
    }

    /// [`PreparedScene::transmittance_with`], the leaves found by `walk`: a shaft's cut
    /// ([`Bvh::gather`]) gives the tree's answer, bit for bit (see `bvh/cut.rs`).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn transmittance_by(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        w_max: f32,
        leaving: u32,
        walk: Walk<'_>,
        blocker: &mut u32,
    ) -> Shadow {
        if !finite_ray(o, d) {
            return Shadow::Clear(1.0);
        }
        let limit = f64::from(t_max);
        let cached = *blocker as usize;
        if cached < self.spheres.len() && *blocker != leaving {
            let (c, r) = self.spheres.center_radius(cached);
            if sphere::crosses(o.as_dvec3(), d.as_dvec3(), c, r, limit) {
                return Shadow::Blocked;
            }
            // A miss ends the run of rays it blocked: the next rays do not pay for the test
            // until another opaque blocker is found.
            *blocker = NO_OBJECT;
        }
        // The ray goes to f64 at each exact test rather than up front, as most light rays meet
        // none (the compiler still hoists part of it).
        let mut t = 1.0f32;
        let mut cross = |transparency: f32| {
            if !(transparency > 0.0) {
                return false;
            }
            t *= transparency;
            !(t * w_max < self.cutoff)
        };
        let ns = self.spheres.len();
        for (j, p) in self.planes.iter().enumerate() {
            if (ns + j) as u32 != leaving
                && plane::crosses(
                    o.as_dvec3(),
                    d.as_dvec3(),
                    p.normal.as_dvec3(),
                    p.offset.into(),
                    limit,
                )
                && !cross(self.materials[p.material as usize].transparency)
            {
                return Shadow::Blocked;
            }
        }
        let s = &self.spheres;
        let ray = BoxRay::new(o, d);
        let group_ray = GroupRay::new(o, d);
        let mut blocked = false;
        // Any order serves: every crossing counts, and any blocker ends the walk.
        walk.visit(
            &self.bvh,
            &ray,
            t_max,
            #[inline(always)]
            |first, count| {
                for i in s.candidates(&group_ray, first, count) {
                    if i as u32 == leaving {
                        continue;
                    }
                    let (c, r) = s.center_radius(i);
                    if sphere::crosses(o.as_dvec3(), d.as_dvec3(), c, r, limit) {
                        let transparency = self.materials[s.material[i] as usize].transparency;
                        if !cross(transparency) {
                            if !(transparency > 0.0) {
                                *blocker = i as u32;
                            }
                            blocked = true;
                            return Visit::Stop;
                        }
                    }
                }
                Visit::Continue(t_max)
            },
        );
        if blocked {
            Shadow::Blocked
        } else {
            Shadow::Clear(t)
        }
    }
}

/// How a ray finds the leaves it may meet.
pub enum Walk<'a> {
    /// The whole tree, from the root, with a caller-kept stack.
    Tree(&'a mut TraversalStack),
    /// From a cut of the tree by a region holding the ray (a shaft, a frustum), with a
    /// caller-kept stack.
    Cut(&'a Cut, &'a mut TraversalStack),
}

impl Walk<'_> {
    /// Visits the leaves the ray meets within the limit, the tree's near to far.
    #[inline(always)]
    fn visit_nearest(
        self,
        bvh: &Bvh,
        ray: &BoxRay,
        t_max: f32,
        leaf: impl FnMut(usize, usize) -> Visit,
    ) {
        match self {
            Walk::Tree(stack) => bvh.traverse(ray, t_max, stack, leaf),
            Walk::Cut(cut, stack) => bvh.walk::<true>(ray, t_max, Some(cut), stack, leaf),
        }
    }

    /// Visits the leaves the ray meets within `t_max`, in the tree walk's order.
    #[inline(always)]
    fn visit(self, bvh: &Bvh, ray: &BoxRay, t_max: f32, leaf: impl FnMut(usize, usize) -> Visit) {
        match self {
            Walk::Tree(stack) => bvh.traverse_any_order(ray, t_max, stack, leaf),
            Walk::Cut(cut, stack) => bvh.walk::<false>(ray, t_max, Some(cut), stack, leaf),
        }
    }
}

/// No object: see [`PreparedScene::transmittance_with`].
pub const NO_OBJECT: u32 = u32::MAX;

/// Whether every component of the ray is finite: `x · 0` is 0 for a finite `x` and NaN for an
/// infinite or NaN one, so every lane of `o·0 + d·0` is 0 exactly when all are finite. In
/// vector registers, where scalar code would need six `is_finite` tests, with a branch on each
/// component's bits.
#[inline(always)]
fn finite_ray(o: Vec3, d: Vec3) -> bool {
    let zero = Vec3A::from(o) * 0.0 + Vec3A::from(d) * 0.0;
    zero.cmpeq(Vec3A::ZERO).all()
}
