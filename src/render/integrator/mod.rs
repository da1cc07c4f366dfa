//! The ray-queue integrator: Whitted ray tracing unrolled into two circular queues per worker.
//!
//! Each worker renders whole tiles, repeating these verbs (the shape of pbrt-v4's wavefront
//! integrator):
//! 1. feed eye rays into the object queue as room allows;
//! 2. pop an object ray and find its nearest hit (a miss adds `w ⊙ background`);
//! 3. add the immediately available colour `w ⊙ (emission + ambient_global ⊙ ambient_m +
//!    Σ att·spot·ambient_l ⊙ ambient_m)`;
//! 4. enqueue the reflection and refraction rays whose weights pass the cutoff;
//! 5. enqueue one light ray per light with `N·L > 0` (draining the light queue when full);
//! 6. trace light rays: they add their precomputed Blinn-Phong term times the transmission.
//!
//! Contributions go straight into the tile's fixed-point sums; nothing is passed back up.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

use glam::Vec3;

use super::adaptive::AdaptiveTile;
use super::bvh::{Cut, Frustum, TraversalStack};
use super::film::{Film, TileSums};
use super::media::MediaStack;
use super::prepared::PreparedScene;
use super::queries::NO_OBJECT;
use super::queue::RingQueue;
use super::region::Region;
use super::shafts::Shafts;
use super::{Isa, Progress, RayStats, RenderError, RenderOptions};

mod shading;

/// Tile edge in pixels. Fixed (never derived from the thread count) so the work split, and with
/// it every ray, is the same for any number of threads; 32 is small enough to balance 2–16
/// cores on 1080p and big enough that per-tile overhead is negligible.
pub const TILE: u32 = 32;

/// Object rays between polls of the cancel flag.
const CANCEL_POLL: u32 = 256;

/// An object ray (eye, reflection or refraction).
///
/// In this field order (`repr(C)` keeps it) the three vectors start 16 bytes apart, so that
/// reading one never straddles two of the 16-byte stores that copied the ray out of the queue:
/// such a load cannot be forwarded from the stores and waits for them to retire. The ray is 80
/// bytes either way.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct ObjectRay {
    o: Vec3,
    /// Pixel within the tile.
    pixel: u32,
    d: Vec3,
    depth: u16,
    /// Object rays this ray and its descendants may still trace (`budget.rs`).
    budget: u16,
    w: Vec3,
    media: MediaStack,
}

// The layout the comment above relies on.
const _: () = assert!(
    std::mem::size_of::<ObjectRay>() == 80
        && std::mem::offset_of!(ObjectRay, d) == 16
        && std::mem::offset_of!(ObjectRay, w) == 32
);

/// A light (shadow) ray, carrying the lighting it adds if it arrives.
#[derive(Clone, Copy, Debug)]
struct LightRay {
    o: Vec3,
    d: Vec3,
    t_max: f32,
    /// Largest component of the object ray's weight, for the transmission cutoff.
    w_max: f32,
    /// The object the ray leaves and cannot cross again (or `NO_OBJECT`).
    leaving: u32,
    /// `w · att · spot · (diffuse + specular)`, evaluated at the hit.
    contribution: Vec3,
    pixel: u32,
    /// The light's index, for its shadow cache.
    light: u32,
    /// Whether the ray leaves an eye ray's hit. Those of a batch start close together, within
    /// a tile, and share the batch's shafts; the others (from reflection and refraction hits,
    /// spread over the scene) walk from the root, and do not widen the shafts.
    from_eye: bool,
}

/// One eye ray to feed: a sample of a frame pixel, and the slot of the tile's sums it adds to
/// (the pixel within the tile, or in adaptive passes the sample's own slot).
#[derive(Clone, Copy, Debug)]
struct EyeSample {
    x: u32,
    y: u32,
    sample: u32,
    slot: u32,
}

