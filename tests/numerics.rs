//! Numerical robustness: golden refraction vectors, scale and translation invariance,
//! self-intersection, NaN rays.

use glam::{DVec3, Vec3};
use rayq::render::optics::refract;
use rayq::render::prepared::PreparedScene;
use rayq::render::queries::Shadow;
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

/// Snell: sin θt = η sin θi. Golden values, computed independently:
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

/// Scaling every length by 2^k gives a bit-identical image.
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

/// The scene moved far from the origin renders like the original (camera-relative f32 data):
/// at most 0.1% of pixels off by more than 1/255.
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

/// Spheres of radius 10^k, k in −4..7, hit from outside at many points; rays spawned outward
/// never re-hit the sphere, rays spawned inward exit at the analytic chord.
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

/// A shell of radius 1 + δ around a unit sphere; the ray spawned outward from the inner sphere
/// finds the outer shell at distance δ.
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

/// NaN and infinite rays miss and never panic.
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

/// Pixels (as 8-bit) where two images differ by more than 1/255.
fn pixels_off(a: &rayq::render::Image, b: &[f64]) -> usize {
    a.rgb
        .chunks(3)
        .zip(b.chunks(3))
        .filter(|(x, y)| {
            x.iter()
                .zip(y.iter())
                .any(|(p, q)| (f64::from(*p) - q).abs() > 1.0 / 255.0)
        })
        .count()
}

fn reference_rgb(scene: &rayq::scene::Scene) -> Vec<f64> {
    rayq::render::reference::render(scene)
        .rgb
        .iter()
        .flat_map(|p| p.to_array())
        .collect()
}

/// The eye 1 unit above a sphere of radius 1e6 used as ground. Hit points lie within a few f32
/// ulps of the surface, and the image agrees with the f64 reference.
#[test]
fn eye_near_a_huge_sphere() {
    let mut scene = empty(64, 48);
    let ground = add_material(&mut scene, Material::default());
    scene.spheres.push(Sphere {
        center: DVec3::new(0.0, -1e6, 0.0),
        radius: 1e6,
        material: ground,
    });
    scene.camera.eye = DVec3::new(0.0, 1.0, 0.0);
    scene.camera.look_at = DVec3::new(0.0, 0.0, 10.0);
    scene.lights.push(crate::scenes::point_light(
        DVec3::new(3.0, 5.0, 4.0),
        DVec3::ONE,
    ));
    let prepared = PreparedScene::new(&scene);
    let c = prepared.spheres.center(0);
    for y in 24..48 {
        for x in (0..64).step_by(7) {
            let d = prepared.camera.direction(x, y, 0).as_vec3();
            let hit = prepared.closest_hit(Vec3::ZERO, d).expect("the ground");
            let sp = prepared.surface_point(Vec3::ZERO, d, hit);
            let p = sp.p.as_dvec3();
            let off = ((p - c).length() - 1e6).abs();
            let ulp = f64::from(sp.p.abs().max_element()) * f64::from(f32::EPSILON);
            assert!(
                off <= 4.0 * ulp,
                "({x}, {y}): {off} from the surface, ulp {ulp}"
            );
        }
    }
    let img = render_image(&scene, &RenderOptions::default()).unwrap();
    assert_eq!(pixels_off(&img, &reference_rgb(&scene)), 0);
}

/// The eye inside huge spheres used as walls (smallpt's room, radius 1e5): mirror bounces
/// between the walls never re-hit their own wall.
#[test]
fn eye_inside_huge_wall_spheres() {
    let mut scene = empty(64, 48);
    let wall = add_material(
        &mut scene,
        Material {
            diffuse: DVec3::new(0.6, 0.5, 0.4),
            reflectivity: 0.5,
            ..Material::default()
        },
    );
    let r = 1e5;
    for (axis, side) in [
        (0, 1.0),
        (0, -1.0),
        (1, 1.0),
        (1, -1.0),
        (2, 1.0),
        (2, -1.0),
    ] {
        let mut center = DVec3::ZERO;
        center[axis] = side * (r + 50.0);
        scene.spheres.push(Sphere {
            center,
            radius: r,
            material: wall,
        });
    }
    scene.camera.eye = DVec3::new(10.0, 5.0, -30.0);
    scene.camera.look_at = DVec3::new(0.0, 0.0, 50.0);
    scene.lights.push(crate::scenes::point_light(
        DVec3::new(0.0, 40.0, 0.0),
        DVec3::ONE,
    ));
    let img = render_image(&scene, &RenderOptions::default()).unwrap();
    assert!(pixels_off(&img, &reference_rgb(&scene)) * 1000 <= 64 * 48);
}

