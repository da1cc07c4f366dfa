//! The queue renderer: closed-form pixels, agreement with the f64 reference, the render API's
//! cancelling, progress and errors, and images free of NaN.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use glam::DVec3;
use rayq::render::{self, Film, Image, RenderError, RenderOptions, reference};
use rayq::scene::{Camera, Light, LightKind, Material, Plane, Scene, Sphere};

use crate::scenes::{add_material, empty, model1, model2, point_light, psnr};

pub(crate) fn render_with(scene: &Scene, options: &RenderOptions) -> Image {
    render::render_image(scene, options).expect("render")
}

pub(crate) fn quick(scene: &Scene) -> Image {
    render_with(scene, &RenderOptions::default())
}

pub(crate) fn as_f64(image: &Image) -> Vec<f64> {
    image.rgb.iter().map(|&v| f64::from(v)).collect()
}

pub(crate) fn reference_f64(scene: &Scene) -> Vec<f64> {
    reference::render(scene)
        .rgb
        .iter()
        .flat_map(|p| p.to_array())
        .collect()
}

pub(crate) fn assert_close(got: [f32; 3], want: [f64; 3], tol: f64, what: &str) {
    for c in 0..3 {
        assert!(
            (f64::from(got[c]) - want[c]).abs() <= tol,
            "{what}: channel {c}: got {:?}, want {want:?}",
            got
        );
    }
}

/// One sphere, one point light, the centre pixel by hand.
///
/// Unit sphere at the origin, eye (0, 0, −5): the centre ray hits p = (0, 0, −1) with N = V =
/// (0, 0, −1). Light at (4, 0, −4): L = (4, 0, −3)/5, N·L = 0.6, d = 5, att = 1/(1 + 0.01·25) =
/// 0.8. H = normalize(L + V) = (0.8, 0, −1.6)/√3.2, N·H = 1.6/√3.2 = 2/√5, (N·H)² = 0.8.
/// colour = emission + ambient_g·ambient_m + att·ambient_l·ambient_m
///        + att·(N·L·diffuse_l·diffuse_m + (N·H)²·specular_l·specular_m)
/// R: 0.01 + 0.1·0.2 + 0.8·0.1·0.2 + 0.8·(0.6·0.5 + 0.8·0.25) = 0.446
/// G: 0    + 0.02    + 0.016       + 0.8·(0.6·0.6 + 0.2)      = 0.484
/// B: 0    + 0.02    + 0.016       + 0.8·(0.6·0.7 + 0.2)      = 0.532
fn one_sphere_scene() -> Scene {
    let mut scene = empty(3, 3);
    scene.settings.ambient = DVec3::splat(0.1);
    scene.camera = Camera {
        eye: DVec3::new(0.0, 0.0, -5.0),
        look_at: DVec3::ZERO,
        up: DVec3::Y,
        fov: 30.0,
    };
    let m = add_material(
        &mut scene,
        Material {
            ambient: DVec3::splat(0.2),
            diffuse: DVec3::new(0.5, 0.6, 0.7),
            specular: DVec3::splat(0.25),
            emission: DVec3::new(0.01, 0.0, 0.0),
            shininess: 2.0,
            ..Material::default()
        },
    );
    scene.spheres.push(Sphere {
        center: DVec3::ZERO,
        radius: 1.0,
        material: m,
    });
    scene.lights.push(Light {
        kind: LightKind::Point {
            position: DVec3::new(4.0, 0.0, -4.0),
            attenuation: DVec3::new(1.0, 0.0, 0.01),
        },
        ambient: DVec3::splat(0.1),
        diffuse: DVec3::ONE,
        specular: DVec3::ONE,
    });
    scene
}

#[test]
fn one_sphere_centre_pixel_by_hand() {
    let scene = one_sphere_scene();
    let want = [0.446, 0.484, 0.532];
    assert_close(quick(&scene).pixel(1, 1), want, 2e-6, "queue");
    let r = reference::render(&scene).pixel(1, 1);
    for c in 0..3 {
        assert!((r[c] - want[c]).abs() < 1e-12, "reference {r:?}");
    }
}

