//! A cut of the tree by a region (a batch's shaft, a tile's frustum): the subtrees and leaves
//! whose boxes meet it, gathered once, so that each ray of the batch starts its walk there
//! instead of at the root. The gathering descends while the cut stays within
//! [`MAX_ENTRIES`]; where the region meets few leaves the cut is those leaves, and a ray tests a
//! handful of boxes; where it meets many, the rays still skip the levels above the cut, which
//! every one of them would walk. A cut is conservative — a subtree is left out only when its
//! box is surely outside the region — so a ray inside the region meets everything in it that it
//! meets in the tree, and a subtree's box holds every box below it.

use super::{Bvh, Frustum, Shaft, WIDTH, WideNode};

/// Most entries in a cut: four nodes' lanes, tested by each ray before it walks below them.
pub const MAX_ENTRIES: usize = 16;
/// Most nodes the gathering visits: it stops descending there (a region that meets many
/// boxes), and the cut is what it has reached.
const MAX_VISITS: usize = 48;

/// The entries of a cut, four to a node. A lane holds a subtree's root like a `WideNode`'s
/// child: a node's index where `count` is 0, else a leaf. Entries are stored last visited
/// first, so that the walk, which pushes a node's lanes in order and pops the last, visits them
/// in the tree walk's depth-first order.
#[derive(Clone, Debug)]
pub struct Cut {
    pub(super) nodes: [WideNode; MAX_ENTRIES / WIDTH],
    pub(super) entries: usize,
}

impl Default for Cut {
    fn default() -> Self {
        Cut {
            nodes: [WideNode::EMPTY; MAX_ENTRIES / WIDTH],
            entries: 0,
        }
    }
}

impl Cut {
    /// The nodes holding the entries.
    #[inline(always)]
    pub(super) fn nodes(&self) -> &[WideNode] {
        &self.nodes[..self.entries.div_ceil(WIDTH)]
    }

    /// Entries that are subtrees rather than leaves.
    pub fn subtrees(&self) -> usize {
        (0..self.entries)
            .filter(|&e| self.nodes[e / WIDTH].count[e % WIDTH] == 0)
            .count()
    }

    fn push(&mut self, node: &WideNode, lane: usize) {
        let (k, slot) = (self.entries / WIDTH, self.entries % WIDTH);
        let into = &mut self.nodes[k];
        if slot == 0 {
            *into = WideNode::EMPTY;
        }
        for axis in 0..3 {
            into.min[axis][slot] = node.min[axis][lane];
            into.max[axis][slot] = node.max[axis][lane];
        }
        into.first[slot] = node.first[lane];
        into.count[slot] = node.count[lane];
        into.valid |= 1 << slot;
        self.entries += 1;
    }
}

/// An entry while gathering: lane `lane` of node `node`, and whether it is final (a leaf, or a
/// subtree whose children would not fit).
#[derive(Clone, Copy, Default)]
struct Entry {
    node: u32,
    lane: u8,
    done: bool,
}

impl Bvh {
    /// The cut of the tree by the shaft: see `Bvh::cut_where`.
    pub fn gather(&self, shaft: &Shaft, cut: &mut Cut) -> bool {
        self.cut_where(|node| shaft.overlaps(node), cut)
    }

    /// The cut of the tree by the frustum: see `Bvh::cut_where`.
    pub fn gather_frustum(&self, frustum: &Frustum, cut: &mut Cut) -> bool {
        self.cut_where(|node| frustum.overlaps(node), cut)
    }

    /// Cuts the tree where `overlaps` (a lane mask per node, conservative) keeps boxes:
    /// starting from the root's children, each pass replaces every subtree entry by its
    /// children that `overlaps` keeps, where they fit within [`MAX_ENTRIES`], until nothing
    /// changes or [`MAX_VISITS`] nodes have been visited; level by level, so that the cut
    /// goes down evenly. A node's children take its place in the walk's order (lanes from
    /// the last), so the cut stays in depth-first order. `false` (and no cut) for a tree of
    /// one node or one leaf, which the walk handles as cheaply ([`Bvh::has_inner_nodes`]).
    fn cut_where(&self, overlaps: impl Fn(&WideNode) -> u32, cut: &mut Cut) -> bool {
        cut.entries = 0;
        if !self.has_inner_nodes() {
            return false;
        }
        let mut entries = [Entry::default(); MAX_ENTRIES];
        // Replaces entries[at] by the lanes of `node` in `mask`, in visit order; `false` if
        // they do not fit.
        let expand = |entries: &mut [Entry; MAX_ENTRIES], len: &mut usize, at: usize, node: u32| {
            let mask = overlaps(&self.nodes[node as usize]);
            let k = mask.count_ones() as usize;
            if *len - 1 + k > MAX_ENTRIES {
                return false;
            }
            entries.copy_within(at + 1..*len, at + k);
            let n = &self.nodes[node as usize];
            // The walk visits the last lane met first.
            let mut lanes = mask;
            for slot in (at..at + k).rev() {
                let lane = lanes.trailing_zeros();
                lanes &= lanes - 1;
                entries[slot] = Entry {
                    node,
                    lane: lane as u8,
                    done: n.count[lane as usize] != 0,
                };
            }
            *len = *len - 1 + k;
            true
        };
        // The root, as a subtree entry of its own that always expands (at most four lanes).
        let mut len = 1;
        let _ = expand(&mut entries, &mut len, 0, 0);
        let mut visits = 1;
        loop {
            let mut changed = false;
            let mut at = 0;
            while at < len {
                let e = entries[at];
                if e.done {
                    at += 1;
                    continue;
                }
                if visits == MAX_VISITS {
                    break;
                }
                visits += 1;
                let child = self.nodes[e.node as usize].first[usize::from(e.lane)];
                let before = len;
                if expand(&mut entries, &mut len, at, child) {
                    changed = true;
                    // Past the children: the next pass takes them.
                    at += len + 1 - before;
                } else {
                    entries[at].done = true;
                    at += 1;
                }
            }
            if !changed || visits == MAX_VISITS {
                break;
            }
        }
        for e in entries[..len].iter().rev() {
            cut.push(&self.nodes[e.node as usize], usize::from(e.lane));
        }
        true
    }
}
