//! The pinhole camera: a pixel and a sample index to an eye-ray direction, in f64.
//!
//! Both renderers use it, so they sample the same positions. Directions are computed without the
//! eye's position: the queue renderer's eye is the origin of its camera-relative frame.

use glam::DVec3;

use crate::scene::Camera;

/// The plastic number, the R2 sequence's generator (Roberts 2018, "The unreasonable effectiveness
/// of quasirandom sequences"): `g` is the real root of `x³ = x + 1`.
const PLASTIC: f64 = 1.324_717_957_244_746;

/// Offset of sample `index` inside its pixel, in [0, 1)².
///
/// The R2 low-discrepancy sequence `frac(½ + i·(1/g, 1/g²))` (Roberts 2018): deterministic,
/// well spread for any sample count, and sample 0 is the pixel centre (½, ½).
pub fn sample_offset(index: u32) -> (f64, f64) {
    let i = f64::from(index);
    let a1 = 1.0 / PLASTIC;
    let a2 = 1.0 / (PLASTIC * PLASTIC);
    (frac(0.5 + a1 * i), frac(0.5 + a2 * i))
}

/// The fractional part of a non-negative `x` below 2^63. A cast instead of `f64::fract`, which
/// is a libm `trunc` call on baseline x86-64; a signed one, which is one instruction where the
/// unsigned one is a branchy sequence.
#[inline]
fn frac(x: f64) -> f64 {
    x - (x as i64) as f64
}

/// A right-handed pinhole camera with a vertical field of view.
#[derive(Clone, Debug)]
pub struct PinholeCamera {
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    /// tan(fov/2): half the image height at distance 1.
    tan_half: f64,
    /// width / height.
    aspect: f64,
    /// `2/height`: pixel pitch on the screen at unit distance, before `tan_half`.
    sy: f64,
}

impl PinholeCamera {
    /// The camera for an image of `width × height` pixels.
    ///
    /// `forward = normalize(look_at − eye)`, `right = normalize(forward × up)`,
    /// `up' = right × forward` (the basis of GLU's `gluLookAt`).
    pub fn new(camera: &Camera, width: u32, height: u32) -> Self {
        let forward = (camera.look_at - camera.eye).normalize();
        let right = forward.cross(camera.up).normalize();
        let up = right.cross(forward);
        PinholeCamera {
            forward,
            right,
            up,
            tan_half: (camera.fov.to_radians() * 0.5).tan(),
            aspect: f64::from(width) / f64::from(height),
            sy: 2.0 / f64::from(height),
        }
    }

    /// The unit direction through pixel `(x, y)` (from the top-left) at sample `sample`.
    pub fn direction(&self, x: u32, y: u32, sample: u32) -> DVec3 {
        self.direction_unnormalized(x, y, sample).normalize()
    }

    /// The direction through the sample, at unit distance along `forward` (not unit length).
    #[inline]
    pub fn direction_unnormalized(&self, x: u32, y: u32, sample: u32) -> DVec3 {
        let (ox, oy) = sample_offset(sample);
        self.toward(f64::from(x) + ox, f64::from(y) + oy)
    }

    /// The direction through the point `(x, y)` of the image, in pixels from its top-left
    /// corner, at unit distance along `forward`.
    #[inline]
    pub fn toward(&self, x: f64, y: f64) -> DVec3 {
        // Screen coordinates at unit distance: x in [−aspect, aspect] to the right, y in
        // [−1, 1] upwards, both scaled by tan(fov/2); pixels are square (pitch 2/height).
        let u = (x * self.sy - self.aspect) * self.tan_half;
        let v = (1.0 - y * self.sy) * self.tan_half;
        self.forward + u * self.right + v * self.up
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_zero_is_the_pixel_centre() {
        assert_eq!(sample_offset(0), (0.5, 0.5));
        for i in 0..64 {
            let (x, y) = sample_offset(i);
            assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
        }
    }

    #[test]
    fn centre_of_an_odd_image_looks_forward() {
        let cam = Camera::default();
        let c = PinholeCamera::new(&cam, 3, 3);
        let d = c.direction(1, 1, 0);
        assert!((d - DVec3::Z).length() < 1e-15);
        // Top-left pixel looks up and to the left (right-handed, looking along +z with y up:
        // right = z × y = −x).
        let tl = c.direction(0, 0, 0);
        assert!(tl.y > 0.0 && tl.x > 0.0);
    }
}
