//! Building the hierarchy: top-down binned-SAH splits, exact ones for nodes of a few
//! primitives ([`small_split`]) (object-median splits below
//! [`SAH_DEPTH`] and where centroids coincide) into a binary tree flattened depth-first, leaves
//! moved onto group boundaries, then collapsed into the 4-wide tree. Every buffer is reserved
//! fallibly.

use glam::{DVec3, Vec3A};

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
            let mut prims: Vec<Prim> = try_buffer(n, |v| {
                v.extend(boxes.iter().enumerate().map(|(i, &b)| Prim {
                    bounds: b,
                    id: i as u32,
                }))
            })?;
            let mut scratch: Vec<Prim> = try_buffer(n, |v| v.extend_from_slice(&prims))?;
            let mut bins: Vec<u8> = try_buffer(n, |v| v.resize(n, 0))?;
            // A binary tree over n leaves has at most 2n − 1 nodes: no push reallocates.
            let mut binary = BinaryTree(try_buffer(2 * n, |_| {})?);
            let summary = Summary::of(&prims);
            let mut work = Work {
                items: &mut prims,
                scratch: &mut scratch,
                bins: &mut bins,
                offset: 0,
                depth: 0,
                home: true,
            };
            copies = binary.build_node(&key, &mut work, summary)?;
            drop(scratch);
            let ids: Vec<u32> = try_buffer(n, |v| v.extend(prims.iter().map(|p| p.id)))?;
            drop(prims);
            order = binary.align_leaves(&ids)?;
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

/// A primitive as the builder moves it: its box and its index, together, so that every pass
/// over a node's primitives reads memory in order rather than gathering by index.
#[derive(Clone, Copy, Debug)]
struct Prim {
    bounds: Aabb,
    id: u32,
}

impl Prim {
    /// The box's centre in f64 (exact: the sum of two f32 values halved).
    #[inline]
    fn centroid(&self) -> DVec3 {
        (self.bounds.min.as_dvec3() + self.bounds.max.as_dvec3()) * 0.5
    }
}

/// A node's primitives and the buffers of the same length that its split works in.
struct Work<'a> {
    items: &'a mut [Prim],
    /// Where a partition writes before copying back.
    scratch: &'a mut [Prim],
    /// Each primitive's SAH bin.
    bins: &'a mut [u8],
    /// Where `items` starts in the whole order.
    offset: usize,
    depth: u32,
    /// Whether `items` lies in the primitives' own buffer (a partition writes into the other
    /// buffer, which then holds the items: no copy back).
    home: bool,
}

impl Work<'_> {
    /// The first `mid` primitives and the rest, each with its share of the buffers.
    fn split(&mut self, mid: usize) -> (Work<'_>, Work<'_>) {
        let (li, ri) = self.items.split_at_mut(mid);
        let (ls, rs) = self.scratch.split_at_mut(mid);
        let (lb, rb) = self.bins.split_at_mut(mid);
        let depth = self.depth + 1;
        (
            Work {
                items: li,
                scratch: ls,
                bins: lb,
                offset: self.offset,
                depth,
                home: self.home,
            },
            Work {
                items: ri,
                scratch: rs,
                bins: rb,
                offset: self.offset + mid,
                depth,
                home: self.home,
            },
        )
    }

    /// Keeps only the first `n` items (and as much of the buffers).
    fn truncate(&mut self, n: usize) {
        self.items = &mut std::mem::take(&mut self.items)[..n];
        self.scratch = &mut std::mem::take(&mut self.scratch)[..n];
        self.bins = &mut std::mem::take(&mut self.bins)[..n];
    }

    /// Ends the node as a leaf: its items go back to the primitives' own buffer, where the
    /// order is read from.
    fn leaf(&mut self) {
        if !self.home {
            self.scratch.copy_from_slice(self.items);
        }
    }
}

/// A node's box and its centroids' bounds, each a pair of SIMD vectors, so that adding a
/// primitive is four vector operations. Centroids are kept doubled, as `min + max` of the box
/// in f32: binning needs only their order and spread, and every summary computes them the
/// same way.
#[derive(Clone, Copy, Debug)]
struct Summary {
    lo: Vec3A,
    hi: Vec3A,
    cmin: Vec3A,
    cmax: Vec3A,
}

impl Summary {
    const EMPTY: Summary = Summary {
        lo: Vec3A::splat(f32::INFINITY),
        hi: Vec3A::splat(f32::NEG_INFINITY),
        cmin: Vec3A::splat(f32::INFINITY),
        cmax: Vec3A::splat(f32::NEG_INFINITY),
    };

