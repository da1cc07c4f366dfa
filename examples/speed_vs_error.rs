//! The speed-against-error report:
//!
//! `cargo run --release --features report --example speed_vs_error [runs] [width] [height]`
//! (defaults: 7 timed rounds after one warm-up round, 640×360 for the model scenes; the SPD
//! sphereflake renders at `height × height`, square as the SPD draws it).
//!
//! For scenes/model1.scene, scenes/model2.scene and the SPD sphereflake assets/spd/balls4.nff
//! (read by the real front ends) it renders a converged reference, [`REFERENCE`]: uniform
//! sampling at 256 samples, cutoff 0, max_depth 10, with the queue renderer, cached under
//! `target/speed-vs-error/` by the scene's fingerprint. Then a ladder of settings: one axis at a
//! time around the defaults (samples 1/4/16/64, cutoff 0.1/0.01/1/255/0, max_depth 1..8) and
//! adaptive sampling at several thresholds and maximum counts. For each it reports the median
//! render time of `runs` interleaved rounds (film allocation excluded), rays and Mrays/s (all
//! rays: eye, reflection, refraction, light), samples per pixel, RMSE, PSNR and the largest
//! channel error against the reference, on values clamped to [0, 1] as an image shows them. It
//! writes `docs/speed-vs-error.md` and one plot per scene, `docs/speed-vs-error-NAME.png` (RMSE
//! against time, both log scale, the Pareto front drawn and labelled).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use plotters::prelude::*;
use plotters::style::FontStyle;
use rayq::render::{Film, RayStats, RenderOptions, render};
use rayq::scene::{RenderSettings, Scene};

/// DejaVu Sans (Bitstream Vera licence, assets/DejaVuSans-LICENSE.txt): plotters' ab_glyph
/// backend draws text only with fonts registered from bytes.
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The reference: uniform sampling at 256 samples, no cutoff, twice the default depth.
const REFERENCE: Setting = Setting {
    samples: 256,
    adaptive: 0.0,
    cutoff: 0.0,
    max_depth: 10,
};

/// One rung of the ladder.
#[derive(Clone, Copy, PartialEq)]
struct Setting {
    samples: u32,
    adaptive: f64,
    cutoff: f64,
    max_depth: u32,
}

/// Which axis a setting varies, for the plot's colours.
#[derive(Clone, Copy, PartialEq)]
enum Axis {
    /// Uniform sampling, samples varied (the defaults are its first point).
    Samples,
    /// Cutoff or depth varied at one sample.
    CutoffDepth,
    /// Adaptive sampling.
    Adaptive,
}

impl Setting {
    fn default_settings() -> Setting {
        let d = RenderSettings::default();
        Setting {
            samples: d.samples,
            adaptive: d.adaptive,
            cutoff: d.cutoff,
            max_depth: d.max_depth,
        }
    }

    fn axis(&self) -> Axis {
        let d = Setting::default_settings();
        if self.adaptive > 0.0 {
            Axis::Adaptive
        } else if self.cutoff == d.cutoff && self.max_depth == d.max_depth {
            Axis::Samples
        } else {
            Axis::CutoffDepth
        }
    }

    fn cutoff_text(&self) -> String {
        if (self.cutoff - 1.0 / 255.0).abs() < 1e-12 {
            "1/255".into()
        } else {
            format!("{}", self.cutoff)
        }
    }

    /// A short label: what differs from the defaults (`a16 t0.05`: adaptive, at most 16
    /// samples, threshold 0.05).
    fn label(&self) -> String {
        let d = Setting::default_settings();
        let mut parts = Vec::new();
        if self.adaptive > 0.0 {
            parts.push(format!("a{} t{}", self.samples, self.adaptive));
        } else if self.samples != d.samples {
            parts.push(format!("s{}", self.samples));
        }
        if self.cutoff != d.cutoff {
            parts.push(format!("c{}", self.cutoff_text()));
        }
        if self.max_depth != d.max_depth {
            parts.push(format!("d{}", self.max_depth));
        }
        if parts.is_empty() {
            "default".into()
        } else {
            parts.join(" ")
        }
    }
}

