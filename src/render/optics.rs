//! Mirror reflection and Snell refraction directions (f32, for the queue renderer).

use glam::Vec3;

/// The mirror direction of `d` about the normal `n` (either orientation): `d − 2(d·n)n`.
#[inline]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// The refracted direction of the unit direction `d` through a surface with unit normal `n`
/// (either orientation), with `eta = n1/n2`; `None` on total internal reflection.
///
/// Snell's law in vector form (pbrt-v4 `Refract`): with `n_f` facing the incoming ray,
/// `cos_i = −d·n_f`, `k = 1 − η²(1 − cos_i²)`; `k < 0` is total internal reflection, else
/// `t = η·d + (η·cos_i − √k)·n_f`.
#[inline]
pub fn refract(d: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let n_f = if d.dot(n) < 0.0 { n } else { -n };
    let cos_i = -d.dot(n_f);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if k < 0.0 {
        return None;
    }
    Some((eta * d + (eta * cos_i - k.sqrt()) * n_f).normalize())
}
