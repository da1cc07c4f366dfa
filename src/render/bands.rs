//! Rendering a window of the frame band by band, each band handed to an encoder as it is done,
//! so that memory is the scene plus one band, whatever the image's size.

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use super::output::{BandSource, OutputError, Pixels};
use super::prepared::PreparedScene;
use super::region::Region;
use super::{Film, Progress, RayStats, RenderOptions};

/// Pixels per band: 4 Mi pixels is 48 MiB of film (and as much again of float rows for the
/// float formats' encoders), while a
/// 1080p frame is still one band and a 16384-wide poster's bands hold 8 tile rows, thousands of
/// tiles to share among the workers.
pub const BAND_PIXELS: u64 = 1 << 22;

/// The bands of a window, rendered one at a time when an encoder asks for them.
pub struct RenderedBands<'a> {
    prepared: &'a PreparedScene,
    options: &'a RenderOptions,
    cancel: &'a AtomicBool,
    progress: &'a (dyn Fn(&Progress) + Sync),
    bands: Vec<Region>,
    next: usize,
    film: Option<Film>,
    pixels_before: u64,
    rays_before: u64,
    pixels_total: u64,
    /// Ray counts of the bands rendered so far.
    pub stats: RayStats,
    /// Time spent rendering them (not encoding).
    pub render_time: Duration,
}

impl<'a> RenderedBands<'a> {
    /// The bands of `window` (in frame coordinates), each at most [`BAND_PIXELS`] pixels but at
    /// least one tile row; `progress` counts pixels over the whole window.
    pub fn new(
        prepared: &'a PreparedScene,
        window: Region,
        options: &'a RenderOptions,
        cancel: &'a AtomicBool,
        progress: &'a (dyn Fn(&Progress) + Sync),
    ) -> Self {
        RenderedBands {
            prepared,
            options,
            cancel,
            progress,
            bands: window.bands(BAND_PIXELS).collect(),
            next: 0,
            film: None,
            pixels_before: 0,
            rays_before: 0,
            pixels_total: window.pixels(),
            stats: RayStats::default(),
            render_time: Duration::ZERO,
        }
    }
}

impl BandSource for RenderedBands<'_> {
    fn next_band(&mut self) -> Result<Option<(Region, Pixels<'_>)>, OutputError> {
        let Some(&band) = self.bands.get(self.next) else {
            return Ok(None);
        };
        self.next += 1;
        let started = Instant::now();
        // The previous band's film goes before this band's is made.
        self.film = None;
        let film = Film::try_for_window(band, self.prepared.samples)?;
        let (pixels_before, rays_before, total) =
            (self.pixels_before, self.rays_before, self.pixels_total);
        let progress = self.progress;
        let report = move |p: &Progress| {
            progress(&Progress {
                rays_done: rays_before + p.rays_done,
                pixels_done: pixels_before + p.pixels_done,
                pixels_total: total,
            })
        };
        let stats =
            super::render_prepared(self.prepared, self.options, &film, self.cancel, &report)?;
        self.stats += stats;
        self.rays_before += stats.total();
        self.pixels_before += band.pixels();
        self.render_time += started.elapsed();
        let film = self.film.insert(film);
        Ok(Some((band, Pixels::Film(film))))
    }
}
