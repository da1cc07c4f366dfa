//! Checking: evaluates `let` and `for`, types every value, validates every block, and collects
//! every problem as a diagnostic. The result is a [`Checked`] program: evaluated, typed records
//! that still carry names and spans, for `lower` to turn into a `Scene`.
//!
//! The parts: [`scope`] (variables, and names that may be materials), [`eval`] (expressions),
//! [`block`] (properties against [`schema`]), [`warnings`] (whole-scene checks), [`error`] (every
//! problem and its wording) and [`report`] (each once, with its loop iteration). This file walks
//! the items, runs the loops within their limits and keeps the checked records.

pub mod block;
pub mod error;
pub mod eval;
pub mod report;
pub mod schema;
pub mod scope;
pub mod value;
mod warnings;

use glam::DVec3;

use crate::check::error::CheckError;
use crate::check::eval::{CONSTANTS, Evaluator};
use crate::check::report::Reporter;
use crate::check::schema::{MaterialRef, PlaneBlock, RenderBlock, SphereBlock};
use crate::check::scope::{NameInfo, Names, Scope};
use crate::check::value::Value;
use crate::diag::{Diagnostics, closest};
use crate::limits::{MAX_ITERATIONS, MAX_OBJECTS};
use crate::scene::{Camera, Light, Material, RenderSettings};
use crate::source::Span;
use crate::syntax::ast::{Block, BlockKind, Expr, ExprKind, For, Ident, Item, ItemKind};

/// Limits on what loops may generate, so that no scene makes the checker run or allocate
/// without bound.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Spheres, planes and lights, in all.
    pub max_objects: u64,
    /// Loop iterations, in all (so that loops generating nothing are bounded too).
    pub max_iterations: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_objects: MAX_OBJECTS,
            max_iterations: MAX_ITERATIONS,
        }
    }
}

/// A sphere as checked: evaluated, with its material still a name.
#[derive(Clone, Debug)]
pub struct CheckedSphere {
    /// Centre.
    pub center: DVec3,
    /// Radius, positive.
    pub radius: f64,
    /// Name id of its material, if it names one.
    pub material: Option<MaterialRef>,
}

/// A plane as checked.
#[derive(Clone, Debug)]
pub struct CheckedPlane {
    /// Unit normal.
    pub normal: DVec3,
    /// `normal · p = offset`.
    pub offset: f64,
    /// Name id of its material, if it names one.
    pub material: Option<MaterialRef>,
    /// The `plane` keyword.
    pub span: Span,
}

/// A declared material.
#[derive(Clone, Debug)]
pub struct CheckedMaterial<'s> {
    /// Its name as declared.
    pub name: Ident<'s>,
    /// Its properties with defaults filled in.
    pub material: Material,
}

/// The checked program: everything evaluated and valid, names and spans still attached.
#[derive(Debug, Default)]
pub struct Checked<'s> {
    /// The `render` block with defaults filled in, if there was one.
    pub settings: Option<RenderSettings>,
    /// The `camera` block, if there was one, with the span of its `eye` value.
    pub camera: Option<(Camera, Span)>,
    /// Declared materials in order.
    pub materials: Vec<CheckedMaterial<'s>>,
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

/// How many objects and iterations are left.
struct Budget {
    limits: Limits,
    objects: u64,
    iterations: u64,
    /// Set once a limit is hit: nothing more is evaluated.
    exhausted: bool,
}

/// Walks the items of a file in order, evaluating and validating.
pub struct Checker<'s> {
    scope: Scope<'s>,
    names: Names<'s>,
    report: Reporter<'s>,
    out: Checked<'s>,
    budget: Budget,
    first_item: Option<Span>,
    render_span: Option<Span>,
    /// A `light` was written, even if it had errors (so "no lights" stays quiet).
    saw_light: bool,
    /// Length of the source in bytes, for [`Checker::grow_spheres`] (0: unknown).
    source_len: usize,
}

impl<'s> Checker<'s> {
    /// A checker keeping up to `cap` errors and `cap` warnings.
    pub fn new(limits: Limits, cap: usize) -> Self {
        Checker {
            scope: Scope::new(CONSTANTS),
            names: Names::default(),
            report: Reporter::new(cap),
            out: Checked::default(),
            budget: Budget {
                limits,
                objects: 0,
                iterations: 0,
                exhausted: false,
            },
            first_item: None,
            render_span: None,
            saw_light: false,
            source_len: 0,
        }
    }

