//! Adaptive supersampling: refinement exactly where the threshold says, the same image for any
//! thread count, queue capacity and window of the frame, uniform rendering untouched.

use std::sync::atomic::AtomicBool;

use glam::DVec3;
use rayq::render::camera::PinholeCamera;
use rayq::render::{self, Film, Image, RayStats, Region, RenderOptions};
use rayq::scene::{Camera, Material, Scene, Sphere};

use crate::scenes::{add_material, empty, model1, model2};

fn rendered(scene: &Scene, options: &RenderOptions) -> (Image, RayStats) {
    let film = Film::try_for_scene(scene).unwrap();
    let stats = render::render(scene, options, &film, &AtomicBool::new(false), &|_| {}).unwrap();
    (film.to_image(), stats)
}

fn with(scene: &Scene, samples: u32, adaptive: f64) -> Scene {
    let mut s = scene.clone();
    s.settings.samples = samples;
    s.settings.adaptive = adaptive;
    s
}

fn bits(image: &Image) -> Vec<u32> {
    image.rgb.iter().map(|v| v.to_bits()).collect()
}

fn clamp01(v: f32) -> f32 {
    if v > 0.0 { v.min(1.0) } else { 0.0 }
}

/// The documented rule for the first refinement, computed here from a 1-sample render (whose
/// pixels are exactly the centres): a pixel is refined when a neighbour's centre differs from
/// its own by more than `t` in some channel, clamped to [0, 1].
fn refined_by_centres(centres: &Image, t: f32) -> Vec<bool> {
    let (w, h) = (centres.width as i64, centres.height as i64);
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let c = centres.pixel(x as u32, y as u32);
            let mut differs = false;
            for (dx, dy) in (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (dx, dy))) {
                let (nx, ny) = (x + dx, y + dy);
                if (dx, dy) == (0, 0) || nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let n = centres.pixel(nx as u32, ny as u32);
                differs |= (0..3).any(|k| (clamp01(c[k]) - clamp01(n[k])).abs() > t);
            }
            out.push(differs);
        }
    }
    out
}

/// With at most 4 samples there is one refinement: every pixel of the adaptive render is,
/// bit for bit, either the uniform 4-sample pixel (refined) or the 1-sample pixel (not), and it
/// is refined exactly where the centres say. Model1 and model2 carry lighting, shadows,
/// reflection and refraction into the decision.
#[test]
fn refined_pixels_are_the_uniform_ones_and_only_where_the_centres_differ() {
    let options = RenderOptions::default();
    for scene in [model1(96, 54), model2(96, 54)] {
        let (one, _) = rendered(&with(&scene, 1, 0.0), &options);
        let (four, _) = rendered(&with(&scene, 4, 0.0), &options);
        for t in [0.02f32, 0.1, 0.3] {
            let (adaptive, stats) = rendered(&with(&scene, 4, f64::from(t)), &options);
            let want = refined_by_centres(&one, t);
            let refined = want.iter().filter(|&&r| r).count() as u64;
            assert!(
                refined > 0 && refined < want.len() as u64,
                "t {t}: {refined}"
            );
            for (i, &r) in want.iter().enumerate() {
                let pick = if r { &four } else { &one };
                for k in 3 * i..3 * i + 3 {
                    assert_eq!(
                        adaptive.rgb[k].to_bits(),
                        pick.rgb[k].to_bits(),
                        "t {t}, pixel {i}, refined {r}"
                    );
                }
            }
            assert_eq!(stats.refined, refined);
            assert_eq!(stats.samples, want.len() as u64 + 3 * refined);
            assert_eq!((stats.pixels, stats.max_samples), (96 * 54, 4));
        }
    }
}