/// A floor lit from straight above through a transparency-0.5 sphere: exactly half the
/// unshadowed diffuse term (0.8 · N·L = 0.8).
#[test]
fn partial_shadow_is_exactly_half() {
    let mut scene = empty(3, 3);
    scene.camera = Camera {
        eye: DVec3::new(0.0, 3.0, -3.0),
        look_at: DVec3::ZERO,
        up: DVec3::Y,
        fov: 20.0,
    };
    let floor = add_material(
        &mut scene,
        Material {
            ambient: DVec3::ZERO,
            diffuse: DVec3::splat(0.8),
            ..Material::default()
        },
    );
    scene.planes.push(Plane {
        normal: DVec3::Y,
        offset: 0.0,
        material: floor,
    });
    scene
        .lights
        .push(point_light(DVec3::new(0.0, 10.0, 0.0), DVec3::ONE));
    let lit = quick(&scene).pixel(1, 1);
    assert_close(lit, [0.8; 3], 1e-6, "unshadowed");
    let glass = add_material(
        &mut scene,
        Material {
            transparency: 0.5,
            ..Material::default()
        },
    );
    scene.spheres.push(Sphere {
        center: DVec3::new(0.0, 5.0, 0.0),
        radius: 1.0,
        material: glass,
    });
    let half = quick(&scene).pixel(1, 1);
    assert_eq!(half, lit.map(|v| v * 0.5));
    assert!(
        (reference::render(&scene).pixel(1, 1) - DVec3::splat(0.4))
            .abs()
            .max_element()
            < 1e-12
    );
}

/// A black mirror sphere (no ambient, no lights) shows `reflectivity × background`; a miss shows
/// the background.
#[test]
fn mirror_shows_the_background() {
    let mut scene = empty(5, 5);
    scene.settings.background = DVec3::new(0.2, 0.4, 0.6);
    let m = add_material(
        &mut scene,
        Material {
            ambient: DVec3::ZERO,
            reflectivity: 0.5,
            ..Material::default()
        },
    );
    scene.spheres.push(Sphere {
        center: DVec3::ZERO,
        radius: 2.0,
        material: m,
    });
    scene.camera.fov = 30.0;
    let img = quick(&scene);
    assert_close(img.pixel(2, 2), [0.1, 0.2, 0.3], 1e-6, "mirror");
    assert_close(img.pixel(0, 0), [0.2, 0.4, 0.6], 1e-6, "miss");
}

/// The eye inside a glass half-space (ior 1.5) looks up at its surface at a known angle: below
/// the critical angle asin(1/1.5) = 41.81° the ray leaves to the blue background; above it,
/// total internal reflection sends it down to a red emissive floor.
#[test]
fn total_internal_reflection_at_a_known_angle() {
    let scene_at = |degrees: f64| {
        let mut scene = empty(1, 1);
        scene.settings.background = DVec3::new(0.0, 0.0, 1.0);
        let glass = add_material(&mut scene, crate::scenes::clear_glass());
        let red = add_material(
            &mut scene,
            Material {
                ambient: DVec3::ZERO,
                diffuse: DVec3::ZERO,
                emission: DVec3::new(1.0, 0.0, 0.0),
                ..Material::default()
            },
        );
        scene.planes.push(Plane {
            normal: DVec3::Y,
            offset: 0.0,
            material: glass,
        });
        scene.planes.push(Plane {
            normal: DVec3::Y,
            offset: -10.0,
            material: red,
        });
        let eye = DVec3::new(0.0, -1.0, 0.0);
        let a = degrees.to_radians();
        scene.camera = Camera {
            eye,
            look_at: eye + DVec3::new(a.sin(), a.cos(), 0.0),
            up: DVec3::Z,
            fov: 10.0,
        };
        scene
    };
    for (deg, want) in [
        (30.0, [0.0, 0.0, 1.0]),
        (41.5, [0.0, 0.0, 1.0]),
        (42.2, [1.0, 0.0, 0.0]),
        (60.0, [1.0, 0.0, 0.0]),
    ] {
        let scene = scene_at(deg);
        assert_close(
            quick(&scene).pixel(0, 0),
            want,
            1e-6,
            &format!("queue at {deg}°"),
        );
        let r = reference::render(&scene).pixel(0, 0).to_array();
        assert_eq!(r, want, "reference at {deg}°");
    }
}

