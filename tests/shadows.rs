//! The shadow cache (the opaque sphere that last blocked a ray toward a light, tested first)
//! changes no answer: whatever it holds, every light ray comes out as the walk alone says.

use glam::{DVec3, Vec3};
use rayq::render::bvh::TraversalStack;
use rayq::render::prepared::PreparedScene;
use rayq::render::queries::{NO_OBJECT, Shadow};
use rayq::scene::{Material, Sphere};

use crate::scenes::{add_material, empty};

#[test]
fn the_shadow_cache_changes_no_answer() {
    let mut scene = empty(8, 8);
    let opaque = add_material(&mut scene, Material::default());
    let glass = add_material(
        &mut scene,
        Material {
            transparency: 0.5,
            ..Material::default()
        },
    );
    // A row of opaque and half-transparent spheres between the ground and a light above.
    for k in 0..12 {
        scene.spheres.push(Sphere {
            center: DVec3::new(f64::from(k) * 1.5 - 8.0, 3.0, f64::from(k % 3)),
            radius: 0.4 + 0.05 * f64::from(k % 4),
            material: if k % 3 == 0 { glass } else { opaque },
        });
    }
    scene.camera.eye = DVec3::new(0.0, 10.0, -20.0);
    let prepared = PreparedScene::new(&scene);
    let light = Vec3::new(0.5, 9.0, 1.0) - Vec3::new(0.0, 10.0, -20.0);
    let opaque_slots: Vec<u32> = (0..prepared.spheres.len() as u32)
        .filter(|&i| prepared.material(i).transparency <= 0.0)
        .collect();
    let mut stack = TraversalStack::default();
    let (mut blocked, mut clear, mut partial) = (0, 0, 0);
    for i in 0..40 {
        for j in 0..12 {
            // A point on the ground (y = 0), camera-relative, and the ray toward the light.
            let p = Vec3::new(i as f32 * 0.45 - 9.0, -10.0, j as f32 * 0.3 + 19.0);
            let to = light - p;
            let (d, t_max) = (to.normalize(), to.length());
            let walk = |blocker: &mut u32| {
                prepared.transmittance_with(
                    p,
                    d,
                    t_max,
                    1.0,
                    NO_OBJECT,
                    &mut TraversalStack::default(),
                    blocker,
                )
            };
            let mut none = NO_OBJECT;
            let alone = walk(&mut none);
            match alone {
                Shadow::Blocked => blocked += 1,
                Shadow::Clear(1.0) => clear += 1,
                Shadow::Clear(_) => partial += 1,
            }
            // What the walk leaves is an opaque blocker of this very ray, or nothing.
            if none != NO_OBJECT {
                assert_eq!(alone, Shadow::Blocked);
                assert!(opaque_slots.contains(&none));
                let mut again = none;
                assert_eq!(walk(&mut again), Shadow::Blocked);
                assert_eq!(again, none, "a hit keeps the cache");
            }
            // Whatever the cache holds (any opaque slot, padding, nothing), the answer is the
            // same; the walk never leaves a transparent sphere there.
            for cached in opaque_slots.iter().copied().chain([NO_OBJECT]) {
                let mut blocker = cached;
                let answer = prepared.transmittance_with(
                    p,
                    d,
                    t_max,
                    1.0,
                    NO_OBJECT,
                    &mut stack,
                    &mut blocker,
                );
                assert_eq!(answer, alone, "ray {i},{j} with slot {cached} cached");
            }
        }
    }
    // The rays cover every case.
    assert!(
        blocked > 20 && clear > 20 && partial > 5,
        "{blocked} {clear} {partial}"
    );
}
