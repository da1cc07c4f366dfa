//! Checking: evaluates `let`, `for` and `if`, types every value, validates every block, and
//! collects every problem as a diagnostic. The result is a [`Checked`] program: evaluated, typed
//! records that still carry names and spans, for `lower` to turn into a `Scene`.
//!
//! The parts: [`scope`] (variables, and names that may be materials), [`eval`] (expressions),
//! [`block`] (properties against [`schema`]), [`materials`] (named, derived and written in
//! place), `warnings` (whole-scene checks), [`error`] (every problem and its wording) and
//! [`report`] (each once, with its loop iteration), and `declarations` (each declaration read
//! and kept as a checked record). This file walks the items and runs the loops within their
//! limits.

pub mod block;
mod declarations;
pub mod error;
pub mod eval;
pub mod materials;
mod points;
pub mod report;
pub mod schema;
pub mod scope;
pub mod value;
mod warnings;

use std::collections::HashMap;

use glam::DVec3;

use crate::check::error::CheckError;
use crate::check::eval::{Budget, CONSTANTS, Evaluator};
use crate::check::materials::{CheckedMaterial, Materials};
use crate::check::report::Reporter;
use crate::check::scope::{NameInfo, Names, Scope};
use crate::check::value::Value;
use crate::diag::Diagnostics;
use crate::limits::{
    MAX_ITERATIONS, MAX_LIGHTS, MAX_MATERIALS, MAX_OBJECTS, MAX_PLANES, MAX_STEPS,
};
use crate::scene::{Camera, Light, RenderSettings};
use crate::source::Span;
use crate::syntax::ast::{BlockKind, Expr, For, Ident, If, Item, ItemKind, Over};

/// Limits on what loops may generate, so that no scene makes the checker run or allocate
/// without bound.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Spheres, planes and lights, in all.
    pub max_objects: u64,
    /// Loop iterations and list elements, in all (so that loops generating nothing are
    /// bounded too).
    pub max_iterations: u64,
    /// Lights, in all.
    pub max_lights: u64,
    /// Planes, in all.
    pub max_planes: u64,
    /// Evaluation steps (items and expressions evaluated), in all.
    pub max_steps: u64,
    /// Distinct materials written in place, in all.
    pub max_materials: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_objects: MAX_OBJECTS,
            max_iterations: MAX_ITERATIONS,
            max_lights: MAX_LIGHTS,
            max_planes: MAX_PLANES,
            max_steps: MAX_STEPS,
            max_materials: MAX_MATERIALS,
        }
    }
}

/// Which material an object has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MaterialRef {
    /// A name's id, resolved when the file is done.
    Named(u32),
    /// A material written in place: its index in [`Checked::anonymous`].
    Anonymous(u32),
}

/// A sphere as checked: evaluated, with its material still a name.
#[derive(Clone, Debug)]
pub struct CheckedSphere {
    /// Centre.
    pub center: DVec3,
    /// Radius, positive.
    pub radius: f64,
    /// Its material, if it names one.
    pub material: Option<MaterialRef>,
}

/// A plane as checked.
#[derive(Clone, Debug)]
pub struct CheckedPlane {
    /// Unit normal.
    pub normal: DVec3,
    /// `normal · p = offset`.
    pub offset: f64,
    /// Its material, if it names one.
    pub material: Option<MaterialRef>,
    /// The `plane` keyword.
    pub span: Span,
}

/// The checked program: everything evaluated and valid, names and spans still attached.
#[derive(Debug, Default)]
pub struct Checked<'s> {
    /// The `render` block with defaults filled in, if there was one.
    pub settings: Option<RenderSettings>,
    /// The `camera` block, if there was one, with the span of its `eye` value.
    pub camera: Option<(Camera, Span)>,
    /// Declared materials in order, resolved.
    pub materials: Vec<CheckedMaterial<'s>>,
    /// The distinct materials written in place.
    pub anonymous: Vec<crate::scene::Material>,
    /// Spheres in order. Their spans are kept apart, in [`Checked::sphere_spans`], so that a
    /// checked sphere has the size of a lowered one and lowering reuses the vector in place
    /// instead of copying every record into a new one.
    pub spheres: Vec<CheckedSphere>,
    /// The `sphere` keyword of each of [`Checked::spheres`].
    pub sphere_spans: Vec<Span>,
    /// Planes in order.
    pub planes: Vec<CheckedPlane>,
    /// Lights in order, with the span of their `position` value (or keyword).
    pub lights: Vec<(Light, Span)>,
    /// The names that are not variables (material references and declarations), by id.
    pub names: Vec<NameInfo<'s>>,
}

