//! Lowering: the checked program to a render-ready [`Scene`]. Resolves material names (and
//! materials written in place) to indices, fills in the default camera and settings, and drops
//! every name and span.
//!
//! Lowering cannot fail: `check` has already rejected everything that would make the scene
//! invalid, so this is only a change of representation.

use crate::check::{Checked, MaterialRef};
use crate::scene::{Material, Plane, Scene, Sphere};

// Lowering the spheres reuses their vector only if the two records have one size and alignment.
const _: () = assert!(
    size_of::<crate::check::CheckedSphere>() == size_of::<Sphere>()
        && align_of::<crate::check::CheckedSphere>() == align_of::<Sphere>()
);

/// Builds the scene from a program that checked without errors.
pub fn lower(checked: Checked<'_>) -> Scene {
    // The named materials, then the distinct ones written in place.
    let named = checked.materials.len() as u32;
    let mut materials: Vec<Material> = checked.materials.into_iter().map(|m| m.material).collect();
    materials.extend(checked.anonymous);
    // Objects that name no material get OpenGL's default one, appended only if needed.
    let mut default_index = None;
    let names = checked.names;
    let mut resolve = |material: Option<MaterialRef>| -> u32 {
        let index = match material {
            Some(MaterialRef::Named(id)) => names.get(id as usize).and_then(|n| n.material),
            Some(MaterialRef::Anonymous(index)) => Some(named + index),
            None => None,
        };
        match index {
            Some(index) => index,
            None => *default_index.get_or_insert_with(|| {
                materials.push(Material::default());
                (materials.len() - 1) as u32
            }),
        }
    };
    // In place: a checked sphere has a lowered sphere's size (`Checked::spheres`).
    let spheres = checked
        .spheres
        .into_iter()
        .map(|s| Sphere {
            center: s.center,
            radius: s.radius,
            material: resolve(s.material),
        })
        .collect();
    let planes = checked
        .planes
        .into_iter()
        .map(|p| Plane {
            normal: p.normal,
            offset: p.offset,
            material: resolve(p.material),
        })
        .collect();
    Scene {
        settings: checked.settings.unwrap_or_default(),
        camera: checked.camera.map(|(camera, _)| camera).unwrap_or_default(),
        materials,
        spheres,
        planes,
        lights: checked.lights.into_iter().map(|(light, _)| light).collect(),
    }
}
