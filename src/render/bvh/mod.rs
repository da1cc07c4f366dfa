//! A bounding volume hierarchy over spheres (planes are unbounded and tested separately).
//!
//! Built top-down with the binned surface-area heuristic (Wald 2007, "On fast Construction of
//! SAH-based Bounding Volume Hierarchies"; pbrt-v4 `BVHAggregate::buildRecursive`), the exact
//! heuristic over every split position for nodes of a few primitives, flattened
//! depth-first, then collapsed into a 4-wide tree whose nodes hold their children's boxes one SIMD
//! lane each (Dammertz, Hanika, Keller 2008, "Shallow Bounding Volume Hierarchies for Fast SIMD
//! Ray Tracing of Incoherent Rays"; Embree's BVH4): one node visit tests four boxes with the
//! same instructions a binary tree spends on one. Boxes are f32, rounded outward from f64, and
//! the slab test widens its far distance by `1 + 2γ(3)` (pbrt-v4 `Bounds3::IntersectP`), so a box
//! never rejects a ray that hits its contents. Every quantity is a ratio or a comparison of
//! lengths, so the tree of a scene scaled by 2^k is the same tree.

mod build;
mod collapse;
mod cut;
mod frustum;
mod refit;
mod shaft;
mod split;
mod traverse;

pub use cut::Cut;
pub use frustum::Frustum;
pub use shaft::Shaft;
pub use traverse::{BoxRay, TraversalStack, Visit};

use glam::{DVec3, Vec3, Vec3A, Vec4};

/// Primitives per SIMD group: a leaf is one group, tested four lanes at once
/// ([`super::sphere::candidates`]), and starts at a multiple of `GROUP` in [`Bvh::order`].
pub const GROUP: usize = 4;
/// Most primitives in a leaf: one group. Testing a group costs the same for one primitive as
/// for four, so smaller sets are never split, and the SAH counts groups, not primitives.
const MAX_LEAF: usize = GROUP;
/// SAH bins along the split axis (pbrt-v4 uses 12) for nodes of fewer than
/// [`FINE_BINS_FROM`] primitives.
const BINS: usize = 12;
/// SAH bins for nodes of at least [`FINE_BINS_FROM`] primitives: the splits near the root,
/// which every ray's walk passes, are placed more finely. A node's pass over its primitives
/// costs the same for any number of bins, but the sweep over the bins is paid per node, so the
/// many small nodes keep [`BINS`].
const FINE_BINS: usize = 32;
/// Primitives from which a node is split with [`FINE_BINS`].
const FINE_BINS_FROM: usize = 256;

// A primitive's bin is kept in a byte.
const _: () = assert!(BINS <= 256 && FINE_BINS <= 256);
/// Below this depth the SAH chooses splits; deeper, splits are at the object median, so the
/// depth is at most `SAH_DEPTH + ⌈log2 n⌉ ≤ 40 + 32 = 72` for any u32 count, which bounds the
/// traversal stack (`traverse.rs`: a cut's entries plus three per level).
const SAH_DEPTH: u32 = 40;
/// Children per wide node: the lanes of an SSE register.
const WIDTH: usize = 4;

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
        Aabb {
            min: round_down(c - r),
            max: round_up(c + r),
        }
    }
}

/// A box grown in SIMD registers: each point or box it takes in is a lane-wise minimum and
/// maximum, where [`Aabb`]'s three-component corners take a scalar operation per component.
/// The fourth lanes are not part of the box.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SimdBounds {
    pub(crate) lo: Vec3A,
    pub(crate) hi: Vec3A,
}

impl SimdBounds {
    pub(crate) const EMPTY: SimdBounds = SimdBounds {
        lo: Vec3A::splat(f32::INFINITY),
        hi: Vec3A::splat(f32::NEG_INFINITY),
    };

    /// Takes in the box from `lo` to `hi` (a point where they are equal).
    #[inline(always)]
    pub(crate) fn grow(&mut self, lo: Vec3A, hi: Vec3A) {
        self.lo = self.lo.min(lo);
        self.hi = self.hi.max(hi);
    }

