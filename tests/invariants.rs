//! What the image does not depend on: the queue's capacity, the thread count, the instruction
//! set, copies of a sphere and spheres that are not numbers left out; and what each toggle changes: only the pixels whose rays
//! meet what it turns off.

use glam::DVec3;
use rayq::render::bvh::HOLE;
use rayq::render::{self, Image, Isa, RenderOptions, reference};
use rayq::scene::{Material, Scene, Sphere};

use crate::render::{as_f64, quick, reference_f64, render_with, sphere_field};
use crate::scenes::{model1, model2, psnr};

/// The queue's capacity bounds the light queue's batches, and with them which rays share a
/// shaft's cut and which walk from the root: in the field of two thousand spheres, with glass
/// in the shadows and light rays from reflection and refraction hits, none of it shows.
#[test]
fn queue_capacity_does_not_change_the_image() {
    let mut field = sphere_field(96, 72);
    field.settings.max_depth = 3;
    for scene in [model1(160, 120), model2(160, 120), field] {
        let default = quick(&scene);
        for capacity in [1, 2, 64] {
            let small = render_with(
                &scene,
                &RenderOptions {
                    queue_capacity: capacity,
                    ..RenderOptions::default()
                },
            );
            assert!(small == default, "capacity {capacity}");
        }
    }
}

#[test]
fn thread_count_does_not_change_the_image() {
    let scene = model2(160, 120);
    let with = |threads| {
        render_with(
            &scene,
            &RenderOptions {
                threads: Some(threads),
                ..RenderOptions::default()
            },
        )
    };
    let one = with(1);
    assert!(with(2) == one);
    assert!(with(8) == one);
}

/// The tracer's AVX2 copy gives the baseline's image bit for bit (`render/isa.rs`), for the
/// models and for a field of two thousand spheres (the tree's walks, frustum and shaft cuts,
/// glass among them). Trivially true on a processor without AVX2.
#[test]
fn instruction_set_does_not_change_the_image() {
    let mut field = sphere_field(96, 72);
    field.settings.max_depth = 3;
    for scene in [model1(160, 120), model2(160, 120), field] {
        let with = |isa| {
            render_with(
                &scene,
                &RenderOptions {
                    isa,
                    threads: Some(2),
                    ..RenderOptions::default()
                },
            )
        };
        assert!(with(Isa::Best) == with(Isa::Baseline));
    }
}

/// Pixels whose ray tree (eye ray, reflections, refractions) meets an object with `pick`, from
/// a reference pass where only those objects are visible (lighting off: each hit adds its
/// diffuse colour; the tree's weights are unchanged).
fn tree_meets(scene: &Scene, pick: impl Fn(&Material) -> bool) -> Vec<bool> {
    let mut mask = scene.clone();
    mask.settings.lighting = false;
    mask.settings.background = DVec3::ZERO;
    for m in &mut mask.materials {
        m.diffuse = if pick(m) { DVec3::ONE } else { DVec3::ZERO };
    }
    reference::render(&mask)
        .rgb
        .iter()
        .map(|p| p.max_element() > 0.0)
        .collect()
}

/// Checks that `toggled` equals `base` at every pixel outside `may_change`, and differs inside.
fn changes_only_where(base: &Image, toggled: &Image, may_change: &[bool], what: &str) {
    let mut changed = 0;
    for (i, &may) in may_change.iter().enumerate() {
        let same = base.rgb[3 * i..3 * i + 3] == toggled.rgb[3 * i..3 * i + 3];
        if !may {
            assert!(
                same,
                "{what}: pixel {i} changed but its rays meet no such object"
            );
        } else if !same {
            changed += 1;
        }
    }
    assert!(changed > 100, "{what}: only {changed} pixels changed");
}

#[test]
fn refraction_toggle_changes_only_pixels_that_see_glass() {
    let scene = model2(160, 120);
    let mut off = scene.clone();
    off.settings.refractions = false;
    let sees = tree_meets(&scene, |m| m.transparency > 0.0);
    changes_only_where(&quick(&scene), &quick(&off), &sees, "no-refractions");
}

