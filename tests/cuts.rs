//! Cuts of the tree (`render/bvh/cut.rs`) give the walk's answers: a batch's shaft for its
//! light rays, a tile's frustum for its eye rays, whether the cut is all leaves or stops at
//! subtrees.

use glam::{DVec3, Vec3};
use rayq::render::bvh::{Aabb, Cut, Frustum, Shaft, TraversalStack};
use rayq::render::prepared::PreparedScene;
use rayq::render::queries::{NO_OBJECT, Shadow, Walk};
use rayq::scene::{Material, Plane, Sphere};

use crate::scenes::{add_material, empty};

/// A small xorshift generator in [0, 1).
fn rng(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A light ray walked from its shaft's cut (`bvh/shaft.rs`) gets the walk's answer, bit for
/// bit — the same transmission through the same transparent spheres in the same order, the
/// same cutoff, the same blocker left in the cache — for a positional and a directional light,
/// in batches of rays from patches of the ground, small ones (cuts of leaves) and wide ones
/// (cuts that stop at subtrees).
#[test]
fn a_shafts_cut_gives_the_walks_answer() {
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
    let mut next = rng(0x2545_f491_4f6c_dd1d);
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
    let (mut stack, mut cut_stack) = (TraversalStack::default(), TraversalStack::default());
    let mut cut = Cut::default();
    let (mut with_subtrees, mut partial, mut blocked, mut cut_off) = (0, 0, 0, 0);
    for patch in 0..200 {
        // Every fourth patch twelve times as wide.
        let size = if patch % 4 == 0 { 36.0 } else { 3.0 };
        let corner = Vec3::new(
            next() as f32 * 56.0 - 28.0,
            0.0,
            next() as f32 * 56.0 - 28.0,
        ) - eye;
        let origins: Vec<Vec3> = (0..30)
            .map(|_| corner + Vec3::new(next() as f32 * size, 0.0, next() as f32 * size))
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
        assert!(prepared.bvh.gather(&shaft, &mut cut));
        with_subtrees += usize::from(cut.subtrees() > 0);
        // The cache carried along the batch, as a worker carries it.
        let (mut walk_cache, mut cut_cache) = (NO_OBJECT, NO_OBJECT);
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
                let from_list = prepared.transmittance_by(
                    o,
                    d,
                    t_max,
                    w_max,
                    NO_OBJECT,
                    Walk::Cut(&cut, &mut cut_stack),
                    &mut cut_cache,
                );
                assert_eq!(from_list, walked, "patch {patch}, ray from {o}");
                assert_eq!(cut_cache, walk_cache, "patch {patch}, ray from {o}");
                match walked {
                    Shadow::Clear(t) if t < 1.0 => partial += 1,
                    Shadow::Blocked if w_max < 1.0 => cut_off += 1,
                    Shadow::Blocked => blocked += 1,
                    Shadow::Clear(_) => {}
                }
            }
        }
    }
    // Cuts of both kinds, and the rays met every case.
    assert!(
        with_subtrees > 20
            && with_subtrees < 180
            && partial > 200
            && blocked > 100
            && cut_off > 100,
        "{with_subtrees} cuts with subtrees: {partial} partial, {blocked} blocked, {cut_off} cut off"
    );
}

/// An eye ray walked from its tile's frustum cut gets the walk's nearest hit, ties between
/// coincident spheres included (the lower slot wins in both), for every tile, whether its cut
/// is all leaves or stops at subtrees.
#[test]
fn a_tiles_cut_gives_the_walks_nearest_hit() {
    let (width, height) = (320, 192);
    let mut scene = empty(width, height);
    let m: Vec<u32> = (0..8)
        .map(|k| {
            add_material(
                &mut scene,
                Material {
                    diffuse: DVec3::splat(0.2 + 0.3 * f64::from(k)),
                    ..Material::default()
                },
            )
        })
        .collect();
    let mut next = rng(0x9e37_79b9_7f4a_7c15);
    for k in 0..900 {
        let center = DVec3::new(next() * 80.0 - 40.0, next() * 6.0, next() * 80.0 - 40.0);
        let radius = 0.2 + next() * 0.8;
        scene.spheres.push(Sphere {
            center,
            radius,
            material: m[k % 2],
        });
        // Every tenth has five twins in other materials: the same surface, so exact ties, and
        // more than a leaf holds, so the twins lie in two leaves.
        if k % 10 == 0 {
            for &material in &m[2..7] {
                scene.spheres.push(Sphere {
                    center,
                    radius,
                    material,
                });
            }
        }
    }
    scene.planes.push(Plane {
        normal: DVec3::Y,
        offset: -1.0,
        material: m[0],
    });
    scene.camera.eye = DVec3::new(0.0, 12.0, -60.0);
    scene.camera.look_at = DVec3::ZERO;
    scene.camera.fov = 40.0;
    let prepared = PreparedScene::new(&scene);
    let camera = &prepared.camera;
    let (mut stack, mut cut_stack) = (TraversalStack::default(), TraversalStack::default());
    let mut cut = Cut::default();
    let (mut tiles, mut with_subtrees, mut spheres, mut planes, mut ties) = (0, 0, 0, 0, 0);
    for ty in (0..height).step_by(32) {
        for tx in (0..width).step_by(32) {
            let (x0, y0) = (f64::from(tx) - 1.0, f64::from(ty) - 1.0);
            let (x1, y1) = (f64::from(tx + 32) + 1.0, f64::from(ty + 32) + 1.0);
            let frustum = Frustum::through([
                camera.toward(x0, y0),
                camera.toward(x1, y0),
                camera.toward(x1, y1),
                camera.toward(x0, y1),
            ]);
            assert!(prepared.bvh.gather_frustum(&frustum, &mut cut));
            tiles += 1;
            with_subtrees += usize::from(cut.subtrees() > 0);
            // The ring of pixels around the tile too, and samples off the centre.
            for y in ty.saturating_sub(1)..(ty + 33).min(height) {
                for x in tx.saturating_sub(1)..(tx + 33).min(width) {
                    for sample in 0..3 {
                        let d = camera
                            .direction_unnormalized(x, y, sample)
                            .as_vec3()
                            .normalize();
                        let walked = prepared.closest_hit_with(Vec3::ZERO, d, &mut stack);
                        let from_cut =
                            prepared.closest_hit_by(Vec3::ZERO, d, Walk::Cut(&cut, &mut cut_stack));
                        assert_eq!(from_cut, walked, "pixel {x},{y} sample {sample}");
                        let Some(hit) = walked else { continue };
                        if prepared.is_plane(hit.object) {
                            planes += 1;
                            continue;
                        }
                        spheres += 1;
                        // A twin's hit is the lowest of their slots.
                        let original = prepared.bvh.order[hit.object as usize] as usize;
                        let sp = &scene.spheres[original];
                        let same: Vec<usize> = (0..prepared.bvh.order.len())
                            .filter(|&slot| {
                                let o = prepared.bvh.order[slot] as usize;
                                scene
                                    .spheres
                                    .get(o)
                                    .is_some_and(|t| t.center == sp.center && t.radius == sp.radius)
                            })
                            .collect();
                        ties += usize::from(same.len() > 1);
                        assert_eq!(Some(&(hit.object as usize)), same.first(), "pixel {x},{y}");
                    }
                }
            }
        }
    }
    assert!(
        with_subtrees > 5 && with_subtrees < tiles && spheres > 2000 && planes > 2000 && ties > 100,
        "{tiles} tiles, {with_subtrees} cut at subtrees: {spheres} sphere hits ({ties} on twins), \
         {planes} plane hits"
    );
}
