//! NFF input: the SPD sphereflake (balls, size 4) reads, renders, and traces the rays the SPD
//! publishes for it.

use std::path::Path;
use std::process::Command;

/// Runs rayq in the package's directory; its exit code and standard error.
fn rayq(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rayq"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const BALLS4: &str = include_str!("../assets/spd/balls4.nff");

/// The SPD's statistics for balls at 513×513, depth 5 (Haines, "A Proposal for Standard
/// Graphics Environments", IEEE CG&A 1987, and the SPD's README): eye rays 263,169 (all hit),
/// reflection rays 175,095, shadow rays 954,368. A classical tracer lands within about 10%.
#[test]
fn balls4_traces_the_rays_the_spd_publishes() {
    let nff = rayq::nff::read(BALLS4).unwrap();
    let mut scene = nff.scene;
    assert_eq!(scene.spheres.len(), 7381);
    assert_eq!((scene.planes.len(), scene.lights.len()), (1, 3));
    assert_eq!(nff.warnings.len(), 1, "the floor polygon became a plane");
    scene.settings.width = 513;
    scene.settings.height = 513;
    let film = rayq::render::Film::try_for_scene(&scene).unwrap();
    let stats = rayq::render::render(
        &scene,
        &rayq::render::RenderOptions::default(),
        &film,
        &std::sync::atomic::AtomicBool::new(false),
        &|_| {},
    )
    .unwrap();
    assert_eq!(stats.eye, 263_169);
    let near = |got: u64, want: f64| (got as f64 / want - 1.0).abs() <= 0.10;
    assert!(near(stats.reflection, 175_095.0), "{stats:?}");
    assert!(near(stats.light, 954_368.0), "{stats:?}");
}

#[test]
fn render_reads_nff_by_its_extension_and_says_where_it_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("one.nff");
    std::fs::write(
        &good,
        "v\nfrom 0 -5 0\nat 0 0 0\nup 0 0 1\nangle 30\nhither 0\nresolution 8 6\n\
         l 3 -3 3\nf 1 0 0 1 0 1 0 1\np 3\n-9 -9 -1\n9 -9 -1\n0 9 -1\ns 0 0 0 1\n",
    )
    .unwrap();
    let out = dir.path().join("one.png");
    let run = |file: &Path| rayq(&["render", s(file), "-o", s(&out)]);
    let (code, err) = run(&good);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("rayq::nff::polygon_as_plane") && err.contains("one.nff:10:1]"),
        "{err}"
    );
    let image = image::open(&out).unwrap().to_rgb8();
    assert_eq!(image.dimensions(), (8, 6));
    // Next to the centre the eye sees the red sphere near (0, −1, 0): N = (0, −1, 0), the light
    // (intensity 1/√1, no ambient) in direction (3, −2, 3)/√22, so red ≈ N·L = 2/√22 = 0.43,
    // 109 of 255 at the exact front point and a little less half a pixel off it.
    let centre = image.get_pixel(4, 3);
    assert!(
        (95..=109).contains(&centre[0]) && centre[1] == 0 && centre[2] == 0,
        "{centre:?}"
    );
    std::fs::remove_file(&out).unwrap();
    let bad = dir.path().join("bad.nff");
    std::fs::write(&bad, "s 0 0 0 1\n  c 0 0 0 1 0 0 1 1\n").unwrap();
    let (code, err) = run(&bad);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("rayq::nff::unsupported")
            && err.contains("cones and cylinders (`c`) are not modelled")
            && err.contains("bad.nff:2:3]"),
        "{err}"
    );
    assert!(!out.exists());
}