/// Where an item stands: at the top level of the file, or inside a loop or an `if`.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Place {
    /// The file's top level.
    Top,
    /// Inside a `for` loop.
    Loop,
    /// Inside an `if`.
    If,
}

/// Walks the items of a file in order, evaluating and validating.
pub struct Checker<'s> {
    scope: Scope<'s>,
    names: Names<'s>,
    report: Reporter<'s>,
    out: Checked<'s>,
    materials: Materials<'s>,
    budget: Budget,
    objects: u64,
    max_objects: u64,
    max_lights: u64,
    max_planes: u64,
    max_materials: u64,
    first_item: Option<Span>,
    render_span: Option<Span>,
    /// A `light` was written, even if it had errors (so "no lights" stays quiet).
    saw_light: bool,
    /// Length of the source in bytes, for [`Checker::grow_spheres`] (0: unknown).
    source_len: usize,
    /// Unused variables, each once, in the order their scopes closed: reported at the end, as
    /// a variable offered as the fix for a misspelt name was meant and so is not unused.
    unused: Vec<(&'s str, Span)>,
    unused_seen: foldhash::HashSet<Span>,
    /// Spheres and planes that repeated the one before them: how many, and the first copy.
    copies: [(u64, Option<Span>); 2],
    /// The values each binding took, by the span of its name, when asked for
    /// ([`Checker::observe_bindings`]).
    observed: Option<HashMap<Span, Observed>>,
}

/// The values one `let` or loop variable took while the file was checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Observed {
    /// The first value.
    pub first: Value,
    /// The last value.
    pub last: Value,
    /// How many times it was bound (once for a top-level `let`).
    pub count: u64,
    /// Whether every value was the first.
    pub constant: bool,
}

impl<'s> Checker<'s> {
    /// A checker keeping up to `cap` errors and `cap` warnings.
    pub fn new(limits: Limits, cap: usize) -> Self {
        Checker {
            scope: Scope::new(CONSTANTS),
            names: Names::default(),
            report: Reporter::new(cap),
            out: Checked::default(),
            materials: Materials::default(),
            budget: Budget {
                iterations: limits.max_iterations,
                limit: limits.max_iterations,
                steps: limits.max_steps,
                step_limit: limits.max_steps,
                exhausted: false,
            },
            objects: 0,
            max_objects: limits.max_objects,
            max_lights: limits.max_lights,
            max_planes: limits.max_planes,
            max_materials: limits.max_materials,
            first_item: None,
            render_span: None,
            saw_light: false,
            source_len: 0,
            unused: Vec::new(),
            unused_seen: foldhash::HashSet::default(),
            observed: None,
            copies: [(0, None); 2],
        }
    }

    /// Records the values every binding takes from now on (for the language server's hover).
    pub fn observe_bindings(&mut self) {
        self.observed.get_or_insert_with(HashMap::default);
    }

    /// The values recorded since [`Checker::observe_bindings`], by the span of each name.
    pub fn take_observed(&mut self) -> HashMap<Span, Observed> {
        self.observed.take().unwrap_or_default()
    }

    /// Tells the checker how long the source is, so that it can size its output well
    /// (`Checker::grow_spheres`).
    pub fn expect_source_len(&mut self, len: usize) {
        self.source_len = len;
    }

    /// Checks a top-level item.
    pub fn check_item(&mut self, item: &Item<'s>) {
        if self.budget.exhausted {
            return;
        }
        self.first_item
            .get_or_insert(Span::at(item.span.start as usize));
        self.item(item, Place::Top);
    }

    /// Finishes: resolves materials and the names that are not variables, runs the whole-scene
    /// checks (not after syntax errors, where "no lights" may only mean the light failed to
    /// parse), and returns the checked program with the check diagnostics.
    pub fn finish(mut self, had_syntax_errors: bool) -> (Checked<'s>, Diagnostics) {
        let unused = self.scope.finish();
        self.report_unused(unused);
        self.materials.resolve(&mut self.names, &mut self.report);
        warnings::resolve_names(
            &mut self.names,
            &self.materials,
            &self.scope,
            &mut self.report,
        );
        for (name, span) in std::mem::take(&mut self.unused) {
            if !self.names.suggested.contains(name) {
                self.report.report(CheckError::UnusedVariable {
                    name: name.to_string(),
                    span,
                });
            }
        }
        self.out.materials = std::mem::take(&mut self.materials.named);
        self.out.anonymous = std::mem::take(&mut self.materials.anonymous);
        self.out.names = std::mem::take(&mut self.names.infos);
        for (what, (count, first)) in ["sphere", "plane"].into_iter().zip(self.copies) {
            if let Some(span) = first {
                self.report
                    .report(CheckError::DuplicateObjects { what, span, count });
            }
        }
        if !had_syntax_errors && !self.budget.exhausted {
            warnings::scene(
                &self.out,
                &self.names.suggested,
                self.first_item.unwrap_or_default(),
                self.saw_light,
                &mut self.report,
            );
        }
        (self.out, self.report.diags)
    }

