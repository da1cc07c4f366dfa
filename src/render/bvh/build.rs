//! Building the hierarchy: top-down binned-SAH splits (object-median splits below
//! [`SAH_DEPTH`] and where centroids coincide) into a binary tree flattened depth-first, leaves
//! moved onto group boundaries, then collapsed into the 4-wide tree. Every buffer is reserved
//! fallibly.

use glam::DVec3;

use super::{Aabb, BINS, Bvh, GROUP, HOLE, MAX_LEAF, SAH_DEPTH, WIDTH, WideNode};
use crate::render::film::{OutOfMemory, try_buffer};

/// A node of the binary tree the builder makes: a leaf holds `count > 0` primitives from
/// `first`; an interior node's first child is the next node and its second child is `first`.
#[derive(Clone, Copy, Debug)]
struct BinaryNode {
    bounds: Aabb,
    first: u32,
    count: u32,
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
    /// Every buffer is reserved fallibly: [`OutOfMemory`] rather than an abort.
    pub fn build_keyed<K: Ord>(boxes: &[Aabb], key: impl Fn(u32) -> K) -> Result<Bvh, OutOfMemory> {
        let n = boxes.len();
        let mut order: Vec<u32> = try_buffer(n, |v| v.extend(0..n as u32))?;
        let mut nodes = Vec::new();
        let mut copies = 0;
        if !boxes.is_empty() {
            let centroids: Vec<DVec3> = try_buffer(n, |v| {
                v.extend(
                    boxes
                        .iter()
                        .map(|b| (b.min.as_dvec3() + b.max.as_dvec3()) * 0.5),
                )
            })?;
            // A binary tree over n leaves has at most 2n − 1 nodes: no push reallocates.
            let mut binary = BinaryTree(try_buffer(2 * n, |_| {})?);
            let input = Input {
                boxes,
                centroids: &centroids,
                key: &key,
            };
            binary.build_node(&input, &mut order, 0, 0, &mut copies)?;
            order = binary.align_leaves(&order)?;
            // No more wide nodes than binary ones.
            nodes = try_buffer(binary.0.len(), |_| {})?;
            binary.collapse(0, &mut nodes);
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

/// The binary tree the builder makes, flattened depth-first.
struct BinaryTree(Vec<BinaryNode>);

impl BinaryTree {
    /// Builds the node for `items` (a slice of `order` starting at `offset`) and returns its index.
    fn build_node<K: Ord>(
        &mut self,
        input: &Input<'_, K, impl Fn(u32) -> K>,
        items: &mut [u32],
        offset: usize,
        depth: u32,
        copies: &mut u64,
    ) -> Result<usize, OutOfMemory> {
        let (boxes, centroids) = (input.boxes, input.centroids);
        let bounds = items
            .iter()
            .fold(Aabb::EMPTY, |a, &i| a.union(boxes[i as usize]));
        let index = self.0.len();
        self.0.push(BinaryNode {
            bounds,
            first: offset as u32,
            count: items.len() as u32,
        });
        if items.len() <= MAX_LEAF {
            return Ok(index);
        }
        // Centroid bounds pick the axis.
        let (cmin, cmax) = items.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), &i| (lo.min(centroids[i as usize]), hi.max(centroids[i as usize])),
        );
        let extent = cmax - cmin;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mut items = items;
        if !(extent[axis] > 0.0) {
            let kept = keep_first_copies(items, input.key);
            *copies += (items.len() - kept) as u64;
            items = &mut items[..kept];
            self.0[index].count = kept as u32;
            if kept <= MAX_LEAF {
                return Ok(index);
            }
        }
        let sah = if !(extent[axis] > 0.0) || depth >= SAH_DEPTH {
            // All centroids coincide (no split separates them), or the tree is deep enough that
            // balance matters more than cost.
            None
        } else {
            sah_split(
                boxes,
                centroids,
                items,
                axis,
                cmin[axis],
                extent[axis],
                bounds,
            )?
        };
        let mid = match sah {
            Some(mid) => mid,
            None if items.len() <= MAX_LEAF => return Ok(index),
            None => {
                // Object median: sort along the axis, ties by index, so it is deterministic
                // (and the order total, so the unstable sort, which needs no buffer, serves).
                items.sort_unstable_by(|&a, &b| {
                    centroids[a as usize][axis]
                        .total_cmp(&centroids[b as usize][axis])
                        .then(a.cmp(&b))
                });
                items.len() / 2
            }
        };
        let (left, right) = items.split_at_mut(mid);
        self.build_node(input, left, offset, depth + 1, copies)?;
        let second = self.build_node(input, right, offset + mid, depth + 1, copies)?;
        let node = &mut self.0[index];
        node.first = second as u32;
        node.count = 0;
        Ok(index)
    }

    /// Moves every leaf to start at a multiple of [`GROUP`], so that its primitives are one
    /// SIMD group; returns the new order, with [`HOLE`] in the padding. Leaves come in
    /// increasing `first` order in the depth-first array, so the order of primitives is kept.
    fn align_leaves(&mut self, order: &[u32]) -> Result<Vec<u32>, OutOfMemory> {
        let mut aligned = try_buffer(order.len() + order.len() / 2 + GROUP, |_| {})?;
        for node in &mut self.0 {
            if node.count > 0 {
                let first = node.first as usize;
                node.first = aligned.len() as u32;
                aligned
                    .try_reserve(node.count as usize + GROUP)
                    .map_err(|_| OutOfMemory {
                        bytes: 4 * (aligned.len() as u64 + GROUP as u64),
                    })?;
                aligned.extend_from_slice(&order[first..first + node.count as usize]);
                aligned.resize(aligned.len().next_multiple_of(GROUP), HOLE);
            }
        }
        Ok(aligned)
    }

    /// The children of binary node `b`, as an interior node's two children.
    fn children(&self, b: usize) -> [usize; 2] {
        [b + 1, self.0[b].first as usize]
    }

    /// Appends the wide node for the binary subtree at `b` (and its descendants) to `wide`,
    /// returning its index. Its children are found by opening the interior node with the
    /// largest box among the current ones until there are four (Dammertz et al. 2008, §3).
    fn collapse(&self, b: usize, wide: &mut Vec<WideNode>) -> u32 {
        let index = wide.len();
        wide.push(WideNode::EMPTY);
        let mut kids: Vec<usize> = if self.0[b].count > 0 {
            vec![b]
        } else {
            self.children(b).to_vec()
        };
        while kids.len() < WIDTH {
            let mut open: Option<(usize, f64)> = None;
            for (pos, &k) in kids.iter().enumerate() {
                let area = self.0[k].bounds.area();
                if self.0[k].count == 0 && open.is_none_or(|(_, best)| area > best) {
                    open = Some((pos, area));
                }
            }
            let Some((pos, _)) = open else {
                break;
            };
            let [a, c] = self.children(kids[pos]);
            kids[pos] = a;
            kids.insert(pos + 1, c);
        }
        let mut node = WideNode::EMPTY;
        for (lane, &k) in kids.iter().enumerate() {
            let child = self.0[k];
            for axis in 0..3 {
                node.min[axis][lane] = child.bounds.min[axis];
                node.max[axis][lane] = child.bounds.max[axis];
            }
            node.valid |= 1 << lane;
            if child.count > 0 {
                node.first[lane] = child.first;
                node.count[lane] = child.count;
            } else {
                node.first[lane] = self.collapse(k, wide);
            }
        }
        wide[index] = node;
        index as u32
    }
}

/// What the build reads of the primitives.
struct Input<'a, K, F: Fn(u32) -> K> {
    boxes: &'a [Aabb],
    centroids: &'a [DVec3],
    /// Equal for exact copies.
    key: &'a F,
}