/// A rectangle of pixels: a tile of the fixed grid, clipped to the film's window.
#[derive(Clone, Copy, Debug)]
struct Tile {
    x0: u32,
    y0: u32,
    w: u32,
    h: u32,
}

/// What all workers share.
struct Shared<'a> {
    film: &'a Film,
    cancel: &'a AtomicBool,
    progress: &'a (dyn Fn(&Progress) + Sync),
    progress_every: u64,
    rays_done: AtomicU64,
    pixels_done: AtomicU64,
    pixels_total: u64,
}

impl Shared<'_> {
    fn report(&self) {
        (self.progress)(&Progress {
            rays_done: self.rays_done.load(Ordering::Relaxed),
            pixels_done: self.pixels_done.load(Ordering::Relaxed),
            pixels_total: self.pixels_total,
        });
    }
}

/// The entry point behind [`super::render_prepared`]: renders the film's window.
pub(crate) fn render(
    prepared: &PreparedScene,
    options: &RenderOptions,
    film: &Film,
    cancel: &AtomicBool,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<RayStats, RenderError> {
    let (width, height) = prepared.frame;
    if film.samples() != prepared.samples || !Region::frame(width, height).contains(&film.window())
    {
        return Err(RenderError::FilmMismatch);
    }
    let tiles: Vec<Tile> = film
        .window()
        .tiles()
        .map(|t| Tile {
            x0: t.x0,
            y0: t.y0,
            w: t.width(),
            h: t.height(),
        })
        .collect();
    let shared = Shared {
        film,
        cancel,
        progress,
        progress_every: options.progress_every.max(1),
        rays_done: AtomicU64::new(0),
        pixels_done: AtomicU64::new(0),
        pixels_total: film.window().pixels(),
    };
    // No more workers than tiles, nor than four per core: a worker beyond those only costs its
    // stack, and under a memory limit a thousand such stacks are what fails (in the thread's
    // start-up, where no error can be caught). The workers drain queues and walk the BVH in
    // loops with stacks of their own on the heap, so a small thread stack is plenty.
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let wanted = options
        .threads
        .unwrap_or_else(rayon::current_num_threads)
        .clamp(1, 4 * cores);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(wanted.min(tiles.len().max(1)))
        .stack_size(WORKER_STACK)
        .build()
        .map_err(|e| RenderError::ThreadPool(e.to_string()))?;
    let samples = prepared.samples;
    // One worker (one pair of queues) per thread, taking the next tile until none is left. A
    // tile's pixels depend only on the tile, so which thread renders it does not matter. A
    // broadcast makes each worker, and allocates its queues, once per thread, where rayon's
    // adaptive splitting would make one per split.
    let next_tile = AtomicUsize::new(0);
    let per_thread = pool.broadcast(|_| {
        let mut worker = Worker::new(
            prepared,
            &shared,
            options.queue_capacity,
            samples,
            options.isa,
        );
        let mut stats = RayStats::default();
        while let Some(tile) = tiles.get(next_tile.fetch_add(1, Ordering::Relaxed)) {
            stats += worker.render_tile(*tile)?;
        }
        Ok(stats)
    });
    let mut stats = RayStats::default();
    for result in per_thread {
        stats += result?;
    }
    shared.report();
    Ok(stats)
}

/// Stack size of a render worker thread.
const WORKER_STACK: usize = 1 << 20;

/// One worker's queues and private tile sums.
struct Worker<'a> {
    scene: &'a PreparedScene,
    shared: &'a Shared<'a>,
    samples: u32,
    objects: RingQueue<ObjectRay>,
    lights: RingQueue<LightRay>,
    /// Depth-first overflow for children that do not fit in the object queue.
    ///
    /// Bound: spilling starts only when the object queue is full, and while the spill stack is
    /// drained nothing is popped from the queue, so it stays full and every child goes here.
    /// Draining pops the top ray and pushes at most two children one level deeper, so the
    /// stack holds at most one waiting sibling per depth below the deepest level plus two at the
    /// deepest, and depths run from 1 to `max_depth`: at most `max_depth + 1` rays.
    spill: Vec<ObjectRay>,
    /// The tile's sums by slot: per pixel, or per ring cell or sample in adaptive passes.
    sums: TileSums,
    /// Adaptive sampling's state for the tile.
    adaptive: AdaptiveTile,
    /// Whether the tile is sampled adaptively (its pixels are then in `adaptive`).
    adaptive_tile: bool,
    stack: TraversalStack,
    /// Per light, the opaque sphere that last blocked a ray toward it (or `NO_OBJECT`):
    /// see [`PreparedScene::transmittance_with`]. Bounded by the light limit.
    blockers: Vec<u32>,
    /// The current batch of light rays' shafts.
    shafts: Shafts,
    /// The cut of the tree by the current tile's frustum, for its eye rays, when `eye_cut_made`.
    eye_cut: Cut,
    eye_cut_made: bool,
    stats: RayStats,
    /// Whether the tracer's loop runs its AVX2 copy (`isa.rs`).
    avx2: bool,
    /// Rays traced but not yet added to the shared count.
    unreported: u64,
    /// Rays traced since this worker's last progress report (across tiles).
    since_progress: u64,
    since_poll: u32,
    tile: Tile,
}

