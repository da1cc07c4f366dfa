//! Choosing and making a node's split: the binned surface-area heuristic (Wald 2007, "On fast
//! Construction of SAH-based Bounding Volume Hierarchies"; pbrt-v4 `BVHAggregate`) over twelve
//! bins, and for nodes of a few primitives the exact heuristic over every position. Both
//! cost a side by the SIMD groups its primitives fill, and both move a node's primitives into
//! the other buffer of [`Work`], which then holds them.

use glam::{DVec3, Vec3A, Vec4};
use rayon::prelude::*;

use super::{Aabb, BINS, FINE_BINS, FINE_BINS_FROM, GROUP, MAX_LEAF, SimdBounds};

/// A primitive as the builder moves it: its box and its index, together, so that every pass
/// over a node's primitives reads memory in order rather than gathering by index. The corners
/// are SIMD vectors, 32 bytes in all: each loads in one instruction and the whole moves in
/// two, where a packed 28-byte box and index take a load per lane. The id's bits ride in the
/// lower corner's fourth lane: box operations work on it too (a lane-wise minimum), but no
/// result of theirs is taken from it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Prim {
    min: Vec4,
    max: Vec4,
}

impl Prim {
    #[inline]
    pub(super) fn new(bounds: Aabb, id: u32) -> Prim {
        Prim {
            min: bounds.min.extend(f32::from_bits(id)),
            max: bounds.max.extend(0.0),
        }
    }

    #[inline(always)]
    pub(super) fn id(&self) -> u32 {
        self.min.w.to_bits()
    }

    #[inline(always)]
    pub(super) fn bounds(&self) -> Aabb {
        Aabb {
            min: self.min.truncate(),
            max: self.max.truncate(),
        }
    }

    /// The corners as SIMD vectors (their fourth lanes are not part of the box).
    #[inline(always)]
    fn corners(&self) -> (Vec3A, Vec3A) {
        (Vec3A::from_vec4(self.min), Vec3A::from_vec4(self.max))
    }

    /// The box's centre in f64 (exact: the sum of two f32 values halved).
    #[inline]
    pub(super) fn centroid(&self) -> DVec3 {
        (self.min.truncate().as_dvec3() + self.max.truncate().as_dvec3()) * 0.5
    }

    /// The centroid's coordinate on `axis`, doubled, in f32, as [`Summary`] bounds it: what
    /// both splits order and bin by.
    #[inline(always)]
    fn doubled_centre(&self, axis: usize) -> f32 {
        // Indexed as arrays: a vector's index is a match on the axis in each call.
        self.min.as_ref()[axis] + self.max.as_ref()[axis]
    }
}

/// A node's primitives and the buffers of the same length that its split works in.
pub(super) struct Work<'a> {
    pub(super) items: &'a mut [Prim],
    /// Where a partition writes before copying back.
    pub(super) scratch: &'a mut [Prim],
    /// Each primitive's SAH bin.
    pub(super) bins: &'a mut [u8],
    /// Where `items` starts in the whole order.
    pub(super) offset: usize,
    pub(super) depth: u32,
    /// Whether `items` lies in the primitives' own buffer (a partition writes into the other
    /// buffer, which then holds the items: no copy back).
    pub(super) home: bool,
}

impl<'a> Work<'a> {
    /// The root's work: all of `items`, in the primitives' own buffer, with `scratch` and
    /// `bins` of the same length.
    pub(super) fn root(items: &'a mut [Prim], scratch: &'a mut [Prim], bins: &'a mut [u8]) -> Self {
        Work {
            items,
            scratch,
            bins,
            offset: 0,
            depth: 0,
            home: true,
        }
    }

    /// The first `mid` primitives and the rest, each with its share of the buffers.
    pub(super) fn split(&mut self, mid: usize) -> (Work<'_>, Work<'_>) {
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
    pub(super) fn truncate(&mut self, n: usize) {
        self.items = &mut std::mem::take(&mut self.items)[..n];
        self.scratch = &mut std::mem::take(&mut self.scratch)[..n];
        self.bins = &mut std::mem::take(&mut self.bins)[..n];
    }

    /// Ends the node as a leaf: its items go back to the primitives' own buffer, where the
    /// order is read from.
    pub(super) fn leaf(&mut self) {
        if !self.home {
            self.scratch.copy_from_slice(self.items);
        }
    }
}

/// A node's box and its centroids' bounds, each grown in SIMD registers, so that adding a
/// primitive is four vector operations. Centroids are kept doubled, as `min + max` of the box
/// in f32: binning needs only their order and spread, and every summary computes them the
/// same way.
#[derive(Clone, Copy, Debug)]
pub(super) struct Summary {
    boxes: SimdBounds,
    pub(super) centres: SimdBounds,
}

impl Summary {
    pub(super) const EMPTY: Summary = Summary {
        boxes: SimdBounds::EMPTY,
        centres: SimdBounds::EMPTY,
    };

