//! `rayq render FILE -o OUT`: check the scene, render it, write the image atomically.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::{EXIT_OK, EXIT_SCENE_ERRORS, EXIT_USAGE, FrontArgs, Io};
use crate::diag::render_all_human;
use crate::limits::{MAX_DEPTH, MAX_DIMENSION, MAX_QUEUE_CAPACITY, MAX_SAMPLES, MAX_THREADS};
use crate::render::output::{Format, write_image};
use crate::render::{Film, Progress, RayStats, RenderOptions};
use crate::scene::{Epsilon, Scene};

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
    /// Print ray counts by kind, times and Mrays/s.
    #[arg(long)]
    stats: bool,
    /// Never draw a progress bar (it is drawn only when standard error is a terminal).
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    front: FrontArgs,
}

fn parse_cutoff(text: &str) -> Result<f64, String> {
    let x: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if (0.0..=1.0).contains(&x) {
        Ok(x)
    } else {
        Err(format!("the cutoff must be in [0, 1], found {text}"))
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
    if Format::from_path(&args.output).is_none() {
        super::io_error(
            io,
            &format!(
                "unknown image format for `{}` (expected .png, .ppm, .exr or .hdr)",
                args.output.display()
            ),
        );
        return EXIT_USAGE;
    }
    let source = match super::read_source(&args.file, io) {
        Ok(source) => source,
        Err(message) => {
            super::io_error(io, &message);
            return EXIT_USAGE;
        }
    };
    let compiled = crate::compile(&source, &args.front.options());
    let _ = write!(
        io.stderr,
        "{}",
        render_all_human(&compiled.diagnostics, &source, io.style)
    );
    let Some(mut scene) = compiled.scene else {
        let _ = writeln!(
            io.stderr,
            "{}: not rendered; the output was not written",
            source.name()
        );
        return EXIT_SCENE_ERRORS;
    };
    args.apply(&mut scene);
    let options = RenderOptions {
        threads: args.threads.map(|t| t as usize),
        queue_capacity: args.queue_capacity as usize,
        ..RenderOptions::default()
    };
    let film = match Film::try_for_scene(&scene) {
        Ok(film) => film,
        Err(e) => {
            super::io_error(
                io,
                &format!(
                    "cannot render {}×{}: {e}",
                    scene.settings.width, scene.settings.height
                ),
            );
            return EXIT_USAGE;
        }
    };
    let pixels = u64::from(scene.settings.width) * u64::from(scene.settings.height);
    let bar = if progress_bar && !args.quiet {
        let bar = ProgressBar::with_draw_target(Some(pixels), ProgressDrawTarget::stderr());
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
    let render_start = Instant::now();
    let stats = crate::render::render(&scene, &options, &film, &AtomicBool::new(false), &report);
    let render_time = render_start.elapsed();
    bar.finish_and_clear();
    let stats = match stats {
        Ok(stats) => stats,
        Err(err) => {
            super::io_error(io, &format!("render failed: {err}"));
            return EXIT_USAGE;
        }
    };
    let write_start = Instant::now();
    if let Err(err) = write_image(&film, &args.output) {
        super::io_error(
            io,
            &format!("cannot write `{}`: {err}", args.output.display()),
        );
        return EXIT_USAGE;
    }
    let write_time = write_start.elapsed();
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
        let _ = write!(
            io.stderr,
            "{}",
            stats_text(&stats, render_time, write_time, started.elapsed())
        );
    }
    EXIT_OK
}

/// The `--stats` report.
fn stats_text(stats: &RayStats, render: Duration, write: Duration, total: Duration) -> String {
    let mrays = stats.total() as f64 / render.as_secs_f64().max(1e-9) / 1e6;
    format!(
        "rays: {} eye, {} reflection, {} refraction, {} light ({} blocked), {} cut off, {} over \
         the budget; {} in all\n\
         time: render {:.3} s ({mrays:.1} Mrays/s), write {:.3} s, total {:.3} s\n",
        stats.eye,
        stats.reflection,
        stats.refraction,
        stats.light,
        stats.blocked,
        stats.cut_off,
        stats.over_budget,
        stats.total(),
        render.as_secs_f64(),
        write.as_secs_f64(),
        total.as_secs_f64(),
    )
}
