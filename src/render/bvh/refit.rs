//! Refitting: new boxes for the same tree. The prepared scene is camera-relative, so moving the
//! eye moves every box; the viewer keeps the tree's shape (which primitives each node holds) and
//! recomputes its boxes bottom-up in one linear pass, rather than building again (the "refit"
//! of pbrt-v4's and Embree's dynamic scenes; Wald, Boulos, Shirley 2007, "Ray Tracing Deformable
//! Scenes Using Dynamic Bounding Volume Hierarchies").

use super::{Aabb, Bvh, WIDTH};
use crate::render::film::{OutOfMemory, try_buffer};

impl Bvh {
    /// A copy, or [`OutOfMemory`]: the tree is as large as the scene.
    pub fn try_clone(&self) -> Result<Bvh, OutOfMemory> {
        Ok(Bvh {
            nodes: try_buffer(self.nodes.len(), |v| v.extend_from_slice(&self.nodes))?,
            order: try_buffer(self.order.len(), |v| v.extend_from_slice(&self.order))?,
            single_leaf: self.single_leaf,
            copies: self.copies,
        })
    }

    /// Sets every node's boxes to the union of its contents, with `slot_box(i)` the box of the
    /// primitive in slot `i` of [`Bvh::order`]. Leaves first, in parallel (they are most of the
    /// work and independent); then interior lanes in one pass from the last node to the first,
    /// which sees every child refitted before its parent, since the tree is laid out
    /// depth-first. With the boxes the tree was built on, the result is the built tree, bit for
    /// bit: min and max are exact.
    pub fn refit(&mut self, slot_box: impl Fn(usize) -> Aabb + Sync) {
        use rayon::prelude::*;
        self.nodes
            .par_iter_mut()
            .with_min_len(1024)
            .for_each(|node| {
                for lane in 0..WIDTH {
                    if node.valid & (1 << lane) != 0 && node.count[lane] > 0 {
                        let first = node.first[lane] as usize;
                        let bounds = (first..first + node.count[lane] as usize)
                            .map(&slot_box)
                            .fold(Aabb::EMPTY, Aabb::union);
                        node.set(lane, bounds);
                    }
                }
            });
        for index in (0..self.nodes.len()).rev() {
            for lane in 0..WIDTH {
                let node = &self.nodes[index];
                if node.valid & (1 << lane) != 0 && node.count[lane] == 0 {
                    let bounds = self.nodes[node.first[lane] as usize].bounds();
                    self.nodes[index].set(lane, bounds);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::super::deterministic_build;
    use super::*;

    /// The slots of the primitives under lane `lane` of node `index`.
    fn slots_under(bvh: &Bvh, index: usize, lane: usize, out: &mut Vec<usize>) {
        let node = &bvh.nodes[index];
        let first = node.first[lane] as usize;
        if node.count[lane] > 0 {
            out.extend(first..first + node.count[lane] as usize);
        } else {
            for l in 0..WIDTH {
                if bvh.nodes[first].valid & (1 << l) != 0 {
                    slots_under(bvh, first, l, out);
                }
            }
        }
    }

    /// Refitting on the boxes the tree was built from gives the built tree, bit for bit; on
    /// moved boxes, every lane's box holds each box beneath it and touches one on every face.
    #[test]
    fn refit_gives_the_built_boxes_and_tight_moved_ones() {
        for n in [3u32, 17, 1000, 20_000] {
            let boxes = deterministic_build::boxes(n);
            let built = Bvh::build_keyed(&boxes, |i| i % 5).unwrap();
            let mut refitted = built.clone();
            refitted.refit(|slot| boxes[built.order[slot] as usize]);
            assert_eq!(
                deterministic_build::hash_of(&refitted),
                deterministic_build::hash_of(&built),
                "{n} boxes"
            );

            let moved: Vec<Aabb> = boxes
                .iter()
                .map(|b| Aabb::of_sphere((b.min + b.max) * 0.5 + Vec3::new(3.3, -70.1, 1e3), 0.5))
                .collect();
            refitted.refit(|slot| moved[built.order[slot] as usize]);
            assert_eq!(refitted.order, built.order);
            let mut slots = Vec::new();
            for (index, node) in refitted.nodes.iter().enumerate() {
                for lane in (0..WIDTH).filter(|l| node.valid & (1 << l) != 0) {
                    slots.clear();
                    slots_under(&refitted, index, lane, &mut slots);
                    let under: Vec<Aabb> = slots
                        .iter()
                        .map(|&s| moved[refitted.order[s] as usize])
                        .collect();
                    for axis in 0..3 {
                        let (lo, hi) = (node.min[axis][lane], node.max[axis][lane]);
                        assert!(under.iter().all(|b| lo <= b.min[axis] && b.max[axis] <= hi));
                        assert!(under.iter().any(|b| b.min[axis] == lo));
                        assert!(under.iter().any(|b| b.max[axis] == hi));
                    }
                }
            }
        }
    }
}
