//! Walking the tree: a ray's slab test against a node's four boxes at once, and the walk that
//! visits the leaves a ray meets, near to far or in a fixed order, from the root or from a cut.

use glam::{Vec3, Vec3A, Vec4};

use super::{Bvh, Cut, WideNode};
use crate::render::sphere::gamma32;

/// Traversal stack entries. The wide tree is no deeper than the binary one (at most 72 levels,
/// see [`super::SAH_DEPTH`]), and each node visit pops one entry and pushes at most four; a walk
/// starts with at most [`super::cut::MAX_ENTRIES`] = 16 entries, so the stack holds at most
/// `16 + 3 · 72 = 232` entries.
const STACK: usize = 256;

/// A ray prepared for box tests.
#[derive(Clone, Copy, Debug)]
pub struct BoxRay {
    o: Vec3A,
    inv_d: Vec3A,
}

impl BoxRay {
    /// From a finite origin and direction.
    ///
    /// A zero direction component would give an infinite inverse and `0 · ∞ = NaN` for an
    /// origin on a slab; `f32::MAX` with the same sign instead keeps every product a number, so
    /// the vector min/max below never see NaN (their NaN rules differ between SSE and scalar
    /// code). The test stays conservative: a ray parallel to a slab it lies outside of gets a
    /// finite positive entry distance instead of +∞, so at worst a box is visited needlessly.
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        // SSE min and max map ±∞ (from ±0) to ±f32::MAX and leave every finite inverse alone.
        let inv = Vec3A::ONE / Vec3A::from(d);
        BoxRay {
            o: o.into(),
            inv_d: inv.min(Vec3A::splat(f32::MAX)).max(Vec3A::splat(-f32::MAX)),
        }
    }

    /// Which of the node's four boxes the ray meets within `(0, t_max)` (bit `i` for lane `i`),
    /// and each box's entry distance. Conservative: the far distance is widened by `1 + 2γ(3)`
    /// to cover the rounding of the slab distances (pbrt-v4 `Bounds3::IntersectP`); widening
    /// after taking the minimum over the axes is the same, as rounding is monotonic.
    #[inline(always)]
    fn hits4(&self, node: &WideNode, t_max: f32) -> (u32, Vec4) {
        let slab = |axis: usize| {
            let o = Vec4::splat(self.o[axis]);
            let inv = Vec4::splat(self.inv_d[axis]);
            let t0 = (node.min[axis] - o) * inv;
            let t1 = (node.max[axis] - o) * inv;
            (t0.min(t1), t0.max(t1))
        };
        let (nx, fx) = slab(0);
        let (ny, fy) = slab(1);
        let (nz, fz) = slab(2);
        let enter = nx.max(ny).max(nz).max(Vec4::ZERO);
        let exit = (fx.min(fy).min(fz) * (1.0 + 2.0 * gamma32(3))).min(Vec4::splat(t_max));
        (enter.cmple(exit).bitmask() & u32::from(node.valid), enter)
    }
}

/// A child waiting on the traversal stack, with the distance at which the ray enters its box.
#[derive(Clone, Copy, Debug, Default)]
struct Pending {
    first: u32,
    count: u32,
    enter: f32,
}

/// The traversal's stack, kept by the caller so that its `STACK` entries are not zeroed again
/// for every ray.
#[derive(Clone, Debug)]
pub struct TraversalStack([Pending; STACK]);

impl Default for TraversalStack {
    fn default() -> Self {
        TraversalStack([Pending::default(); STACK])
    }
}

/// What a leaf visit tells the traversal.
pub enum Visit {
    /// Keep going, considering only hits closer than this.
    Continue(f32),
    /// Stop the traversal.
    Stop,
}

impl Bvh {
    /// Whether a cut (`cut.rs`) can save anything: a tree of one node (or one leaf) is walked
    /// as cheaply as a list of its leaves.
    pub fn has_inner_nodes(&self) -> bool {
        self.single_leaf == 0 && self.nodes.len() >= 2
    }