/// PSNR ≥ 50 dB against the reference, and at most 0.1% of pixels off by more than 1/255.
fn assert_matches_reference(scene: &rayq::scene::Scene) {
    let (fast, oracle) = (as_f64(&quick(scene)), reference_f64(scene));
    let p = psnr(&fast, &oracle);
    assert!(p >= 50.0, "PSNR {p} dB");
    let off = fast
        .chunks(3)
        .zip(oracle.chunks(3))
        .filter(|(a, b)| {
            a.iter()
                .zip(b.iter())
                .any(|(x, y)| (x - y).abs() > 1.0 / 255.0)
        })
        .count();
    let pixels = (scene.settings.width * scene.settings.height) as usize;
    assert!(off * 1000 <= pixels, "{off} pixels off by more than 1/255");
}

#[test]
fn model1_matches_the_reference() {
    assert_matches_reference(&model1(160, 120));
}

#[test]
fn model2_matches_the_reference() {
    assert_matches_reference(&model2(160, 120));
}

#[test]
fn supersampled_model2_matches_the_reference() {
    let mut scene = model2(80, 60);
    scene.settings.samples = 4;
    let p = psnr(&as_f64(&quick(&scene)), &reference_f64(&scene));
    assert!(p >= 50.0, "PSNR {p} dB");
}

#[test]
fn cancel_returns_promptly() {
    let scene = model1(640, 480);
    let film = Film::for_scene(&scene);
    let cancel = AtomicBool::new(true);
    let r = render::render(&scene, &RenderOptions::default(), &film, &cancel, &|_| {});
    assert_eq!(r, Err(RenderError::Cancelled));

    // Cancelled from the first progress report: most of the image is never rendered.
    let cancel = AtomicBool::new(false);
    let last_pixels = AtomicU64::new(0);
    let options = RenderOptions {
        progress_every: 1000,
        ..RenderOptions::default()
    };
    let r = render::render(&scene, &options, &film, &cancel, &|p| {
        last_pixels.store(p.pixels_done, Ordering::Relaxed);
        assert!(p.pixels_done <= p.pixels_total);
        cancel.store(true, Ordering::Relaxed);
    });
    assert_eq!(r, Err(RenderError::Cancelled));
    assert!(last_pixels.load(Ordering::Relaxed) < 640 * 480 / 2);
}

#[test]
fn progress_reports_and_stats_add_up() {
    let scene = model2(160, 120);
    let film = Film::for_scene(&scene);
    let reports = AtomicU64::new(0);
    let last = std::sync::Mutex::new(None);
    let options = RenderOptions {
        progress_every: 5000,
        ..RenderOptions::default()
    };
    let stats = render::render(&scene, &options, &film, &AtomicBool::new(false), &|p| {
        reports.fetch_add(1, Ordering::Relaxed);
        *last.lock().unwrap() = Some(*p);
    })
    .unwrap();
    assert!(reports.load(Ordering::Relaxed) > 5);
    let last = last.lock().unwrap().unwrap();
    assert_eq!(last.pixels_done, 160 * 120);
    assert_eq!(
        last.rays_done,
        stats.eye + stats.reflection + stats.refraction + stats.light
    );
    assert_eq!(stats.eye, 160 * 120);
    assert!(stats.refraction > 0 && stats.reflection > 0 && stats.blocked > 0);
    assert_eq!(stats.total(), last.rays_done);
    assert!(film.to_image() == quick(&scene));
}

#[test]
fn film_mismatch_is_an_error() {
    let scene = model1(16, 12);
    // Wider than the frame; the scene's sample count is 1.
    for film in [Film::new(32, 8, 1), Film::new(16, 12, 2)] {
        let r = render::render(
            &scene,
            &RenderOptions::default(),
            &film,
            &AtomicBool::new(false),
            &|_| {},
        );
        assert_eq!(r, Err(RenderError::FilmMismatch));
    }
}

