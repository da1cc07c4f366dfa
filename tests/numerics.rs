//! Numerical robustness (issue 4's "Robust geometry"): golden refraction vectors, scale and
//! translation invariance, self-intersection, NaN rays.

use glam::{DVec3, Vec3};
use rayq::render::optics::refract;
use rayq::render::prepared::{PreparedScene, Shadow};
use rayq::render::spawn::offset_ray_origin;
use rayq::render::sphere;
use rayq::render::{RenderOptions, render_image};
use rayq::scene::{Material, Sphere};

use crate::scenes::{add_material, empty, mixed};

/// The angle in degrees between `t` and `axis`.
fn angle(t: Vec3, axis: Vec3) -> f64 {
    f64::from(t.normalize().dot(axis.normalize()))
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// Snell: sin θt = η sin θi. Golden values from NUMERICS.md, independently:
/// asin(sin 45° / 1.5) = 28.1255057°, asin(1.5 sin 10°) = 15.0980866°, 1.5 sin 45° > 1 (TIR).
#[test]
fn refraction_golden_vectors() {
    let n = Vec3::Y;
    let incoming = |deg: f64| {
        let a = deg.to_radians();
        Vec3::new(a.sin() as f32, -(a.cos() as f32), 0.0)
    };
    for normal in [n, -n] {
        let t = refract(incoming(45.0), normal, 1.0 / 1.5).unwrap();
        assert!(
            (angle(t, -n) - 28.125_505_7).abs() < 1e-4,
            "{}",
            angle(t, -n)
        );
        let t = refract(incoming(10.0), normal, 1.5).unwrap();
        assert!(
            (angle(t, -n) - 15.098_086_6).abs() < 1e-4,
            "{}",
            angle(t, -n)
        );
        assert_eq!(refract(incoming(45.0), normal, 1.5), None);
        let t = refract(-Vec3::Y, normal, 1.0 / 1.5).unwrap();
        assert_eq!(t, -Vec3::Y);
        // Glass inside water: TIR only above asin(1.33/1.5) = 62.46°.
        assert!(refract(incoming(62.0), normal, 1.5 / 1.33).is_some());
        assert!(refract(incoming(63.0), normal, 1.5 / 1.33).is_none());
    }
}

/// Issue 4 hard case 1: scaling every length by 2^k gives a bit-identical image.
#[test]
fn scaling_by_powers_of_two_is_bit_identical() {
    let base = render_image(&mixed(64, 48, 1.0, DVec3::ZERO), &RenderOptions::default()).unwrap();
    for k in [-20, -12, -6, 6, 12, 20] {
        let s = 2f64.powi(k);
        let img = render_image(&mixed(64, 48, s, DVec3::ZERO), &RenderOptions::default()).unwrap();
        let differing = base
            .rgb
            .chunks(3)
            .zip(img.rgb.chunks(3))
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(differing, 0, "k = {k}");
    }
}

/// Issue 4 hard case 2: the scene moved far from the origin renders like the original (camera-
/// relative f32 data): at most 0.1% of pixels off by more than 1/255.
#[test]
fn translation_far_from_the_origin() {
    let base = render_image(&mixed(64, 48, 1.0, DVec3::ZERO), &RenderOptions::default()).unwrap();
    for shift in [1e2, 1e4, 1e5, 1e6, 1e7] {
        let moved = mixed(64, 48, 1.0, DVec3::new(shift, -0.5 * shift, 0.25 * shift));
        let img = render_image(&moved, &RenderOptions::default()).unwrap();
        let off = base
            .to_rgb8()
            .chunks(3)
            .zip(img.to_rgb8().chunks(3))
            .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.abs_diff(*y) > 1))
            .count();
        assert!(off * 1000 <= 64 * 48, "shift {shift}: {off} pixels off");
    }
}

