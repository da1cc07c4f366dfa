//! Which points (the eye, the lights) lie inside which spheres, for the whole-scene warnings, in
//! time that grows with spheres × log(points) rather than spheres × points: the points in a
//! static k-d tree (Bentley, "Multidimensional binary search trees used for associative
//! searching", CACM 1975), each subtree counting the points in it not found yet, so that a
//! sphere's query skips every subtree whose points are all found.

use glam::DVec3;

/// Points not yet found inside a sphere.
pub struct PointTree {
    /// The points' indices, in the tree's order: the node of a range `lo..hi` is its middle.
    order: Vec<u32>,
    points: Vec<DVec3>,
    /// Per node (by its position in `order`): how many points of its subtree are not found.
    remaining: Vec<u32>,
    found: Vec<bool>,
}

impl PointTree {
    /// A tree of `points`.
    pub fn new(points: &[DVec3]) -> Self {
        let mut order: Vec<u32> = (0..points.len() as u32).collect();
        build(&mut order, points, 0);
        let mut remaining = vec![0; points.len()];
        count(&mut remaining, 0, points.len());
        PointTree {
            order,
            points: points.to_vec(),
            remaining,
            found: vec![false; points.len()],
        }
    }

    /// Whether every point has been found.
    pub fn all_found(&self) -> bool {
        self.remaining.is_empty() || self.remaining[self.remaining.len() / 2] == 0
    }

    /// Calls `each` with the index of every point not found yet that lies strictly inside the
    /// sphere (`|p - center| < radius`), and marks it found.
    pub fn take_inside(&mut self, center: DVec3, radius: f64, each: &mut impl FnMut(usize)) {
        let mut hits = Vec::new();
        self.query(0, self.order.len(), 0, center, radius, &mut hits);
        for at in hits {
            self.mark(at);
            each(self.order[at] as usize);
        }
    }

    fn query(
        &self,
        lo: usize,
        hi: usize,
        depth: usize,
        center: DVec3,
        radius: f64,
        hits: &mut Vec<usize>,
    ) {
        if lo >= hi {
            return;
        }
        let mid = lo + (hi - lo) / 2;
        if self.remaining[mid] == 0 {
            return;
        }
        let p = self.points[self.order[mid] as usize];
        if !self.found[mid] && (p - center).length() < radius {
            hits.push(mid);
        }
        let axis = depth % 3;
        if center[axis] - radius <= p[axis] {
            self.query(lo, mid, depth + 1, center, radius, hits);
        }
        if center[axis] + radius >= p[axis] {
            self.query(mid + 1, hi, depth + 1, center, radius, hits);
        }
    }

    /// Marks the point at `at` (a position in `order`) found, down the path to it.
    fn mark(&mut self, at: usize) {
        self.found[at] = true;
        let (mut lo, mut hi) = (0, self.order.len());
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            self.remaining[mid] -= 1;
            match at.cmp(&mid) {
                std::cmp::Ordering::Less => hi = mid,
                std::cmp::Ordering::Greater => lo = mid + 1,
                std::cmp::Ordering::Equal => break,
            }
        }
    }
}

/// Orders `order` so that each range's middle splits it along the axis of its depth.
fn build(order: &mut [u32], points: &[DVec3], depth: usize) {
    if order.len() <= 1 {
        return;
    }
    let axis = depth % 3;
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| {
        points[a as usize][axis].total_cmp(&points[b as usize][axis])
    });
    let (left, right) = order.split_at_mut(mid);
    build(left, points, depth + 1);
    build(&mut right[1..], points, depth + 1);
}

/// Fills each node's count with the size of its subtree.
fn count(remaining: &mut [u32], lo: usize, hi: usize) {
    if lo >= hi {
        return;
    }
    let mid = lo + (hi - lo) / 2;
    remaining[mid] = (hi - lo) as u32;
    count(remaining, lo, mid);
    count(remaining, mid + 1, hi);
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    proptest! {
        /// The tree finds what testing every point against every sphere finds.
        #[test]
        fn agrees_with_the_pairwise_test(
            points in prop::collection::vec((-4i32..4, -4i32..4, -4i32..4), 0..60),
            spheres in prop::collection::vec(((-4i32..4, -4i32..4, -4i32..4), 0u8..6), 0..30),
        ) {
            let points: Vec<DVec3> = points
                .iter()
                .map(|&(x, y, z)| DVec3::new(x as f64, y as f64, z as f64 * 0.5))
                .collect();
            let mut tree = PointTree::new(&points);
            let mut expected = vec![None; points.len()];
            let mut got = vec![None; points.len()];
            for (n, &((x, y, z), r)) in spheres.iter().enumerate() {
                let center = DVec3::new(x as f64, y as f64, z as f64);
                let radius = r as f64 * 0.75;
                for (p, e) in points.iter().zip(&mut expected) {
                    if e.is_none() && (*p - center).length() < radius {
                        *e = Some(n);
                    }
                }
                tree.take_inside(center, radius, &mut |i| got[i] = Some(n));
            }
            prop_assert_eq!(got, expected);
            prop_assert_eq!(tree.all_found(), points.is_empty() || tree.found.iter().all(|&f| f));
        }
    }
}