/// The ladder: one axis at a time around the defaults, then adaptive sampling.
fn ladder() -> Vec<Setting> {
    let d = Setting::default_settings();
    let mut out = vec![d];
    let mut push = |s: Setting| {
        if !out.contains(&s) {
            out.push(s);
        }
    };
    for samples in [4, 16, 64] {
        push(Setting { samples, ..d });
    }
    for cutoff in [0.1, 0.01, 0.0] {
        push(Setting { cutoff, ..d });
    }
    for max_depth in 1..=8 {
        push(Setting { max_depth, ..d });
    }
    for (samples, adaptive) in [
        (4, 0.1),
        (4, 0.05),
        (16, 0.1),
        (16, 0.05),
        (16, 0.02),
        (16, 0.01),
        (64, 0.05),
        (64, 0.02),
        (64, 0.01),
    ] {
        push(Setting {
            samples,
            adaptive,
            ..d
        });
    }
    out
}

struct Row {
    setting: Setting,
    ms: f64,
    stats: RayStats,
    rmse: f64,
    psnr: f64,
    max_err: f64,
    pareto: bool,
}

fn with_setting(scene: &Scene, s: Setting) -> Scene {
    let mut scene = scene.clone();
    scene.settings.samples = s.samples;
    scene.settings.adaptive = s.adaptive;
    scene.settings.cutoff = s.cutoff;
    scene.settings.max_depth = s.max_depth;
    scene
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// RMSE, PSNR (peak 1) and the largest channel error, on values clamped to [0, 1].
fn errors(got: &[f32], want: &[f32]) -> (f64, f64, f64) {
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    for (&g, &w) in got.iter().zip(want) {
        let e = (f64::from(g).clamp(0.0, 1.0) - f64::from(w).clamp(0.0, 1.0)).abs();
        sum += e * e;
        max = max.max(e);
    }
    let mse = sum / got.len() as f64;
    (mse.sqrt(), -10.0 * mse.log10(), max)
}

/// Marks the rows no other row beats in both time and RMSE.
fn mark_pareto(rows: &mut [Row]) {
    let points: Vec<(f64, f64)> = rows.iter().map(|r| (r.ms, r.rmse)).collect();
    for (i, r) in rows.iter_mut().enumerate() {
        r.pareto = !points
            .iter()
            .enumerate()
            .any(|(j, &(t, e))| j != i && t <= r.ms && e <= r.rmse && (t < r.ms || e < r.rmse));
    }
}

fn render_once(scene: &Scene) -> (Vec<f32>, RayStats) {
    let film = Film::for_scene(scene);
    let stats = render(
        scene,
        &RenderOptions::default(),
        &film,
        &AtomicBool::new(false),
        &|_| {},
    )
    .expect("render");
    (film.to_rgb_f32(), stats)
}

/// The converged reference, from the cache under `target/` when it holds this exact scene.
fn reference(name: &str, scene: &Scene, cache: &Path) -> (Vec<f32>, String) {
    let r = with_setting(scene, REFERENCE);
    let path = cache.join(format!("{name}-{:032x}.f32", r.fingerprint()));
    if let Ok(bytes) = std::fs::read(&path) {
        let rgb: Vec<f32> = bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        if rgb.len() == 3 * (r.settings.width * r.settings.height) as usize {
            eprintln!("{name}: reference from {}", path.display());
            return (rgb, format!("cached in `{}`", relative(&path)));
        }
    }
    let start = Instant::now();
    let (rgb, _) = render_once(&r);
    let secs = start.elapsed().as_secs_f64();
    eprintln!("{name}: reference in {secs:.1} s");
    let bytes: Vec<u8> = rgb.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::create_dir_all(cache).unwrap();
    std::fs::write(&path, bytes).unwrap();
    (rgb, format!("rendered in {secs:.1} s"))
}

fn relative(path: &Path) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    path.strip_prefix(root)
        .unwrap_or(path)
        .display()
        .to_string()
}