    #[inline(always)]
    fn add(&mut self, p: &Prim) {
        let (lo, hi) = (Vec3A::from(p.bounds.min), Vec3A::from(p.bounds.max));
        self.lo = self.lo.min(lo);
        self.hi = self.hi.max(hi);
        let c = lo + hi;
        self.cmin = self.cmin.min(c);
        self.cmax = self.cmax.max(c);
    }

    fn union(self, o: Summary) -> Summary {
        Summary {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
            cmin: self.cmin.min(o.cmin),
            cmax: self.cmax.max(o.cmax),
        }
    }

    fn bounds(&self) -> Aabb {
        Aabb {
            min: self.lo.into(),
            max: self.hi.into(),
        }
    }

    fn of(items: &[Prim]) -> Summary {
        let mut s = Summary::EMPTY;
        items.iter().for_each(|p| s.add(p));
        s
    }
}

/// Subtrees of at least this many primitives, near the root, build their halves on two
/// threads: below it a task costs more than it saves.
const PARALLEL_ITEMS: usize = 1 << 13;

/// How deep in the tree halves still build in parallel: 2^4 tasks cover any core count this
/// machine class has, and the nodes of each parallel half are copied once per level.
const PARALLEL_DEPTH: u32 = 4;

/// The binary tree the builder makes, flattened depth-first.
struct BinaryTree(Vec<BinaryNode>);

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
        let (bounds, cmin, cmax) = (summary.bounds(), summary.cmin, summary.cmax);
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
                .fold(Aabb::EMPTY, |b, p| b.union(p.bounds));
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
                        .then(a.id.cmp(&b.id))
                });
                let mid = work.items.len() / 2;
                let (l, r) = work.items.split_at(mid);
                (mid, Summary::of(l), Summary::of(r))
            }
        };
        let parallel = work.items.len() >= PARALLEL_ITEMS && work.depth < PARALLEL_DEPTH;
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
        // At most four children, in order: an array, not a vector allocated per node.
        let mut kids = [0usize; WIDTH];
        let mut len = if self.0[b].count > 0 {
            kids[0] = b;
            1
        } else {
            kids[..2].copy_from_slice(&self.children(b));
            2
        };
        while len < WIDTH {
            let mut open: Option<(usize, f64)> = None;
            for (pos, &k) in kids[..len].iter().enumerate() {
                let area = self.0[k].bounds.area();
                if self.0[k].count == 0 && open.is_none_or(|(_, best)| area > best) {
                    open = Some((pos, area));
                }
            }
            let Some((pos, _)) = open else {
                break;
            };
            let [a, c] = self.children(kids[pos]);
            kids.copy_within(pos + 1..len, pos + 2);
            (kids[pos], kids[pos + 1]) = (a, c);
            len += 1;
        }
        let mut node = WideNode::EMPTY;
        for (lane, &k) in kids[..len].iter().enumerate() {
            let child = self.0[k];
            for axis in 0..3 {
                node.min[axis][lane] = child.bounds.min[axis];
                node.max[axis][lane] = child.bounds.max[axis];
            }
            node.valid |= 1 << lane;
            if child.count > 0 {
                node.first[lane] = child.first;
                // Leaves hold at most MAX_LEAF primitives (checked beside `WideNode`).
                node.count[lane] = child.count as u8;
            } else {
                node.first[lane] = self.collapse(k, wide);
            }
        }
        wide[index] = node;
        index as u32
    }
}

/// Moves the first of each run of equal keys to the front of `items`, in increasing index
/// order, and returns how many there are: the primitives to keep.
fn keep_first_copies<K: Ord>(items: &mut [Prim], key: impl Fn(u32) -> K) -> usize {
    // The common case, every item a copy of one, in one pass.
    let first = items.iter().map(|p| p.id).min().unwrap_or(0);
    if items.iter().all(|p| key(p.id) == key(first)) {
        let at = items.iter().position(|p| p.id == first).unwrap_or(0);
        items.swap(0, at);
        return 1;
    }
    items.sort_unstable_by(|a, b| key(a.id).cmp(&key(b.id)).then(a.id.cmp(&b.id)));
    let mut kept = 0;
    for i in 0..items.len() {
        if kept == 0 || key(items[i].id) != key(items[kept - 1].id) {
            items[kept] = items[i];
            kept += 1;
        }
    }
    items[..kept].sort_unstable_by_key(|p| p.id);
    kept
}

/// The SIMD groups `n` primitives fill: the cost of testing them.
fn groups(n: usize) -> f64 {
    n.div_ceil(GROUP) as f64
}

/// Nodes of at most this many primitives split by [`small_split`].
const SMALL_SPLIT: usize = 16;

