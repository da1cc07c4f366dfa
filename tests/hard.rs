//! The hard cases rendered from the SCENE FILES in `scenes/` and `scenes/hard/`, through
//! the real front end (`rayq::compile_str`), so that parsing, checking and lowering are part of
//! what is tested. tests/numerics.rs covers the same ideas with scenes built in Rust and unit
//! tests over single rays (golden refraction vectors, self-intersection sweep, thin gap, NaN
//! rays, grazing planes, terminator, eye near/inside huge spheres); those are not repeated here.
//!
//! The comparison criterion (at most 0.1% of pixels off by more than 1/255), decided here
//! as what a user sees in the PNG: both images are clamped to [0, 1] and rounded to 8 bits the
//! way the PNG writer does (`film::to_u8`; the f64 reference the same way in f64), and a pixel
//! is *off* when any channel differs by more than one 8-bit code. One code is allowed because
//! a difference of a few f32 ulps can straddle a rounding boundary. The expected images always
//! come from the independent f64 reference renderer or from the same scene under an exact
//! transformation, never from stored renderer output.

use std::path::{Path, PathBuf};

use rayq::render::{Image, Isa, RenderOptions, reference, render_image};
use rayq::scene::Scene;

use crate::scenes::psnr;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// Compiles scene text through the front end; errors fail the test (warnings are allowed: the
/// hard scenes name theirs, and tests/check.rs checks them).
fn compile(name: &str, text: &str) -> Scene {
    let (_, compiled) = rayq::compile_str(name, text);
    assert!(
        !compiled.diagnostics.has_errors(),
        "{name}: {:?}",
        compiled.diagnostics.iter().collect::<Vec<_>>()
    );
    compiled.scene.unwrap_or_else(|| panic!("{name}: no scene"))
}

/// Shrinks the image to fit `max_w × max_h`, keeping the aspect ratio (the camera's fov is
/// vertical, so the view is the same, only coarser).
fn shrink(scene: &mut Scene, max_w: u32, max_h: u32) {
    let s = &mut scene.settings;
    let f = (f64::from(max_w) / f64::from(s.width)).min(f64::from(max_h) / f64::from(s.height));
    if f < 1.0 {
        s.width = ((f64::from(s.width) * f).round() as u32).max(1);
        s.height = ((f64::from(s.height) * f).round() as u32).max(1);
    }
}

fn scene_files() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in ["scenes", "scenes/hard"] {
        let mut here: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "scene"))
            .collect();
        here.sort();
        files.extend(here);
    }
    files
}

fn quick(scene: &Scene) -> Image {
    render_image(scene, &RenderOptions::default()).expect("render")
}

/// 8 bits as the PNG shows it, for the f64 reference: clamp to [0, 1] (NaN to 0), scale by
/// 255, round half up — `film::to_u8`, in f64.
fn to_u8_f64(v: f64) -> u8 {
    let c = if v > 0.0 { v.min(1.0) } else { 0.0 };
    (c * 255.0 + 0.5) as u8
}

fn reference_rgb8(scene: &Scene) -> (Vec<u8>, Vec<f64>) {
    let r = reference::render(scene);
    let lin: Vec<f64> = r.rgb.iter().flat_map(|p| p.to_array()).collect();
    (lin.iter().map(|&v| to_u8_f64(v)).collect(), lin)
}

/// Pixels whose 8-bit values differ by more than one code in any channel.
fn pixels_off(a: &[u8], b: &[u8]) -> usize {
    assert_eq!(a.len(), b.len());
    a.chunks(3)
        .zip(b.chunks(3))
        .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 1))
        .count()
}

/// Pixels whose f32 values are not bit-identical.
fn pixels_not_identical(a: &Image, b: &Image) -> usize {
    assert_eq!((a.width, a.height), (b.width, b.height));
    a.rgb
        .chunks(3)
        .zip(b.rgb.chunks(3))
        .filter(|(p, q)| {
            p.iter()
                .zip(q.iter())
                .any(|(x, y)| x.to_bits() != y.to_bits())
        })
        .count()
}

/// At most 0.1% of `pixels` (rounded down).
fn allowed(pixels: usize) -> usize {
    pixels / 1000
}

