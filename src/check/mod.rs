//! Checking: evaluates `let` and `for`, types every value, validates every property, and
//! collects every problem as a diagnostic. The result is a [`Checked`] program: evaluated,
//! typed records that still carry names and spans, for `lower` to turn into a `Scene`.

pub mod eval;
pub mod schema;
pub mod value;

use std::collections::HashSet;

use glam::DVec3;

use crate::diag::{Code, Diag, Diagnostics, closest, did_you_mean};
use crate::scene::{Camera, Epsilon, Light, LightKind, Material, RenderSettings};
use crate::syntax::Span;
use crate::syntax::ast::{Block, BlockKind, Expr, For, Ident, Item, ItemKind};
use schema::{MAX_PROPS, Prop, Range};
use value::{Type, Value, fmt_num, fmt_vec};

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
    /// 10 million objects and 10 million loop iterations (docs/language.md).
    fn default() -> Self {
        Limits {
            max_objects: 10_000_000,
            max_iterations: 10_000_000,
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
    pub material: Option<u32>,
}

/// A plane as checked.
#[derive(Clone, Debug)]
pub struct CheckedPlane {
    /// Unit normal.
    pub normal: DVec3,
    /// `normal · p = offset`.
    pub offset: f64,
    /// Name id of its material, if it names one.
    pub material: Option<u32>,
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

/// What a name refers to, for resolving material references when the file is done.
#[derive(Clone, Debug)]
pub struct NameInfo<'s> {
    /// The name.
    pub text: &'s str,
    /// Index into [`Checked::materials`] once declared.
    pub material: Option<u32>,
    /// The first place it is used as a material.
    pub first_use: Option<Span>,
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
    /// Interned names: material references and declarations.
    pub names: Vec<NameInfo<'s>>,
}

/// A variable binding.
struct Var<'s> {
    name: &'s str,
    value: Value,
    span: Span,
    used: bool,
    /// Loop variables are not reported when unused.
    is_loop: bool,
}

/// Walks the items of a file in order, evaluating and validating.
pub struct Checker<'s> {
    diags: Diagnostics,
    /// Errors already reported at a place, so a loop body reports each problem once.
    reported: HashSet<(Code, Span)>,
    vars: Vec<Var<'s>>,
    /// Start of each open scope in `vars`.
    scopes: Vec<usize>,
    /// Interned names. foldhash, not SipHash: hashing a material name was a sixth of checking a
    /// sphere, and its seed is still random per map, so no file can aim at collisions.
    names: foldhash::HashMap<&'s str, u32>,
    out: Checked<'s>,
    limits: Limits,
    objects: u64,
    iterations: u64,
    /// Set once a limit is hit: nothing more is evaluated.
    exhausted: bool,
    /// The loop variables of the iterations being evaluated, for "(when i = 3)" notes.
    loop_stack: Vec<(&'s str, f64)>,
    first_item: Option<Span>,
    render_span: Option<Span>,
    /// A `light` was written, even if it had errors (so "no lights" stays quiet).
    saw_light: bool,
    /// Names offered as did-you-mean: not reported as unused too.
    suggested: HashSet<&'s str>,
    /// Length of the source in bytes, for [`Checker::grow_spheres`] (0: unknown).
    source_len: usize,
}

/// One evaluated property: its value and where the property and value are written.
#[derive(Clone, Copy)]
struct Field {
    value: Value,
    name: Span,
    span: Span,
}

/// The evaluated properties of one block, by schema slot.
struct Fields {
    slots: [Option<Field>; MAX_PROPS],
    schema: &'static [Prop],
}

impl Fields {
    fn new(schema: &'static [Prop]) -> Self {
        Fields {
            slots: [None; MAX_PROPS],
            schema,
        }
    }

    fn get(&self, name: &str) -> Option<Field> {
        self.slots
            .get(schema::slot(self.schema, name))
            .copied()
            .flatten()
    }

    fn number(&self, name: &str) -> Option<f64> {
        match self.get(name)?.value {
            Value::Number(x) => Some(x),
            _ => None,
        }
    }

    fn vector(&self, name: &str) -> Option<DVec3> {
        match self.get(name)?.value {
            Value::Vector(v) => Some(v),
            _ => None,
        }
    }

    fn color(&self, name: &str) -> Option<DVec3> {
        match self.get(name)?.value {
            Value::Color(c) => Some(c),
            _ => None,
        }
    }

    fn boolean(&self, name: &str) -> Option<bool> {
        match self.get(name)?.value {
            Value::Bool(b) => Some(b),
            _ => None,
        }
    }

    fn material(&self) -> Option<u32> {
        match self.get("material")?.value {
            Value::Name(id) => Some(id),
            _ => None,
        }
    }
}

impl<'s> Checker<'s> {
    /// Tells the checker how long the source is, so that it can size its output well
    /// ([`Checker::grow_spheres`]).
    pub fn expect_source_len(&mut self, len: usize) {
        self.source_len = len;
    }

    /// A checker keeping up to `cap` errors and `cap` warnings.
    pub fn new(limits: Limits, cap: usize) -> Self {
        let mut checker = Checker {
            diags: Diagnostics::with_cap(cap),
            reported: HashSet::new(),
            vars: Vec::new(),
            scopes: vec![0],
            names: foldhash::HashMap::default(),
            out: Checked::default(),
            limits,
            objects: 0,
            iterations: 0,
            exhausted: false,
            loop_stack: Vec::new(),
            first_item: None,
            render_span: None,
            saw_light: false,
            suggested: HashSet::new(),
            source_len: 0,
        };
        for (name, value) in eval::CONSTANTS {
            checker.vars.push(Var {
                name,
                value: Value::Number(*value),
                span: Span::default(),
                used: true,
                is_loop: false,
            });
        }
        checker.scopes = vec![checker.vars.len()];
        checker
    }