/// The exact SAH split of a few primitives along `axis`: sorted by centroid (ties by
/// position, so the order is total and the tree deterministic) into the other buffer, which
/// then holds them, and every position between them costed with the model of [`sah_split`].
/// For the nodes near the leaves, the most numerous, this costs a fraction of binning's fixed
/// work (clearing the bins, sweeping them all), and it finds the best of all splits rather
/// than the best of the bins' boundaries.
fn small_split(work: &mut Work<'_>, axis: usize) -> (usize, Summary, Summary) {
    let n = work.items.len();
    debug_assert!(n > 1 && n <= SMALL_SPLIT);
    // Each centroid as an integer of the same order (`f32::total_cmp`'s mapping, then the sign
    // bit flipped), above its position: one integer sort, of keys that are all distinct.
    let mut keys = [u64::MAX; SMALL_SPLIT];
    for (i, (key, p)) in keys.iter_mut().zip(work.items.iter()).enumerate() {
        // Indexed as arrays: a vector's index is a match on the axis in each call.
        let c = p.bounds.min.as_ref()[axis] + p.bounds.max.as_ref()[axis];
        let bits = c.to_bits() as i32;
        let ordered = (bits ^ (((bits >> 31) as u32) >> 1) as i32) as u32 ^ (1 << 31);
        *key = (u64::from(ordered) << 32) | i as u64;
    }
    keys[..n].sort_unstable();
    for (to, key) in work.scratch.iter_mut().zip(&keys) {
        *to = work.items[*key as u32 as usize];
    }
    std::mem::swap(&mut work.items, &mut work.scratch);
    work.home = !work.home;
    let items = &*work.items;
    let mut right_area = [0.0; SMALL_SPLIT];
    let mut acc = Aabb::EMPTY;
    for i in (1..n).rev() {
        acc = acc.union(items[i].bounds);
        right_area[i] = acc.area();
    }
    // NaN costs never win, and the first position then stands: still a split.
    let mut best = (f64::INFINITY, 1);
    let mut acc = Aabb::EMPTY;
    for i in 1..n {
        acc = acc.union(items[i - 1].bounds);
        let cost = acc.area() * groups(i) + right_area[i] * groups(n - i);
        if cost < best.0 {
            best = (cost, i);
        }
    }
    let (left, right) = items.split_at(best.1);
    (best.1, Summary::of(left), Summary::of(right))
}

