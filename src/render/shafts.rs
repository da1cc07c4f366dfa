//! The shafts of a batch of light rays: per light, the leaves its rays in the batch may cross
//! (`bvh/shaft.rs`), found once, so that each ray tests a handful of boxes instead of walking
//! the tree. A light whose shaft meets too many leaves is walked ray by ray, and is not tried
//! again for a few batches; since a list gives the walk's answer, none of this changes a pixel.

use glam::Vec3;

use super::bvh::{Aabb, LeafList, Shaft, TraversalStack};
use super::prepared::PreparedScene;

/// Lights up to which batches are given shafts: each costs a pass over the batch's rays and a
/// gathering per batch, which many lights would not repay.
pub const SHAFT_LIGHTS: usize = 8;
/// Light rays a batch: consecutive rays come from neighbouring pixels, so a batch's origins
/// are close together and its shafts narrow.
pub const BATCH: usize = 256;
/// The most batches a light is left to the walk after its shaft met too many leaves.
const MAX_WAIT: u8 = 32;

/// One light ray as the shafts see it.
#[derive(Clone, Copy, Debug)]
pub struct ShadowRay {
    /// The light's index.
    pub light: u32,
    /// Origin.
    pub o: Vec3,
    /// Direction (unit).
    pub d: Vec3,
    /// Far end of the segment (infinite for a directional light).
    pub t_max: f32,
}

/// Per light: the current batch's list, and how long to leave it to the walk.
#[derive(Debug, Default)]
pub struct Shafts {
    lists: Vec<LeafList>,
    listed: Vec<bool>,
    from: Vec<Aabb>,
    to: Vec<Aabb>,
    /// Whether every ray of the light in the batch is one its shaft describes: along the
    /// light's direction, if it is directional.
    usable: Vec<bool>,
    /// Per light, the direction of its rays if it is directional.
    direction: Vec<Option<Vec3>>,
    /// Batches still to leave to the walk, and how many after the next failure.
    wait: Vec<(u8, u8)>,
}

impl Shafts {
    /// Shafts for a scene's light rays, or none where they would not pay: more than
    /// [`SHAFT_LIGHTS`] lights, or a tree of one node (walked as cheaply as a list of its
    /// leaves).
    pub fn new(scene: &PreparedScene) -> Shafts {
        let n = scene.lights.len();
        if !scene.shadows || n > SHAFT_LIGHTS || !scene.bvh.has_inner_nodes() {
            return Shafts::default();
        }
        Shafts {
            lists: vec![LeafList::default(); n],
            listed: vec![false; n],
            from: vec![EMPTY; n],
            to: vec![EMPTY; n],
            usable: vec![true; n],
            direction: scene
                .lights
                .iter()
                .map(|l| l.directional.then_some(l.position))
                .collect(),
            wait: vec![(0, 1); n],
        }
    }

    /// Finds each light's list for a batch of rays.
    pub fn prepare(
        &mut self,
        scene: &PreparedScene,
        stack: &mut TraversalStack,
        rays: impl Iterator<Item = ShadowRay>,
    ) {
        if self.lists.is_empty() {
            return;
        }
        self.from.fill(EMPTY);
        self.to.fill(EMPTY);
        self.usable.fill(true);
        // A ray that is not finite is not walked at all; one that overflows makes its bounds
        // infinite, and an infinite shaft culls nothing.
        for ray in rays {
            let l = ray.light as usize;
            self.from[l] = grow(self.from[l], ray.o);
            match self.direction[l] {
                Some(d) => self.usable[l] &= ray.d == d,
                None => self.to[l] = grow(self.to[l], ray.o + ray.t_max * ray.d),
            }
        }
        for l in 0..self.lists.len() {
            self.listed[l] = false;
            let from = self.from[l];
            // No rays toward it in this batch, or one the shaft would not hold.
            if from.min.x > from.max.x || !self.usable[l] {
                continue;
            }
            let (wait, next) = &mut self.wait[l];
            if *wait > 0 {
                *wait -= 1;
                continue;
            }
            let shaft = match self.direction[l] {
                Some(d) => Shaft::along(from, d),
                None => Shaft::between(from, self.to[l]),
            };
            self.listed[l] = scene.bvh.gather(&shaft, stack, &mut self.lists[l]);
            if self.listed[l] {
                *next = 1;
            } else {
                *wait = *next;
                *next = (*next * 2).min(MAX_WAIT);
            }
        }
    }

    /// The list of the light's rays in the current batch, if it has one.
    #[inline]
    pub fn list(&self, light: u32) -> Option<&LeafList> {
        let l = light as usize;
        self.listed
            .get(l)
            .is_some_and(|&b| b)
            .then(|| &self.lists[l])
    }
}

const EMPTY: Aabb = Aabb {
    min: Vec3::splat(f32::INFINITY),
    max: Vec3::splat(f32::NEG_INFINITY),
};

fn grow(b: Aabb, p: Vec3) -> Aabb {
    Aabb {
        min: b.min.min(p),
        max: b.max.max(p),
    }
}
