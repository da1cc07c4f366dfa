//! What can only be said when the whole file has been read: which names were materials and which
//! were mistakes, and the whole-scene warnings (unused materials, no lights, no camera, a light
//! or the eye inside an opaque sphere).

use std::collections::HashSet;

use glam::DVec3;

use crate::check::Checked;
use crate::check::error::CheckError;
use crate::check::report::Reporter;
use crate::check::scope::Names;
use crate::diag::closest;
use crate::scene::LightKind;
use crate::source::Span;

/// Reports the names that are not variables and turned out not to be materials either, and
/// the materials used where a value was needed. In source order, after the other errors.
pub fn resolve_names<'s>(names: &mut Names<'s>, checked: &Checked<'s>, report: &mut Reporter<'s>) {
    let declared: Vec<&'s str> = checked.materials.iter().map(|m| m.name.name).collect();
    let mut found: Vec<(CheckError, Option<String>)> = Vec::new();
    for info in names.infos.iter().filter(|n| n.material.is_none()) {
        if let Some((span, variable)) = info.bound_by_let {
            // `let r = raduis;`: the mistake is where it is written, once.
            let suggestion = variable.or_else(|| closest(info.text, declared.iter().copied()));
            found.push((
                CheckError::UnknownVariable {
                    name: info.text.to_string(),
                    span,
                    suggestion: suggestion.map(String::from),
                    in_let: true,
                },
                None,
            ));
        } else if let Some(span) = info.first_use {
            let best = closest(info.text, declared.iter().copied());
            if let Some(best) = best {
                names.suggested.insert(best);
            }
            found.push((
                CheckError::UnknownMaterial {
                    name: info.text.to_string(),
                    span,
                    suggestion: best.map(String::from),
                },
                None,
            ));
        }
    }
    for use_ in &names.not_values {
        let info = &names.infos[use_.id as usize];
        let problem = if info.material.is_some() {
            CheckError::MaterialNotValue {
                name: info.text.to_string(),
                span: use_.span,
            }
        } else if info.bound_by_let.is_some() {
            // Reported at the `let` that bound it.
            continue;
        } else {
            CheckError::UnknownVariable {
                name: info.text.to_string(),
                span: use_.span,
                suggestion: use_.suggestion.map(String::from),
                in_let: false,
            }
        };
        found.push((problem, use_.note.clone()));
    }
    found.sort_by_key(|(problem, _)| problem.diag().primary_span().map(|s| s.start));
    for (problem, note) in found {
        report.report_with(problem, note);
    }
}

/// The whole-scene warnings.
pub fn scene(
    checked: &Checked<'_>,
    suggested: &HashSet<&str>,
    first_item: Span,
    saw_light: bool,
    report: &mut Reporter<'_>,
) {
    // A material named by any object is used, even by one dropped for another mistake.
    let mut used = vec![false; checked.materials.len()];
    for name in checked.names.iter().filter(|n| n.first_use.is_some()) {
        if let Some(index) = name.material {
            used[index as usize] = true;
        }
    }
    for (m, used) in checked.materials.iter().zip(used) {
        let name = m.name.name;
        if !used && !name.starts_with('_') && !suggested.contains(name) {
            report.report(CheckError::UnusedMaterial {
                name: name.to_string(),
                span: m.name.span,
            });
        }
    }
    let has_objects = !checked.spheres.is_empty() || !checked.planes.is_empty();
    if !saw_light && has_objects {
        let span = checked
            .sphere_spans
            .first()
            .copied()
            .or(checked.planes.first().map(|p| p.span))
            .unwrap_or(first_item);
        report.report(CheckError::NoLights { span });
    }
    // The eye and every positional light, tested against the spheres in one pass.
    let eye = checked
        .camera
        .as_ref()
        .map(|(camera, span)| (camera.eye, *span));
    let lights: Vec<(DVec3, Span)> = checked
        .lights
        .iter()
        .filter_map(|(light, span)| match light.kind {
            LightKind::Point { position, .. } | LightKind::Spot { position, .. } => {
                Some((position, *span))
            }
            LightKind::Directional { .. } => None,
        })
        .collect();
    let points: Vec<DVec3> = eye.iter().chain(&lights).map(|(p, _)| *p).collect();
    let mut inside = opaque_spheres_containing(checked, &points).into_iter();
    match eye {
        None if has_objects => report.report(CheckError::NoCamera { span: first_item }),
        Some((eye, span)) => {
            if let Some(sphere) = inside.next().flatten() {
                report.report(CheckError::EyeInsideObject { span, eye, sphere });
            }
        }
        None => {}
    }
    for ((position, span), sphere) in lights.into_iter().zip(inside) {
        if let Some(sphere) = sphere {
            report.report(CheckError::LightInsideObject {
                span,
                position,
                sphere,
            });
        }
    }
}

/// For each point, the first opaque sphere that contains it: one pass over the spheres for all
/// the points.
fn opaque_spheres_containing(checked: &Checked<'_>, points: &[DVec3]) -> Vec<Option<Span>> {
    let mut found = vec![None; points.len()];
    let mut left = points.len();
    for (s, &span) in checked.spheres.iter().zip(&checked.sphere_spans) {
        if left == 0 {
            break;
        }
        let opaque = match s
            .material
            .and_then(|id| checked.names[id as usize].material)
        {
            Some(index) => checked.materials[index as usize].material.transparency == 0.0,
            None => true,
        };
        if !opaque {
            continue;
        }
        for (p, f) in points.iter().zip(&mut found) {
            if f.is_none() && (*p - s.center).length() < s.radius {
                *f = Some(span);
                left -= 1;
            }
        }
    }
    found
}