impl<'a> Worker<'a> {
    fn new(
        scene: &'a PreparedScene,
        shared: &'a Shared<'a>,
        capacity: usize,
        samples: u32,
        isa: Isa,
    ) -> Self {
        Worker {
            scene,
            shared,
            samples,
            objects: RingQueue::new(capacity.min(super::MAX_QUEUE_CAPACITY)),
            lights: RingQueue::new(capacity.min(super::MAX_QUEUE_CAPACITY)),
            spill: Vec::with_capacity(
                (scene.max_depth as usize)
                    .saturating_add(1)
                    .min(crate::limits::MAX_DEPTH as usize),
            ),
            sums: TileSums::default(),
            adaptive: AdaptiveTile::default(),
            adaptive_tile: false,
            stack: TraversalStack::default(),
            blockers: vec![NO_OBJECT; scene.lights.len()],
            shafts: Shafts::new(scene),
            eye_cut: Cut::default(),
            eye_cut_made: false,
            stats: RayStats::default(),
            avx2: isa.uses_avx2(),
            unreported: 0,
            since_progress: 0,
            since_poll: 0,
            tile: Tile {
                x0: 0,
                y0: 0,
                w: 0,
                h: 0,
            },
        }
    }

    /// Renders one tile and publishes it; returns the tile's ray counts.
    fn render_tile(&mut self, tile: Tile) -> Result<RayStats, RenderError> {
        if self.shared.cancel.load(Ordering::Relaxed) {
            return Err(RenderError::Cancelled);
        }
        self.tile = tile;
        self.stats = RayStats::default();
        self.eye_cut_made = self.cut_for_eye_rays(tile);
        let pixels = (tile.w * tile.h) as usize;
        self.adaptive_tile = self.scene.adaptive > 0.0 && self.samples > 1;
        if self.adaptive_tile {
            self.render_adaptive()?;
        } else {
            self.sums.reset(pixels);
            let (w, samples) = (tile.w, u64::from(self.samples));
            // Pixel-major, then sample.
            self.trace_eye_rays(pixels as u64 * samples, |i| {
                let pixel = (i / samples) as u32;
                EyeSample {
                    x: tile.x0 + pixel % w,
                    y: tile.y0 + pixel / w,
                    sample: (i % samples) as u32,
                    slot: pixel,
                }
            })?;
            self.stats.samples = pixels as u64 * samples;
            self.stats.max_samples = self.samples;
        }
        self.stats.pixels = pixels as u64;
        self.publish();
        self.shared
            .rays_done
            .fetch_add(std::mem::take(&mut self.unreported), Ordering::Relaxed);
        self.shared
            .pixels_done
            .fetch_add(pixels as u64, Ordering::Relaxed);
        if self.since_progress >= self.shared.progress_every {
            self.since_progress = 0;
            self.shared.report();
        }
        Ok(self.stats)
    }