#[test]
fn reflection_toggle_changes_only_pixels_that_see_mirrors() {
    let scene = model2(160, 120);
    let mut off = scene.clone();
    off.settings.reflections = false;
    let sees = tree_meets(&scene, |m| m.reflectivity > 0.0);
    changes_only_where(&quick(&scene), &quick(&off), &sees, "no-reflections");
}

#[test]
fn lighting_toggle_changes_only_pixels_that_hit_something() {
    let scene = model1(160, 120);
    let mut off = scene.clone();
    off.settings.lighting = false;
    let hits = tree_meets(&scene, |_| true);
    changes_only_where(&quick(&scene), &quick(&off), &hits, "no-lighting");
}

#[test]
fn shadow_toggle_only_brightens() {
    let scene = model1(160, 120);
    let mut off = scene.clone();
    off.settings.shadows = false;
    let (on, off) = (quick(&scene), quick(&off));
    let mut brighter = 0;
    for (a, b) in on.rgb.iter().zip(&off.rgb) {
        assert!(b >= a, "a pixel got darker without shadows");
        if b > a {
            brighter += 1;
        }
    }
    assert!(brighter > 300, "only {brighter} channels brighter");
    let p = psnr(
        &as_f64(&off),
        &reference_f64(&{
            let mut s = scene.clone();
            s.settings.shadows = false;
            s
        }),
    );
    assert!(p >= 50.0, "no-shadows PSNR {p}");
}

/// Copies of a sphere written apart from each other (so the checker's run of copies does not
/// catch them) are drawn once: the image is the image of the scene written without them.
#[test]
fn scattered_copies_render_as_the_scene_without_them() {
    let mut once = model1(16, 12);
    once.spheres.truncate(2);
    let mut copies = once.clone();
    for _ in 0..20_000 {
        copies.spheres.extend_from_slice(&once.spheres[..2]);
    }
    let prepared = render::prepare(&copies).unwrap();
    assert_eq!(prepared.bvh.copies, 40_000);
    assert!(quick(&copies) == quick(&once));
}

/// Spheres handed to the library with a centre or radius that is not a number, or out of f32's
/// range (no checked scene has one), are left out and never drawn: the image is the scene's
/// without them. Left in, their NaN boxes could make the tree of a big scene, split over
/// threads near its root, depend on how many threads built it.
#[test]
fn spheres_that_are_not_numbers_are_left_out() {
    let once = model1(16, 12);
    let mut odd = once.clone();
    let nan = f64::NAN;
    for (center, radius) in [
        (DVec3::splat(nan), 1.0),
        (DVec3::new(0.0, 1.0, 0.0), nan),
        (DVec3::new(0.0, 1.0, 0.0), f64::INFINITY),
        (DVec3::new(f64::NEG_INFINITY, 1.0, 0.0), 1.0),
        (DVec3::new(1e39, 1.0, 0.0), 1.0),
    ] {
        odd.spheres.insert(
            3,
            Sphere {
                center,
                radius,
                material: 1,
            },
        );
    }
    let prepared = render::prepare(&odd).unwrap();
    let kept: Vec<u32> = prepared
        .bvh
        .order
        .iter()
        .copied()
        .filter(|&i| i != HOLE)
        .collect();
    assert_eq!(kept.len(), once.spheres.len());
    assert!(kept.iter().all(|&i| !(3..8).contains(&i)), "{kept:?}");
    assert!(quick(&odd) == quick(&once));

    // 2^18 spheres, every 97th not a number: the same tree on one thread and on three.
    let mut big = model1(16, 12);
    big.spheres = (0..1u32 << 18)
        .map(|i| {
            let f = f64::from(i);
            let c = DVec3::new(
                (f * 0.754_877_666).fract(),
                (f * 0.569_840_291).fract(),
                0.5,
            );
            Sphere {
                center: if i % 97 == 0 {
                    DVec3::splat(nan)
                } else {
                    100.0 * c
                },
                radius: 0.01,
                material: 1,
            }
        })
        .collect();
    let order = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render::prepare(&big).unwrap().bvh.order)
    };
    let one = order(1);
    assert_eq!(
        one.iter().filter(|&&i| i != HOLE).count(),
        (1 << 18) - (1 << 18) / 97 - 1
    );
    assert!(order(3) == one);
}
