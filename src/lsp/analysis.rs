//! What the language server knows of one document, computed once per change from one parse and
//! one check: the diagnostics of `rayq check`, every name's definition and uses, every property
//! with its schema row, the outline, and the values bindings took. Owned, so that requests read
//! it without parsing again.

use std::collections::HashMap;

use crate::check::Checker;
use crate::check::eval::{BUILTINS, Builtin, CONSTANTS};
use crate::check::schema::{self, Schema};
use crate::diag::{Diag, Diagnostics};
use crate::source::{Source, Span};
use crate::syntax::ast::{Block, BlockKind, Expr, ExprKind, Ident, Item, ItemKind, Over};
use crate::syntax::lexer::{Lexer, Token};

/// What a name is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NameKind {
    /// `let NAME = ...;`
    Let,
    /// `for NAME in ...`
    Loop,
    /// `material NAME { ... }`
    Material,
}

/// Where a name is defined and where it can be seen.
#[derive(Clone, Debug)]
pub struct Definition {
    /// The name.
    pub name: String,
    /// What it names.
    pub kind: NameKind,
    /// The name where it is defined.
    pub span: Span,
    /// The whole item that defines it.
    pub item: Span,
    /// Where uses of it can stand: the rest of its body for a variable, the file for a material.
    pub visible: Span,
}

/// A use of a defined name.
#[derive(Clone, Copy, Debug)]
pub struct Reference {
    /// The name where it is used.
    pub span: Span,
    /// Which definition it refers to (an index into [`Analysis::definitions`]).
    pub definition: usize,
}

/// A property written in a block.
#[derive(Clone, Copy, Debug)]
pub struct PropertyUse {
    /// Its name.
    pub span: Span,
    /// The block's schema.
    pub schema: &'static Schema,
    /// Its row, if the block has such a property.
    pub row: Option<usize>,
}

/// One entry of the outline.
#[derive(Clone, Debug)]
pub struct Outline {
    /// What it is shown as (`sphere`, `material glass`, `let a`, `for i`).
    pub name: String,
    /// More about it (a sphere's centre, a light's kind).
    pub detail: Option<String>,
    /// What it is.
    pub kind: OutlineKind,
    /// The whole item.
    pub span: Span,
    /// What to select: its keyword or its name.
    pub selection: Span,
    /// Items inside (loop and `if` bodies).
    pub children: Vec<Outline>,
}

/// The kinds of outline entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutlineKind {
    /// `render`, `camera`
    Settings,
    /// `material`
    Material,
    /// `light`
    Light,
    /// `sphere`, `plane`
    Object,
    /// `let`
    Let,
    /// `for`, `if`
    Control,
}

/// Everything known of one version of a document.
#[derive(Debug)]
pub struct Analysis {
    /// The text.
    pub source: Source,
    /// Exactly what `rayq check` reports, in its order.
    pub diagnostics: Vec<Diag>,
    /// Every `let`, loop variable and material, in source order.
    pub definitions: Vec<Definition>,
    /// Every use of a defined name, in source order.
    pub references: Vec<Reference>,
    /// Every property name written, in source order.
    pub properties: Vec<PropertyUse>,
    /// Every call of a builtin, by the span of its name.
    pub calls: Vec<(Span, &'static Builtin)>,
    /// Uses of `pi` and the other constants.
    pub constants: Vec<Span>,
    /// Light kinds (`point` in `light point`).
    pub light_kinds: Vec<Span>,
    /// The outline of the file.
    pub outline: Vec<Outline>,
    /// What each binding evaluated to, by the span of its name, as text.
    pub values: HashMap<Span, String>,
}

impl Analysis {
    /// Parses and checks `text` once, keeping what the requests need.
    pub fn new(name: &str, text: String) -> Analysis {
        let source = Source::new(name, text);
        let options = crate::CompileOptions::default();
        let text = source.text();
        let mut diagnostics = Diagnostics::with_cap(options.cap);
        if text.len() > crate::limits::MAX_SOURCE_BYTES {
            // What `compile` says of it, and nothing more: spans could not address it.
            let compiled = crate::compile(&source, &options);
            return Analysis {
                diagnostics: compiled.diagnostics.into_vec(),
                ..Analysis::empty(source)
            };
        }
        let mut checker = Checker::new(options.limits, options.cap);
        checker.expect_source_len(text.len());
        checker.observe_bindings();
        let mut trivia = crate::syntax::Trivia::discarding();
        let mut walk = Walk::new(text);
        crate::syntax::parse_items(
            text,
            &mut |error| diagnostics.syntax_with(|| error.diag()),
            &mut trivia,
            |item| {
                checker.check_item(&item);
                walk.item(&item, text.len());
                walk.outline.extend(outline(&item, text));
            },
        );
        let observed = checker.take_observed();
        let (_, check_diags) = checker.finish(diagnostics.has_syntax_errors());
        diagnostics.absorb(check_diags);
        walk.resolve_materials();
        let values = observed
            .into_iter()
            .map(|(span, o)| {
                let shown = if o.constant {
                    o.first.show()
                } else {
                    format!(
                        "{} … {} ({} values)",
                        o.first.show(),
                        o.last.show(),
                        o.count
                    )
                };
                (span, shown)
            })
            .collect();
        let Walk {
            definitions,
            mut references,
            properties,
            calls,
            constants,
            light_kinds,
            outline,
            ..
        } = walk;
        references.sort_by_key(|r| r.span.start);
        Analysis {
            diagnostics: diagnostics.into_vec(),
            definitions,
            references,
            properties,
            calls,
            constants,
            light_kinds,
            outline,
            values,
            source,
        }
    }

