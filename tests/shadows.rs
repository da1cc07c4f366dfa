//! The shadow cache (the opaque sphere that last blocked a ray toward a light, tested first)
//! changes no answer: whatever it holds, every light ray comes out as the walk alone says.

use glam::{DVec3, Vec3};
use rayq::render::bvh::TraversalStack;
use rayq::render::prepared::{NO_OBJECT, PreparedScene, Shadow};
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

/// A light ray tested against its shaft's list of leaves (`bvh/shaft.rs`) gets the walk's
/// answer, bit for bit — the same transmission through the same transparent spheres in the
/// same order, the same cutoff, the same blocker left in the cache — for a positional and a
/// directional light, in batches of rays from patches of the ground.
#[test]
fn a_shafts_list_gives_the_walks_answer() {
    use rayq::render::bvh::{Aabb, LeafList, Shaft};
    let mut scene = empty(8, 8);
    let opaque = add_material(&mut scene, Material::default());
    let glass = [0.5, 0.8, 0.9].map(|transparency| {
        add_material(
            &mut scene,
            Material {
                transparency,
                ..Material::default()
            },
        )
    });
    // A loose cloud of spheres over the ground, a third of them opaque.
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for k in 0..600 {
        let center = DVec3::new(
            next() * 60.0 - 30.0,
            1.0 + next() * 8.0,
            next() * 60.0 - 30.0,
        );
        scene.spheres.push(Sphere {
            center,
            radius: 0.3 + next() * 1.2,
            material: if k % 3 == 0 { opaque } else { glass[k % 3] },
        });
    }
    scene.camera.eye = DVec3::new(0.0, 20.0, -50.0);
    let prepared = PreparedScene::new(&scene);
    let eye = Vec3::new(0.0, 20.0, -50.0);
    let point = Vec3::new(5.0, 30.0, 4.0) - eye;
    let sun = Vec3::new(-0.3, 1.0, 0.2).normalize();
    let mut stack = TraversalStack::default();
    let mut list = LeafList::default();
    let (mut listed, mut partial, mut blocked, mut cut) = (0, 0, 0, 0);
    for patch in 0..200 {
        let corner = Vec3::new(
            next() as f32 * 56.0 - 28.0,
            0.0,
            next() as f32 * 56.0 - 28.0,
        ) - eye;
        let origins: Vec<Vec3> = (0..30)
            .map(|_| corner + Vec3::new(next() as f32 * 3.0, 0.0, next() as f32 * 3.0))
            .collect();
        let directional = patch % 2 == 1;
        let rays: Vec<(Vec3, Vec3, f32)> = origins
            .iter()
            .map(|&o| {
                if directional {
                    (o, sun, f32::INFINITY)
                } else {
                    let to = point - o;
                    (o, to.normalize(), to.length() * (1.0 - 1.0 / 65536.0))
                }
            })
            .collect();
        let bound = |points: &mut dyn Iterator<Item = Vec3>| {
            points.fold(
                Aabb {
                    min: Vec3::INFINITY,
                    max: Vec3::NEG_INFINITY,
                },
                |b, p| Aabb {
                    min: b.min.min(p),
                    max: b.max.max(p),
                },
            )
        };
        let from = bound(&mut rays.iter().map(|r| r.0));
        let shaft = if directional {
            Shaft::along(from, sun)
        } else {
            Shaft::between(from, bound(&mut rays.iter().map(|r| r.0 + r.2 * r.1)))
        };
        if !prepared.bvh.gather(&shaft, &mut stack, &mut list) {
            continue;
        }
        listed += 1;
        // The cache carried along the batch, as a worker carries it.
        let (mut walk_cache, mut list_cache) = (NO_OBJECT, NO_OBJECT);
        for &(o, d, t_max) in &rays {
            for w_max in [1.0, 0.3] {
                let walked = prepared.transmittance_with(
                    o,
                    d,
                    t_max,
                    w_max,
                    NO_OBJECT,
                    &mut stack,
                    &mut walk_cache,
                );
                let from_list = prepared.transmittance_listed(
                    o,
                    d,
                    t_max,
                    w_max,
                    NO_OBJECT,
                    &list,
                    &mut list_cache,
                );
                assert_eq!(from_list, walked, "patch {patch}, ray from {o}");
                assert_eq!(list_cache, walk_cache, "patch {patch}, ray from {o}");
                match walked {
                    Shadow::Clear(t) if t < 1.0 => partial += 1,
                    Shadow::Blocked if w_max < 1.0 => cut += 1,
                    Shadow::Blocked => blocked += 1,
                    Shadow::Clear(_) => {}
                }
            }
        }
    }
    // Most batches had a list, and the rays met every case.
    assert!(
        listed > 100 && partial > 200 && blocked > 100 && cut > 100,
        "{listed} lists: {partial} partial, {blocked} blocked, {cut} cut off"
    );
}
