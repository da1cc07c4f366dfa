//! Building the hierarchy: top-down SAH splits (`split.rs`; object-median splits below
//! [`SAH_DEPTH`] and where centroids coincide) into a binary tree flattened depth-first, leaves
//! moved onto group boundaries, then collapsed into the 4-wide tree (`collapse.rs`). Every buffer
//! is reserved fallibly.

use rayon::prelude::*;

use super::split::{Prim, SMALL_SPLIT, Summary, Work, sah_split, small_split};
use super::{Aabb, Bvh, MAX_LEAF, SAH_DEPTH};
use crate::render::film::{OutOfMemory, try_buffer};

/// A node of the binary tree the builder makes: a leaf holds `count > 0` primitives from
/// `first`; an interior node's first child is the next node and its second child is `first`.
#[derive(Clone, Copy, Debug)]
pub(super) struct BinaryNode {
    pub(super) bounds: Aabb,
    pub(super) first: u32,
    pub(super) count: u32,
}

impl Bvh {
    /// Builds the hierarchy over the given primitive boxes, or [`OutOfMemory`].
    pub fn build(boxes: &[Aabb]) -> Result<Bvh, OutOfMemory> {
        Bvh::build_keyed(boxes, |i| i)
    }

    /// Builds the hierarchy over the given primitive boxes, leaving out each primitive whose
    /// `key` equals an earlier one's where centroids coincide. No split can separate primitives
    /// with one centroid, so without this ten million copies of one sphere would make one leaf
    /// that every ray tests in full; the earliest copy is kept, so what is drawn is as written
    /// first. Scenes without coinciding centroids pay nothing.
    /// Every buffer is reserved fallibly: [`OutOfMemory`] rather than an abort. The tree
    /// depends only on the boxes and keys, never on the threads that build it.
    pub fn build_keyed<K: Ord>(
        boxes: &[Aabb],
        key: impl Fn(u32) -> K + Sync,
    ) -> Result<Bvh, OutOfMemory> {
        let n = boxes.len();
        let mut order: Vec<u32> = Vec::new();
        let mut nodes = Vec::new();
        let mut copies = 0;
        if !boxes.is_empty() {
            // Filled on rayon's threads: in a fresh process, first touching these pages is
            // most of their cost, and the threads take their page faults side by side.
            let mut prims = map_buffer(boxes, |i, &b| Prim::new(b, i as u32))?;
            let mut scratch = map_buffer(&prims, |_, &p| p)?;
            let mut bins: Vec<u8> = try_buffer(n, |v| v.resize(n, 0))?;
            // A binary tree over n leaves has at most 2n − 1 nodes: no push reallocates.
            let mut binary = BinaryTree(try_buffer(2 * n, |_| {})?);
            // Unions are exact: any grouping of the chunks gives the same summary.
            let summary = if n >= PARALLEL_ITEMS {
                prims
                    .par_chunks(PARALLEL_ITEMS)
                    .map(Summary::of)
                    .reduce(|| Summary::EMPTY, Summary::union)
            } else {
                Summary::of(&prims)
            };
            let mut work = Work::root(&mut prims, &mut scratch, &mut bins);
            copies = binary.build_node(&key, &mut work, summary)?;
            drop(scratch);
            let ids = map_buffer(&prims, |_, p| p.id())?;
            drop(prims);
            (nodes, order) = binary.collapse(&ids)?;
        }
        let single_leaf = if boxes.len() <= MAX_LEAF {
            boxes.len() as u32
        } else {
            0
        };
        Ok(Bvh {
            nodes,
            order,
            single_leaf,
            copies,
        })
    }
}

/// `items` mapped by `f` (with each one's index) into a fallibly reserved vector, on rayon's
/// threads where there are enough items to pay for them (the vector is filled in place).
fn map_buffer<T: Sync, U: Send>(
    items: &[T],
    f: impl Fn(usize, &T) -> U + Sync + Send,
) -> Result<Vec<U>, OutOfMemory> {
    try_buffer(items.len(), |v| {
        if items.len() >= PARALLEL_ITEMS {
            v.par_extend(items.par_iter().enumerate().map(|(i, t)| f(i, t)));
        } else {
            v.extend(items.iter().enumerate().map(|(i, t)| f(i, t)));
        }
    })
}

/// Subtrees of at least this many primitives, near the root, build their halves on two
/// threads, and inputs of as many fill the builder's buffers on rayon's threads: below it a
/// task costs more than it saves.
const PARALLEL_ITEMS: usize = 1 << 13;

/// How deep in the tree halves still build in parallel: deep enough for two tasks a thread
/// (stealing evens out halves of unequal work), at most 2^4 tasks, and no deeper, since each
/// level's right halves are built apart and copied into place. The tree is the same at any
/// depth: only where its nodes are built changes.
fn parallel_depth() -> u32 {
    let threads = rayon::current_num_threads();
    if threads <= 1 {
        0
    } else {
        (threads.next_power_of_two().trailing_zeros() + 1).min(4)
    }
}

/// The binary tree the builder makes, flattened depth-first.
pub(super) struct BinaryTree(pub(super) Vec<BinaryNode>);

