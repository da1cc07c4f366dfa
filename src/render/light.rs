//! Lights in the queue renderer: OpenGL fixed-function attenuation, spot cone and Blinn-Phong.
//!
//! The equation (the OpenGL 2.1 specification §2.14.1, "Lighting"): positional lights
//! attenuate by `1/(kc + kl·d + kq·d²)`; a spot light contributes 0 outside its cone and
//! `max(dir_to_point·axis, 0)^exponent` inside; directional lights have `att = spot = 1`.

use glam::Vec3;

/// A light, camera-relative, in f32.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedLight {
    /// Position (positional lights), or the direction *towards* the light (directional).
    pub position: Vec3,
    /// Whether the light is infinitely far away.
    pub directional: bool,
    /// Attenuation `(kc, kl, kq)`; `(1, 0, 0)` for directional lights.
    pub attenuation: Vec3,
    /// `1/kc` when `kl = kq = 0`: the attenuation without a division per sample (bit-identical,
    /// as `kc + 0·d + 0·d² = kc`).
    pub constant_attenuation: Option<f32>,
    /// Spot axis (unit), used when `spot_cos_cutoff` is `Some`.
    pub spot_axis: Vec3,
    /// Cosine of the cone's half-angle; `None` for no cone (point lights, cutoff 180).
    pub spot_cos_cutoff: Option<f32>,
    /// Spot exponent.
    pub spot_exponent: Exponent,
    /// Ambient intensity.
    pub ambient: Vec3,
    /// Diffuse intensity.
    pub diffuse: Vec3,
    /// Specular intensity.
    pub specular: Vec3,
    /// Whether `ambient` is not zero (adding its zero product would change nothing).
    pub has_ambient: bool,
    /// Whether `specular` is not zero.
    pub has_specular: bool,
}

/// An exponent of the lighting equation (`GL_SHININESS`, `GL_SPOT_EXPONENT`), prepared for
/// raising cosines in `[0, 1]` to it.
///
/// Whole exponents, the usual case (OpenGL takes any value in [0, 128] for both, and scenes
/// mostly give whole numbers), are done by square-and-multiply, inline: `powf` is a libm call,
/// and around it the caller must save every live vector register (all are caller-saved in the
/// System V ABI). The result is within γ(n − 1) ≈ `(n − 1)·u` relative of the exact power
/// (u = 2^-24: each multiply adds a rounding, and each squaring doubles the error already
/// there), 3.5e-6 for n = 60. That is far below what an 8-bit channel shows; the unit test
/// checks the bound, and the reference renderer's f64 `powf` the images.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exponent {
    /// A whole exponent up to [`Exponent::MAX_WHOLE`].
    Whole(u32),
    /// Any other exponent, raised by `powf`.
    Real(f32),
}

impl Exponent {
    /// The largest exponent taken as whole. The error bound grows with `n` (6.1e-5 relative at
    /// 1024, a sixtieth of an 8-bit step at most); past it `powf`, correctly rounded to within
    /// an ulp, is worth its cost. Scenes rarely go past OpenGL's 128.
    pub const MAX_WHOLE: u32 = 1024;
    /// Exponents below `2^FIXED_STEPS` are raised in that many steps, unrolled.
    const FIXED_STEPS: u32 = 8;

    /// The exponent `e`.
    pub fn new(e: f32) -> Self {
        if e >= 0.0 && e <= Self::MAX_WHOLE as f32 && e.fract() == 0.0 {
            Exponent::Whole(e as u32)
        } else {
            Exponent::Real(e)
        }
    }

    /// `x` raised to the exponent. `x^0` is 1 for every `x`, as with `powf`.
    #[inline(always)]
    pub fn raise(self, x: f32) -> f32 {
        match self {
            // Exponents below 2^8 (OpenGL's range and a little beyond) in a fixed eight
            // steps, which the compiler unrolls: each bit's test is then a branch of its own,
            // which a predictor learns for a material's exponent, where a loop's one test of
            // every bit is a pattern (40 = 101000b) that it often misses. The steps past the
            // top bit multiply nothing in, so the products are the same.
            Exponent::Whole(n) if n < 1 << Self::FIXED_STEPS => {
                square_and_multiply(x, n, Self::FIXED_STEPS)
            }
            Exponent::Whole(n) => square_and_multiply(x, n, u32::BITS - n.leading_zeros()),
            Exponent::Real(e) => x.powf(e),
        }
    }
}