#[test]
fn nan_camera_renders_background_without_panic() {
    let mut scene = model2(16, 12);
    scene.camera.eye = DVec3::new(f64::NAN, 0.0, 0.0);
    let img = quick(&scene);
    let bg = scene.settings.background.as_vec3().to_array();
    for y in 0..12 {
        for x in 0..16 {
            assert_eq!(img.pixel(x, y), bg);
        }
    }
    scene.camera.eye = DVec3::new(f64::INFINITY, 0.0, 0.0);
    assert!(quick(&scene).rgb.iter().all(|v| v.is_finite()));
}

#[test]
fn no_nan_or_infinite_pixels() {
    for scene in [model1(80, 60), model2(80, 60)] {
        let img = quick(&scene);
        assert!(img.rgb.iter().all(|v| v.is_finite() && *v >= 0.0));
    }
}

#[test]
fn out_of_range_material_uses_the_default() {
    let mut scene = one_sphere_scene();
    scene.spheres[0].material = 99;
    let img = quick(&scene);
    let r = reference::render(&scene);
    let p = psnr(
        &as_f64(&img),
        &r.rgb.iter().flat_map(|p| p.to_array()).collect::<Vec<_>>(),
    );
    assert!(p > 60.0);
}

/// Nested media against the reference: the eye inside a big glass sphere, looking at water
/// holding glass holding an air bubble, over a transparent (water) floor half-space.
#[test]
fn nested_media_match_the_reference() {
    let mut scene = model2(160, 120);
    scene.spheres.clear();
    let dielectric = |scene: &mut Scene, ior: f64| {
        add_material(
            scene,
            Material {
                ambient: DVec3::ZERO,
                diffuse: DVec3::splat(0.05),
                specular: DVec3::splat(0.5),
                shininess: 50.0,
                reflectivity: 0.1,
                transparency: 0.85,
                ior,
                ..Material::default()
            },
        )
    };
    let glass = dielectric(&mut scene, 1.5);
    let water = dielectric(&mut scene, 1.33);
    let air = dielectric(&mut scene, 1.0);
    let red = add_material(
        &mut scene,
        Material {
            diffuse: DVec3::new(0.8, 0.1, 0.1),
            ..Material::default()
        },
    );
    for (center, radius, m) in [
        (DVec3::new(0.0, 2.0, -8.0), 3.0, glass),
        (DVec3::new(0.0, 1.2, 0.0), 1.2, water),
        (DVec3::new(0.1, 1.2, 0.0), 0.8, glass),
        (DVec3::new(0.2, 1.3, 0.0), 0.3, air),
        (DVec3::new(1.8, 0.8, 2.0), 0.8, red),
    ] {
        scene.spheres.push(Sphere {
            center,
            radius,
            material: m,
        });
    }
    scene.settings.max_depth = 8;
    let p = psnr(&as_f64(&quick(&scene)), &reference_f64(&scene));
    assert!(p >= 50.0, "PSNR {p} dB");
    // The order of the objects does not matter.
    let mut permuted = scene.clone();
    permuted.spheres.reverse();
    let (a, b) = (quick(&scene).to_rgb8(), quick(&permuted).to_rgb8());
    let off = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.abs_diff(**y) > 1)
        .count();
    assert!(
        off * 1000 <= a.len(),
        "{off} channels differ after permuting"
    );
}

/// A user epsilon replaces the automatic offset: small ones agree with the reference, a huge
/// one visibly moves secondary rays.
#[test]
fn fixed_epsilon_overrides_auto() {
    let mut scene = model1(160, 120);
    scene.settings.epsilon = rayq::scene::Epsilon::Fixed(1e-4);
    let p = psnr(&as_f64(&quick(&scene)), &reference_f64(&scene));
    assert!(p >= 45.0, "PSNR {p} dB");
    let auto = quick(&model1(160, 120));
    scene.settings.epsilon = rayq::scene::Epsilon::Fixed(0.5);
    let p = psnr(&as_f64(&quick(&scene)), &as_f64(&auto));
    assert!(p < 40.0, "a 0.5 offset changed little: {p} dB");
}