/// A flat red sphere on black, lighting off: every sample is exactly the sphere's colour or
/// the background, decided here by intersecting the camera's sample rays with the sphere in
/// f64. The expected sample count of each pixel follows the documented ladder 1 → 16 → 64:
/// 16 where a neighbour's centre differs, 64 where those 16 samples disagree too.
#[test]
fn deeper_refinement_follows_the_pixels_own_samples() {
    let (w, h) = (40u32, 30u32);
    let mut scene = empty(w, h);
    scene.settings.lighting = false;
    scene.settings.max_depth = 0;
    scene.settings.samples = 64;
    scene.settings.adaptive = 0.1;
    scene.camera = Camera {
        eye: DVec3::new(0.0, 0.0, -6.0),
        look_at: DVec3::ZERO,
        up: DVec3::Y,
        fov: 40.0,
    };
    let red = add_material(
        &mut scene,
        Material {
            diffuse: DVec3::new(0.75, 0.0, 0.0),
            ..Material::default()
        },
    );
    scene.spheres.push(Sphere {
        center: DVec3::new(0.3, -0.2, 0.0),
        radius: 1.3,
        material: red,
    });
    let camera = PinholeCamera::new(&scene.camera, w, h);
    let sphere = scene.spheres[0].clone();
    let hits = |x: u32, y: u32, s: u32| {
        // |o + t·d − c|² = r² has a real root ahead of the eye (d is unit).
        let d = camera.direction(x, y, s);
        let oc = scene.camera.eye - sphere.center;
        let b = oc.dot(d);
        b * b - (oc.length_squared() - sphere.radius * sphere.radius) > 0.0 && b < 0.0
    };
    let mut counts = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let centre = hits(x, y, 0);
            let mut neighbour_differs = false;
            for (dx, dy) in (-1i64..=1).flat_map(|dy| (-1i64..=1).map(move |dx| (dx, dy))) {
                let (nx, ny) = (i64::from(x) + dx, i64::from(y) + dy);
                if (0..i64::from(w)).contains(&nx) && (0..i64::from(h)).contains(&ny) {
                    neighbour_differs |= hits(nx as u32, ny as u32, 0) != centre;
                }
            }
            let count = if !neighbour_differs {
                1
            } else if (0..16).all(|s| hits(x, y, s) == centre) {
                16
            } else {
                64
            };
            counts.push(count);
        }
    }
    let (image, stats) = rendered(&scene, &RenderOptions::default());
    for y in 0..h {
        for x in 0..w {
            let n = counts[(y * w + x) as usize];
            let k = (0..n).filter(|&s| hits(x, y, s)).count() as f32;
            let want = 0.75 * k / n as f32;
            let got = image.pixel(x, y);
            assert!(
                (got[0] - want).abs() < 1e-6 && got[1] == 0.0,
                "({x}, {y}): {n} samples, {k} on the sphere: want {want}, got {got:?}"
            );
        }
    }
    let most = counts.iter().filter(|&&n| n == 64).count();
    assert!(most > 20, "the silhouette has pixels of 64 samples: {most}");
    assert!(counts.contains(&16), "and pixels where 16 agree");
    assert_eq!(
        stats.samples,
        counts.iter().map(|&n| u64::from(n)).sum::<u64>()
    );
    assert_eq!(
        stats.refined,
        counts.iter().filter(|&&n| n > 1).count() as u64
    );
    assert_eq!(stats.max_samples, 64);
}

#[test]
fn the_image_is_the_same_for_any_thread_count_and_queue_capacity() {
    let scene = with(&model2(120, 80), 16, 0.05);
    let (base, stats) = rendered(&scene, &RenderOptions::default());
    assert!(stats.refined > 0 && stats.max_samples == 16);
    for (threads, queue_capacity) in [(1, 4096), (3, 4096), (2, 1), (2, 7), (8, 100)] {
        let options = RenderOptions {
            threads: Some(threads),
            queue_capacity,
            ..RenderOptions::default()
        };
        let (image, s) = rendered(&scene, &options);
        assert!(
            bits(&image) == bits(&base),
            "{threads} threads, capacity {queue_capacity}"
        );
        assert_eq!(
            (s.samples, s.refined, s.eye),
            (stats.samples, stats.refined, stats.eye)
        );
    }
}

/// Windows cut anywhere, off the tile grid and through refined edges, render exactly the
/// frame's pixels there: a decision at a window's edge reads the neighbour beyond it.
#[test]
fn any_window_renders_the_frames_pixels() {
    let scene = with(&model1(100, 70), 16, 0.05);
    let (frame, _) = rendered(&scene, &RenderOptions::default());
    let prepared = render::prepare(&scene).unwrap();
    for (x0, y0, x1, y1) in [
        (0, 0, 37, 70),
        (37, 0, 100, 33),
        (37, 33, 100, 70),
        (50, 20, 51, 21),
    ] {
        let window = Region { x0, y0, x1, y1 };
        let film = Film::try_for_window(window, 16).unwrap();
        render::render_prepared(
            &prepared,
            &RenderOptions::default(),
            &film,
            &AtomicBool::new(false),
            &|_| {},
        )
        .unwrap();
        let part = film.to_image();
        for y in y0..y1 {
            for x in x0..x1 {
                let (a, b) = (part.pixel(x - x0, y - y0), frame.pixel(x, y));
                assert!(
                    a.map(f32::to_bits) == b.map(f32::to_bits),
                    "({x}, {y}) in {window:?}"
                );
            }
        }
    }
}

/// Off (0, the default) is uniform sampling; a threshold no difference can exceed keeps every
/// pixel at its centre: the 1-sample image, bit for bit.
#[test]
fn off_is_uniform_and_threshold_one_is_the_centres() {
    let scene = model2(64, 48);
    let options = RenderOptions::default();
    let (uniform, u) = rendered(&with(&scene, 4, 0.0), &options);
    assert_eq!((u.samples, u.refined, u.max_samples), (4 * 64 * 48, 0, 4));
    let mut explicit = scene.clone();
    explicit.settings.samples = 4;
    assert_eq!(explicit.settings.adaptive, 0.0);
    assert!(bits(&rendered(&explicit, &options).0) == bits(&uniform));
    let (one, _) = rendered(&with(&scene, 1, 0.0), &options);
    let (centres, s) = rendered(&with(&scene, 16, 1.0), &options);
    assert!(bits(&centres) == bits(&one));
    assert_eq!((s.samples, s.refined), (64 * 48, 0));
    // Only the film's pixels count as samples; the ring's centres are eye rays all the same.
    assert!(s.eye > s.samples);
}
