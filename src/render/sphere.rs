//! Ray/sphere intersection for the queue renderer: f32 data, robust f64 arithmetic.
//!
//! The quadratic is the stable form of Ray Tracing Gems ch. 7 ("Precision Improvements for
//! Ray/Sphere Intersection", Haines, Günther, Akenine-Möller 2019): the discriminant from the
//! perpendicular offset (Hearn & Baker) and the near root as `c/q`. It is evaluated in f64 from
//! the f32 inputs because f32 still cancels catastrophically in `c = f·f − r²` when the ray starts
//! near a huge sphere, which the stable form does not cure (in f64, `f = o − center` is exact
//! for f32 inputs).
//! Every comparison is written so that NaN fails it: rays with NaN or infinite components miss.

use glam::{DVec3, Vec3, Vec4};

/// The two roots `(t_near, t_far)` of a unit-direction ray against a sphere, `None` on a miss.
///
/// `o`, `d` and `center` are f64 copies of f32 values; `d` is unit length to f32 precision.
#[inline(always)]
pub fn roots(o: DVec3, d: DVec3, center: DVec3, radius: f64) -> Option<(f64, f64)> {
    // RTG ch. 7, eq. 7.5–7.7: f = o − c, b = f·d (the book's b is −f·d; the signs follow).
    let f = o - center;
    let b = f.dot(d);
    // Perpendicular-offset discriminant: r² − |f − (f·d)d|², accurate where b² − c cancels.
    let perp = f - b * d;
    let r2 = radius * radius;
    let disc = r2 - perp.dot(perp);
    if !(disc >= 0.0) {
        return None;
    }
    let c = f.dot(f) - r2;
    // q = −(b + sign(b)·√disc): no cancellation; the roots are c/q and q.
    let q = -(b + disc.sqrt().copysign(b));
    let (t0, t1) = (c / q, q);
    if t0 <= t1 {
        Some((t0, t1))
    } else {
        Some((t1, t0))
    }
}

/// The nearest root in `(0, t_max)`, strictly positive.
#[inline(always)]
pub fn nearest(o: DVec3, d: DVec3, center: DVec3, radius: f64, t_max: f64) -> Option<f64> {
    // The far root is not below the near one, so a near root at `t_max` leaves none below it.
    nearest_within(o, d, center, radius, t_max).filter(|&t| t < t_max)
}

/// The nearest root in `(0, t_max]`: [`nearest`], with a root at `t_max` itself, so that the
/// caller can break a tie.
#[inline(always)]
pub fn nearest_within(o: DVec3, d: DVec3, center: DVec3, radius: f64, t_max: f64) -> Option<f64> {
    let (t0, t1) = roots(o, d, center, radius)?;
    if t0 > 0.0 && t0 <= t_max {
        Some(t0)
    } else if t1 > 0.0 && t1 <= t_max {
        Some(t1)
    } else {
        None
    }
}

/// Whether the segment `(0, t_max)` of the ray crosses the sphere's surface at least once: the
/// shadow-ray test, which needs no root, so it takes neither a square root nor a division.
///
/// With `|d| = 1`, `g(t) = |f + t·d|² − r² = t² + 2bt + c` (RTG ch. 7's terms) is convex, and
/// negative exactly inside the sphere. From inside (`c < 0`) the segment crosses iff it ends
/// outside, `g(t_max) > 0`. From outside (`c > 0`) it needs the sphere ahead (`b < 0`) and met
/// (the perpendicular-offset discriminant ≥ 0, as in [`roots`]), and then it crosses iff it
/// ends inside (`g(t_max) < 0`) or beyond the vertex `−b` (then past both roots). From the
/// surface (`c = 0`) the other root is `−2b`. These are the sign decisions [`nearest`] makes
/// (the sign of `c/q` is that of `c`); only where `g(t_max)` rounds to about zero, the light
/// on the surface itself, can the two disagree. NaN fails every comparison, so it misses.
#[inline(always)]
pub fn crosses(o: DVec3, d: DVec3, center: DVec3, radius: f64, t_max: f64) -> bool {
    let f = o - center;
    let b = f.dot(d);
    let r2 = radius * radius;
    let c = f.dot(f) - r2;
    // g(t_max), for finite t_max (the far end of a directional light's ray is outside).
    let g_end = || t_max * t_max + 2.0 * b * t_max + c;
    let finite = t_max < f64::INFINITY;
    if c < 0.0 {
        return !finite || g_end() > 0.0;
    }
    if !(b < 0.0) {
        return false;
    }
    if c == 0.0 {
        return !finite || g_end() > 0.0;
    }
    let perp = f - b * d;
    if !(r2 - perp.dot(perp) >= 0.0) {
        return false;
    }
    !finite || -b < t_max || g_end() < 0.0
}

