//! Collapsing the binary tree into the 4-wide one: each wide node takes the children found by
//! opening the interior node with the largest box among the current ones until there are four
//! (Dammertz et al. 2008, §3), and each leaf becomes one SIMD group of [`Bvh::order`].
//!
//! Large trees collapse on rayon's threads: the subtrees below a top part are collapsed apart,
//! each into nodes of its own, and then placed where the one-thread walk would have put them.
//! The wide tree is the same for any thread count: which children a node takes depends only on
//! the binary tree, and the walk's depth-first order fixes every index.

use rayon::prelude::*;

use super::build::BinaryTree;
use super::{GROUP, HOLE, WIDTH, WideNode};
use crate::render::film::{OutOfMemory, reserve, try_buffer};

/// Binary subtrees of at most this many nodes are collapsed by one task; the part of the tree
/// above them by the walk that places them. Small enough for a few dozen tasks a million
/// primitives (stealing evens them out), large enough that a task is worth its start.
const TASK_NODES: usize = 1 << 14;

/// Where leaves' groups go: the order from the group of leaf `first_leaf` on.
struct Out<'a> {
    ids: &'a [u32],
    order: &'a mut [u32],
    first_leaf: usize,
}

/// A binary subtree: its root, the end of its span in the depth-first array (a subtree's nodes
/// are `root..end`), and how many leaves come before it in depth-first order, which places its
/// leaves' groups in [`Bvh::order`].
#[derive(Clone, Copy, Debug)]
struct Subtree {
    root: usize,
    end: usize,
    leaves_before: usize,
}

impl Subtree {
    fn nodes(&self) -> usize {
        self.end - self.root
    }

    /// A full binary tree of `2L − 1` nodes has `L` leaves.
    fn leaves(&self) -> usize {
        self.nodes().div_ceil(2)
    }
}

impl BinaryTree {
    /// The wide tree and the primitive order of the binary tree whose leaves hold `ids` from
    /// their `first`: nodes depth-first from the root at 0, each leaf's primitives one group
    /// of the order (padded with [`HOLE`]; a leaf holds at most a group), leaves in
    /// depth-first order.
    pub(super) fn collapse(&self, ids: &[u32]) -> Result<(Vec<WideNode>, Vec<u32>), OutOfMemory> {
        let root = Subtree {
            root: 0,
            end: self.0.len(),
            leaves_before: 0,
        };
        let groups = root.leaves() * GROUP;
        let mut order = try_buffer(groups, |v| v.resize(groups, HOLE))?;
        // No more wide nodes than binary ones.
        let mut wide = try_buffer(self.0.len(), |_| {})?;
        let whole = |order| Out {
            ids,
            order,
            first_leaf: 0,
        };
        if rayon::current_num_threads() == 1 || root.nodes() <= TASK_NODES {
            self.collapse_into(root, &mut wide, &mut whole(&mut order), &mut None);
            return Ok((wide, order));
        }
        let mut tasks = Vec::new();
        self.find_tasks(root, &mut tasks);
        // Each task's share of the order: its leaves', which follow one another in depth-first
        // order, with the top part's leaves between them.
        let mut shares = Vec::with_capacity(tasks.len());
        let mut rest: &mut [u32] = &mut order;
        let mut at = 0;
        for t in &tasks {
            let (from, to) = (
                t.leaves_before * GROUP,
                (t.leaves_before + t.leaves()) * GROUP,
            );
            let (_, tail) = std::mem::take(&mut rest).split_at_mut(from - at);
            let (share, tail) = tail.split_at_mut(to - from);
            shares.push(share);
            (rest, at) = (tail, to);
        }
        let parts = tasks
            .par_iter()
            .zip(shares.into_par_iter())
            .map(|(&t, share)| {
                let mut part = Vec::new();
                reserve(&mut part, t.nodes())?;
                let mut out = Out {
                    ids,
                    order: share,
                    first_leaf: t.leaves_before,
                };
                self.collapse_into(t, &mut part, &mut out, &mut None);
                Ok(part)
            })
            .collect::<Result<Vec<Vec<WideNode>>, OutOfMemory>>()?;
        let mut parts = parts.into_iter();
        self.collapse_into(
            root,
            &mut wide,
            &mut whole(&mut order),
            &mut Some(&mut parts),
        );
        Ok((wide, order))
    }

    /// The children of the wide node for `tree`, in order: up to four subtrees.
    fn wide_children(&self, tree: Subtree) -> ([Subtree; WIDTH], usize) {
        let mut kids = [tree; WIDTH];
        let mut len = 1;
        if self.0[tree.root].count == 0 {
            let [a, c] = self.halves(tree);
            (kids[0], kids[1], len) = (a, c, 2);
        }
        while len < WIDTH {
            let mut open: Option<(usize, f64)> = None;
            for (pos, k) in kids[..len].iter().enumerate() {
                let area = self.0[k.root].bounds.area();
                if self.0[k.root].count == 0 && open.is_none_or(|(_, best)| area > best) {
                    open = Some((pos, area));
                }
            }
            let Some((pos, _)) = open else {
                break;
            };
            let [a, c] = self.halves(kids[pos]);
            kids.copy_within(pos + 1..len, pos + 2);
            (kids[pos], kids[pos + 1]) = (a, c);
            len += 1;
        }
        (kids, len)
    }