/// Every bundled scene, shrunk (≤ 96×64; model1 and model2 at 160×120): finite pixels from
/// both renderers, and the queue renderer within the 0.1%-of-pixels criterion of the reference.
#[test]
fn every_scene_file_is_finite_and_matches_the_reference() {
    let files = scene_files();
    assert!(files.len() >= 14, "{files:?}");
    let mut failures = Vec::new();
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let mut scene = compile(&name, &std::fs::read_to_string(path).unwrap());
        if name.starts_with("model") {
            scene.settings.width = 160;
            scene.settings.height = 120;
        } else {
            shrink(&mut scene, 96, 64);
        }
        let img = quick(&scene);
        let bad = img.rgb.iter().filter(|v| !v.is_finite()).count();
        assert_eq!(bad, 0, "{name}: {bad} non-finite channels");
        let (want, lin) = reference_rgb8(&scene);
        assert!(lin.iter().all(|v| v.is_finite()), "{name}: reference");
        let off = pixels_off(&img.to_rgb8(), &want);
        let n = (scene.settings.width * scene.settings.height) as usize;
        eprintln!("{name}: {off} of {n} pixels off");
        if off > allowed(n) {
            failures.push(format!("{name}: {off} of {n} pixels off"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Every bundled scene, shrunk as above and also with four adaptive samples: the tracer's AVX2
/// copy gives the baseline copy's image bit for bit (`render/isa.rs`). On a processor without
/// AVX2 both are the baseline, and this holds trivially.
#[test]
fn every_scene_file_is_the_same_with_either_instruction_set() {
    let with = |scene: &Scene, isa| {
        render_image(
            scene,
            &RenderOptions {
                isa,
                ..RenderOptions::default()
            },
        )
        .expect("render")
    };
    for path in &scene_files() {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let mut scene = compile(&name, &std::fs::read_to_string(path).unwrap());
        shrink(&mut scene, 96, 64);
        let mut adaptive = scene.clone();
        adaptive.settings.samples = 4;
        adaptive.settings.adaptive = 0.05;
        for (what, scene) in [("one sample", &scene), ("adaptive", &adaptive)] {
            let (best, baseline) = (with(scene, Isa::Best), with(scene, Isa::Baseline));
            let differ = pixels_not_identical(&best, &baseline);
            assert_eq!(differ, 0, "{name}, {what}: {differ} pixels differ");
        }
    }
}

/// model1.scene and model2.scene (not the Rust-built models of tests/scenes.rs) at 160×120:
/// PSNR ≥ 50 dB against the reference.
#[test]
fn model_scene_files_psnr_against_the_reference() {
    for name in ["model1.scene", "model2.scene"] {
        let mut scene = compile(name, &read(&format!("scenes/{name}")));
        scene.settings.width = 160;
        scene.settings.height = 120;
        let fast: Vec<f64> = quick(&scene).rgb.iter().map(|&v| f64::from(v)).collect();
        let (_, oracle) = reference_rgb8(&scene);
        let p = psnr(&fast, &oracle);
        assert!(p >= 50.0, "{name}: PSNR {p} dB");
    }
}

/// `text` with the one line that is exactly `from` replaced by `to` (the header comments
/// mention `from` too; those lines stay).
fn replace_line(text: &str, from: &str, to: &str) -> String {
    assert_eq!(
        text.lines().filter(|l| l.trim() == from).count(),
        1,
        "`{from}` must be a line once"
    );
    text.lines()
        .map(|l| if l.trim() == from { to } else { l })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Hard case 1 from scale.scene: every length times pow(2, k) through the front end (the value
/// of `pow` and the f64 vector arithmetic in the checker must be exact, too): f32 images
/// bit-identical to k = 0 in every pixel. (numerics.rs does the same on a Rust-built scene.)
#[test]
fn scale_scene_is_bit_identical_under_powers_of_two() {
    let text = read("scenes/hard/scale.scene");
    let base_scene = compile("scale.scene", &text);
    let base = quick(&base_scene);
    let mut failures = Vec::new();
    for k in [-20, -12, -6, 6, 12, 20] {
        let scaled = replace_line(&text, "let s = 1;", &format!("let s = pow(2, {k});"));
        let scene = compile("scale.scene", &scaled);
        // The edit took effect, exactly.
        assert_eq!(scene.camera.eye, base_scene.camera.eye * 2f64.powi(k));
        assert_eq!(
            scene.spheres[0].radius,
            base_scene.spheres[0].radius * 2f64.powi(k)
        );
        let img = quick(&scene);
        let n = pixels_not_identical(&base, &img);
        if n != 0 {
            failures.push(format!("k = {k}: {n} pixels differ"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Hard case 2 from translate.scene: the scene moved by (d, d, d), d = 1e2 … 1e7: at most 0.1%
/// of pixels off by more than 1/255 from the untranslated image.
#[test]
fn translate_scene_far_from_the_origin() {
    let text = read("scenes/hard/translate.scene");
    let base_scene = compile("translate.scene", &text);
    let base = quick(&base_scene).to_rgb8();
    let pixels = base.len() / 3;
    let mut failures = Vec::new();
    for d in ["1e2", "1e3", "1e4", "1e5", "1e6", "1e7"] {
        let moved = replace_line(
            &text,
            "let t = (0, 0, 0);",
            &format!("let t = ({d}, {d}, {d});"),
        );
        let scene = compile("translate.scene", &moved);
        let shift: f64 = d.parse().unwrap();
        assert_eq!(scene.camera.eye, base_scene.camera.eye + shift);
        let img = quick(&scene);
        let off = pixels_off(&base, &img.to_rgb8());
        if off > allowed(pixels) {
            failures.push(format!("d = {d}: {off} of {pixels} pixels off"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// All permutations of `items`, in lexicographic order of indices.
fn permutations<T: Clone>(items: &[T]) -> Vec<Vec<T>> {
    if items.len() <= 1 {
        return vec![items.to_vec()];
    }
    let mut out = Vec::new();
    for i in 0..items.len() {
        let mut rest = items.to_vec();
        let first = rest.remove(i);
        for mut p in permutations(&rest) {
            p.insert(0, first.clone());
            out.push(p);
        }
    }
    out
}

/// Hard case 13 from bubble.scene: every order of its four sphere lines (an air bubble inside
/// glass, glass inside water) gives the identical f32 image. (render.rs checks one reversal of a
/// Rust-built scene, within 1/255.)
#[test]
fn bubble_scene_does_not_depend_on_object_order() {
    let text = read("scenes/hard/bubble.scene");
    let lines: Vec<&str> = text.lines().collect();
    let spheres: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].starts_with("sphere "))
        .collect();
    assert_eq!(spheres.len(), 4);
    let base = quick(&compile("bubble.scene", &text));
    let mut failures = Vec::new();
    for order in permutations(&spheres).into_iter().skip(1) {
        let mut permuted = lines.clone();
        for (&slot, &from) in spheres.iter().zip(&order) {
            permuted[slot] = lines[from];
        }
        let scene = compile("bubble.scene", &permuted.join("\n"));
        assert_eq!(scene.spheres.len(), 4);
        let img = quick(&scene);
        let n = pixels_not_identical(&base, &img);
        if n != 0 {
            failures.push(format!("order {order:?}: {n} pixels differ"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