/// Four spheres, one per SIMD lane (a BVH leaf's group), for [`candidates`].
#[derive(Clone, Copy, Debug, Default)]
pub struct SphereGroup {
    /// Centre x of each lane's sphere.
    pub cx: Vec4,
    /// Centre y.
    pub cy: Vec4,
    /// Centre z.
    pub cz: Vec4,
    /// Radius.
    pub r: Vec4,
}

/// A ray's origin and direction, each component in every lane.
#[derive(Clone, Copy, Debug)]
pub struct GroupRay {
    o: [Vec4; 3],
    d: [Vec4; 3],
}

impl GroupRay {
    /// From the ray's f32 origin and direction.
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        GroupRay {
            o: [Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z)],
            d: [Vec4::splat(d.x), Vec4::splat(d.y), Vec4::splat(d.z)],
        }
    }
}

/// Relative bound on the f32 rounding of `candidates`' discriminant, as a fraction of
/// `|f|² + r²`. Each of `f`, `b = f·d`, `f − b·d` and the two sums of squares is a handful of
/// roundings whose errors are at most a few `u·|f|` (or `u·|f|²`, `u·r²` for the squares), which
/// adds up to about `γ(24)·(|f|² + r²)`; `γ(64)` leaves a margin over that estimate. Relative,
/// so the test is unchanged when a scene is scaled by 2^k.
const FILTER_BOUND: f32 = gamma32(64);

/// The lanes of `group` whose sphere the ray may meet (bit `i` for lane `i`): a conservative
/// f32 test of four spheres at once, so that the exact f64 test ([`nearest`], [`crosses`]) runs
/// only where it can succeed. A lane is dropped only when its f32 discriminant `r² − |f −
/// (f·d)d|²` is below `−FILTER_BOUND·(|f|² + r²)`, so the f64 one is surely negative too. NaN
/// and overflow keep a lane, for the f64 test to decide, so every decision is the f64 test's.
///
/// Spheres wholly behind the origin are not dropped here. The box test before the leaf culls
/// most of them (except in a tree of one leaf, which has no box test), and the exact tests
/// reject the rest: [`crosses`] on the sign of `f·d`, [`nearest`] on the signs of the roots. A
/// second mask for them would cost more than the exact tests it saves.
#[inline(always)]
pub fn candidates(ray: &GroupRay, group: &SphereGroup) -> u32 {
    let fx = ray.o[0] - group.cx;
    let fy = ray.o[1] - group.cy;
    let fz = ray.o[2] - group.cz;
    let b = fx * ray.d[0] + fy * ray.d[1] + fz * ray.d[2];
    let px = fx - b * ray.d[0];
    let py = fy - b * ray.d[1];
    let pz = fz - b * ray.d[2];
    let ff = fx * fx + fy * fy + fz * fz;
    let r2 = group.r * group.r;
    let margin = (ff + r2) * FILTER_BOUND;
    let disc = r2 - (px * px + py * py + pz * pz);
    !disc.cmplt(-margin).bitmask() & 0b1111
}

/// A surface point with its outward normal and a per-component bound on its rounding error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The point, on the surface to within `error`.
    pub p: Vec3,
    /// Outward unit normal.
    pub n: Vec3,
    /// Per-component absolute error bound of `p` (pbrt-v4's `pError`).
    pub error: Vec3,
}

/// `γ(n) = n·u / (1 − n·u)` for f32 (Higham; pbrt-v4 `gamma`), u = 2^-24.
pub(crate) const fn gamma32(n: u32) -> f32 {
    let nu = n as f32 * (f32::EPSILON * 0.5);
    nu / (1.0 - nu)
}