    /// Checks top-level items, in order.
    pub fn check_items(&mut self, items: &[Item<'s>]) {
        for item in items {
            if self.exhausted {
                return;
            }
            self.first_item.get_or_insert(Span::new(
                item.span.start as usize,
                item.span.start as usize,
            ));
            self.item(item, true);
        }
    }

    /// Finishes: resolves material references, runs the whole-scene checks (not after syntax
    /// errors, where "no lights" may only mean the light failed to parse), and returns the
    /// checked program with the check diagnostics.
    pub fn finish(mut self, had_syntax_errors: bool) -> (Checked<'s>, Diagnostics) {
        self.pop_scope_warnings(0);
        self.resolve_materials();
        if !had_syntax_errors && !self.exhausted {
            self.scene_warnings();
        }
        (self.out, self.diags)
    }

    // ----- diagnostics -----

    /// Reports an error or warning once per place; inside a loop, notes the iteration.
    pub(crate) fn error(&mut self, mut diag: Diag) {
        let span = diag.primary_span().unwrap_or_default();
        if !self.reported.insert((diag.code, span)) {
            return;
        }
        let about_the_loop = matches!(diag.code, Code::MisplacedItem | Code::TooManyObjects);
        if !self.loop_stack.is_empty()
            && diag.severity == crate::diag::Severity::Error
            && !about_the_loop
        {
            let when: Vec<String> = self
                .loop_stack
                .iter()
                .map(|(name, value)| format!("{name} = {}", fmt_num(*value)))
                .collect();
            if let Some(label) = diag.labels.first_mut() {
                let sep = if label.text.is_empty() { "" } else { " " };
                label.text = format!("{}{sep}(when {})", label.text, when.join(", "));
            }
        }
        self.diags.push(diag);
    }

    // ----- names and scopes -----

    fn intern(&mut self, name: &'s str) -> u32 {
        if let Some(&id) = self.names.get(name) {
            return id;
        }
        let id = self.out.names.len() as u32;
        self.out.names.push(NameInfo {
            text: name,
            material: None,
            first_use: None,
        });
        self.names.insert(name, id);
        id
    }

    pub(crate) fn name_text(&self, id: u32) -> &'s str {
        self.out.names[id as usize].text
    }

    pub(crate) fn is_declared_material(&self, id: u32) -> bool {
        self.out.names[id as usize].material.is_some()
    }

    /// A variable's value, or the name as a (possible) material reference.
    pub(crate) fn lookup(&mut self, name: &'s str) -> Value {
        if let Some(var) = self.vars.iter_mut().rev().find(|v| v.name == name) {
            var.used = true;
            return var.value;
        }
        Value::Name(self.intern(name))
    }

    pub(crate) fn suggest_variable(&mut self, name: &str) -> Option<String> {
        let best = closest(name, self.vars.iter().map(|v| v.name))?;
        // The user meant it, so it is not unused.
        if let Some(var) = self.vars.iter_mut().rev().find(|v| v.name == best) {
            var.used = true;
        }
        Some(format!("did you mean `{best}`?"))
    }

    fn bind(&mut self, name: Ident<'s>, value: Value, is_loop: bool) {
        let scope_start = *self.scopes.last().unwrap_or(&0);
        if let Some(earlier) = self.vars[scope_start..]
            .iter()
            .find(|v| v.name == name.name)
        {
            let earlier = earlier.span;
            self.error(
                Diag::error(
                    Code::DuplicateVariable,
                    format!("`{}` is already defined in this scope", name.name),
                )
                .with_label(name.span, "defined again here")
                .with_label(earlier, "first defined here")
                .with_help("choose another name; inner blocks may shadow outer names"),
            );
            return;
        }
        self.vars.push(Var {
            name: name.name,
            value,
            span: name.span,
            used: false,
            is_loop,
        });
    }

    fn push_scope(&mut self) {
        self.scopes.push(self.vars.len());
    }

    fn pop_scope(&mut self) {
        let start = self.scopes.pop().unwrap_or(0);
        self.pop_scope_warnings(start);
        self.vars.truncate(start);
    }

    fn pop_scope_warnings(&mut self, start: usize) {
        let is_unused =
            |v: &Var<'_>| !v.used && !v.is_loop && !v.name.starts_with('_') && !v.span.is_empty();
        // The common case, once per loop iteration: nothing to report, nothing to allocate.
        if !self.vars[start..].iter().any(is_unused) {
            return;
        }
        let unused: Vec<(&'s str, Span)> = self.vars[start..]
            .iter()
            .filter(|v| !v.used && !v.is_loop && !v.name.starts_with('_') && !v.span.is_empty())
            .map(|v| (v.name, v.span))
            .collect();
        for (name, span) in unused {
            self.error(
                Diag::warning(Code::UnusedVariable, format!("unused variable `{name}`"))
                    .with_label(span, "defined here but never used")
                    .with_help(format!("remove it, or name it `_{name}`")),
            );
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
                let id = self.intern(name.name);
                if allowed || self.out.names[id as usize].material.is_none() {
                    self.material(*name, block);
                }
            }
            ItemKind::Light { kind, block } => self.light(*kind, block),
            ItemKind::Let { name, value } => {
                if let Some(v) = self.eval(value) {
                    self.bind(*name, v, false);
                } else {
                    // Bind a placeholder so later uses do not also report "unknown variable".
                    self.bind(*name, Value::Number(0.0), false);
                    if let Some(var) = self.vars.last_mut() {
                        var.used = true;
                    }
                }
            }
            ItemKind::For(for_loop) => self.for_loop(for_loop, item.span),
            ItemKind::Error => {}
        }
    }