    /// The tile by adaptive sampling (`adaptive.rs`): the centres of the tile and of the ring
    /// around it, then passes of more samples for the pixels still refined, each published.
    fn render_adaptive(&mut self) -> Result<(), RenderError> {
        let tile = self.tile;
        let threshold = self.scene.adaptive;
        let samples = self.samples;
        let mut a = std::mem::take(&mut self.adaptive);
        a.begin((tile.x0, tile.y0), (tile.w, tile.h), self.scene.frame);
        self.sums.reset(((tile.w + 2) * (tile.h + 2)) as usize);
        let traced = self.trace_eye_rays(a.cells.len() as u64, |i| {
            let cell = a.cells[i as usize];
            let (x, y) = a.cell_pixel(cell);
            EyeSample {
                x,
                y,
                sample: 0,
                slot: cell,
            }
        });
        a.after_centres(&self.sums.sums, threshold);
        let mut have = 1;
        let mut result = traced;
        while result.is_ok() && !a.refine.is_empty() && have < samples {
            self.adaptive = std::mem::take(&mut a);
            self.publish();
            a = std::mem::take(&mut self.adaptive);
            let next = super::adaptive::next_count(have, samples);
            let batch = next - have;
            // In chunks of pixels, so the sums stay bounded (`PASS_SLOTS`).
            let per_chunk = (super::adaptive::PASS_SLOTS / batch as usize).max(1);
            let mut first = 0;
            while result.is_ok() && first < a.refine.len() {
                let chunk = &a.refine[first..a.refine.len().min(first + per_chunk)];
                self.sums.reset(chunk.len() * batch as usize);
                result = self.trace_eye_rays(chunk.len() as u64 * u64::from(batch), |i| {
                    let p = chunk[(i / u64::from(batch)) as usize];
                    EyeSample {
                        x: tile.x0 + p % tile.w,
                        y: tile.y0 + p / tile.w,
                        sample: have + (i % u64::from(batch)) as u32,
                        slot: i as u32,
                    }
                });
                let n = chunk.len();
                a.after_batch(first, &self.sums.sums, (batch, next), samples, threshold);
                first += n;
            }
            a.end_pass();
            have = next;
        }
        let (refined, total) = a.totals();
        self.stats.refined = refined;
        self.stats.samples = total;
        self.stats.max_samples = have;
        self.adaptive = a;
        result
    }

