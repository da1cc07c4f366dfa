//! Adaptive supersampling: more eye rays only where a tile's first results disagree.
//!
//! The rule, after POV-Ray's `+AM` anti-aliasing (POV-Ray 3.7 reference, "Anti-aliasing
//! options") with R2 samples in place of POV-Ray's sub-pixel grid:
//! 1. every pixel traces sample 0, its centre;
//! 2. a pixel whose centre differs from any of its 8 neighbours' centres by more than the
//!    threshold is refined to [`FIRST`] samples (samples 0–15 of the R2 sequence, `camera.rs`);
//! 3. a refined pixel whose samples so far differ among themselves by more than the threshold
//!    goes on to [`GROWTH`]× as many, and so on; every count is cut to `samples`.
//!
//! The difference of two colours is the largest channel difference of the colours clamped to
//! [0, 1], as an 8-bit image shows them: `max_c |clamp(a_c) − clamp(b_c)|`.
//!
//! Decisions must not depend on where a tile (or a part of the frame) ends: a pixel at a tile's
//! edge reads centres that belong to the next tile. Each tile therefore also traces the centres
//! of the one-pixel ring around it (inside the frame) without adding them to the film; a centre
//! depends only on its pixel, so the ring sees exactly what the neighbouring tile sees. Steps 3
//! and on read only the pixel's own samples. A pixel refined to `samples` sums exactly the rays
//! of a uniform render at `samples`, so it comes out bit-identical to it.

use glam::Vec3;

use super::film::sample_value;

/// The most sample slots (three fixed-point sums each) a worker holds in one refinement pass:
/// a pass of more pixels × samples runs in chunks of pixels, so that a worker's sums stay
/// near 400 KB at 4096 samples as at 16.
pub const PASS_SLOTS: usize = 8192;

/// Samples of a pixel's first refinement. Fewer decide too early: where an edge cuts a
/// fifth off a pixel, 4 samples all miss it 41% of the time (0.8^4), agree, and stop; on
/// model1 those pixels carried most of the error of a 1 → 4 → 16 ladder. 16 R2 samples leave
/// no gap of that size.
pub const FIRST: u32 = 16;

/// How many times the samples grow in each later refinement.
pub const GROWTH: u32 = 4;

/// The sample count after `have` samples: [`FIRST`] after the centre, then [`GROWTH`] times
/// as many, at most `samples`.
pub fn next_count(have: u32, samples: u32) -> u32 {
    let next = if have <= 1 {
        FIRST
    } else {
        have.saturating_mul(GROWTH)
    };
    next.min(samples)
}

/// The difference of two colours as the threshold reads it: the largest channel difference of
/// the colours clamped to [0, 1] (NaN counts as 0).
pub fn difference(a: Vec3, b: Vec3) -> f32 {
    (clamp01(a) - clamp01(b)).abs().max_element()
}

fn clamp01(c: Vec3) -> Vec3 {
    let ch = |v: f32| if v > 0.0 { v.min(1.0) } else { 0.0 };
    Vec3::new(ch(c.x), ch(c.y), ch(c.z))
}

/// One tile's adaptive state, reused from tile to tile by a worker.
#[derive(Debug, Default)]
pub(crate) struct AdaptiveTile {
    /// The tile's size and the frame's.
    w: u32,
    h: u32,
    /// The frame coordinates of the ring's top-left cell (one left of and above the tile), as
    /// signed values since it may lie outside the frame.
    ox: i64,
    oy: i64,
    /// Ring grid cells (`(w + 2) × (h + 2)`, row-major) whose centres are traced: those inside
    /// the frame.
    pub cells: Vec<u32>,
    /// Per ring cell, its centre colour; only cells in `cells` are meaningful.
    centres: Vec<Vec3>,
    /// Per ring cell, whether it lies inside the frame.
    inside: Vec<bool>,
    /// Per tile pixel, the fixed-point sums of its samples so far (three channels).
    pub pixel_sums: Vec<u128>,
    /// Per tile pixel, its samples so far.
    pub counts: Vec<u32>,
    /// Per tile pixel, the smallest and largest clamped channel values of its samples.
    lo: Vec<Vec3>,
    hi: Vec<Vec3>,
    /// Tile pixels to refine next, in increasing order.
    pub refine: Vec<u32>,
    /// Per pixel of `refine`, whether the pass so far keeps it.
    keep: Vec<bool>,
}