/// Two thousand spheres, some glass, some mirrors, overlapping and nested by chance: the BVH
/// path agrees with the reference's brute force.
///
/// Depth 2: between small convex mirrors each bounce magnifies a position error by about
/// 2·distance/radius (≈ 20 here), so f32 and f64 paths legitimately part after a few bounces
/// without any wrong hit.
#[test]
fn many_spheres_match_the_reference() {
    let mut scene = sphere_field(96, 72);
    scene.settings.max_depth = 2;
    let (fast, oracle) = (as_f64(&quick(&scene)), reference_f64(&scene));
    let p = psnr(&fast, &oracle);
    assert!(p >= 50.0, "PSNR {p} dB");
}

/// model1's camera, lights and floor over two thousand small spheres, one in seven glass.
pub(crate) fn sphere_field(width: u32, height: u32) -> Scene {
    let mut scene = model1(width, height);
    scene.spheres.clear();
    let glass = add_material(
        &mut scene,
        Material {
            diffuse: DVec3::splat(0.05),
            reflectivity: 0.1,
            transparency: 0.8,
            ior: 1.4,
            ..Material::default()
        },
    );
    let first_colour = 1;
    for i in 0..2000u32 {
        // A deterministic scatter (Weyl sequence) over a 12 × 12 patch of floor, radii 0.05–0.3.
        let u = (f64::from(i) * 0.754_877_666).fract();
        let v = (f64::from(i) * 0.569_840_291).fract();
        let w = (f64::from(i) * 0.362_437_8).fract();
        let material = if i % 7 == 0 {
            glass
        } else {
            first_colour + i % 10
        };
        scene.spheres.push(Sphere {
            center: DVec3::new(12.0 * u - 6.0, 0.3 + 3.0 * w, 12.0 * v - 4.0),
            radius: 0.05 + 0.25 * w,
            material,
        });
    }
    scene
}

/// A glass that both reflects and refracts, between two mirrors, at depth 64 with no cutoff:
/// without a budget its ray tree would double at every bounce.
const EXPLODING: &str = "\
render { width: 12, height: 9, max_depth: 64, cutoff: 0 }
camera { eye: (0, 0, -3), look_at: (0, 0, 0) }
light point { position: (0, 2, -2) }
material mirror { reflectivity: 1 }
material g { reflectivity: 0.5, transparency: 0.5, ior: 1.5 }
plane { normal: (0, 0, 1), offset: -3.5, material: mirror }
plane { normal: (0, 0, -1), offset: -3.5, material: mirror }
sphere { center: (0, 0, 0), radius: 1, material: g }
";

#[test]
fn every_sample_stays_within_its_ray_budget() {
    let (_, compiled) = rayq::compile_str("explode.scene", EXPLODING);
    let scene = compiled.scene.expect("valid");
    let film = Film::for_scene(&scene);
    let stats = render::render(
        &scene,
        &RenderOptions::default(),
        &film,
        &AtomicBool::new(false),
        &|_| {},
    )
    .unwrap();
    let samples = 12 * 9;
    let object_rays = stats.eye + stats.reflection + stats.refraction;
    assert!(stats.over_budget > 0, "{stats:?}");
    assert!(object_rays <= samples * u64::from(rayq::limits::RAYS_PER_SAMPLE));
    // The budget is split by the ray tree alone: the same image for any threads and queue.
    let default = quick(&scene);
    for (threads, capacity) in [(1, 1), (2, 3), (8, 64)] {
        let options = RenderOptions {
            threads: Some(threads),
            queue_capacity: capacity,
            ..RenderOptions::default()
        };
        assert!(
            render_with(&scene, &options) == default,
            "{threads} {capacity}"
        );
    }
    // And the reference spends the same budget the same way.
    assert_matches_reference(&scene);
}