/// `rayq import` writes a scene file in the canonical layout that is the same scene: the same
/// fingerprint (every number to the bit) and the same pixels as rendering the NFF file.
#[test]
fn import_writes_a_scene_file_that_renders_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let scene_file = dir.path().join("balls4.scene");
    let (code, err) = rayq(&["import", "assets/spd/balls4.nff", "-o", s(&scene_file)]);
    assert_eq!(code, Some(0), "{err}");
    // The polygon-as-plane warning, once, where the polygon is.
    assert_eq!(err.matches("the polygon of 4 vertices").count(), 1, "{err}");
    assert!(
        err.contains("rayq::nff::polygon_as_plane") && err.contains("balls4.nff:13:1]"),
        "{err}"
    );
    let text = std::fs::read_to_string(&scene_file).unwrap();
    assert!(text.starts_with("// Imported by `rayq import` from assets/spd/balls4.nff"));
    assert_eq!(rayq::fmt::format(&text).unwrap(), text, "canonical layout");
    let (_, compiled) = rayq::compile_str("balls4.scene", &text);
    let codes: Vec<_> = compiled.diagnostics.iter().map(|d| d.code).collect();
    assert!(codes.is_empty(), "{codes:?}");
    let mut imported = compiled.scene.unwrap();
    let mut direct = rayq::nff::read(BALLS4).unwrap().scene;
    assert_eq!(imported.fingerprint(), direct.fingerprint());
    for scene in [&mut imported, &mut direct] {
        scene.settings.width = 64;
        scene.settings.height = 64;
    }
    let options = rayq::render::RenderOptions::default();
    let a = rayq::render::render_image(&imported, &options).unwrap();
    let b = rayq::render::render_image(&direct, &options).unwrap();
    assert!(
        a.rgb
            .iter()
            .zip(&b.rgb)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    // A bad file writes nothing.
    let bad = dir.path().join("bad.nff");
    std::fs::write(&bad, "pp 3\n").unwrap();
    let target = dir.path().join("bad.scene");
    let (code, err) = rayq(&["import", s(&bad), "-o", s(&target)]);
    assert_eq!(code, Some(1), "{err}");
    assert!(!target.exists());
}

#[path = "../benches/common/mod.rs"]
mod common;

/// The benchmarks' sphereflake generator writes the SPD's own file: the same header, and the
/// same spheres in the same order to the 6 digits the SPD prints.
#[test]
fn the_generated_sphereflake_is_the_spds() {
    let generated = common::sphereflake_nff(4);
    let head = |t: &str| t.split("\ns ").next().unwrap().to_owned();
    assert_eq!(head(&generated), head(BALLS4));
    let ours = rayq::nff::read(&generated).unwrap().scene.spheres;
    let spd = rayq::nff::read(BALLS4).unwrap().scene.spheres;
    assert_eq!(ours.len(), spd.len());
    for (i, (a, b)) in ours.iter().zip(&spd).enumerate() {
        let close = (a.center - b.center).abs().max_element() <= 2e-6
            && (a.radius - b.radius).abs() <= 2e-6 * b.radius;
        assert!(close, "sphere {i}: {a:?} against the SPD's {b:?}");
    }
    assert_eq!(common::g6(1.110_223e-16), "1.11022e-16");
    assert_eq!(common::g6(-12.0), "-12");
    assert_eq!(common::g6(0.006_172_839_5), "0.00617284");
    assert_eq!(common::g6(100_000.0), "100000");
    assert_eq!(common::g6(1_234_567.0), "1.23457e+06");
}

/// How NFF problems read: one snapshot per kind, rendered as every diagnostic is.
#[test]
fn nff_diagnostics_read_like_every_other() {
    let cases = [
        ("unsupported", "s 0 0 0 1\n  pp 3\n0 0 0 0 0 1\n"),
        (
            "bad_number",
            "v\nfrom 0 0 0\nat 1 0 0\nup 0 0 1\nangle forty\n",
        ),
        ("end_of_file", "s 0 0 0\n"),
        ("polygon_as_plane", "p 3\n0 0 0\n1 0 0\n0 1 0\n"),
    ];
    for (name, text) in cases {
        let source = rayq::source::Source::new(format!("{name}.nff"), text);
        let mut diags = rayq::diag::Diagnostics::with_cap(10);
        match rayq::nff::read(text) {
            Ok(nff) => nff.warnings.iter().for_each(|w| diags.push(w.diag())),
            Err(e) => diags.push(e.diag()),
        }
        let rendered = rayq::diag::render_all_human(&diags, &source, rayq::diag::Style::Plain);
        insta::with_settings!({
            snapshot_path => "snapshots/nff",
            prepend_module_to_snapshot => false,
            omit_expression => true,
        }, {
            insta::assert_snapshot!(name, rendered);
        });
    }
}