    #[inline(always)]
    pub(crate) fn union(self, o: SimdBounds) -> SimdBounds {
        SimdBounds {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    pub(crate) fn aabb(&self) -> Aabb {
        Aabb {
            min: self.lo.into(),
            max: self.hi.into(),
        }
    }

    /// The surface area of [`SimdBounds::aabb`].
    #[inline(always)]
    pub(crate) fn area(&self) -> f64 {
        self.aabb().area()
    }
}

/// `f` moved one step toward +∞ (`up`) or −∞ where `when`, else `f`, without a branch: one
/// step is one unit of the bits, away from zero on the side of the step and toward it on the
/// other. Where a nearest f32 is stepped back toward `x`, it is never the zero of the wrong
/// sign (rounding keeps the sign, so −0 never lies below a positive `x`, nor +0 above a
/// negative one), and from an infinity the step gives the largest finite value, as `next_up`
/// and `next_down` do.
#[inline(always)]
fn step_if(f: f32, when: bool, up: bool) -> f32 {
    let bits = f.to_bits();
    // +1 or −1 (all ones) by the sign bit, negated for a step down.
    let away = (bits as i32 >> 31) as u32 | 1;
    let step = if up { away } else { away.wrapping_neg() };
    f32::from_bits(bits.wrapping_add(step & 0u32.wrapping_sub(u32::from(when))))
}

/// Per component, the largest f32 not above `x`: the nearest, stepped one unit in the last
/// place down where it rounded up. Converted and compared as whole vectors, and stepped by bit
/// arithmetic, not a branch a component (`next_down` tests for NaN, infinities and zero): the
/// boxes of a million spheres are a pass of their own in preparation, twice.
fn round_down(x: DVec3) -> Vec3 {
    let f = x.as_vec3();
    let above = f.as_dvec3().cmpgt(x).bitmask();
    Vec3::new(
        step_if(f.x, above & 1 != 0, false),
        step_if(f.y, above & 2 != 0, false),
        step_if(f.z, above & 4 != 0, false),
    )
}

/// Per component, the smallest f32 not below `x`.
fn round_up(x: DVec3) -> Vec3 {
    let f = x.as_vec3();
    let below = f.as_dvec3().cmplt(x).bitmask();
    Vec3::new(
        step_if(f.x, below & 1 != 0, true),
        step_if(f.y, below & 2 != 0, true),
        step_if(f.z, below & 4 != 0, true),
    )
}

/// The smallest f32 not below `x` (infinity stays infinity).
///
/// Without a branch: whether the nearest f32 rounded down is as likely as not for a ray's
/// distance to its hit, so a branch on it is mispredicted half the time.
#[inline]
pub(crate) fn round_up_f32(x: f64) -> f32 {
    let f = x as f32;
    step_if(f, f64::from(f) < x, true)
}

/// A node of the 4-wide tree: the boxes of up to four children, lane `i` holding child `i`, so
/// that one slab test covers all four.
///
/// 128 bytes, aligned to a cache line: a node visit touches exactly two lines.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct WideNode {
    /// Lower corners: x, y and z of the four children.
    min: [Vec4; 3],
    /// Upper corners.
    max: [Vec4; 3],
    /// Child `i`: a wide node's index when `count[i] == 0`, else the primitives
    /// `first[i]..first[i] + count[i]`.
    first: [u32; WIDTH],
    /// At most [`MAX_LEAF`] primitives a leaf.
    count: [u8; WIDTH],
    /// Bit `i` is set when lane `i` holds a child.
    valid: u8,
}

const _: () = assert!(std::mem::size_of::<WideNode>() == 128 && MAX_LEAF <= u8::MAX as usize);

impl WideNode {
    const EMPTY: WideNode = WideNode {
        min: [Vec4::ZERO; 3],
        max: [Vec4::ZERO; 3],
        first: [0; WIDTH],
        count: [0; WIDTH],
        valid: 0,
    };