impl BinaryTree {
    /// Builds the node for `work.items` and its subtree, appended depth-first; returns how
    /// many primitives it left out as copies.
    /// `summary` is `work.items`' box and centroid bounds, which the parent's split knows.
    fn build_node<K: Ord>(
        &mut self,
        key: &(impl Fn(u32) -> K + Sync),
        work: &mut Work<'_>,
        summary: Summary,
    ) -> Result<u64, OutOfMemory> {
        let (bounds, cmin, cmax) = (summary.bounds(), summary.centres.lo, summary.centres.hi);
        let index = self.0.len();
        self.0.push(BinaryNode {
            bounds,
            first: work.offset as u32,
            count: work.items.len() as u32,
        });
        if work.items.len() <= MAX_LEAF {
            work.leaf();
            return Ok(0);
        }
        // Centroid bounds pick the axis.
        let extent = cmax - cmin;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mut copies = 0;
        if !(extent[axis] > 0.0) {
            let kept = keep_first_copies(work.items, key);
            copies = (work.items.len() - kept) as u64;
            work.truncate(kept);
            self.0[index].count = kept as u32;
            // The box of what is kept: a copy left out may have had a larger one.
            self.0[index].bounds = work
                .items
                .iter()
                .fold(Aabb::EMPTY, |b, p| b.union(p.bounds()));
            if kept <= MAX_LEAF {
                work.leaf();
                return Ok(copies);
            }
        }
        let sah = if !(extent[axis] > 0.0) || work.depth >= SAH_DEPTH {
            // All centroids coincide (no split separates them), or the tree is deep enough that
            // balance matters more than cost.
            None
        } else if work.items.len() <= SMALL_SPLIT {
            Some(small_split(work, axis))
        } else {
            sah_split(work, axis, cmin[axis], extent[axis], bounds)
        };
        let (mid, left_summary, right_summary) = match sah {
            Some(split) => split,
            None if work.items.len() <= MAX_LEAF => {
                work.leaf();
                return Ok(copies);
            }
            None => {
                // Object median: sort along the axis, ties by index, so it is deterministic
                // (and the order total, so the unstable sort, which needs no buffer, serves).
                work.items.sort_unstable_by(|a, b| {
                    a.centroid()[axis]
                        .total_cmp(&b.centroid()[axis])
                        .then(a.id().cmp(&b.id()))
                });
                let mid = work.items.len() / 2;
                let (l, r) = work.items.split_at(mid);
                (mid, Summary::of(l), Summary::of(r))
            }
        };
        let parallel = work.items.len() >= PARALLEL_ITEMS && work.depth < parallel_depth();
        let (mut left, mut right) = work.split(mid);
        let second = if parallel {
            // The right half into a tree of its own, appended after the left half: the same
            // depth-first array as building one after the other.
            let (l, r) = rayon::join(
                || self.build_node(key, &mut left, left_summary),
                || {
                    let mut tree = BinaryTree(try_buffer(2 * right.items.len(), |_| {})?);
                    let copies = tree.build_node(key, &mut right, right_summary)?;
                    Ok::<_, OutOfMemory>((tree, copies))
                },
            );
            let (tree, right_copies) = r?;
            copies += l? + right_copies;
            let second = self.0.len();
            self.0.extend(tree.0.into_iter().map(|mut node| {
                if node.count == 0 {
                    node.first += second as u32;
                }
                node
            }));
            second
        } else {
            copies += self.build_node(key, &mut left, left_summary)?;
            let second = self.0.len();
            copies += self.build_node(key, &mut right, right_summary)?;
            second
        };
        // The children's union rather than the box of every item: copies left out below
        // would otherwise stay in it (and a refit, which sees only what is kept, would differ).
        let bounds = self.0[index + 1].bounds.union(self.0[second].bounds);
        let node = &mut self.0[index];
        node.bounds = bounds;
        node.first = second as u32;
        node.count = 0;
        Ok(copies)
    }
}

/// Moves the first of each run of equal keys to the front of `items`, in increasing index
/// order, and returns how many there are: the primitives to keep.
fn keep_first_copies<K: Ord>(items: &mut [Prim], key: impl Fn(u32) -> K) -> usize {
    // The common case, every item a copy of one, in one pass.
    let first = items.iter().map(|p| p.id()).min().unwrap_or(0);
    if items.iter().all(|p| key(p.id()) == key(first)) {
        let at = items.iter().position(|p| p.id() == first).unwrap_or(0);
        items.swap(0, at);
        return 1;
    }
    items.sort_unstable_by(|a, b| key(a.id()).cmp(&key(b.id())).then(a.id().cmp(&b.id())));
    let mut kept = 0;
    for i in 0..items.len() {
        if kept == 0 || key(items[i].id()) != key(items[kept - 1].id()) {
            items[kept] = items[i];
            kept += 1;
        }
    }
    items[..kept].sort_unstable_by_key(|p| p.id());
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keep_first_copies_sorts_and_keeps_the_earliest() {
        let prims = |ids: &[u32]| -> Vec<Prim> {
            ids.iter().map(|&id| Prim::new(Aabb::EMPTY, id)).collect()
        };
        let ids = |p: &[Prim]| p.iter().map(|p| p.id()).collect::<Vec<_>>();
        let mut items = prims(&[9, 4, 7, 1, 3]);
        // Keys: 9 → 0, 4 → 1, 7 → 1, 1 → 0, 3 → 2.
        let key = |i: u32| [0, 0, 9, 2, 1, 9, 9, 1, 9, 0][i as usize];
        let kept = keep_first_copies(&mut items, key);
        assert_eq!(ids(&items[..kept]), [1, 3, 4]);
        let mut same = prims(&[5, 2, 8]);
        assert_eq!(keep_first_copies(&mut same, |_| 0), 1);
        assert_eq!(same[0].id(), 2);
    }
}
