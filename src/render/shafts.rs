//! The shafts of a batch of light rays: per light, the cut of the tree by the region that the
//! batch's rays from eye rays' hits stay in (`bvh/shaft.rs`, `bvh/cut.rs`), found once, so
//! that each such ray starts its walk there instead of at the root: a handful of leaves' boxes
//! where the shaft meets few, the levels above the cut skipped where it meets many. Rays from
//! reflection and refraction hits are spread over the scene; in a shaft they would widen it
//! for all, so they walk from the root. Since a cut gives the walk's answer, none of this
//! changes a pixel.

use glam::{Vec3, Vec3A};

use super::bvh::{Cut, Shaft, SimdBounds};
use super::prepared::PreparedScene;

/// Lights up to which batches are given shafts: each costs a pass over the batch's rays and a
/// gathering per batch, which many lights would not repay.
pub const SHAFT_LIGHTS: usize = 8;
/// Light rays a batch: consecutive rays from eye rays' hits come from neighbouring pixels, so
/// a batch's origins are close together and its shafts narrow. A shaft's gathering costs
/// about as much as a few dozen rays' walks, which a batch this size repays.
pub const BATCH: usize = 512;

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

/// Per light: the current batch's cut.
#[derive(Debug, Default)]
pub struct Shafts {
    cuts: Vec<Cut>,
    has_cut: Vec<bool>,
    /// Per light, the bounds of the origins and far ends of the batch's rays that leave eye
    /// rays' hits (the only rays the shafts serve).
    from: Vec<SimdBounds>,
    to: Vec<SimdBounds>,
    /// Whether every ray of the light that the shaft serves is one it describes: along the
    /// light's direction, if it is directional.
    usable: Vec<bool>,
    /// Per light, whether it is directional, and then the direction of its rays (else zero).
    along: Vec<(bool, Vec3A)>,
}

impl Shafts {
    /// Shafts for a scene's light rays, or none where they would not pay: more than
    /// [`SHAFT_LIGHTS`] lights, or a tree of one node (walked as cheaply as a cut).
    pub fn new(scene: &PreparedScene) -> Shafts {
        let n = scene.lights.len();
        if !scene.shadows || n > SHAFT_LIGHTS || !scene.bvh.has_inner_nodes() {
            return Shafts::default();
        }
        Shafts {
            cuts: vec![Cut::default(); n],
            has_cut: vec![false; n],
            from: vec![SimdBounds::EMPTY; n],
            to: vec![SimdBounds::EMPTY; n],
            usable: vec![true; n],
            along: scene
                .lights
                .iter()
                .map(|l| {
                    (
                        l.directional,
                        if l.directional {
                            l.position.into()
                        } else {
                            Vec3A::ZERO
                        },
                    )
                })
                .collect(),
        }
    }

    /// Finds each light's cut for a batch of rays.
    pub fn prepare(&mut self, scene: &PreparedScene, rays: impl Iterator<Item = ShadowRay>) {
        if self.cuts.is_empty() {
            return;
        }
        self.from.fill(SimdBounds::EMPTY);
        self.to.fill(SimdBounds::EMPTY);
        self.usable.fill(true);
        // Both boxes and the direction's test for every ray, whichever kind its light is, with
        // no branch on it: consecutive rays go to different lights, in no pattern a predictor
        // learns (a directional light's far ends are not finite, and its `to` is not used). A
        // ray that is not finite is not walked at all; one that overflows makes its bounds
        // infinite, and an infinite shaft culls nothing.
        for ray in rays {
            let l = ray.light as usize;
            let (o, d) = (Vec3A::from(ray.o), Vec3A::from(ray.d));
            let end = o + ray.t_max * d;
            self.from[l].grow(o, o);
            self.to[l].grow(end, end);
            let (directional, along) = self.along[l];
            self.usable[l] &= !directional | d.cmpeq(along).all();
        }
        for l in 0..self.cuts.len() {
            self.has_cut[l] = false;
            let from = self.from[l].aabb();
            // No rays toward it in this batch, or one the shaft would not hold.
            if from.min.x > from.max.x || !self.usable[l] {
                continue;
            }
            let shaft = match self.along[l] {
                (true, d) => Shaft::along(from, d.into()),
                (false, _) => Shaft::between(from, self.to[l].aabb()),
            };
            self.has_cut[l] = scene.bvh.gather(&shaft, &mut self.cuts[l]);
        }
    }

    /// The cut for the light's rays in the current batch, if it has one.
    #[inline]
    pub fn cut(&self, light: u32) -> Option<&Cut> {
        let l = light as usize;
        self.has_cut
            .get(l)
            .is_some_and(|&b| b)
            .then(|| &self.cuts[l])
    }
}
