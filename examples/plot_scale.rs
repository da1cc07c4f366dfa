//! The plot of `scripts/bench-scale.sh`'s table: render time against object count, rayq and
//! POV-Ray 3.7, for random sphere fields (lines) and the SPD sphereflakes (points).
//!
//! `cargo run --release --features report --example plot_scale [target/bench-scale.tsv]`
//! writes docs/scale.png.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::FontStyle;

/// DejaVu Sans (Bitstream Vera licence, assets/DejaVuSans-LICENSE.txt).
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

struct Row {
    scene: String,
    objects: f64,
    rayq_render: f64,
    pov_render: f64,
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tsv = std::env::args()
        .nth(1)
        .unwrap_or_else(|| root.join("target/bench-scale.tsv").display().to_string());
    let text = std::fs::read_to_string(&tsv)
        .unwrap_or_else(|e| panic!("{tsv}: {e} (run scripts/bench-scale.sh first)"));
    let rows: Vec<Row> = text
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            let n = |i: usize| f.get(i)?.parse::<f64>().ok();
            Some(Row {
                scene: f.first()?.to_string(),
                objects: n(1)?,
                rayq_render: n(2)?,
                pov_render: n(5)?,
            })
        })
        .collect();
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .unwrap_or_else(|_| panic!("assets/DejaVuSans.ttf is not a font"));
    const W: u32 = 900;
    const H: u32 = 560;
    let mut buf = vec![0u8; (W * H * 3) as usize];
    {
        let area = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        area.fill(&WHITE).unwrap();
        let tmin = rows
            .iter()
            .map(|r| r.rayq_render)
            .fold(f64::INFINITY, f64::min)
            / 1.5;
        let tmax = rows.iter().map(|r| r.pov_render).fold(0.0, f64::max) * 1.5;
        let mut chart = ChartBuilder::on(&area)
            .caption(
                "Render time against object count (2 cores)",
                ("sans-serif", 22),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((5.0..2e6).log_scale(), (tmin..tmax).log_scale())
            .unwrap();
        chart
            .configure_mesh()
            .x_desc("objects (log scale)")
            .y_desc("render phase, s (log scale)")
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.2}"))
            .label_style(("sans-serif", 14))
            .draw()
            .unwrap();
        let field: Vec<&Row> = rows
            .iter()
            .filter(|r| r.scene.starts_with("random"))
            .collect();
        let spd: Vec<&Row> = rows.iter().filter(|r| r.scene.starts_with("SPD")).collect();
        let orange = RGBColor(230, 120, 0);
        for (color, what, time) in [
            (
                BLUE,
                "rayq: prepare + trace",
                (|r: &Row| r.rayq_render) as fn(&Row) -> f64,
            ),
            (orange, "POV-Ray 3.7: bounding + trace", |r: &Row| {
                r.pov_render
            }),
        ] {
            chart
                .draw_series(LineSeries::new(
                    field.iter().map(|r| (r.objects, time(r))),
                    color.stroke_width(2),
                ))
                .unwrap()
                .label(format!("{what}, random spheres at 640×360"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart
                .draw_series(
                    spd.iter()
                        .map(|r| TriangleMarker::new((r.objects, time(r)), 7, color.filled())),
                )
                .unwrap()
                .label(format!("{what}, SPD sphereflake at 1024²"))
                .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 6, color.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .unwrap();
        area.present().unwrap();
    }
    let out = root.join("docs/scale.png");
    image::save_buffer(&out, &buf, W, H, image::ExtendedColorType::Rgb8).unwrap();
    eprintln!("wrote {}", out.display());
}