/// The binned-SAH split of `work.items` along `axis`: partitions them (stably: each side keeps
/// its order, so the tree is deterministic) and returns the split position, or `None` when a
/// leaf is cheaper (cost model: traversal 1, each group of primitives 1).
fn sah_split(
    work: &mut Work<'_>,
    axis: usize,
    cmin: f32,
    extent: f32,
    bounds: Aabb,
) -> Option<(usize, Summary, Summary)> {
    let mut counts = [0usize; BINS];
    // Each bin's box and centroid bounds: the children's summaries are unions of them.
    // Two sets, for even and odd items, merged after: consecutive primitives often fall in
    // one bin, and a single set would chain each update on the one before through memory.
    let mut sets = [[Summary::EMPTY; BINS]; 2];
    // The doubled centroid's bin, as in `Summary::add`: the largest centroid, at exactly
    // BINS, and any rounding past it land in the last bin. Clamped in f32 (NaN to the first
    // bin, as a saturating `as` would put it), and converted through i32: a float-to-usize
    // conversion is two conversions and a select on x86-64, to-i32 is one.
    let scale = BINS as f32 / extent;
    let bin_of = |p: &Prim| {
        let c = p.bounds.min[axis] + p.bounds.max[axis];
        ((c - cmin) * scale).max(0.0).min((BINS - 1) as f32) as i32 as usize
    };
    let pairs = work
        .items
        .chunks_exact(2)
        .zip(work.bins.chunks_exact_mut(2));
    for (p, bin) in pairs {
        let (b0, b1) = (bin_of(&p[0]), bin_of(&p[1]));
        (bin[0], bin[1]) = (b0 as u8, b1 as u8);
        counts[b0] += 1;
        counts[b1] += 1;
        sets[0][b0].add(&p[0]);
        sets[1][b1].add(&p[1]);
    }
    if work.items.len() % 2 == 1 {
        let last = work.items.len() - 1;
        let b = bin_of(&work.items[last]);
        work.bins[last] = b as u8;
        counts[b] += 1;
        sets[0][b].add(&work.items[last]);
    }
    let bin_summaries: [Summary; BINS] = std::array::from_fn(|b| sets[0][b].union(sets[1][b]));
    let bin_boxes = bin_summaries.map(|s| s.bounds());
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
    let items = work.items.len();
    let total = bounds.area();
    let split_cost = 1.0 + best.0 / total;
    if !(best.0 < f64::INFINITY) || (items <= MAX_LEAF && !(split_cost < groups(items))) {
        return None;
    }
    // Bins 0..=best go left, the rest right, each in its order, into the other buffer, which
    // then holds the items.
    let mid: usize = counts[..=best.1].iter().sum();
    let (mut l, mut r) = (0, mid);
    for (p, &bin) in work.items.iter().zip(work.bins.iter()) {
        // Without a branch: which side a primitive goes to is a coin toss to the predictor.
        let left = usize::from(usize::from(bin) <= best.1);
        let at = if left == 1 { l } else { r };
        work.scratch[at] = *p;
        l += left;
        r += 1 - left;
    }
    std::mem::swap(&mut work.items, &mut work.scratch);
    work.home = !work.home;
    let left = bin_summaries[..=best.1]
        .iter()
        .fold(Summary::EMPTY, |a, &b| a.union(b));
    let right = bin_summaries[best.1 + 1..]
        .iter()
        .fold(Summary::EMPTY, |a, &b| a.union(b));
    Some((mid, left, right))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against every split position of the sorted order, costed here from the boxes' own
    /// extents: the one taken is the cheapest, and the sides' summaries are their boxes.
    #[test]
    fn small_split_takes_the_cheapest_position() {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        for trial in 0..3000 {
            let n = 2 + trial % (SMALL_SPLIT - 1);
            let axis = trial % 3;
            let mut items: Vec<Prim> = (0..n as u32)
                .map(|id| {
                    let c = Vec3A::new(next(), next(), next()) * 10.0;
                    // Some centroids repeat along the axis: ties are ordered too.
                    let c = if id % 5 == 4 { c.with_x(0.5) } else { c };
                    let r = Vec3A::new(next(), next(), next()) + 0.01;
                    Prim {
                        bounds: Aabb {
                            min: (c - r).into(),
                            max: (c + r).into(),
                        },
                        id,
                    }
                })
                .collect();
            let mut scratch = items.clone();
            let mut bins = vec![0; n];
            let mut work = Work {
                items: &mut items,
                scratch: &mut scratch,
                bins: &mut bins,
                offset: 0,
                depth: 0,
                home: true,
            };
            let (mid, left, right) = small_split(&mut work, axis);
            let sorted = work.items.to_vec();
            // The doubled centroid in f32, as the builder takes it (`Summary`).
            let centre = |p: &Prim| p.bounds.min[axis] + p.bounds.max[axis];
            assert!(sorted.windows(2).all(|w| centre(&w[0]) <= centre(&w[1])));
            let mut ids: Vec<u32> = sorted.iter().map(|p| p.id).collect();
            ids.sort_unstable();
            assert_eq!(ids, (0..n as u32).collect::<Vec<_>>());
            let side = |ps: &[Prim]| {
                let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                for p in ps {
                    for a in 0..3 {
                        lo[a] = lo[a].min(f64::from(p.bounds.min[a]));
                        hi[a] = hi[a].max(f64::from(p.bounds.max[a]));
                    }
                }
                let e = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
                let area = 2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0]);
                (area * ps.len().div_ceil(GROUP) as f64, lo, hi)
            };
            let cost = |k: usize| side(&sorted[..k]).0 + side(&sorted[k..]).0;
            assert!((1..n).contains(&mid), "{n} primitives, split at {mid}");
            for k in 1..n {
                assert!(
                    cost(mid) <= cost(k) * (1.0 + 1e-12),
                    "trial {trial}: split at {mid} costs {}, at {k} {}",
                    cost(mid),
                    cost(k)
                );
            }
            for (summary, ps) in [(left, &sorted[..mid]), (right, &sorted[mid..])] {
                let (_, lo, hi) = side(ps);
                let b = summary.bounds();
                assert_eq!(
                    (b.min.as_dvec3().to_array(), b.max.as_dvec3().to_array()),
                    (lo, hi)
                );
            }
        }
    }

    #[test]
    fn keep_first_copies_sorts_and_keeps_the_earliest() {
        let prims = |ids: &[u32]| -> Vec<Prim> {
            ids.iter()
                .map(|&id| Prim {
                    bounds: Aabb::EMPTY,
                    id,
                })
                .collect()
        };
        let ids = |p: &[Prim]| p.iter().map(|p| p.id).collect::<Vec<_>>();
        let mut items = prims(&[9, 4, 7, 1, 3]);
        // Keys: 9 → 0, 4 → 1, 7 → 1, 1 → 0, 3 → 2.
        let key = |i: u32| [0, 0, 9, 2, 1, 9, 9, 1, 9, 0][i as usize];
        let kept = keep_first_copies(&mut items, key);
        assert_eq!(ids(&items[..kept]), [1, 3, 4]);
        let mut same = prims(&[5, 2, 8]);
        assert_eq!(keep_first_copies(&mut same, |_| 0), 1);
        assert_eq!(same[0].id, 2);
    }
}