/// Surface points whose light is barely above the horizon (0 < N·L < 0.02) are never shadowed
/// by their own sphere.
#[test]
fn shadow_terminator_is_not_falsely_shadowed() {
    let mut scene = empty(8, 8);
    let m = add_material(&mut scene, Material::default());
    scene.spheres.push(Sphere {
        center: DVec3::new(0.3, 0.1, 5.0),
        radius: 1.7,
        material: m,
    });
    let prepared = PreparedScene::new(&scene);
    let c = prepared.spheres.center(0);
    let r = f64::from(prepared.spheres.radius(0));
    let light = (c + DVec3::new(0.0, 1e4, 0.0)).as_vec3();
    let mut tested = 0;
    for i in 0..4000 {
        // Points on the sphere just on the lit side of the terminator (y slightly above c.y).
        let phi = f64::from(i) * 0.0157;
        let elev = 2e-4 + 0.019 * f64::from(i % 100) / 100.0;
        let n = DVec3::new(
            phi.cos() * (1.0 - elev * elev).sqrt(),
            elev,
            phi.sin() * (1.0 - elev * elev).sqrt(),
        );
        // Hit the sphere along −n from outside, as a renderer would.
        let o = (c + n * 3.0 * r).as_vec3();
        let d = (-n).as_vec3();
        let Some(t) = sphere::nearest(o.as_dvec3(), d.as_dvec3(), c, r, f64::INFINITY) else {
            continue;
        };
        let sp = sphere::surface_point(o.as_dvec3(), d.as_dvec3(), t, c, r);
        let to = light - sp.p;
        let l = to.normalize();
        let nl = sp.n.dot(l);
        if !(nl > 0.0 && nl < 0.02) {
            continue;
        }
        tested += 1;
        let origin = offset_ray_origin(sp.p, sp.error, sp.n, sp.n);
        assert_eq!(
            prepared.transmittance(origin, l, to.length() * 0.99, 1.0),
            Shadow::Clear(1.0),
            "N·L = {nl}"
        );
    }
    assert!(tested > 3000, "{tested}");
}

/// The eye at the centre of a clear glass sphere sees the scene undeviated (every eye ray meets
/// the sphere at normal incidence).
#[test]
fn eye_at_the_centre_of_a_glass_sphere() {
    let outside = crate::scenes::model1(64, 48);
    let mut inside = outside.clone();
    let glass = add_material(&mut inside, crate::scenes::clear_glass());
    inside.spheres.push(Sphere {
        center: inside.camera.eye,
        radius: 0.5,
        material: glass,
    });
    // The refraction step costs one bounce.
    inside.settings.max_depth += 1;
    let a = render_image(&outside, &RenderOptions::default()).unwrap();
    let b = render_image(&inside, &RenderOptions::default()).unwrap();
    let b64: Vec<f64> = b.rgb.iter().map(|&v| f64::from(v)).collect();
    assert!(pixels_off(&a, &b64) * 1000 <= 64 * 48);
    assert_eq!(pixels_off(&b, &reference_rgb(&inside)), 0);
}

/// Shininess 1e4 and 0, a light exactly on a surface, a sphere touching the plane: finite
/// pixels that agree with the reference.
#[test]
fn extreme_materials_and_touching_geometry() {
    let mut scene = crate::scenes::model1(64, 48);
    scene.materials[1].shininess = 1e4;
    scene.materials[2].shininess = 0.0;
    scene.materials[3].specular = DVec3::splat(0.3);
    scene.spheres[4].center.y = scene.spheres[4].radius;
    scene.lights.push(crate::scenes::point_light(
        DVec3::new(0.0, 0.0, 3.0),
        DVec3::splat(0.3),
    ));
    let img = render_image(&scene, &RenderOptions::default()).unwrap();
    assert!(img.rgb.iter().all(|v| v.is_finite()));
    assert!(pixels_off(&img, &reference_rgb(&scene)) * 1000 <= 64 * 48);
}