    /// `render`, `camera` and `material` are global: only at the top level.
    fn allowed_here(&mut self, keyword: Span, what: &str, top_level: bool) -> bool {
        if !top_level {
            self.error(
                Diag::error(
                    Code::MisplacedItem,
                    format!("`{what}` cannot be inside a `for` loop"),
                )
                .with_label(keyword, "only allowed at the top level of the file")
                .with_help(format!("move the `{what}` block out of the loop")),
            );
        }
        top_level
    }

    fn for_loop(&mut self, f: &For<'s>, span: Span) {
        let header = Span::new(span.start as usize, f.end.span.end as usize);
        let start = self.integer(&f.start, "the start of a range");
        let end = self.integer(&f.end, "the end of a range");
        let (Some(start), Some(end)) = (start, end) else {
            return;
        };
        if end <= start {
            self.error(
                Diag::warning(
                    Code::EmptyRange,
                    format!("the range {}..{} is empty", start, end),
                )
                .with_label(f.start.span.to(f.end.span), "this loop runs zero times")
                .with_help("ranges are half-open: `0..3` runs for 0, 1 and 2"),
            );
            return;
        }
        let count = (end - start) as u64;
        // Refuse loops that cannot fit before running a single iteration.
        let direct_objects = f
            .body
            .iter()
            .filter(|i| {
                matches!(&i.kind, ItemKind::Light { .. })
                    || matches!(&i.kind, ItemKind::Block(b) if matches!(b.kind, BlockKind::Sphere | BlockKind::Plane))
            })
            .count() as u64;
        let would_make = count.saturating_mul(direct_objects);
        if self.iterations.saturating_add(count) > self.limits.max_iterations
            || self.objects.saturating_add(would_make) > self.limits.max_objects
        {
            let (what, limit) = if self.objects.saturating_add(would_make) > self.limits.max_objects
            {
                let total = self.objects.saturating_add(would_make);
                (
                    format!("bring the scene to {total} objects"),
                    self.limits.max_objects,
                )
            } else {
                let total = self.iterations.saturating_add(count);
                (
                    format!("bring the loops to {total} iterations"),
                    self.limits.max_iterations,
                )
            };
            self.limit_hit(header, &what, limit);
            return;
        }
        for i in start..end {
            if self.exhausted {
                return;
            }
            self.iterations += 1;
            self.push_scope();
            self.bind(f.var, Value::Number(i as f64), true);
            self.loop_stack.push((f.var.name, i as f64));
            for item in &f.body {
                self.item(item, false);
                if self.exhausted {
                    break;
                }
            }
            self.loop_stack.pop();
            self.pop_scope();
            if self.objects > self.limits.max_objects {
                self.limit_hit(
                    header,
                    "generate more objects than allowed",
                    self.limits.max_objects,
                );
                return;
            }
            if self.iterations > self.limits.max_iterations {
                self.limit_hit(
                    header,
                    "run more iterations than allowed",
                    self.limits.max_iterations,
                );
                return;
            }
        }
    }

    fn limit_hit(&mut self, header: Span, what: &str, limit: u64) {
        self.exhausted = true;
        self.loop_stack.clear();
        self.error(
            Diag::error(
                Code::TooManyObjects,
                format!("this loop would {what}; the limit is {limit}"),
            )
            .with_label(header, "too many")
            .with_help("make the range smaller, or raise the limit with `--max-objects`"),
        );
    }

    /// Counts one object against the limit (loops are refused before they run; this catches
    /// objects written out one by one).
    fn count_object(&mut self, at: Span) {
        self.objects += 1;
        if self.objects > self.limits.max_objects && self.loop_stack.is_empty() {
            self.exhausted = true;
            self.error(
                Diag::error(
                    Code::TooManyObjects,
                    format!(
                        "the scene has more than {} objects",
                        self.limits.max_objects
                    ),
                )
                .with_label(at, "one too many")
                .with_help("raise the limit with `--max-objects`"),
            );
        }
    }

    /// A whole number for a range bound.
    fn integer(&mut self, expr: &Expr<'s>, what: &str) -> Option<i64> {
        let value = self.eval(expr)?;
        let x = match value {
            Value::Number(x) => x,
            Value::Name(id) => {
                self.not_a_value(id, expr.span);
                return None;
            }
            other => {
                self.error(
                    Diag::error(
                        Code::TypeMismatch,
                        format!("expected a number, found {}", other.describe()),
                    )
                    .with_label(expr.span, format!("{what} must be a whole number")),
                );
                return None;
            }
        };
        // 2^53: every integer up to here is exact in f64.
        if x.fract() != 0.0 || x.abs() > 9_007_199_254_740_992.0 {
            self.error(
                Diag::error(
                    Code::NotInteger,
                    format!("{what} must be a whole number, found {}", fmt_num(x)),
                )
                .with_label(expr.span, "not a whole number")
                .with_help(
                    "range bounds are whole numbers: round with `floor(...)` or `round(...)`",
                ),
            );
            return None;
        }
        Some(x as i64)
    }

