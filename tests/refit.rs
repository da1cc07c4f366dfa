//! Preparing a scene again after a camera move reuses its BVH (a refit, not a build): the image
//! is the one a fresh preparation gives, bit for bit; changed spheres get a new tree.

use std::sync::atomic::AtomicBool;

use glam::DVec3;
use rayq::render::{self, Film, PreparedScene, RenderOptions};
use rayq::scene::{Material, Scene, Sphere};

use crate::scenes::{add_material, model1, point_light};

fn image_bits(scene: &Scene, prepared: &PreparedScene) -> Vec<u32> {
    let film = Film::try_for_scene(scene).unwrap();
    let options = RenderOptions::default();
    render::render_prepared(prepared, &options, &film, &AtomicBool::new(false), &|_| {}).unwrap();
    film.to_image().rgb.iter().map(|v| v.to_bits()).collect()
}

/// A field of 3,000 reflective spheres (enough for a deep tree) under two lights.
fn field() -> Scene {
    let mut scene = model1(64, 48);
    scene.spheres.clear();
    scene.lights.push(point_light(
        DVec3::new(-30.0, 50.0, -20.0),
        DVec3::splat(0.4),
    ));
    let shiny = add_material(
        &mut scene,
        Material {
            reflectivity: 0.4,
            ..Material::default()
        },
    );
    let mut s = 12345u64;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..3000 {
        let center = DVec3::new(next() * 40.0 - 20.0, next() * 6.0, next() * 40.0);
        scene.spheres.push(Sphere {
            center,
            radius: 0.1 + 0.6 * next(),
            material: shiny,
        });
    }
    scene
}

#[test]
fn a_camera_move_refits_to_the_image_a_fresh_preparation_gives() {
    for start in [model1(64, 48), field()] {
        let first = render::prepare_reusing(&start, None).unwrap();
        assert_eq!(
            image_bits(&start, &first),
            image_bits(&start, &render::prepare(&start).unwrap())
        );
        let mut previous = first;
        for (k, eye) in [
            DVec3::new(3.0, 4.0, -9.0),
            DVec3::new(-12.5, 1.25, 30.0),
            DVec3::new(0.1, 20.0, 0.2),
        ]
        .into_iter()
        .enumerate()
        {
            let mut moved = start.clone();
            moved.camera.eye = eye;
            moved.lights.truncate(1 + k % 2);
            let reused = render::prepare_reusing(&moved, Some(&previous)).unwrap();
            let fresh = render::prepare(&moved).unwrap();
            assert_eq!(
                image_bits(&moved, &reused),
                image_bits(&moved, &fresh),
                "eye {eye}"
            );
            previous = reused;
        }
        // Moved spheres: the old tree no longer fits, so a new one is built.
        let mut edited = start.clone();
        edited.spheres.iter_mut().for_each(|s| s.center.x += 1.5);
        let rebuilt = render::prepare_reusing(&edited, Some(&previous)).unwrap();
        assert_eq!(
            image_bits(&edited, &rebuilt),
            image_bits(&edited, &render::prepare(&edited).unwrap())
        );
    }
}