    fn eval(&mut self) -> Evaluator<'_, 's> {
        Evaluator {
            scope: &mut self.scope,
            names: &mut self.names,
            report: &mut self.report,
            budget: &mut self.budget,
            quiet: false,
        }
    }

    fn report_unused(&mut self, unused: Vec<(&'s str, Span)>) {
        // Past a limit nothing more is evaluated, so a variable may only seem unused.
        if self.budget.exhausted {
            return;
        }
        for (name, span) in unused {
            if self.unused_seen.insert(span) {
                self.unused.push((name, span));
            }
        }
    }

    fn bind(&mut self, name: Ident<'s>, value: Option<Value>, is_loop: bool) {
        if let (Some(observed), Some(value)) = (&mut self.observed, &value) {
            observed
                .entry(name.span)
                .and_modify(|o| {
                    o.count += 1;
                    o.constant &= o.first == *value;
                    o.last = value.clone();
                })
                .or_insert_with(|| Observed {
                    first: value.clone(),
                    last: value.clone(),
                    count: 1,
                    constant: true,
                });
        }
        if let Err(earlier) = self.scope.bind(name, value, is_loop) {
            self.report.report(CheckError::DuplicateVariable {
                name: name.name.to_string(),
                span: name.span,
                earlier,
            });
        }
    }

    // ----- items -----

    fn item(&mut self, item: &Item<'s>, place: Place) {
        if !self.budget.step(item.span, &mut self.report) {
            return;
        }
        match &item.kind {
            ItemKind::Block(block) => match block.kind {
                BlockKind::Render => {
                    if self.allowed_here(block.keyword, "render", place) {
                        self.render(block);
                    }
                }
                BlockKind::Camera => {
                    if self.allowed_here(block.keyword, "camera", place) {
                        self.camera(block);
                    }
                }
                BlockKind::Sphere => self.sphere(block),
                BlockKind::Plane => self.plane(block),
                BlockKind::Material | BlockKind::Light => {}
            },
            ItemKind::Material { name, base, block } => {
                let allowed = self.allowed_here(block.keyword, "material", place);
                // A misplaced material is still declared (once), so its uses do not also
                // report it unknown.
                let id = self.names.intern(name.name);
                if allowed || self.names.material(id).is_none() {
                    self.material(*name, *base, block);
                }
            }
            ItemKind::Light { kind, block } => self.light(*kind, block),
            ItemKind::Let { name, value } => {
                // A failed value poisons the name, so its uses report nothing more.
                let value = self.eval().eval(value);
                self.bind(*name, value, false);
            }
            ItemKind::For(for_loop) => self.for_loop(for_loop, item.span),
            ItemKind::If(conditional) => self.conditional(conditional),
            ItemKind::Error => {}
        }
    }

    /// `render`, `camera` and `material` are global: only at the top level.
    fn allowed_here(&mut self, keyword: Span, what: &'static str, place: Place) -> bool {
        if place != Place::Top {
            self.report.report(CheckError::MisplacedItem {
                keyword: what,
                span: keyword,
                in_if: place == Place::If,
            });
        }
        place == Place::Top
    }

    /// Runs items in a scope of their own.
    fn body(&mut self, items: &[Item<'s>], place: Place) {
        for item in items {
            self.item(item, place);
            if self.budget.exhausted {
                break;
            }
        }
    }

    /// `if`: the items of the branch the condition picks. The other branch is not checked, as
    /// the body of a loop that runs zero times is not.
    fn conditional(&mut self, i: &If<'s>) {
        let Some(holds) = self.eval().condition(&i.cond) else {
            return;
        };
        let items = if holds {
            Some(&i.then)
        } else {
            i.otherwise.as_ref()
        };
        if let Some(items) = items {
            self.scope.push();
            self.body(items, Place::If);
            let unused = self.scope.pop();
            self.report_unused(unused);
        }
    }

    fn for_loop(&mut self, f: &For<'s>, span: Span) {
        let header = Span::new(span.start as usize, f.over.span().end as usize);
        let values: Vec<Value> = match &f.over {
            Over::Range(start, end) => {
                let start = self.bound(start, "the start of a range");
                let end = self.bound(end, "the end of a range");
                let (Some(start), Some(end)) = (start, end) else {
                    return;
                };
                if end <= start {
                    self.report.report(CheckError::EmptyRange {
                        span: f.over.span(),
                        start,
                        end,
                    });
                    return;
                }
                let count = (i128::from(end) - i128::from(start)).min(i128::from(u64::MAX)) as u64;
                if !self.loop_fits(f, count, header) {
                    return;
                }
                return self.iterate(f, header, (start..end).map(|i| Value::Number(i as f64)));
            }
            Over::List(list) => match self.eval().eval(list) {
                Some(Value::List(items)) => items.to_vec(),
                Some(other) => {
                    self.report.report(CheckError::NotAList {
                        found: other.ty(),
                        span: list.span,
                        need: "a `for` runs over a range `a..b` or a list",
                    });
                    return;
                }
                None => return,
            },
        };
        if self.loop_fits(f, values.len() as u64, header) {
            self.iterate(f, header, values.into_iter());
        }
    }

    /// Whether a loop of `count` iterations fits the limits, refused before a single iteration
    /// runs: its iterations, and its iterations × the objects directly in its body.
    fn loop_fits(&mut self, f: &For<'s>, count: u64, header: Span) -> bool {
        let direct_objects = f
            .body
            .iter()
            .filter(|i| {
                matches!(&i.kind, ItemKind::Light { .. })
                    || matches!(&i.kind, ItemKind::Block(b) if matches!(b.kind, BlockKind::Sphere | BlockKind::Plane))
            })
            .count() as u64;
        let objects = self
            .objects
            .saturating_add(count.saturating_mul(direct_objects));
        if objects > self.max_objects {
            let what = format!("bring the scene to {objects} objects");
            self.limit_hit(header, what, self.max_objects);
            return false;
        }
        if count > self.budget.iterations {
            let total = (self.budget.limit - self.budget.iterations).saturating_add(count);
            let what = format!("bring the loops to {total} iterations");
            self.limit_hit(header, what, self.budget.limit);
            return false;
        }
        true
    }

    fn iterate(&mut self, f: &For<'s>, header: Span, values: impl Iterator<Item = Value>) {
        for value in values {
            if self.budget.exhausted {
                return;
            }
            self.budget.iterations = self.budget.iterations.saturating_sub(1);
            let failures = self.report.failures;
            self.scope.push();
            self.bind(f.var, Some(value.clone()), true);
            self.report.loops.push((f.var.name, value));
            self.body(&f.body, Place::Loop);
            self.report.loops.pop();
            let unused = self.scope.pop();
            self.report_unused(unused);
            // A body that failed once is not run again: its errors are reported (with the
            // iteration that failed), and running on would only cost time.
            if self.report.failures > failures {
                return;
            }
            if self.objects > self.max_objects {
                let what = "generate more objects than allowed".to_string();
                self.limit_hit(header, what, self.max_objects);
                return;
            }
        }
    }

    fn limit_hit(&mut self, span: Span, what: String, limit: u64) {
        self.stop(CheckError::LoopOverLimit { span, what, limit });
    }

    /// Checking stops at a limit (or out of memory): nothing more is evaluated, the file's
    /// errors so far stand, and the problem is about the whole scene, so it gets no iteration
    /// note.
    fn stop(&mut self, problem: CheckError) {
        self.budget.exhausted = true;
        self.report.loops.clear();
        self.report.report(problem);
    }

    /// Counts one object against the limit (loops are refused before they run; this catches
    /// objects written out one by one).
    fn count_object(&mut self, at: Span) {
        self.objects += 1;
        if self.objects > self.max_objects && self.report.loops.is_empty() {
            self.budget.exhausted = true;
            self.report.report(CheckError::ObjectOverLimit {
                span: at,
                limit: self.max_objects,
            });
        }
    }

    /// A whole number for a range bound. Bounds past 2^63 saturate: such a loop is refused by
    /// the iteration limit before it runs.
    fn bound(&mut self, expr: &Expr<'s>, what: &'static str) -> Option<i64> {
        let value = self.eval().eval(expr)?;
        let x = match value {
            Value::Number(x) => x,
            Value::Name(id) => {
                self.eval().not_a_value(id, expr.span);
                return None;
            }
            other => {
                self.report.report(CheckError::RangeBoundNotNumber {
                    what,
                    found: other.ty(),
                    span: expr.span,
                });
                return None;
            }
        };
        if x.fract() != 0.0 {
            self.report.report(CheckError::BoundNotInteger {
                what,
                found: x,
                span: expr.span,
            });
            return None;
        }
        Some(x as i64)
    }
}
