//! Shaft culling for light rays (Haines and Wallace 1994, "Shaft Culling for Efficient Ray-Cast
//! Radiosity"): the light rays of a batch toward one light lie in one convex region — the hull
//! of their origins' box and their ends' box, or for a directional light the origins' box swept
//! along the light's direction. The leaves of the tree whose boxes meet that region are found
//! once for the batch, as a cut of the tree (`cut.rs`); each ray then walks from there, instead
//! of from the root.
//!
//! A ray walked from the cut finds the same crossings as the walk, in the same order: a subtree
//! left out of the cut has a box outside the region, so it holds nothing the ray crosses; the
//! cut keeps the walk's depth-first order (children pushed in lane order, the last popped
//! first), so the crossings multiply the transmission in the walk's order and the first blocker
//! found is the walk's. So a render is the same, bit for bit, with or without shafts, however
//! the rays were batched.
//!
//! The region is tested against a node's four boxes in f32: against its bounding box, and, in
//! each of the three coordinate planes, against the lines of its projection's outline that are
//! not axis-aligned (a separating-axis test with a subset of the axes, so conservative). Every
//! line's offset is the maximum over the region's corners, computed in f64 and rounded up, and
//! the region is widened by `2^-14` of its largest coordinate, far more than the rounding of the
//! rays' ends and directions; the nodes' side of each test is bounded by `γ(5)`.

use glam::{DVec2, DVec3, Vec3, Vec4};

use super::{Aabb, WideNode, round_down, round_up, round_up_f32};
use crate::render::sphere::gamma32;

/// Lines per region: in each of the three coordinate planes, at most one slanted edge per
/// corner kind for two boxes (four), or two for a swept box.
const MAX_LINES: usize = 12;
/// How far the region is widened, relative to its largest coordinate.
const WIDEN: f64 = 1.0 / 16384.0;

/// A line of the region's outline in the plane of axes `a` and `b`: the region lies where
/// `na·x_a + nb·x_b ≤ offset`.
#[derive(Clone, Copy, Debug, Default)]
struct Line {
    a: usize,
    b: usize,
    na: f32,
    nb: f32,
    offset: f32,
}

/// The convex region a batch of light rays toward one light stays in.
#[derive(Clone, Copy, Debug)]
pub struct Shaft {
    lo: Vec4,
    hi: Vec4,
    lines: [Line; MAX_LINES],
    count: usize,
}

