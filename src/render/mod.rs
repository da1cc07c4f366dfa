//! The renderers: the ray-queue raytracer and its f64 reference, plus film and image output.
//!
//! The fast renderer is shaped like pbrt-v4's wavefront integrator: two fixed-capacity circular
//! queues per worker (object rays, light rays), rays carrying their pixel and an RGB weight and
//! adding weighted contributions straight into an order-independent fixed-point [`Film`].
//! Its geometry is camera-relative f32 data ([`prepared`]) intersected with robust formulas
//! (Haines et al., Ray Tracing Gems ch. 7, for spheres; pbrt-v4's `OffsetRayOrigin` for spawning).
//! [`mod@reference`] is the deliberately simple recursive f64 oracle the tests compare it against.

// `!(x > 0.0)` is deliberate throughout: unlike `x <= 0.0` it is true for NaN, so a NaN value
// takes the "miss"/"reject" branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]

pub mod adaptive;
pub mod bands;
pub mod budget;
pub mod bvh;
pub mod camera;
pub mod film;
pub mod integrator;
pub mod isa;
pub mod light;
pub mod media;
pub mod merge;
pub mod optics;
pub mod output;
pub mod plane;
pub mod prepared;
pub mod queries;
pub mod queue;
pub mod reference;
pub mod region;
pub mod shafts;
pub mod spawn;
pub mod sphere;

use std::fmt;
use std::ops::AddAssign;
use std::sync::atomic::AtomicBool;

use crate::scene::Scene;

pub use film::{Film, Image};
pub use isa::Isa;
pub use prepared::PreparedScene;
pub use region::Region;

/// How the renderer runs; what it renders comes from [`Scene::settings`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RenderOptions {
    /// Worker threads; `None` uses rayon's default (one per core).
    pub threads: Option<usize>,
    /// Capacity of each worker's object-ray queue and of its light-ray queue, in rays; clamped
    /// to `1..=`[`MAX_QUEUE_CAPACITY`]. The image does not depend on it; memory does (about 130
    /// bytes per unit per worker).
    pub queue_capacity: usize,
    /// Rays a worker traces between progress reports (and film publications); at least 1.
    pub progress_every: u64,
    /// The instructions the tracer's loop uses ([`Isa`]). The image does not depend on it.
    pub isa: Isa,
}

/// The default queue capacity: 4096 object rays (80 bytes each) plus 4096 light rays (48 bytes)
/// is about 0.5 MiB per worker, so a worker's queues stay in its core's L2 cache; much smaller
/// or much larger queues render more slowly.
pub const DEFAULT_QUEUE_CAPACITY: usize = 4096;

/// The largest queue capacity used; larger requests (from the library, where nothing else
/// bounds them) are clamped so that the allocation cannot abort.
pub use crate::limits::MAX_QUEUE_CAPACITY;

impl Default for RenderOptions {
    /// All cores, [`DEFAULT_QUEUE_CAPACITY`], a progress report every 2^18 rays per worker, the
    /// best instructions the processor has.
    fn default() -> Self {
        RenderOptions {
            threads: None,
            queue_capacity: DEFAULT_QUEUE_CAPACITY,
            progress_every: 1 << 18,
            isa: Isa::Best,
        }
    }
}

/// A progress report: the film has been published up to this point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// Rays (object and light) traced so far, all workers together.
    pub rays_done: u64,
    /// Pixels whose every ray has been traced.
    pub pixels_done: u64,
    /// Pixels in the image.
    pub pixels_total: u64,
}

/// Ray counts by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayStats {
    /// Eye (camera) rays traced.
    pub eye: u64,
    /// Reflection rays traced.
    pub reflection: u64,
    /// Refraction rays traced (including the mirror-direction rays of total internal reflection).
    pub refraction: u64,
    /// Light (shadow) rays evaluated.
    pub light: u64,
    /// Light rays stopped by an opaque object or by transmission below the cutoff.
    pub blocked: u64,
    /// Reflection and refraction rays not spawned because their weight fell below the cutoff.
    pub cut_off: u64,
    /// Reflection and refraction rays not spawned because their sample's ray budget was spent.
    pub over_budget: u64,
    /// Pixels rendered into the film.
    pub pixels: u64,
    /// Samples of those pixels, all together (eye rays traced only for an adaptive decision
    /// are not among them).
    pub samples: u64,
    /// The most samples any pixel got.
    pub max_samples: u32,
    /// Pixels adaptive sampling gave more than one sample (0 for uniform sampling).
    pub refined: u64,
}