fn measure(name: &str, scene: &Scene, runs: usize, cache: &Path, md: &mut String) -> Vec<Row> {
    let (oracle, how) = reference(name, scene, cache);
    let settings = ladder();
    // Timing rounds, interleaved: each round renders every setting once, so that the load of
    // the shared machine, which drifts over seconds, falls on all settings alike rather than on
    // whichever ran during a busy spell. The untimed first round doubles as the warm-up.
    let options = RenderOptions::default();
    let cancel = AtomicBool::new(false);
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); settings.len()];
    for round in 0..=runs.max(1) {
        for (i, &setting) in settings.iter().enumerate() {
            let s = with_setting(scene, setting);
            let film = Film::for_scene(&s);
            let start = Instant::now();
            render(&s, &options, &film, &cancel, &|_| {}).expect("render");
            if round > 0 {
                times[i].push(start.elapsed().as_secs_f64() * 1e3);
            }
        }
    }
    let mut rows = Vec::new();
    for (setting, times) in settings.into_iter().zip(times) {
        let (rgb, stats) = render_once(&with_setting(scene, setting));
        let (rmse, psnr, max_err) = errors(&rgb, &oracle);
        let ms = median(times);
        eprintln!(
            "{name}: {:<12} {ms:8.1} ms  RMSE {rmse:.2e}",
            setting.label()
        );
        rows.push(Row {
            setting,
            ms,
            stats,
            rmse,
            psnr,
            max_err,
            pareto: false,
        });
    }
    mark_pareto(&mut rows);

    let w = scene.settings.width;
    let h = scene.settings.height;
    let _ = writeln!(md, "## {name} ({w}×{h})\n");
    let _ = writeln!(
        md,
        "Reference: uniform sampling at {} samples, cutoff 0, max_depth {} ({how}).\n\n\
         ![{name}: RMSE against time](speed-vs-error-{name}.png)\n",
        REFERENCE.samples, REFERENCE.max_depth
    );
    let _ = writeln!(
        md,
        "| setting | samples | adaptive | cutoff | max_depth | time (ms) | rays | Mrays/s \
         | samples/pixel | refined | RMSE | PSNR (dB) | max error | Pareto |"
    );
    let _ = writeln!(
        md,
        "|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|:-:|"
    );
    for r in &rows {
        let s = &r.stats;
        let spp = s.samples as f64 / s.pixels.max(1) as f64;
        let refined = if r.setting.adaptive > 0.0 {
            format!("{:.1}%", 100.0 * s.refined as f64 / s.pixels.max(1) as f64)
        } else {
            "–".into()
        };
        let adaptive = if r.setting.adaptive > 0.0 {
            format!("{}", r.setting.adaptive)
        } else {
            "off".into()
        };
        let _ = writeln!(
            md,
            "| {} | {} | {adaptive} | {} | {} | {:.1} | {} | {:.1} | {spp:.2} | {refined} | {:.2e} \
             | {:.1} | {:.4} | {} |",
            r.setting.label(),
            r.setting.samples,
            r.setting.cutoff_text(),
            r.setting.max_depth,
            r.ms,
            s.total(),
            s.total() as f64 / r.ms / 1e3,
            r.rmse,
            r.psnr,
            r.max_err,
            if r.pareto { "●" } else { "" }
        );
    }
    let _ = writeln!(md, "\n{}\n", summary(&rows));
    rows
}

