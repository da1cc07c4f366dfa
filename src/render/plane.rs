//! Ray/plane intersection for the queue renderer: f32 data, f64 arithmetic, NaN-safe.
//!
//! `t = (offset − n·o) / (n·d)`. A ray parallel to the plane (`n·d = ±0`) or a NaN `t` is a
//! miss, never a NaN hit; hit points are re-projected onto the plane because for tilted planes
//! the raw `o + t·d` lies below it about half the time.

use glam::{DVec3, Vec3};

use super::sphere::{SurfacePoint, gamma32, gamma64};

/// The ray parameter of the crossing in `(0, t_max)`, or `None`.
#[inline(always)]
pub fn hit(o: DVec3, d: DVec3, normal: DVec3, offset: f64, t_max: f64) -> Option<f64> {
    let denom = normal.dot(d);
    if denom == 0.0 {
        return None;
    }
    let t = (offset - normal.dot(o)) / denom;
    // NaN fails both comparisons.
    if t > 0.0 && t < t_max { Some(t) } else { None }
}

/// Whether the segment `(0, t_max)` of the ray crosses the plane: [`hit`]'s test without its
/// division (the shadow-ray test). `t = num/denom` lies in `(0, t_max)` iff `num` and `denom`
/// are nonzero with the same sign and `|num| < t_max·|denom|`; the two forms can differ only
/// where `t` rounds to `t_max`, or underflows to 0.
#[inline(always)]
pub fn crosses(o: DVec3, d: DVec3, normal: DVec3, offset: f64, t_max: f64) -> bool {
    let denom = normal.dot(d);
    let num = offset - normal.dot(o);
    // NaN fails every comparison.
    let same_side = (num > 0.0 && denom > 0.0) || (num < 0.0 && denom < 0.0);
    same_side && num.abs() < t_max * denom.abs()
}

/// The hit point at `t`, re-projected onto the plane in f64, then rounded to f32.
///
/// Error bound as for spheres (see [`super::sphere::surface_point`]): `γ32(4)·|p_i|` for the
/// rounding to f32 plus `γ64(16)·(|offset| + |p|∞)` for the f64 arithmetic.
pub fn surface_point(o: DVec3, d: DVec3, t: f64, normal: DVec3, offset: f64) -> SurfacePoint {
    let raw = o + t * d;
    // Project along the normal onto n·p = offset. `normal` is unit to f32 precision, so not
    // dividing by n·n leaves a residual 2^-23 times the (already tiny) raw residual.
    let p64 = raw - (normal.dot(raw) - offset) * normal;
    let p = p64.as_vec3();
    let far = (offset.abs() + p64.abs().max_element()) as f32;
    SurfacePoint {
        p,
        n: normal.as_vec3(),
        error: gamma32(4) * p.abs() + Vec3::splat(gamma64(16) as f32 * far),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crosses_agrees_with_hit() {
        let n = DVec3::new(0.3, 0.9, -0.2).normalize();
        for i in 0..2000 {
            let a = f64::from(i) * 0.7;
            let o = DVec3::new(a.sin() * 3.0, (a * 1.3).cos() * 3.0, (a * 0.4).sin());
            let d = DVec3::new((a * 2.1).cos(), (a * 0.9).sin(), (a * 1.7).cos()).normalize();
            for t_max in [0.5, 2.0, 10.0, f64::INFINITY] {
                let t = (0.4 - n.dot(o)) / n.dot(d);
                if (t - t_max).abs() < 1e-9 {
                    continue;
                }
                assert_eq!(
                    crosses(o, d, n, 0.4, t_max),
                    hit(o, d, n, 0.4, t_max).is_some()
                );
            }
        }
        assert!(!crosses(DVec3::Y, DVec3::X, DVec3::Y, 0.0, f64::INFINITY));
        assert!(!crosses(
            DVec3::Y,
            DVec3::new(f64::NAN, -1.0, 0.0),
            DVec3::Y,
            0.0,
            5.0
        ));
        assert!(crosses(DVec3::Y, -DVec3::Y, DVec3::Y, 0.0, 5.0));
        assert!(!crosses(DVec3::Y, -DVec3::Y, DVec3::Y, 0.0, 0.5));
    }

    #[test]
    fn parallel_and_nan_rays_miss() {
        let n = DVec3::Y;
        assert_eq!(
            hit(DVec3::new(0.0, 1.0, 0.0), DVec3::X, n, 0.0, f64::INFINITY),
            None
        );
        assert_eq!(
            hit(DVec3::new(0.0, 1.0, 0.0), -DVec3::X, n, 0.0, f64::INFINITY),
            None
        );
        // Origin on the plane, direction in it: 0/0.
        assert_eq!(hit(DVec3::ZERO, DVec3::X, n, 0.0, f64::INFINITY), None);
        let nan = DVec3::new(f64::NAN, -1.0, 0.0);
        assert_eq!(
            hit(DVec3::new(0.0, 1.0, 0.0), nan, n, 0.0, f64::INFINITY),
            None
        );
        assert_eq!(
            hit(DVec3::new(0.0, 1.0, 0.0), -DVec3::Y, n, 0.0, f64::INFINITY),
            Some(1.0)
        );
    }

    #[test]
    fn tilted_plane_points_are_reprojected() {
        let n = DVec3::new(1.0, 2.0, 3.0).normalize();
        let n32 = n.as_vec3().as_dvec3();
        let o = DVec3::new(0.3, 5.0, -2.0);
        for i in 0..200 {
            let a = f64::from(i) * 0.1;
            let d = DVec3::new(a.sin(), -1.0, a.cos()).normalize();
            if let Some(t) = hit(o, d, n32, 0.7, f64::INFINITY) {
                let sp = surface_point(o, d, t, n32, 0.7);
                let res = (n32.dot(sp.p.as_dvec3()) - 0.7).abs();
                let bound = n32.abs().dot(sp.error.as_dvec3());
                assert!(res <= bound, "{res} > {bound}");
            }
        }
    }
}