/// Issue 4 hard case 6: spheres of radius 10^k, k in −4..7, hit from outside at many points;
/// rays spawned outward never re-hit the sphere, rays spawned inward exit at the analytic chord.
#[test]
fn spawned_rays_never_self_intersect() {
    for k in -4..=7 {
        let r = 10f64.powi(k);
        let center = Vec3::new(0.3, -0.2, 0.7) * r as f32 * 3.0;
        let c = center.as_dvec3();
        let r32 = r as f32;
        for i in 0..500 {
            // A direction on a golden-angle spiral, and an eye ray aimed at that point.
            let z = 1.0 - 2.0 * (f64::from(i) + 0.5) / 500.0;
            let phi = f64::from(i) * 2.399_963_229_728_653;
            let dir = DVec3::new(
                (1.0 - z * z).sqrt() * phi.cos(),
                (1.0 - z * z).sqrt() * phi.sin(),
                z,
            );
            let o = (c + dir * 4.0 * r).as_vec3();
            let d = (c + dir * 0.5 * r - o.as_dvec3()).normalize().as_vec3();
            let (o64, d64) = (o.as_dvec3(), d.as_dvec3());
            let Some(t) = sphere::nearest(o64, d64, c, r32.into(), f64::INFINITY) else {
                continue;
            };
            let sp = sphere::surface_point(o64, d64, t, c, r32.into());
            // Outward: reflect about the normal.
            let refl = d - 2.0 * d.dot(sp.n) * sp.n;
            let po = offset_ray_origin(sp.p, sp.error, sp.n, refl);
            assert_eq!(
                sphere::nearest(po.as_dvec3(), refl.as_dvec3(), c, r32.into(), f64::INFINITY),
                None,
                "k = {k}, i = {i}: outward ray re-hit"
            );
            // Inward along −n: the exit is the diameter, 2r.
            let pi = offset_ray_origin(sp.p, sp.error, sp.n, -sp.n);
            let exit = sphere::nearest(
                pi.as_dvec3(),
                (-sp.n).as_dvec3(),
                c,
                r32.into(),
                f64::INFINITY,
            )
            .expect("inward ray must exit");
            assert!(
                (exit / (2.0 * r) - 1.0).abs() < 1e-5,
                "k = {k}: chord {exit} vs {}",
                2.0 * r
            );
        }
    }
}

/// Issue 4 hard case 7: a shell of radius 1 + δ around a unit sphere; the ray spawned outward
/// from the inner sphere finds the outer shell at distance δ.
#[test]
fn thin_gap_is_found() {
    for delta in [1e-2, 1e-3, 1e-4, 1e-5] {
        let mut scene = empty(4, 4);
        let m = add_material(&mut scene, Material::default());
        for radius in [1.0, 1.0 + delta] {
            scene.spheres.push(Sphere {
                center: DVec3::ZERO,
                radius,
                material: m,
            });
        }
        let prepared = PreparedScene::new(&scene);
        // From the inner sphere's surface point facing the camera, outward along the normal.
        let p = (DVec3::new(0.0, 0.0, -1.0) - scene.camera.eye).as_vec3();
        let sp = sphere::surface_point(
            DVec3::ZERO,
            p.as_dvec3().normalize(),
            p.as_dvec3().length(),
            (-scene.camera.eye).as_vec3().as_dvec3(),
            1.0,
        );
        let o = offset_ray_origin(sp.p, sp.error, sp.n, sp.n);
        let hit = prepared.closest_hit(o, sp.n).expect("the shell");
        // The origin sits a few f32 ulps of |p| ≈ 9 (camera-relative) above the inner sphere,
        // so the shell is a little nearer than δ.
        let offset = f64::from((o - sp.p).length());
        assert!(offset < 1e-5, "offset {offset}");
        assert!(
            (hit.t + offset - delta).abs() < 1e-6,
            "δ = {delta}: t = {}",
            hit.t
        );
    }
}

/// Issue 4 hard case 9: NaN and infinite rays miss and never panic.
#[test]
fn nan_and_infinite_rays_miss() {
    let scene = mixed(8, 8, 1.0, DVec3::ZERO);
    let prepared = PreparedScene::new(&scene);
    let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
    for &b in &bad {
        for axis in 0..3 {
            let mut o = Vec3::new(0.0, 0.0, 0.0);
            o[axis] = b;
            let mut d = Vec3::Z;
            assert_eq!(prepared.closest_hit(o, d), None);
            d[axis] = b;
            assert_eq!(prepared.closest_hit(Vec3::ZERO, d), None);
            assert_eq!(
                prepared.transmittance(Vec3::ZERO, d, 1.0, 1.0),
                Shadow::Clear(1.0)
            );
        }
    }
    assert_eq!(prepared.closest_hit(Vec3::ZERO, Vec3::ZERO), None);
}