/// The front, and what adaptive sampling buys against uniform sampling at equal error.
fn summary(rows: &[Row]) -> String {
    let mut front: Vec<&Row> = rows.iter().filter(|r| r.pareto).collect();
    front.sort_by(|a, b| a.ms.total_cmp(&b.ms));
    let names: Vec<String> = front.iter().map(|r| r.setting.label()).collect();
    let adaptive_on_front = front
        .iter()
        .filter(|r| r.setting.axis() == Axis::Adaptive)
        .count();
    let mut s = format!(
        "Pareto front, fastest first: {}. Adaptive settings on it: {adaptive_on_front} of {}.\n\n",
        names.join(", "),
        front.len()
    );
    let _ = writeln!(
        s,
        "| uniform | time (ms) | RMSE | fastest adaptive within 1.25× its RMSE | time (ms) | RMSE \
         | time ratio |\n|---|--:|--:|---|--:|--:|--:|"
    );
    for samples in [4, 16, 64] {
        let Some(u) = rows
            .iter()
            .find(|r| r.setting.axis() == Axis::Samples && r.setting.samples == samples)
        else {
            continue;
        };
        let best = rows
            .iter()
            .filter(|r| r.setting.axis() == Axis::Adaptive && r.rmse <= 1.25 * u.rmse)
            .min_by(|a, b| a.ms.total_cmp(&b.ms));
        match best {
            Some(a) => {
                let _ = writeln!(
                    s,
                    "| s{samples} | {:.1} | {:.2e} | {} | {:.1} | {:.2e} | {:.2}× |",
                    u.ms,
                    u.rmse,
                    a.setting.label(),
                    a.ms,
                    a.rmse,
                    a.ms / u.ms
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "| s{samples} | {:.1} | {:.2e} | none | | | |",
                    u.ms, u.rmse
                );
            }
        }
    }
    s
}

fn plot(name: &str, rows: &[Row], path: &Path) {
    const W: u32 = 960;
    const H: u32 = 640;
    let mut buf = vec![0u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        root.fill(&WHITE).unwrap();
        let tmin = rows.iter().map(|r| r.ms).fold(f64::INFINITY, f64::min) / 1.3;
        let tmax = rows.iter().map(|r| r.ms).fold(0.0, f64::max) * 1.8;
        let emin = rows
            .iter()
            .map(|r| r.rmse.max(1e-9))
            .fold(f64::INFINITY, f64::min)
            / 1.6;
        let emax = rows.iter().map(|r| r.rmse).fold(0.0, f64::max) * 1.6;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{name}: RMSE against render time"),
                ("sans-serif", 22),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d((tmin..tmax).log_scale(), (emin..emax).log_scale())
            .unwrap();
        chart
            .configure_mesh()
            .x_desc("median render time (ms, log scale)")
            .y_desc("RMSE against uniform 256 samples (log scale)")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .label_style(("sans-serif", 14))
            .draw()
            .unwrap();
        let point = |r: &Row| (r.ms, r.rmse.max(1e-9));
        let mut front: Vec<&Row> = rows.iter().filter(|r| r.pareto).collect();
        front.sort_by(|a, b| a.ms.total_cmp(&b.ms));
        chart
            .draw_series(LineSeries::new(
                front.iter().map(|r| point(r)),
                RED.stroke_width(2),
            ))
            .unwrap()
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
        let green = RGBColor(0, 140, 60);
        let grey = RGBColor(140, 140, 140);
        for (axis, color, what) in [
            (Axis::CutoffDepth, grey, "1 sample, cutoff or depth varied"),
            (Axis::Samples, BLUE, "uniform samples 1, 4, 16, 64"),
            (Axis::Adaptive, green, "adaptive (max samples, threshold)"),
        ] {
            let mut pts: Vec<&Row> = rows.iter().filter(|r| r.setting.axis() == axis).collect();
            pts.sort_by(|a, b| a.ms.total_cmp(&b.ms));
            if axis == Axis::Samples {
                chart
                    .draw_series(LineSeries::new(
                        pts.iter().map(|r| point(r)),
                        color.stroke_width(1),
                    ))
                    .unwrap();
            }
            chart
                .draw_series(pts.iter().map(|r| Circle::new(point(r), 5, color.filled())))
                .unwrap()
                .label(what)
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
        }
        // Labels on the front only, alternately above and below the line, and only where no
        // label is already near: 1-sample settings often lie within the timing noise of each
        // other, and the table names them all.
        let mut labelled: Vec<(f64, f64)> = Vec::new();
        let near = |a: (f64, f64), b: (f64, f64)| {
            (a.0 / b.0).log10().abs() < 0.08 && (a.1 / b.1).log10().abs() < 0.08
        };
        let mut labels = Vec::new();
        for r in &front {
            let p = point(r);
            if labelled.iter().all(|&q| !near(p, q)) {
                labelled.push(p);
                labels.push((p, r.setting.label()));
            }
        }
        chart
            .draw_series(labels.into_iter().enumerate().map(|(i, (p, text))| {
                let dy = if i % 2 == 0 { -20 } else { 8 };
                EmptyElement::at(p) + Text::new(text, (8, dy), ("sans-serif", 13).into_font())
            }))
            .unwrap();
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .unwrap();
        root.present().unwrap();
    }
    image::save_buffer(path, &buf, W, H, image::ExtendedColorType::Rgb8).unwrap();
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cores} cores ({cpu})")
}

