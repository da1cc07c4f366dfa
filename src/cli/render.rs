//! `rayq render FILE -o OUT`: check the scene, render it, write the image atomically.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::{EXIT_OK, EXIT_SCENE_ERRORS, EXIT_USAGE, FrontArgs, Io};
use crate::diag::render_all_human;
use crate::limits::{MAX_DEPTH, MAX_DIMENSION, MAX_QUEUE_CAPACITY, MAX_SAMPLES, MAX_THREADS};
use crate::render::bands::RenderedBands;
use crate::render::output::{Format, ImageHeader, OutputError, PartTag, write_bands};
use crate::render::region::{PartIndex, Region};
use crate::render::{Isa, Progress, RayStats, RenderOptions};
use crate::scene::{Epsilon, Scene};
use crate::source::Source;

/// `rayq render`
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The scene file (`-` reads standard input).
    file: PathBuf,
    /// The image to write: `.png`, `.ppm`, `.exr` or `.hdr`.
    #[arg(short, long)]
    output: PathBuf,
    /// Image width in pixels (overrides the scene's `render` block).
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_DIMENSION)))]
    width: Option<u32>,
    /// Image height in pixels.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_DIMENSION)))]
    height: Option<u32>,
    /// Anti-aliasing samples per pixel.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_SAMPLES)))]
    samples: Option<u32>,
    /// Adaptive supersampling threshold in [0, 1]: pixels get more samples, up to
    /// `--samples`, only where colours differ by more than this (0: every pixel alike).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_adaptive)]
    adaptive: Option<f64>,
    /// Bounces after the eye ray.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(0..=i64::from(MAX_DEPTH)))]
    max_depth: Option<u32>,
    /// Ray contribution cutoff in [0, 1] (0 turns it off).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_cutoff)]
    cutoff: Option<f64>,
    /// Secondary-ray offset: `auto` or a distance in scene units.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_epsilon)]
    epsilon: Option<Epsilon>,
    /// Worker threads (default: one per core; at most four per core and one per tile are
    /// started). The image does not depend on it.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u64).range(1..=MAX_THREADS))]
    threads: Option<u64>,
    /// Capacity of each worker's ray queues. The image does not depend on it.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u64).range(1..=MAX_QUEUE_CAPACITY as u64), default_value_t = crate::render::DEFAULT_QUEUE_CAPACITY as u64)]
    queue_capacity: u64,
    /// Turn off local lighting (each hit shows its diffuse colour).
    #[arg(long)]
    no_lighting: bool,
    /// Turn off shadows.
    #[arg(long)]
    no_shadows: bool,
    /// Turn off reflection rays.
    #[arg(long)]
    no_reflections: bool,
    /// Turn off refraction rays.
    #[arg(long)]
    no_refractions: bool,
    /// Render only part I of N of the frame (I from 0): whole rows, as equal as can be. Write
    /// parts as `.exr` and join them with `rayq merge`.
    #[arg(
        long,
        value_name = "I/N",
        conflicts_with = "region",
        allow_hyphen_values = true
    )]
    tile: Option<PartIndex>,
    /// Render only the pixels X0 ≤ x < X1, Y0 ≤ y < Y1 of the frame.
    #[arg(long, value_name = "X0,Y0,X1,Y1", allow_hyphen_values = true)]
    region: Option<Region>,
    /// The instructions the tracer uses: `best` is AVX2 where the processor has it, `baseline`
    /// is SSE2 always. The image does not depend on it.
    #[arg(long, value_enum, default_value_t = IsaArg::Best)]
    isa: IsaArg,
    /// Print ray counts by kind, times and Mrays/s.
    #[arg(long)]
    stats: bool,
    /// Never draw a progress bar (it is drawn only when standard error is a terminal).
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    front: FrontArgs,
}

/// `--isa`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum IsaArg {
    /// AVX2 where the processor has it, else baseline.
    Best,
    /// Baseline x86-64 (SSE2).
    Baseline,
}

fn parse_cutoff(text: &str) -> Result<f64, String> {
    parse_unit(text, "the cutoff")
}

fn parse_adaptive(text: &str) -> Result<f64, String> {
    parse_unit(text, "the adaptive threshold")
}

/// A number in [0, 1].
fn parse_unit(text: &str, what: &str) -> Result<f64, String> {
    let x: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if (0.0..=1.0).contains(&x) {
        Ok(x)
    } else {
        Err(format!("{what} must be in [0, 1], found {text}"))
    }
}