impl Shaft {
    /// The hull of two boxes: rays from points of `from` to points of `to` (a positional
    /// light's rays, from their origins to their ends).
    pub fn between(from: Aabb, to: Aabb) -> Shaft {
        let corners = |b: Aabb| -> [DVec3; 2] { [b.min.as_dvec3(), b.max.as_dvec3()] };
        let (f, t) = (corners(from), corners(to));
        let extent = scale(&[from, to]);
        let widen = WIDEN * extent;
        let mut shaft = Shaft::bounded(f[0].min(t[0]) - widen, f[1].max(t[1]) + widen);
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            // Corner `k` of a rectangle: the lower (0) or upper (1) side in `a` by bit 0, in
            // `b` by bit 1.
            let corner = |c: [DVec3; 2], k: usize| DVec2::new(c[k & 1][a], c[k >> 1][b]);
            let points: [DVec2; 8] = std::array::from_fn(|k| {
                if k < 4 {
                    corner(f, k)
                } else {
                    corner(t, k - 4)
                }
            });
            // A slanted edge of the outline joins the corners of one kind of the two
            // rectangles, where each sticks out beyond the other on one of that corner's two
            // sides (Haines and Wallace's test); its outward normal points to that corner's
            // quadrant.
            for k in 0..4 {
                let (side_a, side_b) = (k & 1, k >> 1);
                let beyond = |axis: usize, side: usize| {
                    let (x, y) = (f[side][axis], t[side][axis]);
                    if side == 0 { x < y } else { x > y }
                };
                if beyond(a, side_a) == beyond(b, side_b) {
                    continue;
                }
                let n = (points[k + 4] - points[k]).perp();
                let toward = DVec2::new(
                    if side_a == 0 { -1.0 } else { 1.0 },
                    if side_b == 0 { -1.0 } else { 1.0 },
                );
                let n = if n.dot(toward) < 0.0 { -n } else { n };
                shaft.line(a, b, n, &points, extent);
            }
        }
        shaft
    }

    /// A box swept to infinity along `direction`: rays from points of `from` along it (a
    /// directional light's rays, which share one direction).
    pub fn along(from: Aabb, direction: Vec3) -> Shaft {
        let (lo, hi) = (from.min.as_dvec3(), from.max.as_dvec3());
        let d = direction.as_dvec3();
        let extent = scale(&[from]);
        let widen = WIDEN * extent;
        let open = |x: f64, toward: bool, inf: f64| if toward { inf } else { x };
        let low = DVec3::new(
            open(lo.x, d.x < 0.0, f64::NEG_INFINITY),
            open(lo.y, d.y < 0.0, f64::NEG_INFINITY),
            open(lo.z, d.z < 0.0, f64::NEG_INFINITY),
        );
        let high = DVec3::new(
            open(hi.x, d.x > 0.0, f64::INFINITY),
            open(hi.y, d.y > 0.0, f64::INFINITY),
            open(hi.z, d.z > 0.0, f64::INFINITY),
        );
        let mut shaft = Shaft::bounded(low - widen, high + widen);
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            let w = DVec2::new(d[a], d[b]);
            if w == DVec2::ZERO {
                continue;
            }
            let points: [DVec2; 4] = std::array::from_fn(|k| {
                DVec2::new(
                    if k & 1 == 0 { lo[a] } else { hi[a] },
                    if k & 2 == 0 { lo[b] } else { hi[b] },
                )
            });
            // Perpendicular to the sweep, exactly (a swap and a negation), so that sweeping
            // changes nothing along the normal: the two sides of the swept rectangle.
            shaft.line(a, b, w.perp(), &points, extent);
            shaft.line(a, b, -w.perp(), &points, extent);
        }
        shaft
    }

    /// A region with only its bounding box, rounded outward to f32.
    fn bounded(lo: DVec3, hi: DVec3) -> Shaft {
        Shaft {
            lo: round_down(lo).extend(0.0),
            hi: round_up(hi).extend(0.0),
            lines: [Line::default(); MAX_LINES],
            count: 0,
        }
    }

    /// Adds the line with normal `n` (rounded to f32) through the farthest of `points` along
    /// it, widened: any normal is sound, since the region lies within the points' hull and the
    /// offset is their maximum; `extent` is the largest coordinate of the region.
    fn line(&mut self, a: usize, b: usize, n: DVec2, points: &[DVec2], extent: f64) {
        let (na, nb) = (n.x as f32, n.y as f32);
        if self.count == MAX_LINES
            || (na == 0.0 && nb == 0.0)
            || !(na.is_finite() && nb.is_finite())
        {
            return;
        }
        let n = DVec2::new(na.into(), nb.into());
        let far = points
            .iter()
            .map(|&p| n.dot(p))
            .fold(f64::NEG_INFINITY, f64::max);
        // A displacement of at most `w` in each coordinate moves `n·x` by at most `|n|₁·w`.
        let widen = WIDEN * n.abs().element_sum() * extent;
        self.lines[self.count] = Line {
            a,
            b,
            na,
            nb,
            offset: round_up_f32(far + widen),
        };
        self.count += 1;
    }

    /// Which of the node's four boxes may meet the region (bit `i` for lane `i`).
    #[inline]
    pub(super) fn overlaps(&self, node: &WideNode) -> u32 {
        let lane = |v: Vec4, axis: usize| Vec4::splat(v[axis]);
        let mut out = Vec4::ZERO.cmpne(Vec4::ZERO);
        for axis in 0..3 {
            out |= node.min[axis].cmpgt(lane(self.hi, axis));
            out |= node.max[axis].cmplt(lane(self.lo, axis));
        }
        for line in &self.lines[..self.count] {
            // The box's corner least far along the normal.
            let qa = if line.na > 0.0 {
                node.min[line.a]
            } else {
                node.max[line.a]
            };
            let qb = if line.nb > 0.0 {
                node.min[line.b]
            } else {
                node.max[line.b]
            };
            let (pa, pb) = (qa * line.na, qb * line.nb);
            let error = (pa.abs() + pb.abs()) * gamma32(5);
            out |= (pa + pb - error).cmpgt(Vec4::splat(line.offset));
        }
        !out.bitmask() & u32::from(node.valid)
    }
}