/// Grazing and parallel rays on a tilted plane, origins on the plane.
#[test]
fn grazing_and_parallel_rays_on_a_tilted_plane() {
    use rayq::render::plane;
    let n = Vec3::new(0.3, 0.9, -0.2).normalize().as_dvec3();
    let offset = 0.7;
    for i in 0..1000 {
        let a = f64::from(i) * 0.37;
        // A direction in the plane (parallel): never a hit, never NaN.
        let in_plane = n
            .cross(DVec3::new(a.cos(), 0.0, a.sin()))
            .normalize()
            .as_vec3()
            .as_dvec3();
        let on = (n * offset).as_vec3().as_dvec3();
        if let Some(t) = plane::hit(on, in_plane, n, offset, f64::INFINITY) {
            assert!(t.is_finite() && t > 0.0);
        }
        // Grazing: tilted 1e-4 rad towards the plane from 1 unit above it.
        let o = (n * (offset + 1.0)).as_vec3().as_dvec3();
        let d = (in_plane - n * 1e-4).normalize();
        let t = plane::hit(o, d, n, offset, f64::INFINITY).expect("grazing hit");
        let sp = plane::surface_point(o, d, t, n, offset);
        let res = (n.dot(sp.p.as_dvec3()) - offset).abs();
        assert!(res <= n.abs().dot(sp.error.as_dvec3()), "residual {res}");
    }
}

/// A small sphere far away (radius / distance = 1e-4). Rays aimed across its silhouette must be
/// classified hit or miss exactly as an f64 solution of the same f32 ray says, outside a band
/// of a few ulps around the silhouette; the naive f32 quadratic (`b² − c`) fails this badly,
/// which shows the test can fail.
#[test]
fn small_far_sphere_silhouette() {
    let (distance, radius) = (1.0e4f32, 1.0f32);
    let o = glam::Vec3::new(0.0, 0.0, -distance);
    let mut wrong_robust = 0;
    let mut wrong_naive = 0;
    let mut outside_band = 0;
    let n = 20_000;
    for i in 0..n {
        // Aim at points on rings from 0.99999 r to 1.00001 r around the silhouette.
        let rel = 1.0 + 1e-5 * (2.0 * (i as f64 + 0.5) / n as f64 - 1.0);
        let phi = i as f64 * 2.399_963; // the golden angle spreads the rays around the ring
        let target = glam::DVec3::new(phi.cos(), phi.sin(), 0.0) * (radius as f64 * rel);
        let d = (target - o.as_dvec3()).normalize().as_vec3();
        // Exact: distance from the centre to the f32 ray's line, in f64 (|o × d| / |d|).
        let (o64, d64) = (o.as_dvec3(), d.as_dvec3());
        let line_distance = o64.cross(d64).length() / d64.length();
        let truth = line_distance < radius as f64;
        // A few ulps of f32 around the silhouette are allowed either way.
        let band = 8.0 * f32::EPSILON as f64 * radius as f64;
        if (line_distance - radius as f64).abs() <= band {
            continue;
        }
        outside_band += 1;
        let robust =
            sphere::nearest(o64, d64, glam::DVec3::ZERO, radius as f64, f64::INFINITY).is_some();
        if robust != truth {
            wrong_robust += 1;
        }
        // The textbook f32 form: b = f·d, c = f·f − r², hit when b² − c ≥ 0 and the root is ahead.
        let f = o;
        let b = f.dot(d);
        let c = f.dot(f) - radius * radius;
        let naive = b * b - c >= 0.0 && -b > 0.0;
        if naive != truth {
            wrong_naive += 1;
        }
    }
    assert!(
        outside_band > n / 2,
        "the rays must mostly lie outside the ulp band"
    );
    assert_eq!(
        wrong_robust, 0,
        "robust form misclassified {wrong_robust} of {outside_band}"
    );
    assert!(
        wrong_naive > outside_band / 10,
        "the naive f32 form should fail here (it misclassified only {wrong_naive})"
    );
}
