//! A list of leaves: those of the tree whose boxes meet a region (a batch's shaft, a tile's
//! frustum), gathered once, in the order the walk visits leaves, so that each ray of the batch
//! tests a few boxes instead of walking the tree from the root. A list is conservative — a leaf
//! is left out only when its box is surely outside the region — so a ray inside the region
//! meets everything in the list that it meets in the tree.

use super::{BoxRay, Bvh, Frustum, Pending, Shaft, TraversalStack, Visit, WIDTH, WideNode};

/// Most leaves in a list: past it the walk, which culls by the ray's own box tests, costs less
/// than testing every leaf's box.
pub const MAX_LEAVES: usize = 16;
/// Most nodes the gathering visits before it gives up (a region that meets many boxes).
const MAX_VISITS: usize = 48;

/// The leaves of a region, four to a node in the order the walk would visit them.
#[derive(Clone, Debug)]
pub struct LeafList {
    nodes: [WideNode; MAX_LEAVES / WIDTH],
    leaves: usize,
}

impl Default for LeafList {
    fn default() -> Self {
        LeafList {
            nodes: [WideNode::EMPTY; MAX_LEAVES / WIDTH],
            leaves: 0,
        }
    }
}

impl LeafList {
    fn push(&mut self, node: &WideNode, lane: usize) -> bool {
        if self.leaves == MAX_LEAVES {
            return false;
        }
        let (k, slot) = (self.leaves / WIDTH, self.leaves % WIDTH);
        let list = &mut self.nodes[k];
        if slot == 0 {
            *list = WideNode::EMPTY;
        }
        for axis in 0..3 {
            list.min[axis][slot] = node.min[axis][lane];
            list.max[axis][slot] = node.max[axis][lane];
        }
        list.first[slot] = node.first[lane];
        list.count[slot] = node.count[lane];
        list.valid |= 1 << slot;
        self.leaves += 1;
        true
    }

    /// Visits, in the list's order (the any-order walk's), the listed leaves whose boxes the
    /// ray meets within the current limit, which starts at `t_max` and is what the last visit
    /// returned.
    #[inline(always)]
    pub fn traverse(&self, ray: &BoxRay, t_max: f32, mut leaf: impl FnMut(usize, usize) -> Visit) {
        let mut limit = t_max;
        for node in &self.nodes[..self.leaves.div_ceil(WIDTH)] {
            let (mut mask, _) = ray.hits4(node, limit);
            while mask != 0 {
                let lane = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let count = usize::from(node.count[lane]);
                match leaf(node.first[lane] as usize, count) {
                    Visit::Continue(t) => limit = t,
                    Visit::Stop => return,
                }
            }
        }
    }
}

impl Bvh {
    /// Lists the leaves whose boxes may meet the shaft: see [`Bvh::gather_where`].
    pub fn gather(&self, shaft: &Shaft, stack: &mut TraversalStack, list: &mut LeafList) -> bool {
        self.gather_where(|node| shaft.overlaps(node), stack, list)
    }

    /// Lists the leaves whose boxes may meet the frustum: see [`Bvh::gather_where`].
    pub fn gather_frustum(
        &self,
        frustum: &Frustum,
        stack: &mut TraversalStack,
        list: &mut LeafList,
    ) -> bool {
        self.gather_where(|node| frustum.overlaps(node), stack, list)
    }

    /// Lists the leaves whose boxes `overlaps` keeps (a lane mask per node, conservative), in
    /// the order [`Bvh::traverse_any_order`] visits leaves; `false` when there are more than
    /// [`MAX_LEAVES`], or finding them takes too long, or a list would save nothing
    /// ([`Bvh::has_inner_nodes`]).
    fn gather_where(
        &self,
        overlaps: impl Fn(&WideNode) -> u32,
        stack: &mut TraversalStack,
        list: &mut LeafList,
    ) -> bool {
        list.leaves = 0;
        if !self.has_inner_nodes() {
            return false;
        }
        // Children met, as their node and lane: pushed in lane order and popped last first,
        // as the walk does; a visit pushes at most four, so the walk's stack bound holds.
        let stack = &mut stack.0;
        let mut sp = 0;
        let mut visits = 0;
        let mut current = 0usize;
        loop {
            visits += 1;
            if visits > MAX_VISITS {
                return false;
            }
            let node = &self.nodes[current];
            let mut mask = overlaps(node);
            while mask != 0 {
                let lane = mask.trailing_zeros();
                mask &= mask - 1;
                stack[sp] = Pending {
                    first: current as u32,
                    count: lane,
                    enter: 0.0,
                };
                sp += 1;
            }
            loop {
                if sp == 0 {
                    return true;
                }
                sp -= 1;
                let Pending { first, count, .. } = stack[sp];
                let (node, lane) = (&self.nodes[first as usize], count as usize);
                if node.count[lane] == 0 {
                    current = node.first[lane] as usize;
                    break;
                }
                if !list.push(node, lane) {
                    return false;
                }
            }
        }
    }
}