impl AdaptiveTile {
    /// Starts a tile of `w × h` pixels whose top-left is `(x0, y0)` in a `frame`: fills
    /// [`AdaptiveTile::cells`] with the ring cells to trace.
    pub fn begin(&mut self, (x0, y0): (u32, u32), (w, h): (u32, u32), frame: (u32, u32)) {
        self.w = w;
        self.h = h;
        self.ox = i64::from(x0) - 1;
        self.oy = i64::from(y0) - 1;
        let (rw, rh) = (w + 2, h + 2);
        let cells = (rw * rh) as usize;
        self.cells.clear();
        self.inside.clear();
        self.inside.resize(cells, false);
        self.centres.clear();
        self.centres.resize(cells, Vec3::ZERO);
        for cy in 0..rh {
            for cx in 0..rw {
                let (x, y) = (self.ox + i64::from(cx), self.oy + i64::from(cy));
                if (0..i64::from(frame.0)).contains(&x) && (0..i64::from(frame.1)).contains(&y) {
                    let cell = cy * rw + cx;
                    self.cells.push(cell);
                    self.inside[cell as usize] = true;
                }
            }
        }
        let pixels = (w * h) as usize;
        self.pixel_sums.clear();
        self.pixel_sums.resize(3 * pixels, 0);
        self.counts.clear();
        self.counts.resize(pixels, 0);
        self.lo.clear();
        self.lo.resize(pixels, Vec3::ZERO);
        self.hi.clear();
        self.hi.resize(pixels, Vec3::ZERO);
        self.refine.clear();
    }

    /// The frame coordinates of ring cell `cell`, which lies inside the frame.
    pub fn cell_pixel(&self, cell: u32) -> (u32, u32) {
        let rw = self.w + 2;
        (
            (self.ox + i64::from(cell % rw)) as u32,
            (self.oy + i64::from(cell / rw)) as u32,
        )
    }

    /// The ring cell of tile pixel `p`.
    fn cell_of(&self, p: u32) -> usize {
        ((p / self.w + 1) * (self.w + 2) + p % self.w + 1) as usize
    }

    /// Takes the traced centres (`sums` holds three channels per ring cell, indexed by cell):
    /// each tile pixel's centre becomes its first sample, and [`AdaptiveTile::refine`] the
    /// pixels whose centre differs from a neighbour's by more than `threshold`.
    pub fn after_centres(&mut self, sums: &[u128], threshold: f32) {
        for &cell in &self.cells {
            let c = cell as usize;
            self.centres[c] = clamp01(sample_value(&sums[3 * c..3 * c + 3]));
        }
        let rw = (self.w + 2) as usize;
        self.refine.clear();
        for p in 0..self.w * self.h {
            let c = self.cell_of(p);
            let i = p as usize;
            self.pixel_sums[3 * i..3 * i + 3].copy_from_slice(&sums[3 * c..3 * c + 3]);
            self.counts[i] = 1;
            let centre = self.centres[c];
            self.lo[i] = centre;
            self.hi[i] = centre;
            // The 8 neighbours; the ring keeps every index in bounds.
            let differs = [c - rw - 1, c - rw, c - rw + 1, c - 1, c + 1, c + rw - 1]
                .into_iter()
                .chain([c + rw, c + rw + 1])
                .any(|q| self.inside[q] && difference(centre, self.centres[q]) > threshold);
            if differs {
                self.refine.push(p);
            }
        }
    }

    /// Takes part of a refinement pass: `sums` holds, for the pixels
    /// `refine[first..first + n]`, `batch` samples each (three channels per sample, pixel by
    /// pixel), which bring them to `count` samples. A pixel whose samples differ by more than
    /// `threshold` is kept for the next pass if `count < samples`; [`AdaptiveTile::end_pass`]
    /// then keeps only those.
    pub fn after_batch(
        &mut self,
        first: usize,
        sums: &[u128],
        (batch, count): (u32, u32),
        samples: u32,
        threshold: f32,
    ) {
        let batch = batch as usize;
        if first == 0 {
            self.keep.clear();
        }
        for (r, pixel_samples) in sums.chunks_exact(3 * batch).enumerate() {
            let i = self.refine[first + r] as usize;
            for s in pixel_samples.chunks_exact(3) {
                for (acc, &v) in self.pixel_sums[3 * i..3 * i + 3].iter_mut().zip(s) {
                    *acc = acc.saturating_add(v);
                }
                let v = clamp01(sample_value(s));
                self.lo[i] = self.lo[i].min(v);
                self.hi[i] = self.hi[i].max(v);
            }
            self.counts[i] = count;
            self.keep
                .push(count < samples && (self.hi[i] - self.lo[i]).max_element() > threshold);
        }
    }

