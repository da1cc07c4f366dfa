//! Point, spot and directional lights: closed-form pixels on a floor, and every kind together
//! against the f64 reference.

use glam::DVec3;
use rayq::render::reference;
use rayq::scene::{Camera, Light, LightKind, Material, Plane, Scene, Sphere};

use crate::render::{as_f64, assert_close, quick, reference_f64};
use crate::scenes::{add_material, empty, model2, point_light, psnr};

/// A floor seen from above at the point `target`, lit by `light` only; diffuse 0.5, no ambient.
fn floor_point(target: DVec3, light: Light) -> Scene {
    let mut scene = empty(1, 1);
    let m = add_material(
        &mut scene,
        Material {
            ambient: DVec3::ZERO,
            diffuse: DVec3::splat(0.5),
            ..Material::default()
        },
    );
    scene.planes.push(Plane {
        normal: DVec3::Y,
        offset: 0.0,
        material: m,
    });
    scene.camera = Camera {
        eye: DVec3::new(0.0, 5.0, -1.0),
        look_at: target,
        up: DVec3::Y,
        fov: 5.0,
    };
    scene.lights.push(light);
    scene
}

/// Spot at (0, 4, 0) pointing down, cutoff 30°, exponent 2. At (2, 0, 0): the direction to the
/// point is (2, −4, 0)/√20, cos a = 4/√20 (26.6°, inside), spot = cos² a = 0.8, N·L = 4/√20,
/// value = 0.8 · 0.894427191 · 0.5 = 0.357770876. At (3, 0, 0) the angle is 36.9°: dark.
#[test]
fn spot_light_cone_by_hand() {
    let spot = |target| {
        floor_point(
            target,
            Light {
                kind: LightKind::Spot {
                    position: DVec3::new(0.0, 4.0, 0.0),
                    direction: -DVec3::Y,
                    cutoff: 30.0,
                    exponent: 2.0,
                    attenuation: DVec3::new(1.0, 0.0, 0.0),
                },
                ambient: DVec3::ZERO,
                diffuse: DVec3::ONE,
                specular: DVec3::ZERO,
            },
        )
    };
    let inside = spot(DVec3::new(2.0, 0.0, 0.0));
    assert_close(
        quick(&inside).pixel(0, 0),
        [0.357_770_876; 3],
        1e-6,
        "inside",
    );
    assert!((reference::render(&inside).pixel(0, 0).x - 0.357_770_876).abs() < 1e-9);
    let outside = spot(DVec3::new(3.0, 0.0, 0.0));
    assert_eq!(quick(&outside).pixel(0, 0), [0.0; 3]);
    assert_eq!(reference::render(&outside).pixel(0, 0), DVec3::ZERO);
}

/// A directional light travelling along (−1, −1, 0)/√2: N·L = 1/√2 everywhere on the floor, no
/// attenuation: 0.5/√2 = 0.353553391; an opaque sphere in its path shadows the point fully.
#[test]
fn directional_light_by_hand() {
    let light = Light {
        kind: LightKind::Directional {
            direction: DVec3::new(-1.0, -1.0, 0.0).normalize(),
        },
        ambient: DVec3::ZERO,
        diffuse: DVec3::ONE,
        specular: DVec3::ZERO,
    };
    let mut scene = floor_point(DVec3::new(0.5, 0.0, 0.5), light);
    assert_close(quick(&scene).pixel(0, 0), [0.353_553_391; 3], 1e-6, "lit");
    let m = add_material(&mut scene, Material::default());
    scene.spheres.push(Sphere {
        center: DVec3::new(50.5, 50.0, 0.5),
        radius: 1.0,
        material: m,
    });
    assert_eq!(quick(&scene).pixel(0, 0), [0.0; 3]);
    assert_eq!(reference::render(&scene).pixel(0, 0), DVec3::ZERO);
}

/// Every light kind, specular highlights and attenuation together, against the reference.
#[test]
fn all_light_kinds_match_the_reference() {
    let mut scene = model2(160, 120);
    scene.lights = vec![
        Light {
            kind: LightKind::Spot {
                position: DVec3::new(2.0, 6.0, -3.0),
                direction: DVec3::new(-0.3, -1.0, 0.5).normalize(),
                cutoff: 35.0,
                exponent: 8.0,
                attenuation: DVec3::new(0.5, 0.05, 0.01),
            },
            ambient: DVec3::splat(0.05),
            diffuse: DVec3::new(0.9, 0.8, 0.6),
            specular: DVec3::ONE,
        },
        Light {
            kind: LightKind::Directional {
                direction: DVec3::new(0.4, -1.0, 0.3).normalize(),
            },
            ambient: DVec3::ZERO,
            diffuse: DVec3::splat(0.3),
            specular: DVec3::splat(0.3),
        },
        point_light(DVec3::new(-6.0, 4.0, -4.0), DVec3::new(0.2, 0.3, 0.5)),
    ];
    let p = psnr(&as_f64(&quick(&scene)), &reference_f64(&scene));
    assert!(p >= 50.0, "PSNR {p} dB");
}