/// The report's scenes: name, scene at its report size.
fn scenes(root: &Path, width: u32, height: u32) -> Vec<(&'static str, Scene)> {
    let mut out = Vec::new();
    for name in ["model1", "model2"] {
        let file = format!("{name}.scene");
        let text = std::fs::read_to_string(root.join("scenes").join(&file)).unwrap();
        let (_, compiled) = rayq::compile_str(&file, &text);
        let mut scene = compiled.scene.expect("the bundled scene compiles");
        scene.settings.width = width;
        scene.settings.height = height;
        out.push((name, scene));
    }
    let text = std::fs::read_to_string(root.join("assets/spd/balls4.nff")).unwrap();
    let mut balls = rayq::nff::read(&text).expect("balls4 reads").scene;
    balls.settings.width = height;
    balls.settings.height = height;
    out.push(("balls4", balls));
    out
}

fn main() {
    let mut args = std::env::args().skip(1);
    let runs: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(7);
    let width: u32 = args.next().and_then(|a| a.parse().ok()).unwrap_or(640);
    let height: u32 = args.next().and_then(|a| a.parse().ok()).unwrap_or(360);
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .unwrap_or_else(|_| panic!("assets/DejaVuSans.ttf is not a font"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let docs = root.join("docs");
    let cache: PathBuf = root.join("target/speed-vs-error");
    std::fs::create_dir_all(&docs).unwrap();

    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Speed against error\n\n\
         Generated by `cargo run --release --features report --example speed_vs_error {runs} \
         {width} {height}` (examples/speed_vs_error.rs; do not edit by hand). Machine: {}, \
         shared with other engineers' builds, so times are noisy: each is the median of {runs} \
         runs of the queue renderer on all cores (film allocation excluded), the settings \
         interleaved round by round after a warm-up round; the rays column is the noise-free \
         measure of work.\n\n\
         The model scenes render at {width}×{height}, the SPD sphereflake (balls, size 4: \
         7,381 spheres, read from assets/spd/balls4.nff) at {height}×{height}. The error is \
         measured against a converged reference: uniform sampling at {} samples, cutoff 0, \
         max_depth {}, rendered once and cached under `target/speed-vs-error/`; on values \
         clamped to [0, 1] as an image shows them: RMSE, PSNR = −20·log10(RMSE), and the \
         largest channel error (1/255 = 0.0039). The ladder varies one axis at a time around \
         the defaults (samples 1, cutoff 1/255, max_depth 5; labels name what differs: `s4` = 4 \
         samples, `c0.1` = cutoff 0.1, `d3` = max_depth 3), then samples adaptively: `a16 \
         t0.05` refines up to 16 samples where colours differ by more than 0.05 \
         (docs/language.md, \"Adaptive supersampling\"). Samples/pixel is the mean the film got; \
         refined is the share of pixels given more than one. A setting is on the Pareto front \
         (●) when no other is both at least as fast and at least as accurate. Rays counts \
         every ray traced: eye (for adaptive sampling including the centres traced just \
         outside each tile), reflection, refraction and light rays. Under each table, the \
         fastest adaptive setting whose RMSE is within 1.25× that of each uniform setting.\n",
        machine(),
        REFERENCE.samples,
        REFERENCE.max_depth,
    );
    for (name, scene) in scenes(root, width, height) {
        let rows = measure(name, &scene, runs, &cache, &mut md);
        plot(
            name,
            &rows,
            &docs.join(format!("speed-vs-error-{name}.png")),
        );
    }
    std::fs::write(docs.join("speed-vs-error.md"), md).unwrap();
    eprintln!("wrote docs/speed-vs-error.md and docs/speed-vs-error-{{model1,model2,balls4}}.png");
}
