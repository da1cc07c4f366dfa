//! Where secondary rays start: robust origin offsets and shadow-ray limits, with no absolute
//! epsilon anywhere, so scaling a scene by 2^k scales every spawned origin by exactly 2^k.

use glam::Vec3;

use crate::scene::Epsilon;

/// The fraction of the distance to a positional light that a light ray covers: `1 − 2^-16`.
///
/// Relative, like pbrt-v4's `ShadowEpsilon` (`1 − 1e-4`), so that a light lying on a surface is
/// not shadowed by that surface; 2^-16 is about 100 f32 ulps, far above the error of the
/// distance, and a power of two keeps the limit scale invariant.
pub const SHADOW_T_FACTOR: f32 = 1.0 - 1.0 / 65536.0;

/// How secondary-ray origins leave a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Spawn {
    /// From the hit point's error bound (pbrt-v4 `OffsetRayOrigin`).
    Auto,
    /// A fixed distance along the normal (the user's `epsilon`).
    Fixed(f32),
}

impl From<Epsilon> for Spawn {
    fn from(e: Epsilon) -> Self {
        match e {
            Epsilon::Auto => Spawn::Auto,
            Epsilon::Fixed(e) => Spawn::Fixed(e as f32),
        }
    }
}

/// pbrt-v4 `OffsetRayOrigin` (src/pbrt/ray.h): move `p` along `n` by `d = |n|·error` to the side
/// `w` leaves towards, then round each moved component one more float away, so the rounding of
/// the addition cannot pull the origin back inside the error box.
#[inline(always)]
pub fn offset_ray_origin(p: Vec3, error: Vec3, n: Vec3, w: Vec3) -> Vec3 {
    let d = n.abs().dot(error);
    let mut offset = d * n;
    if w.dot(n) < 0.0 {
        offset = -offset;
    }
    let mut po = p + offset;
    for i in 0..3 {
        if offset[i] > 0.0 {
            po[i] = po[i].next_up();
        } else if offset[i] < 0.0 {
            po[i] = po[i].next_down();
        }
    }
    po
}

/// The origin of a ray leaving the surface point `p` (normal `n`, error bound `error`) in
/// direction `w`.
#[inline(always)]
pub fn spawn_origin(spawn: Spawn, p: Vec3, error: Vec3, n: Vec3, w: Vec3) -> Vec3 {
    match spawn {
        Spawn::Auto => offset_ray_origin(p, error, n, w),
        Spawn::Fixed(e) => {
            if w.dot(n) < 0.0 {
                p - e * n
            } else {
                p + e * n
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_goes_to_the_side_of_w_and_scales_exactly() {
        let p = Vec3::new(1.5, -2.25, 3.0);
        let e = Vec3::splat(1e-6);
        let n = Vec3::new(0.0, 1.0, 0.0);
        let up = offset_ray_origin(p, e, n, Vec3::Y);
        let down = offset_ray_origin(p, e, n, -Vec3::Y);
        assert!(up.y > p.y && down.y < p.y);
        assert_eq!((up.x, up.z), (p.x, p.z));
        let k = 2f32.powi(12);
        assert_eq!(offset_ray_origin(p * k, e * k, n, Vec3::Y), up * k);
    }
}