    /// Tells the checker how long the source is, so that it can size its output well
    /// ([`Checker::grow_spheres`]).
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
        self.item(item, true);
    }

    /// Finishes: resolves the names that are not variables, runs the whole-scene checks (not
    /// after syntax errors, where "no lights" may only mean the light failed to parse), and
    /// returns the checked program with the check diagnostics.
    pub fn finish(mut self, had_syntax_errors: bool) -> (Checked<'s>, Diagnostics) {
        let unused = self.scope.finish();
        self.report_unused(unused);
        warnings::resolve_names(&mut self.names, &self.out, &mut self.report);
        self.out.names = std::mem::take(&mut self.names.infos);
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
        }
    }

    fn report_unused(&mut self, unused: Vec<(&'s str, Span)>) {
        for (name, span) in unused {
            self.report.report(CheckError::UnusedVariable {
                name: name.to_string(),
                span,
            });
        }
    }

    fn bind(&mut self, name: Ident<'s>, value: Option<Value>, is_loop: bool) {
        if let Err(earlier) = self.scope.bind(name, value, is_loop) {
            self.report.report(CheckError::DuplicateVariable {
                name: name.name.to_string(),
                span: name.span,
                earlier,
            });
        }
    }

    // ----- items -----

    fn item(&mut self, item: &Item<'s>, top_level: bool) {
        match &item.kind {
            ItemKind::Block(block) => match block.kind {
                BlockKind::Render => {
                    if self.allowed_here(block.keyword, "render", top_level) {
                        self.render(block);
                    }
                }
                BlockKind::Camera => {
                    if self.allowed_here(block.keyword, "camera", top_level) {
                        self.camera(block);
                    }
                }
                BlockKind::Sphere => self.sphere(block),
                BlockKind::Plane => self.plane(block),
                BlockKind::Material | BlockKind::Light => {}
            },
            ItemKind::Material { name, block } => {
                let allowed = self.allowed_here(block.keyword, "material", top_level);
                // A misplaced material is still declared (once), so its uses do not also
                // report it unknown.
                let id = self.names.intern(name.name);
                if allowed || self.names.material(id).is_none() {
                    self.material(*name, block);
                }
            }
            ItemKind::Light { kind, block } => self.light(*kind, block),
            ItemKind::Let { name, value } => self.let_item(*name, value),
            ItemKind::For(for_loop) => self.for_loop(for_loop, item.span),
            ItemKind::Error => {}
        }
    }

    /// `let NAME = EXPR;`: a failed value poisons the name, so its uses report nothing more.
    fn let_item(&mut self, name: Ident<'s>, value: &Expr<'s>) {
        let evaluated = self.eval().eval(value);
        // A bare name that is no variable: a material, or a mistake. Which is known when
        // the file is done; a mistake is reported here, where it is written.
        if let (Some(Value::Name(id)), ExprKind::Name(text)) = (evaluated, &value.kind)
            && self.names.material(id).is_none()
        {
            let suggestion = self.scope.closest(text);
            self.names.bind_by_let(id, value.span, suggestion);
        }
        self.bind(name, evaluated, false);
    }

    /// `render`, `camera` and `material` are global: only at the top level.
    fn allowed_here(&mut self, keyword: Span, what: &'static str, top_level: bool) -> bool {
        if !top_level {
            self.report.report(CheckError::MisplacedItem {
                keyword: what,
                span: keyword,
            });
        }
        top_level
    }

    fn for_loop(&mut self, f: &For<'s>, span: Span) {
        let header = Span::new(span.start as usize, f.end.span.end as usize);
        let start = self.bound(&f.start, "the start of a range");
        let end = self.bound(&f.end, "the end of a range");
        let (Some(start), Some(end)) = (start, end) else {
            return;
        };
        if end <= start {
            self.report.report(CheckError::EmptyRange {
                span: f.start.span.to(f.end.span),
                start,
                end,
            });
            return;
        }
        let count = (i128::from(end) - i128::from(start)).min(i128::from(u64::MAX)) as u64;
        // Refuse loops that cannot fit before running a single iteration.
        let direct_objects = f
            .body
            .iter()
            .filter(|i| {
                matches!(&i.kind, ItemKind::Light { .. })
                    || matches!(&i.kind, ItemKind::Block(b) if matches!(b.kind, BlockKind::Sphere | BlockKind::Plane))
            })
            .count() as u64;
        let limits = self.budget.limits;
        let objects = self
            .budget
            .objects
            .saturating_add(count.saturating_mul(direct_objects));
        let iterations = self.budget.iterations.saturating_add(count);
        if objects > limits.max_objects {
            let what = format!("bring the scene to {objects} objects");
            self.limit_hit(header, what, limits.max_objects);
            return;
        }
        if iterations > limits.max_iterations {
            let what = format!("bring the loops to {iterations} iterations");
            self.limit_hit(header, what, limits.max_iterations);
            return;
        }
        for i in start..end {
            if self.budget.exhausted {
                return;
            }
            self.budget.iterations += 1;
            self.scope.push();
            self.bind(f.var, Some(Value::Number(i as f64)), true);
            self.report.loops.push((f.var.name, i as f64));
            for item in &f.body {
                self.item(item, false);
                if self.budget.exhausted {
                    break;
                }
            }
            self.report.loops.pop();
            let unused = self.scope.pop();
            self.report_unused(unused);
            if self.budget.objects > limits.max_objects {
                let what = "generate more objects than allowed".to_string();
                self.limit_hit(header, what, limits.max_objects);
                return;
            }
            if self.budget.iterations > limits.max_iterations {
                let what = "run more iterations than allowed".to_string();
                self.limit_hit(header, what, limits.max_iterations);
                return;
            }
        }
    }

    fn limit_hit(&mut self, span: Span, what: String, limit: u64) {
        self.budget.exhausted = true;
        self.report.loops.clear();
        self.report
            .report(CheckError::LoopOverLimit { span, what, limit });
    }

    /// Counts one object against the limit (loops are refused before they run; this catches
    /// objects written out one by one).
    fn count_object(&mut self, at: Span) {
        self.budget.objects += 1;
        let limit = self.budget.limits.max_objects;
        if self.budget.objects > limit && self.report.loops.is_empty() {
            self.budget.exhausted = true;
            self.report
                .report(CheckError::ObjectOverLimit { span: at, limit });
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

    // ----- blocks -----

    fn render(&mut self, block: &Block<'s>) {
        if let Some(earlier) = self.render_span {
            self.duplicate_block(block.keyword, earlier, "render");
            return;
        }
        self.render_span = Some(block.keyword);
        let read = self
            .eval()
            .block(block, &schema::RENDER, "`render`")
            .and_then(|slots| RenderBlock::read(&slots));
        // A faulty block keeps the defaults, so the rest is checked as if it were fine.
        let settings = match read {
            Some(b) => RenderSettings {
                width: b.width,
                height: b.height,
                samples: b.samples,
                max_depth: b.max_depth,
                cutoff: b.cutoff,
                epsilon: b.epsilon,
                background: b.background,
                ambient: b.ambient,
                lighting: b.lighting,
                shadows: b.shadows,
                reflections: b.reflections,
                refractions: b.refractions,
            },
            None => RenderSettings::default(),
        };
        self.out.settings = Some(settings);
    }

    fn duplicate_block(&mut self, span: Span, earlier: Span, keyword: &'static str) {
        self.report.report(CheckError::DuplicateBlock {
            keyword,
            span,
            earlier,
        });
    }

    fn camera(&mut self, block: &Block<'s>) {
        if let Some((_, earlier)) = self.out.camera {
            self.duplicate_block(block.keyword, earlier, "camera");
            return;
        }
        let read = self
            .eval()
            .block(block, &schema::CAMERA, "`camera`")
            .and_then(|slots| schema::CameraBlock::read(&slots));
        let Some(b) = read else {
            // Remember that there is a camera so "no camera" is not reported too.
            self.out.camera = Some((Camera::default(), block.keyword));
            return;
        };
        let camera = block::camera(&b, block.keyword, &mut self.report);
        let eye = b.at.eye.map_or(block.keyword, |at| at.value);
        self.out.camera = Some((camera, eye));
    }

    fn material(&mut self, name: Ident<'s>, block: &Block<'s>) {
        let id = self.names.intern(name.name);
        if let Some(index) = self.names.material(id) {
            let earlier = self.out.materials[index as usize].name.span;
            self.report.report(CheckError::DuplicateMaterial {
                name: name.name.to_string(),
                span: name.span,
                earlier,
            });
            return;
        }
        let what = format!("material `{}`", name.name);
        let read = self
            .eval()
            .block(block, &schema::MATERIAL, &what)
            .and_then(|slots| schema::MaterialBlock::read(&slots));
        let material = match read {
            Some(b) => block::material(&b, block.keyword, &mut self.report),
            None => Material::default(),
        };
        // Declared even if its properties had errors, so uses do not also report it unknown.
        let index = self.out.materials.len() as u32;
        self.out.materials.push(CheckedMaterial { name, material });
        self.names.infos[id as usize].material = Some(index);
    }

    fn light(&mut self, kind: Ident<'s>, block: &Block<'s>) {
        self.saw_light = true;
        let Some(&(kind_name, schema)) = schema::LIGHT_KINDS.iter().find(|(k, _)| *k == kind.name)
        else {
            self.report.report(CheckError::UnknownLightKind {
                name: kind.name.to_string(),
                span: kind.span,
                suggestion: closest(kind.name, schema::LIGHT_KINDS.iter().map(|(k, _)| *k)),
            });
            return;
        };
        let what = format!("`light {kind_name}`");
        let Some(slots) = self.eval().block(block, &schema, &what) else {
            return;
        };
        let keyword = block.keyword;
        let Some((light, at)) = block::light(kind_name, &slots, keyword, &mut self.report) else {
            return;
        };
        self.count_object(keyword);
        let at = at.map_or(keyword, |at| at.value);
        self.out.lights.push((light, at));
    }

    fn sphere(&mut self, block: &Block<'s>) {
        let read = self
            .eval()
            .block(block, &schema::SPHERE, "`sphere`")
            .and_then(|slots| SphereBlock::read(&slots));
        let Some(b) = read else {
            return;
        };
        self.count_object(block.keyword);
        if self.out.spheres.len() == self.out.spheres.capacity() {
            self.grow_spheres(block.keyword.end as usize);
        }
        self.out.spheres.push(CheckedSphere {
            center: b.center,
            radius: b.radius,
            material: b.material,
        });
        self.out.sphere_spans.push(block.keyword);
    }

    /// Makes room for more spheres when the vector is full, the sphere being checked ending at
    /// byte `at`. Doubling leaves each outgrown block behind, and the allocator keeps freed
    /// memory a while, so once a sixteenth of the file is behind, the vector grows to the count
    /// projected from how far into the file this sphere is (5% over, and at most 17 times its
    /// length, since `at` is at least a sixteenth): a file of spheres allocates its final
    /// block once. An overestimate costs address space, not memory: pages never written are
    /// never resident. Before that, in loops, and wherever the projection is short, it doubles.
    fn grow_spheres(&mut self, at: usize) {
        let len = self.out.spheres.len();
        // Inside a loop `at` stays put while the count grows: no projection there.
        let projected =
            if at > 0 && self.report.loops.is_empty() && at.saturating_mul(16) >= self.source_len {
                (len as f64 * self.source_len as f64 / at as f64 * 1.05) as usize
            } else {
                0
            };
        let target = projected.max(2 * len).max(16);
        self.out.spheres.reserve_exact(target - len);
        self.out.sphere_spans.reserve_exact(target - len);
    }

    fn plane(&mut self, block: &Block<'s>) {
        let read = self
            .eval()
            .block(block, &schema::PLANE, "`plane`")
            .and_then(|slots| PlaneBlock::read(&slots));
        let Some(b) = read else {
            return;
        };
        let Some((normal, offset)) = block::plane(&b, block.keyword, &mut self.report) else {
            return;
        };
        self.count_object(block.keyword);
        self.out.planes.push(CheckedPlane {
            normal,
            offset,
            material: b.material,
            span: block.keyword,
        });
    }
}
