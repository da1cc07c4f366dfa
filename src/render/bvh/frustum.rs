//! A tile's frustum: the eye rays through a rectangle of the image, which all start at the eye
//! (the origin of the camera-relative frame), lie in the cone of the four planes through the
//! eye and the rectangle's sides. A node's box is outside it when its corner least far along a
//! side's outward normal is beyond that side, by more than the widening: `2^-16` of the
//! corner's distance in angle, far more than the rounding of an eye ray's direction (computed in
//! f64, rounded to f32 and normalised in f32: a few units of 2^-24). The node's side of each test
//! is bounded by `γ(5)`.

use glam::{DVec3, Vec4};

use super::WideNode;
use crate::render::sphere::gamma32;

/// How far the sides are widened, as an angle.
const WIDEN: f32 = 1.0 / 65536.0;

/// The cone of eye rays through a rectangle of the image.
#[derive(Clone, Copy, Debug)]
pub struct Frustum {
    /// The sides' outward normals (unit length, to f32 precision), x, y and z by lane: side `k`
    /// in lane `k`.
    normal: [[f32; 3]; 4],
}

impl Frustum {
    /// The cone through the directions toward the rectangle's corners, in order around it.
    pub fn through(corners: [DVec3; 4]) -> Frustum {
        let inside: DVec3 = corners.iter().sum();
        let normal = std::array::from_fn(|k| {
            let n = corners[k].cross(corners[(k + 1) % 4]).normalize_or_zero();
            let n = if n.dot(inside) > 0.0 { -n } else { n };
            n.as_vec3().to_array()
        });
        Frustum { normal }
    }

    /// Which of the node's four boxes may meet the cone (bit `i` for lane `i`).
    #[inline]
    pub(super) fn overlaps(&self, node: &WideNode) -> u32 {
        // The farthest a point of each box can be from the eye, bounded by the sum over the
        // axes of the larger of |min| and |max|.
        let far = (0..3)
            .map(|a| node.min[a].abs().max(node.max[a].abs()))
            .fold(Vec4::ZERO, |acc, x| acc + x);
        let mut out = Vec4::ZERO.cmpne(Vec4::ZERO);
        for n in &self.normal {
            // The box's corner least far along the normal, and its reach along it.
            let mut reach = Vec4::ZERO;
            let mut size = Vec4::ZERO;
            for (a, &na) in n.iter().enumerate() {
                let q = if na > 0.0 { node.min[a] } else { node.max[a] };
                let p = q * na;
                reach += p;
                size += p.abs();
            }
            let slack = size * gamma32(5) + far * WIDEN;
            out |= (reach - slack).cmpgt(Vec4::ZERO);
        }
        !out.bitmask() & u32::from(node.valid)
    }
}