    /// Traces `total` eye rays, the `i`-th from `eye(i)`, and everything they spawn, into the
    /// tile's sums by slot.
    fn trace_eye_rays(
        &mut self,
        total: u64,
        eye: impl Fn(u64) -> EyeSample,
    ) -> Result<(), RenderError> {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: the one requirement of a `target_feature` function is that the processor
            // has the features it enables. `avx2` is set only from `Isa::uses_avx2`, which is
            // true only where `is_x86_feature_detected!` found each of them on this processor.
            return unsafe { self.trace_eye_rays_avx2(total, eye) };
        }
        self.trace_eye_rays_on(total, eye)
    }

    /// [`Worker::trace_eye_rays_on`] compiled with AVX2 and the bit-manipulation extensions
    /// (`isa.rs`): the loop and everything it inlines, which is the whole of a ray's work but
    /// the per-batch shaft and per-tile frustum cuts. The list matches `isa::avx2_present`;
    /// FMA stays off, so that the image is the baseline's.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    fn trace_eye_rays_avx2(
        &mut self,
        total: u64,
        eye: impl Fn(u64) -> EyeSample,
    ) -> Result<(), RenderError> {
        self.trace_eye_rays_on(total, eye)
    }

    /// The loop of [`Worker::trace_eye_rays`], inlined into each instruction set's copy. Each
    /// ray's work below it is `inline(always)`, so that it is compiled into the copy rather than
    /// called in baseline code, and has one call site (the light queue's drain two: when the
    /// queue is full, and at the end), so that it is compiled once a copy.
    #[inline(always)]
    fn trace_eye_rays_on(
        &mut self,
        total: u64,
        eye: impl Fn(u64) -> EyeSample,
    ) -> Result<(), RenderError> {
        // Keep half the queue free for the children of the rays in it.
        let feed_limit = (self.objects.capacity() / 2).max(1);
        let mut next = 0u64;
        loop {
            while next < total && self.objects.len() < feed_limit {
                let ray = self.eye_ray(eye(next));
                // Cannot fail: the queue is below its capacity.
                let _ = self.objects.push(ray);
                self.stats.eye += 1;
                next += 1;
            }
            let Some(mut ray) = self.objects.pop() else {
                break;
            };
            // The ray, then its spilled descendants, depth first: one call site.
            loop {
                self.trace_object(ray);
                match self.spill.pop() {
                    Some(child) => ray = child,
                    None => break,
                }
            }
            self.since_poll += 1;
            if self.since_poll >= CANCEL_POLL {
                self.since_poll = 0;
                if self.shared.cancel.load(Ordering::Relaxed) {
                    return Err(RenderError::Cancelled);
                }
            }
            if self.since_progress >= self.shared.progress_every {
                self.report_progress();
            }
        }
        self.drain_lights();
        Ok(())
    }

    /// Cuts the tree by the frustum of the tile's eye rays, the ring of pixels around it
    /// included (adaptive sampling traces their centres); `false` where the tree is walked.
    fn cut_for_eye_rays(&mut self, tile: Tile) -> bool {
        let scene = self.scene;
        let (x0, y0) = (f64::from(tile.x0) - 1.0, f64::from(tile.y0) - 1.0);
        let (x1, y1) = (
            f64::from(tile.x0 + tile.w) + 1.0,
            f64::from(tile.y0 + tile.h) + 1.0,
        );
        let camera = &scene.camera;
        let frustum = Frustum::through([
            camera.toward(x0, y0),
            camera.toward(x1, y0),
            camera.toward(x1, y1),
            camera.toward(x0, y1),
        ]);
        scene.bvh.gather_frustum(&frustum, &mut self.eye_cut)
    }

    /// The eye ray of one sample.
    fn eye_ray(&self, e: EyeSample) -> ObjectRay {
        // Normalised in f32, which is cheaper than an f64 square root and division per eye ray.
        let d = self
            .scene
            .camera
            .direction_unnormalized(e.x, e.y, e.sample)
            .as_vec3()
            .normalize();
        ObjectRay {
            o: Vec3::ZERO,
            d,
            w: Vec3::ONE,
            pixel: e.slot,
            depth: 0,
            budget: super::budget::RAYS_PER_SAMPLE as u16,
            media: self.scene.eye_media,
        }
    }

    /// Publishes the tile's pixels as they stand.
    fn publish(&self) {
        let (film, t) = (self.shared.film, self.tile);
        if self.adaptive_tile {
            let a = &self.adaptive;
            film.publish_counted(t.x0, t.y0, t.w, &a.pixel_sums, &a.counts);
        } else {
            film.publish(t.x0, t.y0, t.w, &self.sums.sums);
        }
    }

    fn report_progress(&mut self) {
        self.publish();
        self.shared
            .rays_done
            .fetch_add(std::mem::take(&mut self.unreported), Ordering::Relaxed);
        self.since_progress = 0;
        self.shared.report();
    }

    /// Counts one traced ray.
    #[inline]
    fn count_ray(&mut self) {
        self.unreported += 1;
        self.since_progress += 1;
    }
}
