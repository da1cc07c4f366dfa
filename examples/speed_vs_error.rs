//! The speed-against-error report (issue 4):
//!
//! `cargo run --release --features report --example speed_vs_error [runs] [width] [height]`
//! (defaults: 7 timed rounds after one warm-up round, 640×360; at 320×180 a render takes about 15 ms
//! and the timings were mostly noise on the shared 2-core machine).
//!
//! For scenes/model1.scene and scenes/model2.scene (compiled by the real front end, resized to
//! `width × height`) it renders a reference with the f64 reference renderer at
//! [`REFERENCE`] (16 samples, cutoff 0, max_depth 10: more samples, no cutoff and twice the
//! default depth than any fast setting), then a ladder of fast settings with the queue renderer,
//! one axis at a time around the defaults (samples 1, cutoff 1/255, max_depth 5):
//! samples 1/4/16, cutoff 0.1/0.01/1/255/0, max_depth 1..8, and the reference's own settings
//! (the f32 error floor). For each it reports the median render time of `runs` interleaved rounds (film
//! allocation excluded), Mrays/s (all rays: eye, reflection, refraction, light), RMSE, PSNR and
//! the maximum channel error against the reference, on values clamped to [0, 1] as an image
//! shows them. It writes `docs/speed-vs-error.md` (the tables) and
//! `docs/speed-vs-error-model1.png` / `-model2.png` (RMSE against time, both log scale, the
//! Pareto front marked, the defaults labelled).

use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use plotters::prelude::*;
use plotters::style::FontStyle;
use rayq::render::{Film, RenderOptions, reference, render};
use rayq::scene::{RenderSettings, Scene};

/// DejaVu Sans (Bitstream Vera licence, assets/DejaVuSans-LICENSE.txt): plotters' ab_glyph
/// backend draws text only with fonts registered from bytes.
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The reference's settings: (samples, cutoff, max_depth).
const REFERENCE: (u32, f64, u32) = (16, 0.0, 10);

/// One rung of the ladder.
#[derive(Clone, Copy, PartialEq)]
struct Setting {
    samples: u32,
    cutoff: f64,
    max_depth: u32,
}

impl Setting {
    fn default_settings() -> Setting {
        let d = RenderSettings::default();
        Setting {
            samples: d.samples,
            cutoff: d.cutoff,
            max_depth: d.max_depth,
        }
    }

    fn cutoff_text(&self) -> String {
        if (self.cutoff - 1.0 / 255.0).abs() < 1e-12 {
            "1/255".into()
        } else {
            format!("{}", self.cutoff)
        }
    }