/// Moves the first of each run of equal keys to the front of `items`, in increasing index
/// order, and returns how many there are: the primitives to keep.
fn keep_first_copies<K: Ord>(items: &mut [u32], key: impl Fn(u32) -> K) -> usize {
    // The common case, every item a copy of one, in one pass.
    let first = items.iter().copied().min().unwrap_or(0);
    if items.iter().all(|&i| key(i) == key(first)) {
        items[0] = first;
        return 1;
    }
    items.sort_unstable_by(|&a, &b| key(a).cmp(&key(b)).then(a.cmp(&b)));
    let mut kept = 0;
    for i in 0..items.len() {
        if kept == 0 || key(items[i]) != key(items[kept - 1]) {
            items[kept] = items[i];
            kept += 1;
        }
    }
    items[..kept].sort_unstable();
    kept
}

/// The SIMD groups `n` primitives fill: the cost of testing them.
fn groups(n: usize) -> f64 {
    n.div_ceil(GROUP) as f64
}

/// The binned-SAH split of `items` along `axis`: partitions `items` and returns the split
/// position, or `None` when a leaf is cheaper (cost model: traversal 1, each group of primitives 1).
fn sah_split(
    boxes: &[Aabb],
    centroids: &[DVec3],
    items: &mut [u32],
    axis: usize,
    cmin: f64,
    extent: f64,
    bounds: Aabb,
) -> Result<Option<usize>, OutOfMemory> {
    let bin_of = |i: u32| {
        let b = ((centroids[i as usize][axis] - cmin) / extent * BINS as f64) as usize;
        b.min(BINS - 1)
    };
    let mut counts = [0usize; BINS];
    let mut bin_boxes = [Aabb::EMPTY; BINS];
    for &i in items.iter() {
        let b = bin_of(i);
        counts[b] += 1;
        bin_boxes[b] = bin_boxes[b].union(boxes[i as usize]);
    }
    // Cost of splitting after each bin, from prefix and suffix sweeps.
    let mut best = (f64::INFINITY, 0usize);
    let mut right_area = [0.0; BINS];
    let mut right_count = [0usize; BINS];
    let (mut acc, mut n) = (Aabb::EMPTY, 0);
    for b in (1..BINS).rev() {
        acc = acc.union(bin_boxes[b]);
        n += counts[b];
        right_area[b] = acc.area();
        right_count[b] = n;
    }
    let (mut acc, mut n) = (Aabb::EMPTY, 0);
    for b in 0..BINS - 1 {
        acc = acc.union(bin_boxes[b]);
        n += counts[b];
        if n == 0 || right_count[b + 1] == 0 {
            continue;
        }
        let cost = acc.area() * groups(n) + right_area[b + 1] * groups(right_count[b + 1]);
        if cost < best.0 {
            best = (cost, b);
        }
    }
    let total = bounds.area();
    let split_cost = 1.0 + best.0 / total;
    if !(best.0 < f64::INFINITY) || (items.len() <= MAX_LEAF && !(split_cost < groups(items.len())))
    {
        return Ok(None);
    }
    // Partition: bins 0..=best go left, stable order otherwise (deterministic).
    let mut left: Vec<u32> = try_buffer(items.len(), |_| {})?;
    let mut right: Vec<u32> = try_buffer(items.len(), |_| {})?;
    for &i in items.iter() {
        if bin_of(i) <= best.1 {
            left.push(i);
        } else {
            right.push(i);
        }
    }
    let mid = left.len();
    items[..mid].copy_from_slice(&left);
    items[mid..].copy_from_slice(&right);
    Ok(Some(mid))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keep_first_copies_sorts_and_keeps_the_earliest() {
        let mut items = [9, 4, 7, 1, 3];
        // Keys: 9 → 0, 4 → 1, 7 → 1, 1 → 0, 3 → 2.
        let key = |i: u32| [0, 0, 9, 2, 1, 9, 9, 1, 9, 0][i as usize];
        let kept = keep_first_copies(&mut items, key);
        assert_eq!(&items[..kept], &[1, 3, 4]);
        let mut same = [5, 2, 8];
        assert_eq!(keep_first_copies(&mut same, |_| 0), 1);
        assert_eq!(same[0], 2);
    }
}