    /// Ends a refinement pass: [`AdaptiveTile::refine`] keeps the pixels to refine further.
    pub fn end_pass(&mut self) {
        let mut keep = self.keep.iter();
        self.refine.retain(|_| keep.next() == Some(&true));
    }

    /// Pixels of the tile given more than one sample, and the samples of all of them.
    pub fn totals(&self) -> (u64, u64) {
        let refined = self.counts.iter().filter(|&&n| n > 1).count() as u64;
        let samples = self.counts.iter().map(|&n| u64::from(n)).sum();
        (refined, samples)
    }
}

#[cfg(test)]
mod tests {
    use super::super::film::to_fixed;
    use super::*;

    #[test]
    fn counts_go_to_sixteen_then_grow_fourfold_up_to_samples() {
        let ladder = |samples| {
            let mut v = vec![1];
            while *v.last().unwrap() < samples {
                v.push(next_count(*v.last().unwrap(), samples));
            }
            v
        };
        assert_eq!(ladder(16), [1, 16]);
        assert_eq!(ladder(4), [1, 4]);
        assert_eq!(ladder(2), [1, 2]);
        assert_eq!(ladder(300), [1, 16, 64, 256, 300]);
        assert_eq!(ladder(1), [1]);
    }

    #[test]
    fn difference_is_the_largest_clamped_channel_difference() {
        assert_eq!(
            difference(Vec3::new(0.5, 0.2, 0.0), Vec3::new(0.25, 0.3, 0.0)),
            0.25
        );
        // Above 1 and below 0 an 8-bit image shows no difference.
        assert_eq!(difference(Vec3::splat(5.0), Vec3::splat(1.0)), 0.0);
        assert_eq!(difference(Vec3::splat(-1.0), Vec3::ZERO), 0.0);
        assert_eq!(difference(Vec3::splat(f32::NAN), Vec3::ZERO), 0.0);
    }

    fn sums_of(colours: &[f32]) -> Vec<u128> {
        colours
            .iter()
            .flat_map(|&g| [to_fixed(g), to_fixed(g), to_fixed(g)])
            .collect()
    }

    /// A 3×2 tile at the frame's top-left corner of a 4×2 frame: the ring's top row and left
    /// column lie outside and are not traced; a bright pixel refines itself and its neighbours,
    /// the neighbour across the tile's right edge included.
    #[test]
    fn centres_refine_the_pixel_and_its_neighbours() {
        let mut t = AdaptiveTile::default();
        t.begin((0, 0), (3, 2), (4, 2));
        // Ring 5×4: inside the frame are columns 1..=4 of rows 1..=2.
        assert_eq!(t.cells, [6, 7, 8, 9, 11, 12, 13, 14]);
        assert_eq!(t.cell_pixel(9), (3, 0));
        let mut grey = vec![0.5f32; 20];
        // Frame pixel (3, 1), right of the tile: cell 14.
        grey[14] = 0.9;
        t.after_centres(&sums_of(&grey), 0.1);
        // Tile pixels 2 = (2, 0) and 5 = (2, 1) touch (3, 1).
        assert_eq!(t.refine, [2, 5]);
        assert_eq!(t.counts, [1; 6]);
        // At a threshold of the difference itself nothing is refined (it must exceed it).
        t.begin((0, 0), (3, 2), (4, 2));
        t.after_centres(&sums_of(&grey), 0.4);
        assert!(t.refine.is_empty());
    }

    #[test]
    fn a_pixel_stops_when_its_samples_agree() {
        let mut t = AdaptiveTile::default();
        t.begin((0, 0), (2, 1), (2, 1));
        let mut centres = vec![0.0f32; 12];
        centres[5] = 0.0;
        centres[6] = 1.0;
        t.after_centres(&sums_of(&centres), 0.1);
        assert_eq!(t.refine, [0, 1]);
        // Pixel 0's next three samples agree with its centre (0); pixel 1's spread 1 → 0.5.
        t.after_batch(0, &sums_of(&[0.0, 0.0, 0.0]), (3, 4), 16, 0.1);
        t.after_batch(1, &sums_of(&[1.0, 0.5, 1.0]), (3, 4), 16, 0.1);
        t.end_pass();
        assert_eq!(t.refine, [1]);
        assert_eq!(t.counts, [4, 4]);

        assert_eq!(t.pixel_sums[3], to_fixed(3.5));
        // At the last count nothing goes on.
        t.after_batch(0, &sums_of(&[0.0; 12]), (12, 16), 16, 0.1);
        t.end_pass();
        assert!(t.refine.is_empty());
        assert_eq!(t.totals(), (2, 20));
    }
}