    fn empty(source: Source) -> Analysis {
        Analysis {
            source,
            diagnostics: Vec::new(),
            definitions: Vec::new(),
            references: Vec::new(),
            properties: Vec::new(),
            calls: Vec::new(),
            constants: Vec::new(),
            light_kinds: Vec::new(),
            outline: Vec::new(),
            values: HashMap::new(),
        }
    }

    /// The definition a name at `offset` defines or refers to.
    pub fn definition_at(&self, offset: usize) -> Option<usize> {
        let inside = |s: Span| s.start as usize <= offset && offset <= s.end as usize;
        self.definitions
            .iter()
            .position(|d| inside(d.span))
            .or_else(|| {
                self.references
                    .iter()
                    .find(|r| inside(r.span))
                    .map(|r| r.definition)
            })
    }

    /// Every place a definition's name is written: the definition, then its uses in order.
    pub fn occurrences(&self, definition: usize) -> Vec<Span> {
        let mut spans = vec![self.definitions[definition].span];
        spans.extend(
            self.references
                .iter()
                .filter(|r| r.definition == definition)
                .map(|r| r.span),
        );
        spans
    }

    /// The variables visible at `offset` (the innermost of each name), then the materials.
    pub fn visible_at(&self, offset: usize) -> Vec<&Definition> {
        let mut seen: HashMap<&str, &Definition> = HashMap::new();
        for d in &self.definitions {
            let v = d.visible;
            if (v.start as usize) <= offset && offset <= v.end as usize {
                // Later definitions visible here are the inner ones.
                seen.insert(&d.name, d);
            }
        }
        let mut visible: Vec<&Definition> = seen.into_values().collect();
        visible.sort_by_key(|d| (d.kind == NameKind::Material, d.name.clone()));
        visible
    }
}

/// The walk over the items that finds definitions and uses, with the variables in scope.
struct Walk<'s> {
    text: &'s str,
    definitions: Vec<Definition>,
    references: Vec<Reference>,
    properties: Vec<PropertyUse>,
    calls: Vec<(Span, &'static Builtin)>,
    constants: Vec<Span>,
    light_kinds: Vec<Span>,
    outline: Vec<Outline>,
    /// The variables in scope, innermost last: (name, definition).
    scopes: Vec<Vec<(&'s str, usize)>>,
    /// Names that are not variables where they are used: materials, resolved at the end
    /// (materials may be declared after their use).
    unresolved: Vec<(&'s str, Span)>,
}

impl<'s> Walk<'s> {
    fn new(text: &'s str) -> Self {
        Walk {
            text,
            definitions: Vec::new(),
            references: Vec::new(),
            properties: Vec::new(),
            calls: Vec::new(),
            constants: Vec::new(),
            light_kinds: Vec::new(),
            outline: Vec::new(),
            scopes: vec![Vec::new()],
            unresolved: Vec::new(),
        }
    }

    fn define(&mut self, name: Ident<'s>, kind: NameKind, item: Span, visible: Span) -> usize {
        self.definitions.push(Definition {
            name: name.name.to_string(),
            kind,
            span: name.span,
            item,
            visible,
        });
        self.definitions.len() - 1
    }

    /// An item; `end` is where its enclosing body ends (what a `let` in it is visible until).
    fn item(&mut self, item: &Item<'s>, end: usize) {
        match &item.kind {
            ItemKind::Block(block) => self.block(block, None),
            ItemKind::Material { name, base, block } => {
                let visible = Span::new(0, self.text.len());
                self.define(*name, NameKind::Material, item.span, visible);
                if let Some(base) = base {
                    self.unresolved.push((base.name, base.span));
                }
                self.block(block, None);
            }
            ItemKind::Light { kind, block } => {
                self.light_kinds.push(kind.span);
                let schema = schema::LIGHT_KINDS
                    .iter()
                    .find(|(k, _)| *k == kind.name)
                    .map(|(_, s)| s);
                self.block(block, schema);
            }
            ItemKind::Let { name, value } => {
                self.expr(value);
                let visible = Span::new(item.span.end as usize, end);
                let d = self.define(*name, NameKind::Let, item.span, visible);
                self.scopes.last_mut().unwrap().push((name.name, d));
            }
            ItemKind::For(f) => {
                match &f.over {
                    Over::Range(a, b) => {
                        self.expr(a);
                        self.expr(b);
                    }
                    Over::List(list) => self.expr(list),
                }
                let body_end = item.span.end as usize;
                let visible = Span::new(f.over.span().end as usize, body_end);
                let d = self.define(f.var, NameKind::Loop, item.span, visible);
                self.scopes.push(vec![(f.var.name, d)]);
                self.body(&f.body, body_end);
                self.scopes.pop();
            }
            ItemKind::If(i) => {
                self.expr(&i.cond);
                let then_end = match i.otherwise.as_deref() {
                    Some([first, ..]) => first.span.start as usize,
                    _ => item.span.end as usize,
                };
                self.scopes.push(Vec::new());
                self.body(&i.then, then_end);
                self.scopes.pop();
                if let Some(otherwise) = &i.otherwise {
                    self.scopes.push(Vec::new());
                    self.body(otherwise, item.span.end as usize);
                    self.scopes.pop();
                }
            }
            ItemKind::Error => {}
        }
    }

    fn body(&mut self, items: &[Item<'s>], end: usize) {
        for item in items {
            self.item(item, end);
        }
    }

    fn block(&mut self, block: &Block<'s>, light: Option<&'static Schema>) {
        let schema = match block.kind {
            BlockKind::Render => Some(&schema::RENDER),
            BlockKind::Camera => Some(&schema::CAMERA),
            BlockKind::Sphere => Some(&schema::SPHERE),
            BlockKind::Plane => Some(&schema::PLANE),
            BlockKind::Material => Some(&schema::MATERIAL),
            BlockKind::Light => light,
        };
        for property in &block.properties {
            if let Some(schema) = schema {
                self.properties.push(PropertyUse {
                    span: property.name.span,
                    schema,
                    row: schema.slot(property.name.name),
                });
            }
            self.expr(&property.value);
        }
    }

    fn expr(&mut self, e: &Expr<'s>) {
        match &e.kind {
            ExprKind::Name(name) => {
                let span = name_span(self.text, e.span, name);
                let variable = self
                    .scopes
                    .iter()
                    .rev()
                    .find_map(|s| s.iter().rev().find(|(n, _)| n == name));
                if let Some(&(_, definition)) = variable {
                    self.references.push(Reference { span, definition });
                } else if CONSTANTS.iter().any(|(c, _)| c == name) {
                    self.constants.push(span);
                } else {
                    self.unresolved.push((name, span));
                }
            }
            ExprKind::Tuple(items) | ExprKind::List(items) => {
                for item in items {
                    self.expr(item);
                }
            }
            ExprKind::Neg(inner) | ExprKind::Not(inner) => self.expr(inner),
            ExprKind::Binary(_, _, operands) | ExprKind::Index(operands, _) => {
                for operand in operands.iter() {
                    self.expr(operand);
                }
            }
            ExprKind::Call(call) => {
                let (name, args) = &**call;
                if let Some(builtin) = BUILTINS.iter().find(|b| b.name == name.name) {
                    self.calls.push((name.span, builtin));
                }
                for arg in args {
                    self.expr(arg);
                }
            }
            ExprKind::If(parts) => {
                for part in parts.iter() {
                    self.expr(part);
                }
            }
            ExprKind::Material(block) => self.block(block, None),
            ExprKind::Number(_)
            | ExprKind::Bool(_)
            | ExprKind::Auto
            | ExprKind::Hex(_)
            | ExprKind::Error => {}
        }
    }

    /// Names that were not variables: uses of materials (declared anywhere in the file).
    fn resolve_materials(&mut self) {
        for (name, span) in std::mem::take(&mut self.unresolved) {
            let material = self
                .definitions
                .iter()
                .position(|d| d.kind == NameKind::Material && d.name == name);
            if let Some(definition) = material {
                self.references.push(Reference { span, definition });
            }
        }
    }
}

/// Where the name itself stands in an expression's span (which may hold parentheses).
fn name_span(text: &str, span: Span, name: &str) -> Span {
    let mut lexer = Lexer::new(&text[..span.end as usize], span.start as usize);
    while let Some((start, token, end)) = lexer.next_token(&mut |_| {}) {
        if token == Token::Ident(name) {
            return Span::new(start, end);
        }
    }
    span
}

/// The outline entry of an item.
fn outline(item: &Item<'_>, text: &str) -> Option<Outline> {
    let entry = |name: String, detail: Option<String>, kind, selection, children| Outline {
        name,
        detail,
        kind,
        span: item.span,
        selection,
        children,
    };
    let value_of = |block: &Block<'_>, property: &str| {
        block
            .properties
            .iter()
            .find(|p| p.name.name == property)
            .map(|p| text[p.value.span.range()].to_string())
    };
    Some(match &item.kind {
        ItemKind::Block(block) => {
            let kind = match block.kind {
                BlockKind::Render | BlockKind::Camera => OutlineKind::Settings,
                _ => OutlineKind::Object,
            };
            let detail = match block.kind {
                BlockKind::Sphere => value_of(block, "center"),
                BlockKind::Plane => value_of(block, "normal"),
                BlockKind::Camera => value_of(block, "eye"),
                _ => None,
            };
            let name = block.kind.keyword().to_string();
            entry(name, detail, kind, block.keyword, Vec::new())
        }
        ItemKind::Material { name, base, .. } => entry(
            name.name.to_string(),
            base.map(|b| format!("from {}", b.name)),
            OutlineKind::Material,
            name.span,
            Vec::new(),
        ),
        ItemKind::Light { kind, block } => entry(
            format!("light {}", kind.name),
            value_of(block, "position").or_else(|| value_of(block, "direction")),
            OutlineKind::Light,
            kind.span,
            Vec::new(),
        ),
        ItemKind::Let { name, value } => entry(
            name.name.to_string(),
            Some(text[value.span.range()].to_string()),
            OutlineKind::Let,
            name.span,
            Vec::new(),
        ),
        ItemKind::For(f) => entry(
            format!("for {}", f.var.name),
            Some(text[f.over.span().range()].to_string()),
            OutlineKind::Control,
            f.var.span,
            f.body.iter().filter_map(|i| outline(i, text)).collect(),
        ),
        ItemKind::If(i) => {
            let mut children: Vec<Outline> =
                i.then.iter().filter_map(|i| outline(i, text)).collect();
            children.extend(
                i.otherwise
                    .iter()
                    .flatten()
                    .filter_map(|i| outline(i, text)),
            );
            entry(
                "if".to_string(),
                Some(text[i.cond.span.range()].to_string()),
                OutlineKind::Control,
                Span::new(item.span.start as usize, item.span.start as usize + 2),
                children,
            )
        }
        ItemKind::Error => return None,
    })
}