    /// A short label: what differs from the defaults.
    fn label(&self) -> String {
        let d = Setting::default_settings();
        let mut parts = Vec::new();
        if self.samples != d.samples {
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

/// The ladder: one axis at a time around the defaults, then the reference's settings.
fn ladder() -> Vec<Setting> {
    let d = Setting::default_settings();
    let mut out = vec![d];
    let mut push = |s: Setting| {
        if !out.contains(&s) {
            out.push(s);
        }
    };
    for samples in [1, 4, 16] {
        push(Setting { samples, ..d });
    }
    for cutoff in [0.1, 0.01, 1.0 / 255.0, 0.0] {
        push(Setting { cutoff, ..d });
    }
    for max_depth in 1..=8 {
        push(Setting { max_depth, ..d });
    }
    let (samples, cutoff, max_depth) = REFERENCE;
    push(Setting {
        samples,
        cutoff,
        max_depth,
    });
    out
}

struct Row {
    setting: Setting,
    ms: f64,
    rays: u64,
    rmse: f64,
    psnr: f64,
    max_err: f64,
    /// Against the reference at the same sample count (cutoff 0, max_depth 10).
    rmse_same: f64,
    max_same: f64,
    pareto: bool,
}

fn with_setting(scene: &Scene, s: Setting) -> Scene {
    let mut scene = scene.clone();
    scene.settings.samples = s.samples;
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
fn errors(got: &[f32], want: &[f64]) -> (f64, f64, f64) {
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    for (&g, &w) in got.iter().zip(want) {
        let e = (f64::from(g).clamp(0.0, 1.0) - w.clamp(0.0, 1.0)).abs();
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

fn measure(name: &str, scene: &Scene, runs: usize, md: &mut String) -> Vec<Row> {
    let (samples, cutoff, max_depth) = REFERENCE;
    let ref_scene = with_setting(
        scene,
        Setting {
            samples,
            cutoff,
            max_depth,
        },
    );
    let start = Instant::now();
    let oracle: Vec<f64> = reference::render(&ref_scene)
        .rgb
        .iter()
        .flat_map(|p| p.to_array())
        .collect();
    let ref_s = start.elapsed().as_secs_f64();
    eprintln!("{name}: reference in {ref_s:.1} s");
    // The same reference at each ladder's sample count: the error of cutoff and depth alone,
    // without the anti-aliasing difference that dominates 1-sample renders against 16 samples.
    let mut same_samples: Vec<(u32, Vec<f64>)> = Vec::new();
    let options = RenderOptions::default();
    let cancel = AtomicBool::new(false);
    let mut rows = Vec::new();
    let settings = ladder();
    // Timing rounds, interleaved: each round renders every setting once, so that the load of
    // the shared machine, which drifts over seconds, falls on all settings alike rather than on
    // whichever ran during a busy spell. The untimed first pass below doubles as the warm-up.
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
    for (setting, times) in settings.into_iter().zip(times) {
        let s = with_setting(scene, setting);
        let film = Film::for_scene(&s);
        let stats = render(&s, &options, &film, &cancel, &|_| {}).expect("render");
        let rgb = film.to_rgb_f32();
        let (rmse, psnr, max_err) = errors(&rgb, &oracle);
        if !same_samples.iter().any(|(n, _)| *n == setting.samples) {
            let r = with_setting(
                scene,
                Setting {
                    samples: setting.samples,
                    cutoff,
                    max_depth,
                },
            );
            let img = reference::render(&r)
                .rgb
                .iter()
                .flat_map(|p| p.to_array())
                .collect();
            same_samples.push((setting.samples, img));
        }
        let same = &same_samples
            .iter()
            .find(|(n, _)| *n == setting.samples)
            .unwrap()
            .1;
        let (rmse_same, _, max_same) = errors(&rgb, same);
        let ms = median(times);
        eprintln!(
            "{name}: {:<10} {ms:8.1} ms  RMSE {rmse:.2e}",
            setting.label()
        );
        rows.push(Row {
            setting,
            ms,
            rays: stats.total(),
            rmse,
            psnr,
            max_err,
            rmse_same,
            max_same,
            pareto: false,
        });
    }
    mark_pareto(&mut rows);

    let w = scene.settings.width;
    let h = scene.settings.height;
    let _ = writeln!(md, "## {name} ({w}×{h})\n");
    let _ = writeln!(
        md,
        "Reference: the f64 reference renderer (one thread) at samples {samples}, cutoff \
         {cutoff}, max_depth {max_depth}, in {ref_s:.1} s.\n\n![{name}: RMSE against time]\
         (speed-vs-error-{name}.png)\n"
    );
    let _ = writeln!(
        md,
        "| setting | samples | cutoff | max_depth | time (ms) | rays | Mrays/s | RMSE | PSNR (dB) \
         | max error | RMSE, same samples | max error, same samples | Pareto |"
    );
    let _ = writeln!(md, "|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|:-:|");
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.1} | {} | {:.1} | {:.2e} | {:.1} | {:.4} | {:.2e} | {:.4} | {} |",
            r.setting.label(),
            r.setting.samples,
            r.setting.cutoff_text(),
            r.setting.max_depth,
            r.ms,
            r.rays,
            r.rays as f64 / r.ms / 1e3,
            r.rmse,
            r.psnr,
            r.max_err,
            r.rmse_same,
            r.max_same,
            if r.pareto { "●" } else { "" }
        );
    }
    let _ = writeln!(md, "\n{}\n", summary(&rows));
    rows
}

/// Where the defaults sit: on the front or not, and their neighbours on it.
fn summary(rows: &[Row]) -> String {
    let d = rows
        .iter()
        .find(|r| r.setting == Setting::default_settings())
        .expect("the defaults are in the ladder");
    let mut front: Vec<&Row> = rows.iter().filter(|r| r.pareto).collect();
    front.sort_by(|a, b| a.ms.total_cmp(&b.ms));
    let names: Vec<String> = front.iter().map(|r| r.setting.label()).collect();
    let mut s = format!(
        "Pareto front, fastest first: {}. The defaults (samples 1, cutoff 1/255, max_depth 5) ",
        names.join(", ")
    );
    if d.pareto {
        let i = front
            .iter()
            .position(|r| r.setting == d.setting)
            .expect("on the front");
        let _ = write!(s, "are on the front, point {} of {}", i + 1, front.len());
        if let Some(next) = front.get(i + 1) {
            let _ = write!(
                s,
                "; the next point, {}, costs {:.1}× the time for {:.2}× less RMSE",
                next.setting.label(),
                next.ms / d.ms,
                d.rmse / next.rmse
            );
        }
        s.push('.');
    } else {
        let better: Vec<String> = rows
            .iter()
            .filter(|r| r.ms <= d.ms && r.rmse <= d.rmse && r.setting != d.setting)
            .map(|r| {
                format!(
                    "{} ({:.1} ms, RMSE {:.2e})",
                    r.setting.label(),
                    r.ms,
                    r.rmse
                )
            })
            .collect();
        let _ = write!(
            s,
            "are not on the front ({:.1} ms, RMSE {:.2e}): dominated by {}.",
            d.ms,
            d.rmse,
            better.join(", ")
        );
    }
    s
}

fn plot(name: &str, rows: &[Row], path: &Path) {
    const W: u32 = 900;
    const H: u32 = 600;
    let mut buf = vec![0u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        root.fill(&WHITE).unwrap();
        let tmin = rows.iter().map(|r| r.ms).fold(f64::INFINITY, f64::min) / 1.5;
        let tmax = rows.iter().map(|r| r.ms).fold(0.0, f64::max) * 1.5;
        let emin = rows
            .iter()
            .map(|r| r.rmse.max(1e-9))
            .fold(f64::INFINITY, f64::min)
            / 2.0;
        let emax = rows.iter().map(|r| r.rmse).fold(0.0, f64::max) * 2.0;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{name}: RMSE against render time (queue renderer)"),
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
            .y_desc("RMSE against the reference (log scale)")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .label_style(("sans-serif", 14))
            .draw()
            .unwrap();
        let mut front: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.pareto)
            .map(|r| (r.ms, r.rmse.max(1e-9)))
            .collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(front.clone(), RED.stroke_width(2)))
            .unwrap()
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
        chart
            .draw_series(rows.iter().enumerate().map(|(i, r)| {
                let color = if r.pareto { RED } else { BLUE };
                let style = if r.pareto {
                    color.filled()
                } else {
                    color.stroke_width(2)
                };
                let is_default = r.setting == Setting::default_settings();
                let font = ("sans-serif", if is_default { 17 } else { 13 }).into_font();
                let text = if is_default {
                    "default (s1 c1/255 d5)".to_string()
                } else {
                    r.setting.label()
                };
                EmptyElement::at((r.ms, r.rmse.max(1e-9)))
                    + Circle::new((0, 0), if is_default { 7 } else { 5 }, style)
                    // Staggered so that settings with nearly equal points stay legible.
                    + Text::new(text, (8, [-16, -4, 8][i % 3]), font)
            }))
            .unwrap()
            .label("a setting (red: on the front)")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, BLUE.stroke_width(2)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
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

fn main() {
    let mut args = std::env::args().skip(1);
    let runs: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(7);
    let width: u32 = args.next().and_then(|a| a.parse().ok()).unwrap_or(640);
    let height: u32 = args.next().and_then(|a| a.parse().ok()).unwrap_or(360);
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .unwrap_or_else(|_| panic!("assets/DejaVuSans.ttf is not a font"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let docs = root.join("docs");
    std::fs::create_dir_all(&docs).unwrap();

    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Speed against error\n\n\
         Generated by `cargo run --release --features report --example speed_vs_error {runs} {width} {height}` \
         (examples/speed_vs_error.rs; do not edit by hand). Machine: {}, shared with other \
         engineers' builds, so times are noisy: each is the median of {runs} runs of the queue \
         renderer on all cores (film allocation excluded), the settings interleaved round by \
         round after a warm-up round; the rays column is the noise-free measure of work.\n\n\
         Each scene file is rendered at {width}×{height}. The error is measured against the f64 \
         reference renderer at samples {}, cutoff {}, max_depth {}, on values clamped to [0, 1] \
         as an image shows them: RMSE, PSNR = −20·log10(RMSE), and the largest channel error \
         (1/255 = 0.0039). The ladder varies one axis at a time around the defaults (samples 1, \
         cutoff 1/255, max_depth 5); labels name what differs (`s4` = 4 samples, `c0.1` = \
         cutoff 0.1, `d3` = max_depth 3). A setting is on the Pareto front (●) when no other \
         is both at least as fast and at least as accurate. Rays counts every ray traced: eye, \
         reflection, refraction and light rays. The last two error columns compare against \
         the reference at the setting's own sample count (still cutoff {}, max_depth {}): the \
         error of cutoff and depth alone, without the anti-aliasing difference that dominates \
         every 1-sample render against a 16-sample reference.\n\n\
         Reading the results: against the 16-sample reference, all 1-sample settings from \
         max_depth 3 up have nearly the same RMSE (aliasing), so their order along the front is \
         decided by times that differ by less than the machine's noise; the rays column and the \
         same-samples columns show what cutoff and depth really change. Only more samples move \
         the error by orders of magnitude, at a cost proportional to the samples.\n",
        machine(),
        REFERENCE.0,
        REFERENCE.1,
        REFERENCE.2,
        REFERENCE.1,
        REFERENCE.2
    );
    for name in ["model1", "model2"] {
        let file = format!("{name}.scene");
        let text = std::fs::read_to_string(root.join("scenes").join(&file)).unwrap();
        let (_, compiled) = rayq::compile_str(&file, &text);
        let mut scene = compiled.scene.expect("the bundled scene compiles");
        scene.settings.width = width;
        scene.settings.height = height;
        let rows = measure(name, &scene, runs, &mut md);
        plot(
            name,
            &rows,
            &docs.join(format!("speed-vs-error-{name}.png")),
        );
    }
    std::fs::write(docs.join("speed-vs-error.md"), md).unwrap();
    eprintln!("wrote docs/speed-vs-error.md and docs/speed-vs-error-model{{1,2}}.png");
}