    /// Visits, near to far, the leaves whose boxes the ray meets within the current limit.
    /// `leaf(first, count)` tests primitives `first..first + count` (in [`Bvh::order`]).
    #[inline]
    pub fn traverse(
        &self,
        ray: &BoxRay,
        t_max: f32,
        stack: &mut TraversalStack,
        leaf: impl FnMut(usize, usize) -> Visit,
    ) {
        self.walk::<true>(ray, t_max, None, stack, leaf);
    }

    /// Visits, in no particular (but a fixed) order, the leaves whose boxes the ray meets within
    /// `t_max`: for shadow rays, which need every crossing or any blocker, not the nearest.
    #[inline]
    pub fn traverse_any_order(
        &self,
        ray: &BoxRay,
        t_max: f32,
        stack: &mut TraversalStack,
        leaf: impl FnMut(usize, usize) -> Visit,
    ) {
        self.walk::<false>(ray, t_max, None, stack, leaf);
    }

    /// The walk: [`Bvh::traverse`] when `NEAR_FIRST`, else [`Bvh::traverse_any_order`], from
    /// the root or from a cut of the tree by a region holding the ray ([`Cut`]), whose
    /// entries are, like a node's children, boxes to test before going below them. From a
    /// cut, the any-order walk visits the same leaves in the same order, less those outside the
    /// region.
    #[inline(always)]
    pub(crate) fn walk<const NEAR_FIRST: bool>(
        &self,
        ray: &BoxRay,
        t_max: f32,
        cut: Option<&Cut>,
        stack: &mut TraversalStack,
        mut leaf: impl FnMut(usize, usize) -> Visit,
    ) {
        if self.single_leaf > 0 {
            let _ = leaf(0, self.single_leaf as usize);
            return;
        }
        if self.nodes.is_empty() {
            return;
        }
        let mut limit = t_max;
        let stack = &mut stack.0;
        let mut sp = 0usize;
        match cut {
            None => push_met::<NEAR_FIRST>(ray, stack, &mut sp, 0, &self.nodes[0], limit),
            // All the cut's entries sorted together, as one node's children are.
            Some(cut) => {
                for node in cut.nodes() {
                    push_met::<NEAR_FIRST>(ray, stack, &mut sp, 0, node, limit);
                }
            }
        }
        while sp > 0 {
            sp -= 1;
            let entry = stack[sp];
            // A hit found since this child was pushed may now lie before its box.
            if NEAR_FIRST && entry.enter > limit {
                continue;
            }
            if entry.count == 0 {
                let (node, base) = (&self.nodes[entry.first as usize], sp);
                push_met::<NEAR_FIRST>(ray, stack, &mut sp, base, node, limit);
                continue;
            }
            match leaf(entry.first as usize, entry.count as usize) {
                Visit::Continue(t) => limit = t,
                Visit::Stop => return,
            }
        }
    }
}

/// Pushes the lanes of `node` the ray meets within `limit`. Near first: nearest last, so that
/// it is popped first (an insertion sort above `base`; equal distances keep lane order, so the
/// order is deterministic).
#[inline(always)]
fn push_met<const NEAR_FIRST: bool>(
    ray: &BoxRay,
    stack: &mut [Pending; STACK],
    sp: &mut usize,
    base: usize,
    node: &WideNode,
    limit: f32,
) {
    let (mut mask, enter) = ray.hits4(node, limit);
    // As an array: indexing the vector by a variable lane goes through a jump table.
    let enter = enter.to_array();
    while mask != 0 {
        let lane = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        let entry = Pending {
            first: node.first[lane],
            count: u32::from(node.count[lane]),
            enter: enter[lane & 3],
        };
        let mut at = *sp;
        if NEAR_FIRST {
            while at > base && stack[at - 1].enter < entry.enter {
                stack[at] = stack[at - 1];
                at -= 1;
            }
        }
        stack[at] = entry;
        *sp += 1;
    }
}
