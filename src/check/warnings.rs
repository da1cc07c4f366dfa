//! What can only be said when the whole file has been read: which names were materials and which
//! were mistakes, and the whole-scene warnings (unused materials, no lights, no camera, a light
//! or the eye inside an opaque sphere).

use std::collections::HashSet;

use glam::DVec3;

use crate::check::error::CheckError;
use crate::check::materials::Materials;
use crate::check::points::PointTree;
use crate::check::report::Reporter;
use crate::check::scope::{Names, Scope};
use crate::check::{Checked, MaterialRef};
use crate::diag::closest;
use crate::scene::LightKind;
use crate::source::Span;

/// Reports the names that are not variables and turned out not to be materials either — once
/// each, where first written — and the materials used where a value was needed. In source
/// order, after the other errors.
pub fn resolve_names<'s>(
    names: &mut Names<'s>,
    materials: &Materials<'s>,
    variables: &Scope<'s>,
    report: &mut Reporter<'s>,
) {
    let declared: Vec<&'s str> = materials.named.iter().map(|m| m.name.name).collect();
    // Where a name is used in arithmetic it could only have been a variable.
    let as_values: HashSet<Span> = names.not_values.iter().map(|u| u.span).collect();
    let mut found: Vec<(Span, CheckError, Option<String>)> = Vec::new();
    // Suggestions are worked out only for what will be shown: the problems are reported in
    // source order, and only the first `room` of them are kept. (Each suggestion scans every
    // name, so working them all out would cost names × mistakes.)
    let mut starts: Vec<u32> = names
        .infos
        .iter()
        .filter(|n| n.material.is_none())
        .filter_map(|n| n.first_mention.map(|s| s.start))
        .chain(
            names
                .not_values
                .iter()
                .filter(|u| names.infos[u.id as usize].material.is_some())
                .map(|u| u.span.start),
        )
        .collect();
    let room = report.room();
    let last_shown = if room == 0 || starts.is_empty() {
        None
    } else {
        let k = (room - 1).min(starts.len() - 1);
        Some(*starts.select_nth_unstable(k).1)
    };
    for info in names.infos.iter().filter(|n| n.material.is_none()) {
        let Some(span) = info.first_mention else {
            continue;
        };
        let shown = last_shown.is_some_and(|last| span.start <= last);
        let material = shown
            .then(|| closest(info.text, declared.iter().copied()))
            .flatten();
        // A name bound somewhere else in the file: in a scope that has closed, or later.
        let elsewhere = variables
            .ever_bound()
            .find(|&(name, _)| name == info.text)
            .map(|(_, at)| at);
        let variable = (shown && elsewhere.is_none())
            .then(|| closest(info.text, variables.ever_bound().map(|(name, _)| name)))
            .flatten();
        let problem = if info.mentioned_as_material {
            if let Some(best) = material {
                names.suggested.insert(best);
            }
            CheckError::UnknownMaterial {
                name: info.text.to_string(),
                span,
                suggestion: material.map(String::from),
            }
        } else {
            // The name offered was meant, so it is not reported unused.
            let suggestion = variable.or(material);
            names.suggested.extend(suggestion);
            CheckError::UnknownVariable {
                name: info.text.to_string(),
                span,
                suggestion: suggestion.map(String::from),
                elsewhere: elsewhere.map(|at| (at, info.bound_before)),
                could_be_material: !as_values.contains(&span),
            }
        };
        found.push((span, problem, None));
    }
    for use_ in &names.not_values {
        let info = &names.infos[use_.id as usize];
        // An unknown name was reported where first written.
        if info.material.is_some() {
            let problem = CheckError::MaterialNotValue {
                name: format!("`{}`", info.text),
                span: use_.span,
            };
            found.push((use_.span, problem, use_.note.clone()));
        }
    }
    found.sort_by_key(|(span, _, _)| span.start);
    for (_, problem, note) in found {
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
    // A material named by any object (or as another's base) is used, even by an object
    // dropped for another mistake.
    let mut used = vec![false; checked.materials.len()];
    for name in checked.names.iter().filter(|n| n.used) {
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

/// Up to this many points (the eye and a few lights, as most scenes have), each sphere tests
/// them all; past it, a k-d tree of them answers in logarithmic time.
const FEW_POINTS: usize = 16;

/// For each point, the first opaque sphere that contains it: one pass over the spheres, each
/// testing the points not found yet (through a k-d tree when there are many).
fn opaque_spheres_containing(checked: &Checked<'_>, points: &[DVec3]) -> Vec<Option<Span>> {
    let mut found = vec![None; points.len()];
    let mut tree = (points.len() > FEW_POINTS).then(|| PointTree::new(points));
    let mut left = points.len();
    for (s, &span) in checked.spheres.iter().zip(&checked.sphere_spans) {
        if left == 0 || tree.as_ref().is_some_and(PointTree::all_found) {
            break;
        }
        let transparency = match s.material {
            Some(MaterialRef::Named(id)) => {
                checked.names[id as usize].material.map_or(0.0, |index| {
                    checked.materials[index as usize].material.transparency
                })
            }
            Some(MaterialRef::Anonymous(index)) => checked.anonymous[index as usize].transparency,
            None => 0.0,
        };
        if transparency != 0.0 {
            continue;
        }
        match &mut tree {
            Some(tree) => tree.take_inside(s.center, s.radius, &mut |i| found[i] = Some(span)),
            None => {
                for (p, f) in points.iter().zip(&mut found) {
                    if f.is_none() && (*p - s.center).length() < s.radius {
                        *f = Some(span);
                        left -= 1;
                    }
                }
            }
        }
    }
    found
}