    #[inline(always)]
    fn add(&mut self, p: &Prim) {
        let (lo, hi) = p.corners();
        self.boxes.grow(lo, hi);
        let c = lo + hi;
        self.centres.grow(c, c);
    }

    pub(super) fn union(self, o: Summary) -> Summary {
        Summary {
            boxes: self.boxes.union(o.boxes),
            centres: self.centres.union(o.centres),
        }
    }

    pub(super) fn bounds(&self) -> Aabb {
        self.boxes.aabb()
    }

    pub(super) fn of(items: &[Prim]) -> Summary {
        let mut s = Summary::EMPTY;
        items.iter().for_each(|p| s.add(p));
        s
    }
}

/// The SIMD groups `n` primitives fill: the cost of testing them.
fn groups(n: usize) -> f64 {
    n.div_ceil(GROUP) as f64
}

/// Nodes of at most this many primitives split by [`small_split`].
pub(super) const SMALL_SPLIT: usize = 16;

/// The exact SAH split of a few primitives along `axis`: sorted by centroid (ties by
/// position, so the order is total and the tree deterministic) into the other buffer, which
/// then holds them, and every position between them costed with the model of [`sah_split`].
/// For the nodes near the leaves, the most numerous, this costs a fraction of binning's fixed
/// work (clearing the bins, sweeping them all), and it finds the best of all splits rather
/// than the best of the bins' boundaries.
pub(super) fn small_split(work: &mut Work<'_>, axis: usize) -> (usize, Summary, Summary) {
    let n = work.items.len();
    debug_assert!(n > 1 && n <= SMALL_SPLIT);
    // Each centroid as an integer of the same order (`f32::total_cmp`'s mapping, then the sign
    // bit flipped), above its position: keys that are all distinct, so their ranks order them.
    let mut keys = [u64::MAX; SMALL_SPLIT];
    for (i, (key, p)) in keys.iter_mut().zip(work.items.iter()).enumerate() {
        let bits = p.doubled_centre(axis).to_bits() as i32;
        let ordered = (bits ^ (((bits >> 31) as u32) >> 1) as i32) as u32 ^ (1 << 31);
        *key = (u64::from(ordered) << 32) | i as u64;
    }
    // Each item's rank, the keys below its own counted: with the keys distinct, the sorted
    // order. Without a branch, where an insertion sort's branches on random keys are a coin
    // toss to the predictor, each miss costing more than the compares that replace it.
    for (i, key) in keys[..n].iter().enumerate() {
        let rank: usize = keys[..n].iter().map(|k| usize::from(k < key)).sum();
        work.scratch[rank] = work.items[i];
    }
    std::mem::swap(&mut work.items, &mut work.scratch);
    work.home = !work.home;
    let items = &*work.items;
    // The sweeps grow boxes in SIMD registers, as the bins do.
    let mut right_area = [0.0; SMALL_SPLIT];
    let mut acc = SimdBounds::EMPTY;
    for i in (1..n).rev() {
        let (lo, hi) = items[i].corners();
        acc.grow(lo, hi);
        right_area[i] = acc.area();
    }
    // NaN costs never win, and the first position then stands: still a split.
    let mut best = (f64::INFINITY, 1);
    let mut acc = SimdBounds::EMPTY;
    for i in 1..n {
        let (lo, hi) = items[i - 1].corners();
        acc.grow(lo, hi);
        let cost = acc.area() * groups(i) + right_area[i] * groups(n - i);
        if cost < best.0 {
            best = (cost, i);
        }
    }
    let (left, right) = items.split_at(best.1);
    (best.1, Summary::of(left), Summary::of(right))
}

/// Nodes of at least this many primitives bin and partition on rayon's threads, in chunks of
/// at least [`PARALLEL_CHUNK`], while fewer subtrees are being built than there are threads
/// (near the root, where the other threads would wait). Counts and unions are exact and the
/// partition keeps each side's order, so the split is the same as on one thread.
const PARALLEL_SPLIT: usize = 1 << 17;
const PARALLEL_CHUNK: usize = 1 << 15;

/// The binned-SAH split of `work.items` along `axis`: partitions them (stably: each side keeps
/// its order, so the tree is deterministic) and returns the split position, or `None` when a
/// leaf is cheaper (cost model: traversal 1, each group of primitives 1). Large nodes are
/// binned finer ([`FINE_BINS`]).
pub(super) fn sah_split(
    work: &mut Work<'_>,
    axis: usize,
    cmin: f32,
    extent: f32,
    bounds: Aabb,
) -> Option<(usize, Summary, Summary)> {
    if work.items.len() >= FINE_BINS_FROM {
        sah_split_in::<FINE_BINS>(work, axis, cmin, extent, bounds)
    } else {
        sah_split_in::<BINS>(work, axis, cmin, extent, bounds)
    }
}

/// [`sah_split`] with `B` bins.
fn sah_split_in<const B: usize>(
    work: &mut Work<'_>,
    axis: usize,
    cmin: f32,
    extent: f32,
    bounds: Aabb,
) -> Option<(usize, Summary, Summary)> {
    let binner = Binner {
        axis,
        cmin,
        scale: B as f32 / extent,
    };
    let threads = if work.items.len() >= PARALLEL_SPLIT {
        rayon::current_num_threads()
    } else {
        1
    };
    let parallel = threads > 1
        && 1usize
            .checked_shl(work.depth)
            .is_some_and(|tasks| tasks < threads);
    let chunk = (work.items.len() / (4 * threads)).max(PARALLEL_CHUNK);
    // In parallel, each chunk's counts, in chunk order: they cut the sides of the partition
    // below (at most `4 · threads + 1` chunks, by the chunk size).
    let mut chunk_counts: Vec<[usize; B]> = Vec::new();
    let mut counts = [0usize; B];
    // Each bin's box and centroid bounds: the children's summaries are unions of them.
    // Two sets, for even and odd items, merged after: consecutive primitives often fall in
    // one bin, and a single set would chain each update on the one before through memory.
    let mut sets = [[Summary::EMPTY; B]; 2];
    let bin_summaries: [Summary; B] = if parallel {
        let per_chunk: Vec<([usize; B], [Summary; B])> = work
            .items
            .par_chunks(chunk)
            .zip(work.bins.par_chunks_mut(chunk))
            .map(|(items, bins)| {
                let mut counts = [0usize; B];
                let mut sets = [[Summary::EMPTY; B]; 2];
                binner.bin(items, bins, &mut counts, &mut sets);
                (counts, merged(&sets))
            })
            .collect();
        let mut summaries = [Summary::EMPTY; B];
        for (chunk_count, chunk_summaries) in &per_chunk {
            for b in 0..B {
                counts[b] += chunk_count[b];
                summaries[b] = summaries[b].union(chunk_summaries[b]);
            }
            chunk_counts.push(*chunk_count);
        }
        summaries
    } else {
        binner.bin(work.items, work.bins, &mut counts, &mut sets);
        merged(&sets)
    };
    let bin_boxes = bin_summaries.map(|s| s.bounds());
    // Cost of splitting after each bin, from prefix and suffix sweeps.
    let mut best = (f64::INFINITY, 0usize);
    let mut right_area = [0.0; B];
    let mut right_count = [0usize; B];
    let (mut acc, mut n) = (Aabb::EMPTY, 0);
    for b in (1..B).rev() {
        acc = acc.union(bin_boxes[b]);
        n += counts[b];
        right_area[b] = acc.area();
        right_count[b] = n;
    }
    let (mut acc, mut n) = (Aabb::EMPTY, 0);
    for b in 0..B - 1 {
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
    let last_left = best.1;
    let mid: usize = counts[..=last_left].iter().sum();
    if parallel {
        let (left, right) = work.scratch.split_at_mut(mid);
        let (mut lefts, mut rights) = (Vec::new(), Vec::new());
        let (mut l, mut r) = (left, right);
        for chunk_count in &chunk_counts {
            // The chunk's share of the left side, and its length.
            let share: usize = chunk_count[..=last_left].iter().sum();
            let len: usize = chunk_count.iter().sum();
            let (a, rest) = std::mem::take(&mut l).split_at_mut(share);
            let (b, rest_r) = std::mem::take(&mut r).split_at_mut(len - share);
            lefts.push(a);
            rights.push(b);
            (l, r) = (rest, rest_r);
        }
        work.items
            .par_chunks(chunk)
            .zip(work.bins.par_chunks(chunk))
            .zip(lefts.into_par_iter().zip(rights.into_par_iter()))
            .for_each(|((items, bins), (l, r))| partition_chunk(items, bins, last_left, l, r));
    } else {
        let (mut l, mut r) = (0, mid);
        for (p, &bin) in work.items.iter().zip(work.bins.iter()) {
            // Without a branch: which side a primitive goes to is a coin toss to the predictor.
            let left = usize::from(usize::from(bin) <= last_left);
            let at = if left == 1 { l } else { r };
            work.scratch[at] = *p;
            l += left;
            r += 1 - left;
        }
    }
    std::mem::swap(&mut work.items, &mut work.scratch);
    work.home = !work.home;
    let left = bin_summaries[..=last_left]
        .iter()
        .fold(Summary::EMPTY, |a, &b| a.union(b));
    let right = bin_summaries[last_left + 1..]
        .iter()
        .fold(Summary::EMPTY, |a, &b| a.union(b));
    Some((mid, left, right))
}

/// The two sets of bin summaries of [`Binner::bin`] merged.
#[inline(always)]
fn merged<const B: usize>(sets: &[[Summary; B]; 2]) -> [Summary; B] {
    std::array::from_fn(|b| sets[0][b].union(sets[1][b]))
}

/// Where a node's primitives fall among the SAH bins along one axis.
#[derive(Clone, Copy)]
struct Binner {
    axis: usize,
    cmin: f32,
    scale: f32,
}

impl Binner {
    /// Each primitive's bin into `bins`, added to its bin's count and to its bin's summary in
    /// `sets` (even items to the first set, odd ones to the second).
    #[inline(always)]
    fn bin<const B: usize>(
        &self,
        items: &[Prim],
        bins: &mut [u8],
        counts: &mut [usize; B],
        sets: &mut [[Summary; B]; 2],
    ) {
        // The doubled centroid's bin, as in `Summary::add`: the largest centroid, at exactly
        // B, and any rounding past it land in the last bin. Clamped in f32 (NaN to the
        // first bin, as a saturating `as` would put it), and converted through i32: a
        // float-to-usize conversion is two conversions and a select on x86-64, to-i32 is one.
        let (axis, cmin, scale) = (self.axis, self.cmin, self.scale);
        let bin_of = |p: &Prim| {
            ((p.doubled_centre(axis) - cmin) * scale)
                .max(0.0)
                .min((B - 1) as f32) as i32 as usize
        };
        for (p, bin) in items.chunks_exact(2).zip(bins.chunks_exact_mut(2)) {
            let (b0, b1) = (bin_of(&p[0]), bin_of(&p[1]));
            (bin[0], bin[1]) = (b0 as u8, b1 as u8);
            counts[b0] += 1;
            counts[b1] += 1;
            sets[0][b0].add(&p[0]);
            sets[1][b1].add(&p[1]);
        }
        if items.len() % 2 == 1 {
            let last = items.len() - 1;
            let b = bin_of(&items[last]);
            bins[last] = b as u8;
            counts[b] += 1;
            sets[0][b].add(&items[last]);
        }
    }
}

/// A chunk's part of a parallel partition: moves the items of bins up to `last_left` into
/// `left` and the rest into `right`, each side in its order. Two slices, as the chunks' shares
/// of either side are apart; the serial partition's one buffer and one select of the index
/// take fewer instructions.
fn partition_chunk(
    items: &[Prim],
    bins: &[u8],
    last_left: usize,
    left: &mut [Prim],
    right: &mut [Prim],
) {
    let (mut l, mut r) = (0, 0);
    for (p, &bin) in items.iter().zip(bins) {
        // Without a branch: which side a primitive goes to is a coin toss to the predictor.
        let goes_left = usize::from(bin) <= last_left;
        let (side, at) = if goes_left {
            (&mut *left, l)
        } else {
            (&mut *right, r)
        };
        side[at] = *p;
        l += usize::from(goes_left);
        r += usize::from(!goes_left);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The id rides in a float lane: every bit pattern comes back, those of NaNs (quiet,
    /// signalling, negative) and infinities included, through copies and a summary's lane-wise
    /// minimum and maximum, which must not touch the box either.
    #[test]
    fn a_primitive_keeps_its_id_bits_and_its_box() {
        let bounds = Aabb {
            min: glam::Vec3::new(-1.0, 2.0, -3.5),
            max: glam::Vec3::new(4.0, 2.5, 0.0),
        };
        let ids = [
            0,
            1,
            0x7f80_0000,
            0x7f80_0001,
            0x7fc0_0000,
            0xff80_0001,
            0xffc0_1234,
            0x8000_0000,
            u32::MAX - 1,
            u32::MAX,
        ];
        let prims: Vec<Prim> = ids.iter().map(|&id| Prim::new(bounds, id)).collect();
        let copied = prims.clone();
        assert_eq!(copied.iter().map(Prim::id).collect::<Vec<_>>(), ids);
        for p in &copied {
            assert_eq!(p.bounds(), bounds);
            assert_eq!(p.centroid(), glam::DVec3::new(1.5, 2.25, -1.75));
        }
        assert_eq!(Summary::of(&copied).bounds(), bounds);
    }

    /// Against every split position of the sorted order, costed here from the boxes' own
    /// extents: the one taken is the cheapest, and the sides' summaries are their boxes.
    #[test]
    fn small_split_takes_the_cheapest_position() {
        let mut rng = crate::test_rng::XorShift::new(0x9E37_79B9_7F4A_7C15);
        let mut next = || rng.unit_f32();
        for trial in 0..3000 {
            let n = 2 + trial % (SMALL_SPLIT - 1);
            let axis = trial % 3;
            let mut items: Vec<Prim> = (0..n as u32)
                .map(|id| {
                    let c = Vec3A::new(next(), next(), next()) * 10.0;
                    // Some centroids repeat along the axis: ties are ordered too.
                    let c = if id % 5 == 4 { c.with_x(0.5) } else { c };
                    let r = Vec3A::new(next(), next(), next()) + 0.01;
                    Prim::new(
                        Aabb {
                            min: (c - r).into(),
                            max: (c + r).into(),
                        },
                        id,
                    )
                })
                .collect();
            let mut scratch = items.clone();
            let mut bins = vec![0; n];
            let mut work = Work::root(&mut items, &mut scratch, &mut bins);
            let (mid, left, right) = small_split(&mut work, axis);
            let sorted = work.items.to_vec();
            // The doubled centroid in f32, as the builder takes it (`Summary`).
            let centre = |p: &Prim| p.bounds().min[axis] + p.bounds().max[axis];
            assert!(sorted.windows(2).all(|w| centre(&w[0]) <= centre(&w[1])));
            let mut ids: Vec<u32> = sorted.iter().map(|p| p.id()).collect();
            ids.sort_unstable();
            assert_eq!(ids, (0..n as u32).collect::<Vec<_>>());
            let side = |ps: &[Prim]| {
                let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                for p in ps {
                    for a in 0..3 {
                        lo[a] = lo[a].min(f64::from(p.bounds().min[a]));
                        hi[a] = hi[a].max(f64::from(p.bounds().max[a]));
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

    /// Nodes from [`FINE_BINS_FROM`] primitives are binned into [`FINE_BINS`], smaller ones
    /// into [`BINS`]: with centroids spread evenly along the axis, every bin is used, the last
    /// one's index telling how many there are.
    #[test]
    fn large_nodes_are_binned_finer() {
        for (n, bins) in [(FINE_BINS_FROM - 1, BINS), (FINE_BINS_FROM, FINE_BINS)] {
            let mut items: Vec<Prim> = (0..n as u32)
                .map(|id| {
                    let c = Vec3A::new(id as f32, 0.0, 0.0);
                    Prim::new(
                        Aabb {
                            min: (c - 0.25).into(),
                            max: (c + 0.25).into(),
                        },
                        id,
                    )
                })
                .collect();
            let bounds = Summary::of(&items).bounds();
            let mut scratch = items.clone();
            let mut bin_of = vec![0; n];
            let mut work = Work::root(&mut items, &mut scratch, &mut bin_of);
            // Doubled centres, as the builder bins them: 0 to 2(n - 1).
            let (cmin, extent) = (0.0, 2.0 * (n - 1) as f32);
            let (mid, _, _) = sah_split(&mut work, 0, cmin, extent, bounds).unwrap();
            assert!((1..n).contains(&mid));
            assert_eq!(bin_of.iter().map(|&b| usize::from(b)).max(), Some(bins - 1));
            let mut used = bin_of.clone();
            used.dedup();
            assert_eq!(used.len(), bins, "{n} primitives");
        }
    }
}