    // ----- blocks -----

    /// Evaluates a block's properties against its schema: unknown, duplicate, mistyped and
    /// out-of-range properties are reported; required ones are checked for.
    fn fields(&mut self, block: &Block<'s>, schema: &'static [Prop], what: &str) -> Option<Fields> {
        let mut fields = Fields::new(schema);
        self.fields_into(block, &mut fields, what).then_some(fields)
    }

    /// [`Checker::fields`] into `fields` (made for the schema), true if it all checked: for the
    /// hot path, where returning the 600-byte table by value was a copy per block.
    fn fields_into(&mut self, block: &Block<'s>, fields: &mut Fields, what: &str) -> bool {
        let schema = fields.schema;
        let mut ok = !block.had_errors;
        for property in &block.properties {
            let name = property.name;
            let Some(slot) = schema.iter().position(|p| p.name == name.name) else {
                let help = self.unknown_property_help(name.name, schema, block.kind);
                self.error(
                    Diag::error(
                        Code::UnknownProperty,
                        format!("unknown property `{}` in {what}", name.name),
                    )
                    .with_label(name.span, "not a property of this block")
                    .with_help(help),
                );
                ok = false;
                continue;
            };
            if let Some(earlier) = fields.slots[slot] {
                self.error(
                    Diag::error(
                        Code::DuplicateProperty,
                        format!("property `{}` is given twice", name.name),
                    )
                    .with_label(name.span, "given again here")
                    .with_label(earlier.name, "first given here")
                    .with_help("remove one of them"),
                );
                ok = false;
                continue;
            }
            let spec = schema[slot];
            match self.eval(&property.value) {
                Some(value) => {
                    let span = property.value.span;
                    match self.typed(value, spec, span) {
                        Some(value) if self.in_range(value, spec, span) => {
                            fields.slots[slot] = Some(Field {
                                value,
                                name: name.span,
                                span,
                            });
                        }
                        _ => ok = false,
                    }
                }
                None => ok = false,
            }
        }
        // Missing required properties (quiet when the block had other errors that may be
        // the same problem, such as a misspelt required property).
        if ok {
            let missing: Vec<&str> = schema
                .iter()
                .enumerate()
                .filter(|(i, p)| p.required && fields.slots[*i].is_none())
                .map(|(_, p)| p.name)
                .collect();
            if !missing.is_empty() {
                let list = missing
                    .iter()
                    .map(|m| format!("`{m}`"))
                    .collect::<Vec<_>>()
                    .join(" and ");
                let example = missing
                    .iter()
                    .map(|m| example_property(m))
                    .collect::<Vec<_>>()
                    .join(", ");
                self.error(
                    Diag::error(
                        Code::MissingProperty,
                        format!(
                            "{what} is missing {} {list}",
                            if missing.len() == 1 {
                                "required property"
                            } else {
                                "required properties"
                            }
                        ),
                    )
                    .with_label(
                        block.keyword,
                        format!("this {} needs {list}", block.kind.keyword()),
                    )
                    .with_help(format!("add {example}")),
                );
                return false;
            }
        }
        ok
    }

    fn unknown_property_help(&self, name: &str, schema: &[Prop], kind: BlockKind) -> String {
        let colourish = matches!(name, "color" | "colour" | "rgb" | "pigment");
        if colourish && schema.iter().any(|p| p.name == "diffuse") {
            return "did you mean `diffuse`? (`ambient` and `specular` colour the other terms)"
                .into();
        }
        if let Some(best) = closest(name, schema.iter().map(|p| p.name)) {
            return format!("did you mean `{best}`?");
        }
        if kind == BlockKind::Light {
            for (light, props) in schema::LIGHT_KINDS {
                if props.iter().any(|p| p.name == name) {
                    return format!("`{name}` is a property of `light {light}`");
                }
            }
        }
        let names: Vec<String> = schema.iter().map(|p| format!("`{}`", p.name)).collect();
        format!("the properties here are {}", names.join(", "))
    }

    /// Checks a value against the property's type (with a did-you-mean for common slips).
    fn typed(&mut self, value: Value, spec: Prop, span: Span) -> Option<Value> {
        let ok = match (spec.ty, value) {
            (Type::Number | Type::Integer, Value::Number(_)) => true,
            (Type::NumberOrAuto, Value::Number(_) | Value::Auto) => true,
            (Type::Vector, Value::Vector(_)) => true,
            (Type::Color, Value::Color(_)) => true,
            (Type::Bool, Value::Bool(_)) => true,
            (Type::Material, Value::Name(id)) => {
                let info = &mut self.out.names[id as usize];
                info.first_use.get_or_insert(span);
                true
            }
            (_, Value::Name(id)) => {
                self.not_a_value(id, span);
                return None;
            }
            _ => false,
        };
        if ok {
            if let (Type::Integer, Value::Number(x)) = (spec.ty, value)
                && x.fract() != 0.0
            {
                self.error(
                    Diag::error(
                        Code::NotInteger,
                        format!(
                            "`{}` must be a whole number, found {}",
                            spec.name,
                            fmt_num(x)
                        ),
                    )
                    .with_label(span, "not a whole number")
                    .with_help(format!("write `{}`", fmt_num(x.round()))),
                );
                return None;
            }
            return Some(value);
        }
        let help = match (spec.ty, value) {
            (Type::Color, Value::Vector(v)) => Some(format!(
                "write a color as `rgb({}, {}, {})`",
                fmt_num(v.x),
                fmt_num(v.y),
                fmt_num(v.z)
            )),
            (Type::Color, Value::Number(x)) => {
                Some(format!("write a grey as `rgb({})`", fmt_num(x)))
            }
            (Type::Vector, Value::Color(_)) => Some("write a vector as `(x, y, z)`".into()),
            (Type::Vector, Value::Number(x)) => {
                Some(format!("write a vector as `({0}, {0}, {0})`", fmt_num(x)))
            }
            (Type::Bool, Value::Number(_)) => Some("write `true` or `false`".into()),
            (Type::Material, _) => Some("write the name of a material: `material: glass`".into()),
            _ => None,
        };
        self.error(
            Diag::error(
                Code::TypeMismatch,
                format!(
                    "expected {}, found {}",
                    spec.ty.describe(),
                    value.describe()
                ),
            )
            .with_label(
                span,
                format!("`{}` takes {}", spec.name, spec.ty.describe()),
            )
            .with_help_opt(help),
        );
        None
    }