fn parse_epsilon(text: &str) -> Result<Epsilon, String> {
    if text == "auto" {
        return Ok(Epsilon::Auto);
    }
    let x: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is neither `auto` nor a number"))?;
    if x.is_finite() && x >= 0.0 {
        Ok(Epsilon::Fixed(x))
    } else {
        Err(format!(
            "epsilon must be `auto` or a non-negative number, found {text}"
        ))
    }
}

impl RenderArgs {
    /// Applies the flags over the scene's `render` block.
    fn apply(&self, scene: &mut Scene) {
        let s = &mut scene.settings;
        s.width = self.width.unwrap_or(s.width);
        s.height = self.height.unwrap_or(s.height);
        s.samples = self.samples.unwrap_or(s.samples);
        s.adaptive = self.adaptive.unwrap_or(s.adaptive);
        s.max_depth = self.max_depth.unwrap_or(s.max_depth);
        s.cutoff = self.cutoff.unwrap_or(s.cutoff);
        s.epsilon = self.epsilon.unwrap_or(s.epsilon);
        s.lighting &= !self.no_lighting;
        s.shadows &= !self.no_shadows;
        s.reflections &= !self.no_reflections;
        s.refractions &= !self.no_refractions;
    }
}

pub(super) fn run(args: &RenderArgs, io: &mut Io<'_>, progress_bar: bool) -> u8 {
    let started = Instant::now();
    // Refuse an unknown format before spending time on the scene.
    let Some(format) = super::output_format(&args.output, io) else {
        return EXIT_USAGE;
    };
    let source = match super::read_source(&args.file, io) {
        Ok(source) => source,
        Err(message) => {
            super::io_error(io, &message);
            return EXIT_USAGE;
        }
    };
    let mut scene = match scene_of(args, &source, io) {
        Ok(scene) => scene,
        Err(code) => {
            let _ = writeln!(
                io.stderr,
                "{}: not rendered; the output was not written",
                source.name()
            );
            return code;
        }
    };
    args.apply(&mut scene);
    let options = RenderOptions {
        threads: args.threads.map(|t| t as usize),
        queue_capacity: args.queue_capacity as usize,
        isa: match args.isa {
            IsaArg::Best => Isa::Best,
            IsaArg::Baseline => Isa::Baseline,
        },
        ..RenderOptions::default()
    };
    let (width, height) = (scene.settings.width, scene.settings.height);
    let window = match (args.tile, args.region) {
        (Some(part), _) => Region::part(part.index, part.count, width, height),
        (None, Some(region)) => region.checked(width, height),
        (None, None) => Ok(Region::frame(width, height)),
    };
    let window = match window {
        Ok(window) => window,
        Err(e) => {
            super::io_error(io, &e.to_string());
            return EXIT_USAGE;
        }
    };
    // Every EXR says what it was rendered from, so that any of them can be merged.
    let tag = (format == Format::Exr).then(|| PartTag {
        scene: format!("{:032x}", scene.fingerprint()),
        version: env!("CARGO_PKG_VERSION").to_owned(),
        samples: scene.settings.samples.max(1),
    });
    let header = ImageHeader {
        frame: (width, height),
        window,
        tag,
    };
    let bar = if progress_bar && !args.quiet {
        let bar =
            ProgressBar::with_draw_target(Some(window.pixels()), ProgressDrawTarget::stderr());
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {percent:>3}%  {elapsed_precise} eta {eta}")
        {
            bar.set_style(style);
        }
        bar
    } else {
        ProgressBar::hidden()
    };
    let report = |p: &Progress| bar.set_position(p.pixels_done);
    let prepare_start = Instant::now();
    let prepared = match crate::render::prepare(&scene) {
        Ok(prepared) => prepared,
        Err(e) => {
            bar.finish_and_clear();
            super::io_error(
                io,
                &format!("cannot prepare {} spheres: {e}", scene.spheres.len()),
            );
            return EXIT_USAGE;
        }
    };
    let prepare_time = prepare_start.elapsed();
    let cancel = AtomicBool::new(false);
    let mut bands = RenderedBands::new(&prepared, window, &options, &cancel, &report);
    let write_start = Instant::now();
    let written = write_bands(&args.output, format, &header, &mut bands);
    let write_time = write_start.elapsed().saturating_sub(bands.render_time);
    bar.finish_and_clear();
    if let Err(err) = written {
        let message = match err {
            OutputError::Render(err) => format!("render failed: {err}"),
            err => format!("cannot write `{}`: {err}", args.output.display()),
        };
        super::io_error(io, &message);
        return EXIT_USAGE;
    }
    let stats = bands.stats;
    if prepared.bvh.copies > 0 {
        let _ = writeln!(
            io.stderr,
            "warning: {} spheres are exact copies of one written earlier (same centre, radius \
             and material) and were drawn once",
            prepared.bvh.copies
        );
    }
    if stats.over_budget > 0 {
        let _ = writeln!(
            io.stderr,
            "warning: {} reflection and refraction rays were not traced: each sample traces at \
             most {} rays (raise `cutoff` or lower `max_depth` to spend them where they show)",
            stats.over_budget,
            crate::limits::RAYS_PER_SAMPLE
        );
    }
    if args.stats {
        let times = Times {
            prepare: prepare_time,
            trace: bands.render_time,
            write: write_time,
            total: started.elapsed(),
        };
        let _ = write!(
            io.stderr,
            "{}",
            stats_text(
                &stats,
                &times,
                prepared.adaptive > 0.0 && prepared.samples > 1,
                options.isa
            )
        );
    }
    EXIT_OK
}