    /// An interior node's two children as subtrees: the first is the next node, and its
    /// subtree, of `2L − 1` nodes for `L` leaves, ends where the second begins.
    fn halves(&self, tree: Subtree) -> [Subtree; 2] {
        let first = Subtree {
            root: tree.root + 1,
            end: self.0[tree.root].first as usize,
            leaves_before: tree.leaves_before,
        };
        let second = Subtree {
            root: first.end,
            end: tree.end,
            leaves_before: first.leaves_before + first.leaves(),
        };
        [first, second]
    }

    /// Appends the wide nodes of `tree` to `wide`, depth-first, indices counted from the start
    /// of `wide`; returns the index of its root. `wide` has room for them all (no more than the
    /// subtree's binary nodes), so no push reallocates. With `parts`, the tasks' nodes (in the
    /// order [`BinaryTree::find_tasks`] listed them) are appended where the walk reaches each
    /// task, their interior children's indices moved by where they now start.
    fn collapse_into(
        &self,
        tree: Subtree,
        wide: &mut Vec<WideNode>,
        out: &mut Out<'_>,
        parts: &mut Option<&mut std::vec::IntoIter<Vec<WideNode>>>,
    ) -> u32 {
        let index = wide.len();
        wide.push(WideNode::EMPTY);
        let (kids, len) = self.wide_children(tree);
        let mut node = WideNode::EMPTY;
        for (lane, &k) in kids[..len].iter().enumerate() {
            let child = self.0[k.root];
            node.set(lane, child.bounds);
            node.valid |= 1 << lane;
            node.first[lane] = if child.count > 0 {
                let (first, count) = (child.first as usize, child.count as usize);
                let at = (k.leaves_before - out.first_leaf) * GROUP;
                out.order[at..at + count].copy_from_slice(&out.ids[first..first + count]);
                // Leaves hold at most MAX_LEAF primitives (checked beside `WideNode`).
                node.count[lane] = count as u8;
                (k.leaves_before * GROUP) as u32
            } else {
                match parts {
                    Some(tasks) if Self::is_task(k) => {
                        let base = wide.len() as u32;
                        // One part a task, met here in the order `find_tasks` listed them.
                        let part = tasks.next().unwrap_or_default();
                        wide.extend(part.into_iter().map(|mut node| {
                            for lane in 0..WIDTH {
                                if node.valid >> lane & 1 == 1 && node.count[lane] == 0 {
                                    node.first[lane] += base;
                                }
                            }
                            node
                        }));
                        base
                    }
                    _ => self.collapse_into(k, wide, out, parts),
                }
            };
        }
        wide[index] = node;
        index as u32
    }

    /// Whether `tree` is collapsed by a task of its own rather than by the walk above.
    fn is_task(tree: Subtree) -> bool {
        tree.nodes() <= TASK_NODES
    }

    /// The tasks below the top part of `tree`, in depth-first order: the order in which
    /// [`BinaryTree::collapse_into`] meets them.
    fn find_tasks(&self, tree: Subtree, tasks: &mut Vec<Subtree>) {
        let (kids, len) = self.wide_children(tree);
        for &k in &kids[..len] {
            if self.0[k.root].count > 0 {
                continue;
            }
            if Self::is_task(k) {
                tasks.push(k);
            } else {
                self.find_tasks(k, tasks);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::bvh::Bvh;
    use crate::render::bvh::deterministic_build::boxes;

    /// Whatever the threads, the wide tree is depth-first (every child after its parent, each
    /// node reached once) and the order holds every primitive once, a leaf's in its group with
    /// holes after them. 200,000 boxes on two threads collapse in tasks.
    #[test]
    fn the_collapse_is_depth_first_and_orders_every_primitive_once() {
        let n = 200_000u32;
        for threads in [1, 2] {
            let bvh = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| Bvh::build(&boxes(n)).unwrap());
            // A full binary tree of L leaves has 2L − 1 nodes, one group of the order a leaf.
            let binary_nodes = 2 * bvh.order.len() / GROUP - 1;
            assert!(binary_nodes > TASK_NODES, "large enough for tasks");
            let mut reached = vec![0u8; bvh.nodes.len()];
            let mut seen = vec![0u8; n as usize];
            reached[0] = 1;
            for (index, node) in bvh.nodes.iter().enumerate() {
                assert_eq!(reached[index], 1, "node {index} reached once");
                for lane in (0..WIDTH).filter(|&l| node.valid >> l & 1 == 1) {
                    let first = node.first[lane] as usize;
                    if node.count[lane] == 0 {
                        assert!(first > index, "a child follows its parent");
                        reached[first] += 1;
                        continue;
                    }
                    assert_eq!(first % GROUP, 0, "a leaf starts a group");
                    let group = &bvh.order[first..first + GROUP];
                    let count = node.count[lane] as usize;
                    for &id in &group[..count] {
                        seen[id as usize] += 1;
                    }
                    assert!(group[count..].iter().all(|&id| id == HOLE));
                }
            }
            assert!(seen.iter().all(|&s| s == 1), "every primitive once");
            assert_eq!(bvh.order.len() % GROUP, 0);
        }
    }
}
