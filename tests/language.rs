//! The expressive parts of the language, by what they make of a scene: remainders, comparisons
//! and conditions, lists, and materials as values. Expected values are worked out by hand in
//! each test.

use glam::DVec3;
use rayq::diag::Code;
use rayq::scene::{DEFAULT_MATERIAL, Scene};

/// A scene with a light and a camera around `items`; panics with the diagnostics on errors.
fn scene(items: &str) -> Scene {
    let text = format!(
        "light point {{ position: (0, 9, 0) }}\ncamera {{ eye: (0, 0, -9), look_at: (0, 0, 0) }}\n{items}"
    );
    let (_, compiled) = rayq::compile_str("l.scene", &text);
    compiled.scene.unwrap_or_else(|| {
        panic!(
            "{items}\n{:#?}",
            compiled.diagnostics.iter().collect::<Vec<_>>()
        )
    })
}

fn codes(items: &str) -> Vec<Code> {
    let text = format!(
        "light point {{ position: (0, 9, 0) }}\ncamera {{ eye: (0, 0, -9), look_at: (0, 0, 0) }}\n{items}"
    );
    let (_, compiled) = rayq::compile_str("l.scene", &text);
    compiled.diagnostics.iter().map(|d| d.code).collect()
}

/// The radii of a scene's spheres, in order.
fn radii(s: &Scene) -> Vec<f64> {
    s.spheres.iter().map(|s| s.radius).collect()
}

#[test]
fn remainders_keep_the_sign_of_the_divisor() {
    // -7 = 3·(-3) + 2, so -7 % 3 = 2; 7 = (-3)·(-3) - 2, so 7 % -3 = -2, shifted to a radius.
    let s = scene(
        "sphere { center: (0, 0, 0), radius: -7 % 3 }\n\
         sphere { center: (1, 0, 0), radius: 7 % 3 }\n\
         sphere { center: (2, 0, 0), radius: 5 + 7 % -3 }\n\
         sphere { center: (3, 0, 0), radius: mod(5.5, 2) }",
    );
    assert_eq!(radii(&s), [2.0, 1.0, 3.0, 1.5]);
}

#[test]
fn conditions_choose_items_and_values() {
    // Spheres for the even i in 0..6 only, each of radius 1 when i < 3, else 2.
    let s = scene(
        "for i in 0..6 {\n\
             if i % 2 == 0 && !(i == 6) {\n\
                 sphere { center: (i, 0, 0), radius: if i < 3 { 1 } else { 2 } }\n\
             } else if i == 5 {\n\
                 sphere { center: (i, 5, 0), radius: 0.5 }\n\
             }\n\
         }",
    );
    let centers: Vec<f64> = s.spheres.iter().map(|s| s.center.x).collect();
    assert_eq!(centers, [0.0, 2.0, 4.0, 5.0]);
    assert_eq!(radii(&s), [1.0, 1.0, 2.0, 0.5]);
}

#[test]
fn the_branch_not_taken_is_checked_for_its_type_only() {
    // 1 / i with i = 0 is in the branch not taken: no division by zero.
    let s = scene(
        "for i in 0..2 { sphere { center: (i, 0, 0), radius: if i > 0 { 1 / i } else { 3 } } }",
    );
    assert_eq!(radii(&s), [3.0, 1.0]);
    // `false && …` does not need its right side; `true || …` neither.
    let s = scene(
        "let z = 0;\n\
         if false && 1 / z > 0 || true || 1 / z > 0 { sphere { center: (0, 0, 0), radius: 1 } }",
    );
    assert_eq!(s.spheres.len(), 1);
    // A type problem in the branch not taken is still one.
    assert_eq!(
        codes("sphere { center: (0, 0, 0), radius: if true { 1 } else { (1, 1, 1) } }"),
        [Code::TypeMismatch]
    );
}

#[test]
fn lists_index_and_loop() {
    let s = scene(
        "let sizes = [0.5, 1, 1.5];\n\
         for i in 0..len(sizes) { sphere { center: (i, 0, 0), radius: sizes[i] } }\n\
         for c in [(0, 1, 0), (0, 2, 0)] { sphere { center: c, radius: sizes[len(sizes) - 1] } }\n\
         let grid = [[1, 2], [3, 4]];\n\
         sphere { center: (9, 9, 9), radius: grid[1][0] }",
    );
    assert_eq!(radii(&s), [0.5, 1.0, 1.5, 1.5, 1.5, 3.0]);
    assert_eq!(s.spheres[4].center, DVec3::new(0.0, 2.0, 0.0));
}