impl RayStats {
    /// All rays traced: eye + reflection + refraction + light.
    pub fn total(&self) -> u64 {
        self.eye + self.reflection + self.refraction + self.light
    }
}

impl AddAssign for RayStats {
    fn add_assign(&mut self, o: RayStats) {
        self.eye += o.eye;
        self.reflection += o.reflection;
        self.refraction += o.refraction;
        self.light += o.light;
        self.blocked += o.blocked;
        self.cut_off += o.cut_off;
        self.over_budget += o.over_budget;
        self.pixels += o.pixels;
        self.samples += o.samples;
        self.max_samples = self.max_samples.max(o.max_samples);
        self.refined += o.refined;
    }
}

/// Why [`render`] stopped without finishing the image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RenderError {
    /// The cancel flag was raised; the film holds a partial image.
    Cancelled,
    /// The film's sample count differs from the scene's, or its window leaves the frame.
    FilmMismatch,
    /// The worker thread pool could not be started.
    ThreadPool(String),
    /// A buffer of the image's size could not be had.
    OutOfMemory(film::OutOfMemory),
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RenderError::Cancelled => write!(f, "rendering was cancelled"),
            RenderError::FilmMismatch => {
                write!(f, "the film does not match the scene's frame and samples")
            }
            RenderError::ThreadPool(e) => write!(f, "cannot start the render threads: {e}"),
            RenderError::OutOfMemory(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for RenderError {}

/// Renders `scene` into `film` with the ray-queue renderer: [`prepare`], then
/// [`render_prepared`].
///
/// `film` must come from [`Film::for_scene`] (or match its width, height and samples) and may be
/// read from other threads while this runs. `cancel` is polled every few hundred rays;
/// `progress` is called from worker threads every [`RenderOptions::progress_every`] rays of a
/// worker and once at the end, each time after the film has been published.
pub fn render(
    scene: &Scene,
    options: &RenderOptions,
    film: &Film,
    cancel: &AtomicBool,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<RayStats, RenderError> {
    let prepared = prepare(scene).map_err(RenderError::OutOfMemory)?;
    integrator::render(&prepared, options, film, cancel, progress)
}

/// The scene in the renderer's form: camera-relative f32 geometry and its BVH. Built once, it
/// renders any number of windows of the frame. [`film::OutOfMemory`] if its buffers (sized by
/// the sphere count) cannot be had.
pub fn prepare(scene: &Scene) -> Result<PreparedScene, film::OutOfMemory> {
    PreparedScene::try_new(scene)
}

/// [`prepare`], reusing `previous`'s BVH when it was prepared from the same spheres (a camera
/// move, a change of lights or settings): linear work in place of a build, the same result.
pub fn prepare_reusing(
    scene: &Scene,
    previous: Option<&PreparedScene>,
) -> Result<PreparedScene, film::OutOfMemory> {
    PreparedScene::try_reusing(scene, previous)
}

/// Renders the window `film` holds (any rectangle of the frame, from
/// [`Film::try_for_window`] with the scene's samples) as [`render`] does. Each pixel comes out
/// exactly as in a render of the whole frame.
pub fn render_prepared(
    prepared: &PreparedScene,
    options: &RenderOptions,
    film: &Film,
    cancel: &AtomicBool,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<RayStats, RenderError> {
    integrator::render(prepared, options, film, cancel, progress)
}

/// Renders `scene` to a linear, unclamped f32 RGB image (no cancel, no progress reports).
pub fn render_image(scene: &Scene, options: &RenderOptions) -> Result<Image, RenderError> {
    let film = Film::try_for_scene(scene).map_err(RenderError::OutOfMemory)?;
    render(scene, options, &film, &AtomicBool::new(false), &|_| {})?;
    let rgb = film.try_to_rgb_f32().map_err(RenderError::OutOfMemory)?;
    Ok(Image {
        width: film.width(),
        height: film.height(),
        rgb,
    })
}