/// `γ(n)` for f64, u = 2^-53.
pub(crate) const fn gamma64(n: u32) -> f64 {
    let nu = n as f64 * (f64::EPSILON * 0.5);
    nu / (1.0 - nu)
}

/// The hit point at `t`, re-projected onto the sphere in f64 (`p = c + r·normalize(p − c)`, as
/// pbrt-v4's `Sphere` refines its hit), then rounded to f32.
///
/// Error bound: rounding to f32 moves each component by at most `u·|p_i|`; the f64 re-projection
/// adds a few ulps of `|c| + r` at f64 precision. We take `γ32(4)·|p_i|` plus
/// `γ64(16)·(|c|∞ + r)`, a comfortable over-estimate that scales with the scene, so it keeps the
/// spawn offset scale invariant.
pub fn surface_point(o: DVec3, d: DVec3, t: f64, center: DVec3, radius: f64) -> SurfacePoint {
    let raw = o + t * d;
    let n64 = (raw - center).normalize();
    let p64 = center + radius * n64;
    let p = p64.as_vec3();
    let far = (center.abs().max_element() + radius) as f32;
    let error = gamma32(4) * p.abs() + Vec3::splat(gamma64(16) as f32 * far);
    SurfacePoint {
        p,
        n: n64.as_vec3(),
        error,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_sphere_straight_on() {
        let r = roots(DVec3::new(0.0, 0.0, -5.0), DVec3::Z, DVec3::ZERO, 1.0).unwrap();
        assert_eq!(r, (4.0, 6.0));
        assert_eq!(
            nearest(DVec3::ZERO, DVec3::Z, DVec3::ZERO, 1.0, f64::INFINITY),
            Some(1.0)
        );
    }

    /// `crosses` agrees with the roots wherever the decision is not within rounding of a tie.
    #[test]
    fn crosses_agrees_with_the_roots() {
        let mut rng = crate::test_rng::XorShift::new(0x2545_F491_4F6C_DD1D);
        let mut next = || rng.signed_f64();
        let (mut checked, mut crossing) = (0, 0);
        for _ in 0..200_000 {
            let o = DVec3::new(next(), next(), next()) * 4.0;
            let center = DVec3::new(next(), next(), next()) * 2.0;
            // Roughly towards the sphere, so that both outcomes are common.
            let d = (center - o + DVec3::new(next(), next(), next()) * 2.0).normalize();
            let radius = 0.1 + next().abs() * 2.0;
            let t_max = if next() > 0.9 {
                f64::INFINITY
            } else {
                next().abs() * 8.0
            };
            let f = o - center;
            let g = |t: f64| (f + t * d).length_squared() - radius * radius;
            // Skip near-ties: an end on the surface, or a tangent ray.
            let perp = f - f.dot(d) * d;
            if g(0.0).abs() < 1e-9
                || (t_max.is_finite() && g(t_max).abs() < 1e-9)
                || (radius * radius - perp.length_squared()).abs() < 1e-9
            {
                continue;
            }
            let expected = nearest(o, d, center, radius, t_max).is_some();
            assert_eq!(
                crosses(o, d, center, radius, t_max),
                expected,
                "{o} {d} {center} {radius} {t_max}"
            );
            checked += 1;
            crossing += usize::from(expected);
        }
        // Both outcomes were exercised, many times.
        assert!(
            checked > 150_000 && crossing > 20_000 && checked - crossing > 20_000,
            "{checked} checked, {crossing} crossing"
        );
    }

    #[test]
    fn nan_and_inf_rays_miss() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let o = DVec3::new(bad, 0.0, -5.0);
            assert_eq!(nearest(o, DVec3::Z, DVec3::ZERO, 1.0, f64::INFINITY), None);
            assert!(!crosses(o, DVec3::Z, DVec3::ZERO, 1.0, f64::INFINITY));
            let d = DVec3::new(0.0, bad, 1.0);
            assert_eq!(
                nearest(
                    DVec3::new(0.0, 0.0, -5.0),
                    d,
                    DVec3::ZERO,
                    1.0,
                    f64::INFINITY
                ),
                None
            );
        }
    }
}