/// The largest coordinate of the boxes, for the widening.
fn scale(boxes: &[Aabb]) -> f64 {
    boxes
        .iter()
        .map(|b| f64::from(b.min.abs().max(b.max.abs()).max_element()))
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::super::{BoxRay, Bvh, Cut, TraversalStack, Visit};
    use super::*;

    fn rng(seed: u64) -> impl FnMut() -> f32 {
        let mut rng = crate::test_rng::XorShift::new(seed);
        move || rng.unit_f32()
    }

    /// A field of small spheres' boxes, sparse enough that shafts hold a few leaves.
    fn field(n: usize, next: &mut impl FnMut() -> f32) -> Vec<Aabb> {
        (0..n)
            .map(|_| {
                let c = Vec3::new(
                    next() * 200.0 - 100.0,
                    next() * 10.0,
                    next() * 200.0 - 100.0,
                );
                Aabb::of_sphere(c, 0.2 + next())
            })
            .collect()
    }

    /// Forty origins on a patch of the ground (2 by 2 units, times `spread`), as one batch of a
    /// tile's hits.
    fn patch(next: &mut impl FnMut() -> f32, spread: f32) -> Vec<Vec3> {
        let corner = Vec3::new(next() * 180.0 - 90.0, 0.0, next() * 180.0 - 90.0);
        (0..40)
            .map(|_| corner + Vec3::new(next() * 2.0, next() * 0.5, next() * 2.0) * spread)
            .collect()
    }

    /// The box of some points.
    fn bound(points: impl Iterator<Item = Vec3>) -> Aabb {
        points.fold(Aabb::EMPTY, |b, p| b.union(Aabb { min: p, max: p }))
    }

    /// The leaves the walk visits for a ray, in its order.
    fn walked(bvh: &Bvh, ray: &BoxRay, t_max: f32) -> Vec<(usize, usize)> {
        let mut seen = Vec::new();
        bvh.traverse_any_order(ray, t_max, &mut TraversalStack::default(), |f, c| {
            seen.push((f, c));
            Visit::Continue(t_max)
        });
        seen
    }

    /// The leaves the walk from the cut visits for a ray, in its order.
    fn from_cut(bvh: &Bvh, cut: &Cut, ray: &BoxRay, t_max: f32) -> Vec<(usize, usize)> {
        let mut seen = Vec::new();
        let mut stack = TraversalStack::default();
        bvh.walk::<false>(ray, t_max, Some(cut), &mut stack, |f, c| {
            seen.push((f, c));
            Visit::Continue(t_max)
        });
        seen
    }

    /// Walked from the cut, a ray visits leaves the walk visits, in the walk's order (a box
    /// holds the boxes below it, and the f32 slab test keeps that order), and none that the
    /// ray's segment really meets (in f64, with a margin) is left out.
    fn check(bvh: &Bvh, cut: &Cut, o: Vec3, d: Vec3, t_max: f32, boxes: &[Aabb]) {
        let ray = BoxRay::new(o, d);
        let walk = walked(bvh, &ray, t_max);
        let cut_walk = from_cut(bvh, cut, &ray, t_max);
        let mut at = 0;
        for l in &cut_walk {
            at += walk[at..]
                .iter()
                .position(|w| w == l)
                .expect("the walk's, in order")
                + 1;
        }
        let (o64, d64) = (o.as_dvec3(), d.as_dvec3());
        let end = if t_max.is_finite() {
            f64::from(t_max)
        } else {
            1e9
        };
        for &(first, count) in &walk {
            let meets = (first..first + count).any(|k| {
                let i = bvh.order[k];
                i != super::super::HOLE && segment_meets(o64, d64, end, boxes[i as usize])
            });
            if meets {
                assert!(cut_walk.contains(&(first, count)), "leaf {first} left out");
            }
        }
    }

    /// Slab test in f64 of the segment `o + t·d`, `0 < t < end`, against a box.
    fn segment_meets(o: DVec3, d: DVec3, end: f64, b: Aabb) -> bool {
        let (mut t0, mut t1) = (0.0f64, end);
        for a in 0..3 {
            let (lo, hi) = (f64::from(b.min[a]), f64::from(b.max[a]));
            if d[a] == 0.0 {
                if o[a] < lo || o[a] > hi {
                    return false;
                }
                continue;
            }
            let (mut n, mut f) = ((lo - o[a]) / d[a], (hi - o[a]) / d[a]);
            if n > f {
                std::mem::swap(&mut n, &mut f);
            }
            t0 = t0.max(n);
            t1 = t1.min(f);
        }
        t0 <= t1
    }

    #[test]
    fn a_point_lights_shaft_keeps_every_leaf_its_rays_meet() {
        let mut next = rng(0x1234_5678_9abc_def1);
        let boxes = field(3000, &mut next);
        let bvh = Bvh::build(&boxes).unwrap();
        let mut cut = Cut::default();
        let (mut leaves_only, mut with_subtrees) = (0, 0);
        for k in 0..300 {
            let light = Vec3::new(next() * 100.0 - 50.0, 40.0 + next() * 40.0, next() * 100.0);
            // Every third batch from a patch fifty times as wide, whose shaft meets many leaves.
            let spread = if k % 3 == 0 { 50.0 } else { 1.0 };
            let origins = patch(&mut next, spread);
            let rays: Vec<(Vec3, Vec3, f32)> = origins
                .iter()
                .map(|&o| {
                    let to = light - o;
                    (o, to.normalize(), to.length() * (1.0 - 1.0 / 65536.0))
                })
                .collect();
            let from = bound(rays.iter().map(|r| r.0));
            let to = bound(rays.iter().map(|r| r.0 + r.2 * r.1));
            assert!(bvh.gather(&Shaft::between(from, to), &mut cut));
            if cut.subtrees() == 0 {
                leaves_only += 1;
            } else {
                with_subtrees += 1;
            }
            for &(o, d, t) in &rays {
                check(&bvh, &cut, o, d, t, &boxes);
            }
        }
        // Most narrow shafts' cuts are leaves (at most 16 of the tree's 750); the wide ones
        // stop higher.
        assert!(
            leaves_only > 150 && with_subtrees > 80,
            "{leaves_only} cuts of leaves, {with_subtrees} with subtrees"
        );
    }

    #[test]
    fn a_directional_lights_shaft_keeps_every_leaf_its_rays_meet() {
        let mut next = rng(0x0fed_cba9_8765_4321);
        let boxes = field(3000, &mut next);
        let bvh = Bvh::build(&boxes).unwrap();
        let mut cut = Cut::default();
        let (mut leaves_only, mut with_subtrees) = (0, 0);
        for k in 0..300 {
            let d = if k % 10 == 0 {
                // Straight up: the sweep is along one axis.
                Vec3::Y
            } else {
                Vec3::new(next() - 0.5, 1.0, next() - 0.5).normalize()
            };
            let spread = if k % 3 == 0 { 50.0 } else { 1.0 };
            let origins = patch(&mut next, spread);
            let from = bound(origins.iter().copied());
            assert!(bvh.gather(&Shaft::along(from, d), &mut cut));
            if cut.subtrees() == 0 {
                leaves_only += 1;
            } else {
                with_subtrees += 1;
            }
            for &o in &origins {
                check(&bvh, &cut, o, d, f32::INFINITY, &boxes);
            }
        }
        assert!(
            leaves_only > 150 && with_subtrees > 80,
            "{leaves_only} cuts of leaves, {with_subtrees} with subtrees"
        );
    }

    /// A shaft over the whole scene cuts the tree near the root, and rays walked from there
    /// still visit every leaf they meet, in the walk's order.
    #[test]
    fn a_wide_shaft_cuts_near_the_root() {
        let mut next = rng(7);
        let boxes = field(3000, &mut next);
        let bvh = Bvh::build(&boxes).unwrap();
        let all = boxes.iter().fold(Aabb::EMPTY, |a, &b| a.union(b));
        let light = Vec3::splat(500.0);
        let mut cut = Cut::default();
        assert!(bvh.gather(
            &Shaft::between(
                all,
                Aabb {
                    min: light,
                    max: light
                }
            ),
            &mut cut
        ));
        assert!(cut.subtrees() > 0);
        for _ in 0..500 {
            let o = all.min + (all.max - all.min) * Vec3::new(next(), next(), next());
            let to = light - o;
            check(&bvh, &cut, o, to.normalize(), to.length() * 0.999, &boxes);
        }
    }
}
