//! A bounding volume hierarchy over spheres (planes are unbounded and tested separately).
//!
//! Built top-down with the binned surface-area heuristic (Wald 2007, "On fast Construction of
//! SAH-based Bounding Volume Hierarchies"; pbrt-v4 `BVHAggregate::buildRecursive`), flattened
//! depth-first so a node's first child follows it. Boxes are f32, rounded outward from f64, and the
//! slab test widens its far distance by `1 + 2γ(3)` (pbrt-v4 `Bounds3::IntersectP`), so a box
//! never rejects a ray that hits its contents. Every quantity is a ratio or a comparison of
//! lengths, so the tree of a scene scaled by 2^k is the same tree.

use glam::{DVec3, Vec3, Vec3A};

use super::sphere::gamma32;

/// Most primitives in a leaf; larger groups are always split. Picked by gut feeling.
const MAX_LEAF: usize = 8;
/// SAH bins along the split axis (pbrt-v4 uses 12).
const BINS: usize = 12;
/// Below this depth the SAH chooses splits; deeper, splits are at the object median, so the
/// depth is at most `SAH_DEPTH + ⌈log2 n⌉ ≤ 40 + 32 = 72` for any u32 count: the traversal
/// stack of [`STACK`] entries cannot overflow (it holds at most one entry per level).
const SAH_DEPTH: u32 = 40;
/// Traversal stack size; see [`SAH_DEPTH`] for why it suffices.
const STACK: usize = 128;

/// An axis-aligned box in f32.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    fn area(self) -> f64 {
        let e = (self.max - self.min).as_dvec3().max(DVec3::ZERO);
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }

    /// The box of a sphere, from f64 bounds rounded outward to f32.
    pub fn of_sphere(center: Vec3, radius: f32) -> Aabb {
        let c = center.as_dvec3();
        let r = f64::from(radius);
        let lo = c - r;
        let hi = c + r;
        Aabb {
            min: Vec3::new(round_down(lo.x), round_down(lo.y), round_down(lo.z)),
            max: Vec3::new(round_up(hi.x), round_up(hi.y), round_up(hi.z)),
        }
    }
}

/// The largest f32 not above `x`.
fn round_down(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) > x { f.next_down() } else { f }
}

/// The smallest f32 not below `x`.
fn round_up(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) < x { f.next_up() } else { f }
}

/// A flattened node: a leaf holds `count > 0` primitives from `first`; an interior node's first
/// child is the next node and its second child is `first`, split along `axis`. The box is kept
/// in SIMD vectors: the slab test then takes one vector operation per step for all three axes.
#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3A,
    max: Vec3A,
    first: u32,
    count: u16,
    axis: u16,
}

/// The hierarchy. Primitives are referred to by their position in [`Bvh::order`].
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// `order[i]` is the original index of the i-th primitive in leaf order.
    pub order: Vec<u32>,
}

/// A ray prepared for box tests.
#[derive(Clone, Copy, Debug)]
pub struct BoxRay {
    o: Vec3A,
    inv_d: Vec3A,
    neg: [bool; 3],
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
        let inv = |x: f32| {
            let r = 1.0 / x;
            if r.is_finite() {
                r
            } else {
                f32::MAX.copysign(x)
            }
        };
        BoxRay {
            o: o.into(),
            inv_d: Vec3A::new(inv(d.x), inv(d.y), inv(d.z)),
            neg: [d.x < 0.0, d.y < 0.0, d.z < 0.0],
        }
    }

    /// Whether the ray meets the box within `(0, t_max)`, conservatively: the far distance is
    /// widened by `1 + 2γ(3)` to cover the rounding of the slab distances (pbrt-v4
    /// `Bounds3::IntersectP`).
    #[inline(always)]
    fn hits(&self, min: Vec3A, max: Vec3A, t_max: f32) -> bool {
        let t0 = (min - self.o) * self.inv_d;
        let t1 = (max - self.o) * self.inv_d;
        let near = t0.min(t1);
        let far = t0.max(t1) * (1.0 + 2.0 * gamma32(3));
        let enter = near.max_element().max(0.0);
        let exit = far.min_element().min(t_max);
        enter <= exit
    }
}

/// The traversal's node stack, kept by the caller so that it is not re-initialised per ray
/// (zeroing 512 bytes per ray measured 6% of model1's render time).
#[derive(Clone, Debug)]
pub struct TraversalStack([u32; STACK]);