    /// Checks a typed value against the property's range.
    fn in_range(&mut self, value: Value, spec: Prop, span: Span) -> bool {
        let name = spec.name;
        let problem: Option<(String, String)> = match (spec.range, value) {
            (_, Value::Color(c)) if c.min_element() < 0.0 => Some((
                format!("`{name}` has a negative component: rgb{}", fmt_vec(c)),
                "colors cannot be negative".into(),
            )),
            (Range::Positive, Value::Number(x)) if x <= 0.0 => Some((
                format!("`{name}` must be positive, found {}", fmt_num(x)),
                "must be greater than 0".into(),
            )),
            (Range::NonNegative, Value::Number(x)) if x < 0.0 => Some((
                format!("`{name}` cannot be negative, found {}", fmt_num(x)),
                "must be 0 or more".into(),
            )),
            (Range::Unit, Value::Number(x)) if !(0.0..=1.0).contains(&x) => Some((
                format!("`{name}` must be between 0 and 1, found {}", fmt_num(x)),
                "outside [0, 1]".into(),
            )),
            (Range::NonZero, Value::Vector(v)) if v == DVec3::ZERO => Some((
                format!("`{name}` cannot be the zero vector"),
                "has no direction".into(),
            )),
            (Range::Int(lo, hi), Value::Number(x)) if x < lo as f64 || x > hi as f64 => Some((
                format!("`{name}` must be from {lo} to {hi}, found {}", fmt_num(x)),
                if x < lo as f64 {
                    "too small".into()
                } else {
                    "too large".into()
                },
            )),
            (Range::Fov, Value::Number(x)) if !(x > 0.0 && x < 180.0) => Some((
                format!(
                    "`fov` must be between 0 and 180 degrees, found {}",
                    fmt_num(x)
                ),
                "outside (0, 180)".into(),
            )),
            (Range::SpotCutoff, Value::Number(x)) if !((0.0..=90.0).contains(&x) || x == 180.0) => {
                Some((
                    format!(
                        "spot `cutoff` must be from 0 to 90 degrees, or 180, found {}",
                        fmt_num(x)
                    ),
                    "outside [0, 90]".into(),
                ))
            }
            (Range::Attenuation, Value::Vector(v)) if v.min_element() < 0.0 => Some((
                "attenuation factors cannot be negative".into(),
                "(constant, linear, quadratic), each 0 or more".into(),
            )),
            (Range::Attenuation, Value::Vector(v)) if v == DVec3::ZERO => Some((
                "attenuation cannot be all zero".into(),
                "the light would be infinitely bright".into(),
            )),
            _ => None,
        };
        let Some((message, label)) = problem else {
            return true;
        };
        let help = match spec.range {
            Range::Attenuation => Some("`attenuation: (1, 0, 0)` means no fall-off".to_string()),
            Range::SpotCutoff => Some("180 means no cone (OpenGL's rule)".to_string()),
            _ => None,
        };
        self.error(
            Diag::error(Code::OutOfRange, message)
                .with_label(span, label)
                .with_help_opt(help),
        );
        false
    }

    fn render(&mut self, block: &Block<'s>) {
        if let Some(earlier) = self.render_span {
            self.duplicate_block(block.keyword, earlier, "render");
            return;
        }
        self.render_span = Some(block.keyword);
        let Some(f) = self.fields(block, schema::RENDER, "`render`") else {
            // Keep defaults so the rest is checked as if it were fine.
            self.out.settings = Some(RenderSettings::default());
            return;
        };
        let mut s = RenderSettings::default();
        let int = |name: &str| f.number(name).map(|x| x as u32);
        s.width = int("width").unwrap_or(s.width);
        s.height = int("height").unwrap_or(s.height);
        s.samples = int("samples").unwrap_or(s.samples);
        s.max_depth = int("max_depth").unwrap_or(s.max_depth);
        s.cutoff = f.number("cutoff").unwrap_or(s.cutoff);
        if let Some(field) = f.get("epsilon") {
            s.epsilon = match field.value {
                Value::Number(e) => Epsilon::Fixed(e),
                _ => Epsilon::Auto,
            };
        }
        s.background = f.color("background").unwrap_or(s.background);
        s.ambient = f.color("ambient").unwrap_or(s.ambient);
        s.lighting = f.boolean("lighting").unwrap_or(s.lighting);
        s.shadows = f.boolean("shadows").unwrap_or(s.shadows);
        s.reflections = f.boolean("reflections").unwrap_or(s.reflections);
        s.refractions = f.boolean("refractions").unwrap_or(s.refractions);
        self.out.settings = Some(s);
    }

