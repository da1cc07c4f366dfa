//! Lights in the queue renderer: OpenGL fixed-function attenuation, spot cone and Blinn-Phong.
//!
//! The equation (issue 3; the OpenGL 2.1 specification §2.14.1, "Lighting"): positional lights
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
    pub spot_exponent: f32,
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
    #[inline]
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
                    cos_a.max(0.0).powf(self.spot_exponent)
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
