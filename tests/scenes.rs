//! Scenes built in Rust for the tests, without the front end: model1, model2 and small helpers.

use glam::DVec3;
use rayq::scene::{
    Camera, Epsilon, Light, LightKind, Material, Plane, RenderSettings, Scene, Sphere,
};

/// An empty scene: default settings at `width × height`, black background, no ambient.
pub fn empty(width: u32, height: u32) -> Scene {
    Scene {
        settings: RenderSettings {
            width,
            height,
            ambient: DVec3::ZERO,
            ..RenderSettings::default()
        },
        camera: Camera::default(),
        materials: Vec::new(),
        spheres: Vec::new(),
        planes: Vec::new(),
        lights: Vec::new(),
    }
}

/// A point light with the given diffuse and specular intensity, no ambient, no attenuation.
pub fn point_light(position: DVec3, rgb: DVec3) -> Light {
    Light {
        kind: LightKind::Point {
            position,
            attenuation: DVec3::new(1.0, 0.0, 0.0),
        },
        ambient: DVec3::ZERO,
        diffuse: rgb,
        specular: rgb,
    }
}

/// Adds a material and returns its index.
/// Perfectly clear glass (ior 1.5): no surface colour, all light transmitted.
pub fn clear_glass() -> Material {
    Material {
        ambient: DVec3::ZERO,
        diffuse: DVec3::ZERO,
        transparency: 1.0,
        ior: 1.5,
        ..Material::default()
    }
}

pub fn add_material(scene: &mut Scene, m: Material) -> u32 {
    scene.materials.push(m);
    (scene.materials.len() - 1) as u32
}

/// Model1's three lights.
fn model_lights() -> Vec<Light> {
    vec![
        point_light(DVec3::new(10.0, 12.0, -10.0), DVec3::splat(0.7)),
        point_light(DVec3::new(-10.0, 8.0, -6.0), DVec3::new(0.5, 0.5, 0.6)),
        point_light(DVec3::new(0.0, 15.0, 5.0), DVec3::splat(0.4)),
    ]
}

/// The diffuse floor `y = 0` with the given grey level.
fn floor(scene: &mut Scene, grey: f64) {
    let m = add_material(
        scene,
        Material {
            ambient: DVec3::splat(0.1 * grey),
            diffuse: DVec3::splat(0.9 * grey),
            ..Material::default()
        },
    );
    scene.planes.push(Plane {
        normal: DVec3::Y,
        offset: 0.0,
        material: m,
    });
}

/// Model1: ten reflective spheres (reflectivity 0.6, radius 0.9) in a ring of radius 3.5 at
/// y = 1, three point lights, a diffuse floor; camera at (0, 4, −12) looking at (0, 1, 0).
pub fn model1(width: u32, height: u32) -> Scene {
    let mut scene = empty(width, height);
    scene.settings.background = DVec3::new(0.05, 0.05, 0.1);
    scene.settings.ambient = DVec3::ONE;
    scene.camera = Camera {
        eye: DVec3::new(0.0, 4.0, -12.0),
        look_at: DVec3::new(0.0, 1.0, 0.0),
        up: DVec3::Y,
        fov: 45.0,
    };
    scene.lights = model_lights();
    floor(&mut scene, 0.8);
    for i in 0..10 {
        let a = f64::from(i) * 2.0 * std::f64::consts::PI / 10.0;
        let k = f64::from(i % 3) / 2.0;
        let color = DVec3::new(0.9 * k + 0.1, 0.5, 1.0 - 0.9 * k);
        let m = add_material(
            &mut scene,
            Material {
                ambient: 0.1 * color,
                diffuse: 0.5 * color,
                specular: DVec3::splat(0.8),
                shininess: 60.0,
                reflectivity: 0.6,
                ..Material::default()
            },
        );
        scene.spheres.push(Sphere {
            center: DVec3::new(3.5 * a.cos(), 1.0, 3.5 * a.sin()),
            radius: 0.9,
            material: m,
        });
    }
    scene
}

/// Model2: a glass sphere (transparency 0.9, ior 1.5, reflectivity 0.05) in front of a red
/// sphere (reflectivity 0.2), model1's lights and a floor; camera at (0, 2, −8).
pub fn model2(width: u32, height: u32) -> Scene {
    let mut scene = empty(width, height);
    scene.settings.background = DVec3::new(0.05, 0.05, 0.1);
    scene.settings.ambient = DVec3::ONE;
    scene.camera = Camera {
        eye: DVec3::new(0.0, 2.0, -8.0),
        look_at: DVec3::new(0.0, 1.0, 0.0),
        up: DVec3::Y,
        fov: 45.0,
    };
    scene.lights = model_lights();
    floor(&mut scene, 0.55);
    let red = add_material(
        &mut scene,
        Material {
            ambient: DVec3::new(0.09, 0.01, 0.01),
            diffuse: DVec3::new(0.63, 0.07, 0.07),
            specular: DVec3::splat(0.6),
            shininess: 40.0,
            reflectivity: 0.2,
            ..Material::default()
        },
    );
    let glass = add_material(
        &mut scene,
        Material {
            ambient: DVec3::ZERO,
            diffuse: DVec3::splat(0.1),
            specular: DVec3::ONE,
            shininess: 120.0,
            reflectivity: 0.05,
            transparency: 0.9,
            ior: 1.5,
            ..Material::default()
        },
    );
    scene.spheres.push(Sphere {
        center: DVec3::new(0.8, 1.2, 2.0),
        radius: 1.2,
        material: red,
    });
    scene.spheres.push(Sphere {
        center: DVec3::new(-0.8, 1.0, -1.0),
        radius: 1.0,
        material: glass,
    });
    scene
}

/// The scale-invariance scene: glass, mirror and diffuse spheres over a plane and a point light
/// without distance attenuation, every length multiplied by `scale`.
pub fn mixed(width: u32, height: u32, scale: f64, shift: DVec3) -> Scene {
    let mut scene = model2(width, height);
    scene.settings.epsilon = Epsilon::Auto;
    let mirror = add_material(
        &mut scene,
        Material {
            diffuse: DVec3::splat(0.05),
            reflectivity: 0.9,
            ..Material::default()
        },
    );
    scene.spheres.push(Sphere {
        center: DVec3::new(-2.2, 0.7, 1.0),
        radius: 0.7,
        material: mirror,
    });
    let at = |p: DVec3| p * scale + shift;
    scene.camera.eye = at(scene.camera.eye);
    scene.camera.look_at = at(scene.camera.look_at);
    for s in &mut scene.spheres {
        s.center = at(s.center);
        s.radius *= scale;
    }
    for p in &mut scene.planes {
        p.offset = p.offset * scale + p.normal.dot(shift);
    }
    for l in &mut scene.lights {
        if let LightKind::Point { position, .. } = &mut l.kind {
            *position = at(*position);
        }
    }
    scene
}

/// Peak signal-to-noise ratio in dB of `a` against `b`, both clamped to [0, 1] as displayed.
pub fn psnr(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let mse: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x.clamp(0.0, 1.0) - y.clamp(0.0, 1.0)).powi(2))
        .sum::<f64>()
        / a.len() as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        -10.0 * mse.log10()
    }
}