    /// Sets child `lane`'s box.
    fn set(&mut self, lane: usize, bounds: Aabb) {
        for axis in 0..3 {
            self.min[axis][lane] = bounds.min[axis];
            self.max[axis][lane] = bounds.max[axis];
        }
    }

    /// The union of the children's boxes.
    fn bounds(&self) -> Aabb {
        (0..WIDTH)
            .filter(|lane| self.valid & (1 << lane) != 0)
            .map(|lane| Aabb {
                min: Vec3::new(self.min[0][lane], self.min[1][lane], self.min[2][lane]),
                max: Vec3::new(self.max[0][lane], self.max[1][lane], self.max[2][lane]),
            })
            .fold(Aabb::EMPTY, Aabb::union)
    }
}

/// A padding entry of [`Bvh::order`]: no primitive.
pub const HOLE: u32 = u32::MAX;

/// The hierarchy. Primitives are referred to by their position in [`Bvh::order`].
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<WideNode>,
    /// When all primitives fit one leaf (up to [`GROUP`]), their count: the traversal then
    /// hands out that leaf without a box test, which would cost as much as the leaf's own
    /// four-lane test and cull no more.
    single_leaf: u32,
    /// `order[i]` is the original index of the i-th primitive in leaf order, or [`HOLE`] where
    /// a leaf's group is padded.
    pub order: Vec<u32>,
    /// Primitives left out as exact copies of another ([`Bvh::build_keyed`]).
    pub copies: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each corner is the nearest f32 on its side of the f64 bound: never inside it, and one
    /// step further out would be too far.
    #[test]
    fn sphere_boxes_round_outward_by_at_most_one_step() {
        let mut rng = crate::test_rng::XorShift::new(0x9e37_79b9_7f4a_7c15);
        let mut next = || rng.next_u64();
        let mut values = vec![
            0.0, -0.0, 1.0, -1.0, 0.1, -0.1, 1e-40, -1e-40, 1e-50, -1e-50, 3e18, -3e18, 1e39, -1e39,
        ];
        for _ in 0..10_000 {
            let bits = next();
            // Random magnitudes from 1e-30 to 1e18, either sign.
            let m = 10f64.powf((bits % 4800) as f64 / 100.0 - 30.0);
            values.push(if bits & 1 << 40 == 0 { m } else { -m });
        }
        for &v in &values {
            let x = DVec3::splat(v);
            let (lo, hi) = (round_down(x).x, round_up(x).x);
            assert!(
                f64::from(lo) <= v && f64::from(lo.next_up()) > v,
                "{v}: {lo}"
            );
            assert!(
                f64::from(hi) >= v && f64::from(hi.next_down()) < v,
                "{v}: {hi}"
            );
        }
    }

    /// `round_up_f32` is `next_up` where the nearest f32 rounded down, of either sign, at
    /// zero, the infinities and the largest finite values.
    #[test]
    fn round_up_f32_steps_up_only_where_it_rounded_down() {
        let mut rng = crate::test_rng::XorShift::new(0x2545_f491_4f6c_dd1d);
        let mut values = vec![
            0.0,
            -0.0,
            1e-50,
            -1e-50,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::from(f32::MAX) * (1.0 + 1e-12),
            -f64::from(f32::MAX) * (1.0 + 1e-12),
            1e300,
            -1e300,
            0.1,
            -0.1,
            1.0,
        ];
        for _ in 0..100_000 {
            let bits = rng.next_u64();
            let m = 10f64.powf((bits % 9000) as f64 / 100.0 - 50.0);
            values.push(if bits & 1 << 40 == 0 { m } else { -m });
        }
        for &x in &values {
            let f = x as f32;
            let expected = if f64::from(f) < x { f.next_up() } else { f };
            let got = round_up_f32(x);
            assert_eq!(got.to_bits(), expected.to_bits(), "{x}");
            assert!(f64::from(got) >= x, "{x}");
        }
        assert!(round_up_f32(f64::NAN).is_nan());
    }