impl Default for TraversalStack {
    fn default() -> Self {
        TraversalStack([0; STACK])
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
    /// Builds the hierarchy over the given primitive boxes.
    pub fn build(boxes: &[Aabb]) -> Bvh {
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * boxes.len()),
            order: (0..boxes.len() as u32).collect(),
        };
        if !boxes.is_empty() {
            let centroids: Vec<DVec3> = boxes
                .iter()
                .map(|b| (b.min.as_dvec3() + b.max.as_dvec3()) * 0.5)
                .collect();
            let mut order = std::mem::take(&mut bvh.order);
            bvh.build_node(boxes, &centroids, &mut order, 0, 0);
            bvh.order = order;
        }
        bvh
    }

    /// Builds the node for `items` (a slice of `order` starting at `offset`) and returns its index.
    fn build_node(
        &mut self,
        boxes: &[Aabb],
        centroids: &[DVec3],
        items: &mut [u32],
        offset: usize,
        depth: u32,
    ) -> usize {
        let bounds = items
            .iter()
            .fold(Aabb::EMPTY, |a, &i| a.union(boxes[i as usize]));
        let index = self.nodes.len();
        self.nodes.push(Node {
            min: bounds.min.into(),
            max: bounds.max.into(),
            first: offset as u32,
            count: items.len() as u16,
            axis: 0,
        });
        if items.len() <= 2 {
            return index;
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
            )
        };
        let mid = match sah {
            Some(mid) => mid,
            None if items.len() <= MAX_LEAF => return index,
            None => {
                // Object median: sort along the axis, ties by index, so it is deterministic.
                items.sort_by(|&a, &b| {
                    centroids[a as usize][axis]
                        .total_cmp(&centroids[b as usize][axis])
                        .then(a.cmp(&b))
                });
                items.len() / 2
            }
        };
        let (left, right) = items.split_at_mut(mid);
        self.build_node(boxes, centroids, left, offset, depth + 1);
        let second = self.build_node(boxes, centroids, right, offset + mid, depth + 1);
        let node = &mut self.nodes[index];
        node.first = second as u32;
        node.count = 0;
        node.axis = axis as u16;
        index
    }

    /// Visits, near to far, the leaves whose boxes the ray meets within the current limit.
    /// `leaf(first, count)` tests primitives `first..first + count` (in [`Bvh::order`]).
    #[inline]
    pub fn traverse(
        &self,
        ray: &BoxRay,
        t_max: f32,
        stack: &mut TraversalStack,
        mut leaf: impl FnMut(usize, usize) -> Visit,
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let mut limit = t_max;
        let stack = &mut stack.0;
        let mut sp = 0usize;
        let mut current = 0usize;
        loop {
            let node = &self.nodes[current];
            if ray.hits(node.min, node.max, limit) {
                if node.count > 0 {
                    match leaf(node.first as usize, node.count as usize) {
                        Visit::Continue(t) => limit = t,
                        Visit::Stop => return,
                    }
                } else {
                    // Near child first: the second child lies on the positive side of the split.
                    let (near, far) = if ray.neg[node.axis as usize] {
                        (node.first as usize, current + 1)
                    } else {
                        (current + 1, node.first as usize)
                    };
                    stack[sp] = far as u32;
                    sp += 1;
                    current = near;
                    continue;
                }
            }
            if sp == 0 {
                return;
            }
            sp -= 1;
            current = stack[sp] as usize;
        }
    }
}

/// The binned-SAH split of `items` along `axis`: partitions `items` and returns the split
/// position, or `None` when a leaf is cheaper (cost model: traversal 1, each primitive 1).
fn sah_split(
    boxes: &[Aabb],
    centroids: &[DVec3],
    items: &mut [u32],
    axis: usize,
    cmin: f64,
    extent: f64,
    bounds: Aabb,
) -> Option<usize> {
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
        let cost = acc.area() * n as f64 + right_area[b + 1] * right_count[b + 1] as f64;
        if cost < best.0 {
            best = (cost, b);
        }
    }
    let total = bounds.area();
    let split_cost = 1.0 + best.0 / total;
    if !(best.0 < f64::INFINITY) || (items.len() <= MAX_LEAF && !(split_cost < items.len() as f64))
    {
        return None;
    }
    // Partition: bins 0..=best go left, stable order otherwise (deterministic).
    let mut left: Vec<u32> = Vec::with_capacity(items.len());
    let mut right: Vec<u32> = Vec::with_capacity(items.len());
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
    Some(mid)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_primitive_is_found_by_some_ray() {
        let boxes: Vec<Aabb> = (0..1000)
            .map(|i| {
                let x = (i % 10) as f32 * 3.0;
                let y = ((i / 10) % 10) as f32 * 3.0;
                let z = (i / 100) as f32 * 3.0 + 10.0;
                Aabb::of_sphere(Vec3::new(x, y, z), 1.0)
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        let mut seen = vec![false; boxes.len()];
        for &i in &bvh.order {
            seen[i as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
        // A ray along +z through column (0,0) must visit the leaves holding all ten spheres there.
        let ray = BoxRay::new(Vec3::ZERO, Vec3::Z);
        let mut found = Vec::new();
        bvh.traverse(
            &ray,
            f32::INFINITY,
            &mut TraversalStack::default(),
            |first, count| {
                for k in first..first + count {
                    let i = bvh.order[k] as usize;
                    if i.is_multiple_of(100) {
                        found.push(i);
                    }
                }
                Visit::Continue(f32::INFINITY)
            },
        );
        found.sort();
        assert_eq!(found, (0..10).map(|k| k * 100).collect::<Vec<_>>());
    }
}