/// The scene of `source`: NFF (by the `.nff` extension) or the scene language, its diagnostics
/// printed; if it has none, the exit code: [`EXIT_SCENE_ERRORS`], or [`EXIT_USAGE`] where an
/// I/O error (out of memory) stopped the checker.
fn scene_of(args: &RenderArgs, source: &Source, io: &mut Io<'_>) -> Result<Scene, u8> {
    if args
        .file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("nff"))
    {
        return super::read_nff(source, io)
            .map(|nff| nff.scene)
            .ok_or(EXIT_SCENE_ERRORS);
    }
    let compiled = crate::compile(source, &args.front.options());
    let _ = write!(
        io.stderr,
        "{}",
        render_all_human(&compiled.diagnostics, source, io.style)
    );
    match compiled.scene {
        Some(scene) => Ok(scene),
        None if compiled.diagnostics.has_io_errors() => Err(EXIT_USAGE),
        None => Err(EXIT_SCENE_ERRORS),
    }
}

/// Where a render's time went.
struct Times {
    /// Preparing the scene: camera-relative geometry and the BVH.
    prepare: Duration,
    /// Tracing rays into the film.
    trace: Duration,
    /// Encoding and writing the image.
    write: Duration,
    /// From start to end, reading and checking the scene included.
    total: Duration,
}

/// The `--stats` line on samples: per pixel, mean and most, and with adaptive sampling the
/// share of pixels refined.
fn samples_text(stats: &RayStats, adaptive: bool) -> String {
    let mean = stats.samples as f64 / stats.pixels.max(1) as f64;
    if adaptive {
        format!(
            "samples: {mean:.2} per pixel, at most {}; {:.1}% of {} pixels refined (adaptive)",
            stats.max_samples,
            100.0 * stats.refined as f64 / stats.pixels.max(1) as f64,
            stats.pixels
        )
    } else {
        format!(
            "samples: {mean:.0} per pixel, {} pixels (uniform)",
            stats.pixels
        )
    }
}

/// The `--stats` report.
fn stats_text(stats: &RayStats, t: &Times, adaptive: bool, isa: Isa) -> String {
    let mrays = stats.total() as f64 / t.trace.as_secs_f64().max(1e-9) / 1e6;
    format!(
        "rays: {} eye, {} reflection, {} refraction, {} light ({} blocked), {} cut off, {} over \
         the budget; {} in all\n\
         {}\n\
         time: prepare {:.3} s, trace {:.3} s ({mrays:.1} Mrays/s), write {:.3} s, total {:.3} s\n\
         instructions: {}\n",
        stats.eye,
        stats.reflection,
        stats.refraction,
        stats.light,
        stats.blocked,
        stats.cut_off,
        stats.over_budget,
        stats.total(),
        samples_text(stats, adaptive),
        t.prepare.as_secs_f64(),
        t.trace.as_secs_f64(),
        t.write.as_secs_f64(),
        t.total.as_secs_f64(),
        isa.describe(),
    )
}
