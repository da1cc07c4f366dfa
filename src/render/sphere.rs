//! Ray/sphere intersection for the queue renderer: f32 data, robust f64 arithmetic.
//!
//! The quadratic is the stable form of Ray Tracing Gems ch. 7 ("Precision Improvements for
//! Ray/Sphere Intersection", Haines, Günther, Akenine-Möller 2019): the discriminant from the
//! perpendicular offset (Hearn & Baker) and the near root as `c/q`. It is evaluated in f64 from
//! the f32 inputs because f32 still cancels catastrophically in `c = f·f − r²` when the ray starts
//! near a huge sphere (`shared/NUMERICS.md`); in f64, `f = o − center` is exact for f32 inputs.
//! Every comparison is written so that NaN fails it: rays with NaN or infinite components miss.

use glam::{DVec3, Vec3};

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
    let (t0, t1) = roots(o, d, center, radius)?;
    if t0 > 0.0 && t0 < t_max {
        Some(t0)
    } else if t1 > 0.0 && t1 < t_max {
        Some(t1)
    } else {
        None
    }
}

/// Whether the segment `(0, t_max)` of the ray crosses the sphere's surface at least once.
#[inline(always)]
pub fn crosses(o: DVec3, d: DVec3, center: DVec3, radius: f64, t_max: f64) -> bool {
    nearest(o, d, center, radius, t_max).is_some()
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

/// The hit point at `t`, re-projected onto the sphere in f64 (`p = c + r·normalize(p − c)`,
/// NUMERICS.md), then rounded to f32.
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

    #[test]
    fn nan_and_inf_rays_miss() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let o = DVec3::new(bad, 0.0, -5.0);
            assert_eq!(nearest(o, DVec3::Z, DVec3::ZERO, 1.0, f64::INFINITY), None);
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