#[test]
fn materials_are_values() {
    // A list of named materials indexed by i % 2; two identical materials written in place are
    // one material in the scene; a derived material changes only what it lists, and its base
    // may come later.
    let s = scene(
        "let ms = [chrome, glass];\n\
         for i in 0..4 { sphere { center: (i, 0, 0), radius: 0.4, material: ms[i % 2] } }\n\
         sphere { center: (0, 3, 0), radius: 1, material: { diffuse: rgb(1, 0, 0) } }\n\
         sphere { center: (2, 3, 0), radius: 1, material: { diffuse: rgb(1, 0, 0) } }\n\
         sphere { center: (4, 3, 0), radius: 1, material: wet }\n\
         material wet: glass { ior: 1.33 }\n\
         material chrome { reflectivity: 0.8 }\n\
         material glass { transparency: 0.9, ior: 1.5, specular: rgb(1) }",
    );
    let m = |i: usize| &s.materials[s.spheres[i].material as usize];
    assert_eq!(m(0).reflectivity, 0.8);
    assert_eq!(m(1).transparency, 0.9);
    assert_eq!(s.spheres[0].material, s.spheres[2].material);
    assert_eq!(s.spheres[1].material, s.spheres[3].material);
    // The two red ones: one material, OpenGL's defaults but for the diffuse.
    assert_eq!(s.spheres[4].material, s.spheres[5].material);
    assert_eq!(m(4).diffuse, DVec3::new(1.0, 0.0, 0.0));
    assert_eq!(m(4).ambient, DEFAULT_MATERIAL.ambient);
    // wet: glass's transparency and specular, its own ior.
    assert_eq!(
        (m(6).transparency, m(6).specular, m(6).ior),
        (0.9, DVec3::ONE, 1.33)
    );
    // chrome, glass, wet, and the one red material written in place.
    assert_eq!(s.materials.len(), 4);
}

#[test]
fn a_material_chain_resolves_in_any_order() {
    let s = scene(
        "sphere { center: (0, 0, 0), radius: 1, material: c }\n\
         material c: b { shininess: 30 }\n\
         material b: a { reflectivity: 0.25 }\n\
         material a { diffuse: rgb(0.5), reflectivity: 0.5 }",
    );
    let m = &s.materials[s.spheres[0].material as usize];
    assert_eq!(
        (m.diffuse, m.reflectivity, m.shininess),
        (DVec3::splat(0.5), 0.25, 30.0)
    );
}

#[test]
fn every_new_form_reports_once() {
    assert_eq!(
        codes("let xs = [1, 2];\nsphere { center: (0, 0, 0), radius: xs[2] }"),
        [Code::IndexOutOfRange]
    );
    assert_eq!(
        codes("material a: a { }\nsphere { center: (0, 0, 0), radius: 1, material: a }"),
        [Code::CyclicMaterial]
    );
    assert_eq!(
        codes("sphere { center: (0, 0, 0), radius: 1, material: [1, 2][0] }"),
        [Code::TypeMismatch]
    );
    // A misspelt material in a list is one error, where it is written.
    assert_eq!(
        codes(
            "material glass { }\nlet ms = [glas, glass];\n\
             for i in 0..2 { sphere { center: (i, 0, 0), radius: 1, material: ms[i] } }"
        ),
        [Code::UnknownVariable]
    );
}

/// Compiles a file of the repository.
fn file_scene(rel: &str) -> Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    let text = std::fs::read_to_string(&path).unwrap();
    let (_, compiled) = rayq::compile_str(rel, &text);
    compiled.scene.unwrap_or_else(|| panic!("{rel} has errors"))
}

/// scenes/model1.scene, one loop colouring sphere I from `I % 3` with its material written in
/// place, renders the image of the three-loop version it replaced (kept as a fixture), pixel for
/// pixel once decoded to 8 bits; and its materials are the three of that version plus the floor.
#[test]
fn model1_in_one_loop_renders_as_in_three() {
    let mut one = file_scene("scenes/model1.scene");
    let mut three = file_scene("tests/fixtures/model1_three_loops.scene");
    assert_eq!(one.spheres.len(), 10);
    assert_eq!(one.materials.len(), 4, "floor and three distinct colours");
    for s in [&mut one, &mut three] {
        (s.settings.width, s.settings.height) = (480, 270);
    }
    let options = rayq::render::RenderOptions::default();
    let a = rayq::render::render_image(&one, &options).unwrap();
    let b = rayq::render::render_image(&three, &options).unwrap();
    let (a, b) = (a.to_rgb8(), b.to_rgb8());
    let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert_eq!(
        differing,
        0,
        "{differing} of {} channel bytes differ",
        a.len()
    );
    // The picture is not empty: the spheres and the floor show.
    assert!(a.iter().filter(|&&v| v > 40).count() > a.len() / 10);
}