    fn duplicate_block(&mut self, here: Span, earlier: Span, what: &str) {
        self.error(
            Diag::error(
                Code::DuplicateBlock,
                format!("a scene has at most one `{what}` block"),
            )
            .with_label(here, "second one here")
            .with_label(earlier, "first one here")
            .with_help("merge their properties into one block"),
        );
    }

    fn camera(&mut self, block: &Block<'s>) {
        if let Some((_, earlier)) = self.out.camera {
            self.duplicate_block(block.keyword, earlier, "camera");
            return;
        }
        let Some(f) = self.fields(block, schema::CAMERA, "`camera`") else {
            // Remember that there is a camera so "no camera" is not reported too.
            self.out.camera = Some((Camera::default(), block.keyword));
            return;
        };
        let f_fields = &f;
        let mut camera = Camera::default();
        camera.eye = f.vector("eye").unwrap_or(camera.eye);
        camera.look_at = f.vector("look_at").unwrap_or(camera.look_at);
        camera.up = f.vector("up").unwrap_or(camera.up);
        camera.fov = f.number("fov").unwrap_or(camera.fov);
        let forward = camera.look_at - camera.eye;
        let eye = f.get("eye").map(|x| x.span).unwrap_or(block.keyword);
        let look_at = f.get("look_at").map(|x| x.span).unwrap_or(block.keyword);
        if forward == DVec3::ZERO || !forward.length().is_normal() {
            self.error(
                Diag::error(
                    Code::DegenerateCamera,
                    "the camera looks at its own position",
                )
                .with_label(look_at, format!("`look_at` is {}", fmt_vec(camera.look_at)))
                .with_label(eye, "the same as `eye`")
                .with_help("move `look_at` to the point the camera should face"),
            );
        } else {
            // Parallel when the sine of the angle between them is negligible.
            // (or NaN, when `up` is too short to normalise).
            let sin = forward.normalize().cross(camera.up.normalize()).length();
            if sin.is_nan() || sin < 1e-9 {
                // Suggest the axis least aligned with the view direction.
                let f = forward.normalize().abs();
                let suggestion = if f.y < 0.9 { "(0, 1, 0)" } else { "(0, 0, 1)" };
                let diag = Diag::error(
                    Code::DegenerateCamera,
                    "the camera's `up` is parallel to its view direction",
                );
                let diag = match f_fields.get("up").map(|x| x.span) {
                    Some(up) => diag
                        .with_label(up, format!("`up` is {}", fmt_vec(camera.up)))
                        .with_label(look_at, "the camera looks along `up`, towards here"),
                    None => diag
                        .with_label(
                            look_at,
                            "the camera looks straight along the default `up` (0, 1, 0)",
                        )
                        .with_label(eye, "from here"),
                };
                self.error(diag.with_help(format!("add `up: {suggestion}`")));
            }
        }
        let eye_span = f.get("eye").map_or(block.keyword, |x| x.span);
        self.out.camera = Some((camera, eye_span));
    }

    fn material(&mut self, name: Ident<'s>, block: &Block<'s>) {
        let id = self.intern(name.name);
        if let Some(index) = self.out.names[id as usize].material {
            let earlier = self.out.materials[index as usize].name.span;
            self.error(
                Diag::error(
                    Code::DuplicateMaterial,
                    format!("material `{}` is declared twice", name.name),
                )
                .with_label(name.span, "declared again here")
                .with_label(earlier, "first declared here")
                .with_help("rename one of them"),
            );
            return;
        }
        let f = self.fields(
            block,
            schema::MATERIAL,
            &format!("material `{}`", name.name),
        );
        let mut m = Material::default();
        if let Some(f) = &f {
            m.ambient = f.color("ambient").unwrap_or(m.ambient);
            m.diffuse = f.color("diffuse").unwrap_or(m.diffuse);
            m.specular = f.color("specular").unwrap_or(m.specular);
            m.emission = f.color("emission").unwrap_or(m.emission);
            m.shininess = f.number("shininess").unwrap_or(m.shininess);
            m.reflectivity = f.number("reflectivity").unwrap_or(m.reflectivity);
            m.transparency = f.number("transparency").unwrap_or(m.transparency);
            m.ior = f.number("ior").unwrap_or(m.ior);
            if m.reflectivity + m.transparency > 1.0 {
                let r = f
                    .get("reflectivity")
                    .map(|x| x.span)
                    .unwrap_or(block.keyword);
                let t = f
                    .get("transparency")
                    .map(|x| x.span)
                    .unwrap_or(block.keyword);
                self.error(
                    Diag::warning(
                        Code::EnergyGain,
                        format!(
                            "reflectivity and transparency add up to {}",
                            fmt_num(((m.reflectivity + m.transparency) * 1e6).round() / 1e6)
                        ),
                    )
                    .with_label(r, "reflectivity")
                    .with_label(t, "transparency")
                    .with_help("keep their sum at most 1, or the surface gives back more light than it receives"),
                );
            }
        }
        // Declared even if its properties had errors, so uses do not also report it unknown.
        let index = self.out.materials.len() as u32;
        self.out
            .materials
            .push(CheckedMaterial { name, material: m });
        self.out.names[id as usize].material = Some(index);
    }