    /// Copies where centroids coincide are left out, the first of each kept; a primitive with
    /// the same centroid but another key (a concentric sphere) stays.
    #[test]
    fn exact_copies_at_one_centroid_are_kept_once() {
        let unit = Aabb::of_sphere(Vec3::ZERO, 1.0);
        let other = Aabb::of_sphere(Vec3::new(5.0, 0.0, 0.0), 1.0);
        // 0, 2, 4, ... are copies at the origin; 1, 3, 5, ... copies at x = 5; 100 is
        // concentric with the first (key 7).
        let mut boxes: Vec<Aabb> = (0..100)
            .map(|i| if i % 2 == 0 { unit } else { other })
            .collect();
        boxes.push(Aabb::of_sphere(Vec3::ZERO, 2.0));
        let bvh = Bvh::build_keyed(&boxes, |i| if i == 100 { 7 } else { i % 2 }).unwrap();
        let mut kept: Vec<u32> = bvh.order.iter().copied().filter(|&i| i != HOLE).collect();
        kept.sort_unstable();
        assert_eq!(kept, [0, 1, 100]);
        assert_eq!(bvh.copies, 98);
        // With distinct keys nothing is left out.
        let bvh = Bvh::build(&boxes).unwrap();
        assert_eq!(bvh.order.iter().filter(|&&i| i != HOLE).count(), 101);
        assert_eq!(bvh.copies, 0);
    }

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
        let bvh = Bvh::build(&boxes).unwrap();
        let mut seen = vec![false; boxes.len()];
        for &i in bvh.order.iter().filter(|&&i| i != HOLE) {
            assert!(!seen[i as usize]);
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
                    assert!(first.is_multiple_of(GROUP) && count <= GROUP);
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

#[cfg(test)]
mod deterministic_build {
    use super::*;

    /// A fixed pseudo-random scene's boxes: every 97th at one centre.
    pub fn boxes(n: u32) -> Vec<Aabb> {
        let mut rng = crate::test_rng::XorShift::new(0x9e37_79b9_7f4a_7c15);
        let mut next = || rng.unit_f32();
        (0..n)
            .map(|i| {
                let c = Vec3::new(next() * 100.0, next() * 100.0, next() * 10.0);
                let c = if i % 97 == 0 { Vec3::splat(5.0) } else { c };
                Aabb::of_sphere(c, 0.01 + next())
            })
            .collect()
    }

    /// The tree of [`boxes`] (keys repeating every 5, so copies are left out too), hashed.
    pub fn hash(n: u32) -> u128 {
        hash_of(&Bvh::build_keyed(&boxes(n), |i| i % 5).unwrap())
    }

    /// A tree's nodes' boxes, children and leaves, and its order, hashed.
    pub fn hash_of(bvh: &Bvh) -> u128 {
        let mut h = xxhash_rust::xxh3::Xxh3::new();
        for node in &bvh.nodes {
            for a in 0..3 {
                for v in node.min[a]
                    .to_array()
                    .into_iter()
                    .chain(node.max[a].to_array())
                {
                    h.update(&v.to_bits().to_le_bytes());
                }
            }
            for k in 0..WIDTH {
                h.update(&node.first[k].to_le_bytes());
                h.update(&node.count[k].to_le_bytes());
            }
            h.update(&node.valid.to_le_bytes());
        }
        for o in &bvh.order {
            h.update(&o.to_le_bytes());
        }
        h.update(&bvh.copies.to_le_bytes());
        h.digest128()
    }

    /// The build splits its work over rayon's threads near the root; the tree must not depend
    /// on how many there are. 100,000 boxes split in parallel down to depth 2 on two threads
    /// and 4 on five (one thread builds serially); 300,000 also bin and partition their
    /// largest nodes in chunks on several threads.
    #[test]
    fn the_tree_is_the_same_for_any_thread_count() {
        let in_pool = |threads: usize, n: u32| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| hash(n))
        };
        for n in [3u32, 17, 1000, 100_000, 300_000] {
            let one = in_pool(1, n);
            assert_eq!(in_pool(2, n), one, "{n} boxes");
            assert_eq!(in_pool(5, n), one, "{n} boxes");
        }
    }
}