/// `x^n` by square-and-multiply over the low `steps` bits of `n` (all of its bits).
#[inline(always)]
fn square_and_multiply(x: f32, n: u32, steps: u32) -> f32 {
    let mut base = x;
    let mut acc = 1.0;
    for bit in 0..steps {
        if n >> bit & 1 == 1 {
            acc *= base;
        }
        base *= base;
    }
    acc
}

/// The light as seen from a surface point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit direction from the point to the light.
    pub l: Vec3,
    /// Distance to the light (infinite for directional lights).
    pub distance: f32,
    /// `att · spot`.
    pub factor: f32,
}

impl PreparedLight {
    /// [`PreparedLight::constant_attenuation`] for the attenuation `(kc, kl, kq)`.
    pub fn constant_attenuation(attenuation: Vec3) -> Option<f32> {
        (attenuation.y == 0.0 && attenuation.z == 0.0).then(|| 1.0 / attenuation.x)
    }

    /// Direction, distance and `att · spot` at the point `p`.
    #[inline(always)]
    pub fn sample(&self, p: Vec3) -> LightSample {
        if self.directional {
            return LightSample {
                l: self.position,
                distance: f32::INFINITY,
                factor: 1.0,
            };
        }
        let to_light = self.position - p;
        let distance = to_light.length();
        let l = to_light * distance.recip();
        let att = match self.constant_attenuation {
            Some(att) => att,
            None => {
                let [kc, kl, kq] = self.attenuation.to_array();
                1.0 / (kc + kl * distance + kq * distance * distance)
            }
        };
        let spot = match self.spot_cos_cutoff {
            None => 1.0,
            Some(cos_cutoff) => {
                let cos_a = (-l).dot(self.spot_axis);
                if cos_a < cos_cutoff {
                    0.0
                } else {
                    self.spot_exponent.raise(cos_a.max(0.0))
                }
            }
        };
        LightSample {
            l,
            distance,
            factor: att * spot,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_exponents_stay_within_their_rounding_bound() {
        let u = f64::from(f32::EPSILON) / 2.0;
        // γ(n − 1) = (n − 1)u / (1 − (n − 1)u): each rounding's error is raised to the power of
        // the squarings after it, n − 1 in all (Higham, "Accuracy and Stability of Numerical
        // Algorithms", §3.1); so 0 for n = 0 and 1, where the result is exact.
        let gamma = |k: u32| f64::from(k) * u / (1.0 - f64::from(k) * u);
        for n in [
            0u32,
            1,
            2,
            3,
            7,
            40,
            60,
            128,
            255,
            256,
            1000,
            Exponent::MAX_WHOLE,
        ] {
            let e = Exponent::new(n as f32);
            assert_eq!(e, Exponent::Whole(n));
            // A grid over [0, 1], and the cosines just below 1 where high powers stay large.
            let grid = (0..=200).map(|k| k as f32 / 200.0);
            let near_one = (0..=200).map(|k| 1.0 - k as f32 * 2f32.powi(-18));
            for x in grid.chain(near_one) {
                let exact = f64::from(x).powi(n as i32);
                let got = f64::from(e.raise(x));
                // Below f32's normal range the relative bound no longer holds.
                let bound = gamma(n.saturating_sub(1)) * exact + f64::from(f32::MIN_POSITIVE);
                assert!((got - exact).abs() <= bound, "{x}^{n}: {got} vs {exact}");
            }
        }
        assert_eq!(Exponent::Whole(0).raise(0.0), 1.0, "0^0 is 1, as with powf");
        assert_eq!(Exponent::Whole(5).raise(0.0), 0.0);
    }

    #[test]
    fn other_exponents_use_powf() {
        assert_eq!(Exponent::new(2.5), Exponent::Real(2.5));
        assert_eq!(Exponent::new(-1.0), Exponent::Real(-1.0));
        assert_eq!(Exponent::new(1e9), Exponent::Real(1e9));
        let limit = Exponent::MAX_WHOLE as f32;
        assert_eq!(Exponent::new(limit), Exponent::Whole(Exponent::MAX_WHOLE));
        assert_eq!(Exponent::new(limit + 1.0), Exponent::Real(limit + 1.0));
        assert!(matches!(Exponent::new(f32::NAN), Exponent::Real(e) if e.is_nan()));
        assert_eq!(Exponent::new(2.5).raise(0.25), 0.25f32.powf(2.5));
    }
}