    fn light(&mut self, kind: Ident<'s>, block: &Block<'s>) {
        self.saw_light = true;
        let Some(&(_, schema)) = schema::LIGHT_KINDS.iter().find(|(k, _)| *k == kind.name) else {
            let help = did_you_mean(kind.name, schema::LIGHT_KINDS.iter().map(|(k, _)| *k))
                .unwrap_or_else(|| "the kinds are `point`, `spot` and `directional`".into());
            self.error(
                Diag::error(
                    Code::UnknownLightKind,
                    format!("unknown light kind `{}`", kind.name),
                )
                .with_label(kind.span, "not a kind of light")
                .with_help(help),
            );
            return;
        };
        let what = format!("`light {}`", kind.name);
        let Some(f) = self.fields(block, schema, &what) else {
            return;
        };
        let attenuation = f.vector("attenuation").unwrap_or(DVec3::X);
        let position = f.vector("position").unwrap_or(DVec3::ZERO);
        // OpenGL's default spot direction is (0, 0, -1).
        let direction = f.vector("direction").unwrap_or(DVec3::NEG_Z);
        let Some(direction) = self.unit(direction, f.get("direction"), block.keyword, "direction")
        else {
            return;
        };
        self.count_object(block.keyword);
        let light_kind = match kind.name {
            "point" => LightKind::Point {
                position,
                attenuation,
            },
            "spot" => LightKind::Spot {
                position,
                direction,
                cutoff: f.number("cutoff").unwrap_or(180.0),
                exponent: f.number("exponent").unwrap_or(0.0),
                attenuation,
            },
            _ => LightKind::Directional { direction },
        };
        let light = Light {
            kind: light_kind,
            ambient: f.color("ambient").unwrap_or(DVec3::ZERO),
            diffuse: f.color("diffuse").unwrap_or(DVec3::ONE),
            specular: f.color("specular").unwrap_or(DVec3::ONE),
        };
        let at = f.get("position").map_or(block.keyword, |x| x.span);
        self.out.lights.push((light, at));
    }

    /// Normalises a direction, or reports one too short or too long to normalise in f64.
    fn unit(&mut self, v: DVec3, field: Option<Field>, keyword: Span, name: &str) -> Option<DVec3> {
        let length = v.length();
        let unit = v / length;
        if length.is_normal() && unit.is_finite() && unit != DVec3::ZERO {
            return Some(unit);
        }
        let span = field.map_or(keyword, |x| x.span);
        self.error(
            Diag::error(
                Code::OutOfRange,
                format!("`{name}` cannot be normalised to a direction"),
            )
            .with_label(span, format!("its length is {}", fmt_num(length)))
            .with_help("give a direction with components near 1, like (0, 1, 0)"),
        );
        None
    }

    fn sphere(&mut self, block: &Block<'s>) {
        let mut f = Fields::new(schema::SPHERE);
        if !self.fields_into(block, &mut f, "`sphere`") {
            return;
        }
        let (Some(center), Some(radius)) = (f.vector("center"), f.number("radius")) else {
            return;
        };
        self.count_object(block.keyword);
        if self.out.spheres.len() == self.out.spheres.capacity() {
            self.grow_spheres(block.keyword.end as usize);
        }
        self.out.spheres.push(CheckedSphere {
            center,
            radius,
            material: f.material(),
        });
        self.out.sphere_spans.push(block.keyword);
    }

    /// Makes room for more spheres when the vector is full, the sphere being checked ending at
    /// byte `at`. Doubling leaves each outgrown block behind, and the allocator keeps freed
    /// memory a while (mimalloc, a second): on a 100,000-sphere file those blocks were about a
    /// sixth of the peak memory (27 MB against 23 MB). So once a sixteenth of the file is behind, the vector grows to the
    /// count projected from how far into the file this sphere is (5% over, and at most 17 times
    /// its length, since `at` is at least a sixteenth): a file of spheres allocates its final
    /// block once. An overestimate costs address space, not memory: pages never written are
    /// never resident. Before that, in loops, and wherever the projection is short, it doubles.
    fn grow_spheres(&mut self, at: usize) {
        let len = self.out.spheres.len();
        // Inside a loop `at` stays put while the count grows: no projection there.
        let projected =
            if at > 0 && self.loop_stack.is_empty() && at.saturating_mul(16) >= self.source_len {
                (len as f64 * self.source_len as f64 / at as f64 * 1.05) as usize
            } else {
                0
            };
        let target = projected.max(2 * len).max(16);
        self.out.spheres.reserve_exact(target - len);
        self.out.sphere_spans.reserve_exact(target - len);
    }

    fn plane(&mut self, block: &Block<'s>) {
        let Some(f) = self.fields(block, schema::PLANE, "`plane`") else {
            return;
        };
        let Some(raw_normal) = f.vector("normal") else {
            return;
        };
        let length = raw_normal.length();
        let Some(normal) = self.unit(raw_normal, f.get("normal"), block.keyword, "normal") else {
            return;
        };
        let offset = match (f.get("offset"), f.get("point")) {
            (Some(offset), Some(point)) => {
                self.error(
                    Diag::error(
                        Code::ConflictingProperties,
                        "a plane takes `offset` or `point`, not both",
                    )
                    .with_label(point.name, "`point` given here")
                    .with_label(offset.name, "`offset` given here")
                    .with_help("keep one: the plane is the points p with `normal · p = offset`, or the one through `point`"),
                );
                return;
            }
            (Some(_), None) => f.number("offset").unwrap_or(0.0) / length,
            (None, Some(_)) => normal.dot(f.vector("point").unwrap_or(DVec3::ZERO)),
            (None, None) => 0.0,
        };
        self.count_object(block.keyword);
        self.out.planes.push(CheckedPlane {
            normal,
            offset,
            material: f.material(),
            span: block.keyword,
        });
    }

    // ----- whole-scene checks -----

    fn resolve_materials(&mut self) {
        let declared: Vec<&'s str> = self.out.materials.iter().map(|m| m.name.name).collect();
        let unknown: Vec<(&'s str, Span)> = self
            .out
            .names
            .iter()
            .filter(|n| n.material.is_none())
            .filter_map(|n| n.first_use.map(|span| (n.text, span)))
            .collect();
        for (name, span) in unknown {
            let best = closest(name, declared.iter().copied());
            if let Some(best) = best {
                self.suggested.insert(best);
            }
            let help = best.map(|b| format!("did you mean `{b}`?")).or_else(|| {
                Some(format!(
                    "declare it: `material {name} {{ diffuse: rgb(0.8) }}`"
                ))
            });
            self.error(
                Diag::error(Code::UnknownMaterial, format!("unknown material `{name}`"))
                    .with_label(span, "no material has this name")
                    .with_help_opt(help),
            );
        }
    }

    fn scene_warnings(&mut self) {
        // By material index: a hash set's insert per object was a tenth of checking a sphere.
        let mut used = vec![false; self.out.materials.len()];
        for id in self
            .out
            .spheres
            .iter()
            .map(|s| s.material)
            .chain(self.out.planes.iter().map(|p| p.material))
            .flatten()
        {
            if let Some(index) = self.out.names[id as usize].material {
                used[index as usize] = true;
            }
        }
        let unused: Vec<Ident<'s>> = self
            .out
            .materials
            .iter()
            .enumerate()
            .filter(|(i, m)| {
                !used[*i] && !m.name.name.starts_with('_') && !self.suggested.contains(m.name.name)
            })
            .map(|(_, m)| m.name)
            .collect();
        for name in unused {
            self.error(
                Diag::warning(
                    Code::UnusedMaterial,
                    format!("material `{}` is never used", name.name),
                )
                .with_label(name.span, "declared here")
                .with_help(format!(
                    "use it with `material: {}`, or remove it",
                    name.name
                )),
            );
        }
        let has_objects = !self.out.spheres.is_empty() || !self.out.planes.is_empty();
        let first = self.first_item.unwrap_or_default();
        if !self.saw_light && has_objects {
            let at = self
                .out
                .sphere_spans
                .first()
                .copied()
                .or(self.out.planes.first().map(|p| p.span))
                .unwrap_or(first);
            self.error(
                Diag::warning(Code::NoLights, "the scene has no lights")
                    .with_label(at, "objects are lit only by ambient light")
                    .with_help("add a light: `light point { position: (10, 10, -10) }`"),
            );
        }
        // The eye and every positional light, tested against the spheres in one pass.
        let eye = self
            .out
            .camera
            .as_ref()
            .map(|(camera, span)| (camera.eye, *span));
        let lights: Vec<(DVec3, Span)> = self
            .out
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
        let mut inside = self.opaque_spheres_containing(&points).into_iter();
        match eye {
            None if has_objects => {
                self.error(
                    Diag::warning(Code::NoCamera, "the scene has no camera")
                        .with_label(
                            first,
                            "the default camera is used: eye (0, 0, -10), looking at the origin",
                        )
                        .with_help("add one: `camera { eye: (0, 2, -8), look_at: (0, 1, 0) }`"),
                );
            }
            Some((eye, camera_span)) => {
                if let Some(sphere) = inside.next().flatten() {
                    self.error(
                        Diag::warning(Code::EyeInsideObject, "the eye is inside an opaque sphere")
                            .with_label(camera_span, format!("the eye is at {}", fmt_vec(eye)))
                            .with_label(sphere, "inside this sphere")
                            .with_help("the image will show only the inside of the sphere"),
                    );
                }
            }
            None => {}
        }
        for ((position, span), sphere) in lights.into_iter().zip(inside) {
            if let Some(sphere) = sphere {
                self.error(
                    Diag::warning(
                        Code::LightInsideObject,
                        "this light is inside an opaque sphere",
                    )
                    .with_label(span, format!("at {}", fmt_vec(position)))
                    .with_label(sphere, "inside this sphere")
                    .with_help("no light from it reaches anything outside"),
                );
            }
        }
    }

    /// For each point, the first opaque sphere that contains it: one pass over the spheres
    /// for all the points (a pass each was a tenth of checking a 100,000-sphere file).
    fn opaque_spheres_containing(&self, points: &[DVec3]) -> Vec<Option<Span>> {
        let mut found = vec![None; points.len()];
        let mut left = points.len();
        for (s, &span) in self.out.spheres.iter().zip(&self.out.sphere_spans) {
            if left == 0 {
                break;
            }
            let opaque = match s
                .material
                .and_then(|id| self.out.names[id as usize].material)
            {
                Some(index) => self.out.materials[index as usize].material.transparency == 0.0,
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
}

/// `radius: 1`, for "add `radius: 1`".
fn example_property(name: &str) -> String {
    match name {
        "center" => "`center: (0, 0, 0)`".into(),
        "radius" => "`radius: 1`".into(),
        "normal" => "`normal: (0, 1, 0)`".into(),
        "eye" => "`eye: (0, 2, -8)`".into(),
        "look_at" => "`look_at: (0, 0, 0)`".into(),
        other => format!("`{other}: ...`"),
    }
}
