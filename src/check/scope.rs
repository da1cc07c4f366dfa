//! Names: variables in nested scopes, and the names that are not variables, which are material
//! references resolved when the whole file has been read (materials may be declared after their
//! use, so what such a name is — a material, or a typo — is only known then).

use std::collections::HashSet;

use crate::check::value::Value;
use crate::source::Span;
use crate::syntax::ast::Ident;

/// Up to this many variables in scope, a lookup scans them rather than hashing the name.
const FEW_VARS: usize = 8;

/// A variable binding.
struct Var<'s> {
    name: &'s str,
    /// `None` when the `let`'s value failed (and was reported): uses of it stay quiet.
    value: Option<Value>,
    span: Span,
    used: bool,
    /// Loop variables are not reported when unused.
    is_loop: bool,
}

/// What a name refers to, among the variables.
#[derive(Clone, Debug, PartialEq)]
pub enum Lookup {
    /// A variable with this value.
    Value(Value),
    /// A variable whose `let` failed: already reported.
    Poisoned,
    /// No variable of this name is in scope.
    Unbound,
}

/// The variables in scope: the builtin constants, then the file scope, then one scope per loop
/// iteration being evaluated.
pub struct Scope<'s> {
    vars: Vec<Var<'s>>,
    /// Start of each open scope in `vars`.
    starts: Vec<usize>,
    /// Every name ever bound, with its first binding, in the order first bound: for
    /// did-you-mean and "defined elsewhere" when the file is done, in an order that does not
    /// depend on hashing.
    ever_bound: Vec<(&'s str, Span)>,
    ever_bound_index: foldhash::HashSet<&'s str>,
    /// Where each name is bound in `vars`, innermost last: a lookup costs the same with a
    /// thousand `let`s in scope as with one.
    index: foldhash::HashMap<&'s str, Vec<u32>>,
}

impl<'s> Scope<'s> {
    /// The builtin constants, and an empty file scope.
    pub fn new(constants: &[(&'static str, f64)]) -> Self {
        let vars = constants
            .iter()
            .map(|&(name, value)| Var {
                name,
                value: Some(Value::Number(value)),
                span: Span::default(),
                used: true,
                is_loop: false,
            })
            .collect::<Vec<_>>();
        let mut index = foldhash::HashMap::<&str, Vec<u32>>::default();
        for (i, v) in vars.iter().enumerate() {
            index.entry(v.name).or_default().push(i as u32);
        }
        Scope {
            starts: vec![vars.len()],
            ever_bound: Vec::new(),
            ever_bound_index: vars.iter().map(|v| v.name).collect(),
            vars,
            index,
        }
    }

    /// A variable's value, marking it used.
    pub fn lookup(&mut self, name: &str) -> Lookup {
        // A few variables are found faster by looking than by hashing.
        let at = if self.vars.len() <= FEW_VARS {
            self.vars.iter().rposition(|v| v.name == name)
        } else {
            let stack = self.index.get(name);
            stack.and_then(|s| s.last()).map(|&i| i as usize)
        };
        match at.map(|i| &mut self.vars[i]) {
            Some(var) => {
                var.used = true;
                var.value.clone().map_or(Lookup::Poisoned, Lookup::Value)
            }
            None => Lookup::Unbound,
        }
    }

    /// Binds a name in the innermost scope (`None`: its value failed), or returns the span of
    /// the binding of that name already there.
    pub fn bind(
        &mut self,
        name: Ident<'s>,
        value: Option<Value>,
        is_loop: bool,
    ) -> Result<(), Span> {
        let start = self.starts.last().copied().unwrap_or(0);
        // The innermost binding of the name, through the index: a body of a thousand `let`s
        // binds each in constant time.
        let innermost = self.index.get(name.name).and_then(|s| s.last());
        if let Some(&at) = innermost.filter(|&&at| at as usize >= start) {
            return Err(self.vars[at as usize].span);
        }
        if self.ever_bound_index.insert(name.name) {
            self.ever_bound.push((name.name, name.span));
        }
        self.index
            .entry(name.name)
            .or_default()
            .push(self.vars.len() as u32);
        self.vars.push(Var {
            name: name.name,
            used: value.is_none(),
            value,
            span: name.span,
            is_loop,
        });
        Ok(())
    }

    /// Whether a variable of this name has been bound so far, in any scope.
    pub fn was_bound(&self, name: &str) -> bool {
        self.ever_bound_index.contains(name)
    }

    /// Every name ever bound in the file (in any scope), with where it was first bound, and
    /// the builtin constants.
    pub fn ever_bound(&self) -> impl Iterator<Item = (&'s str, Span)> + '_ {
        let constants = self.vars[..self.starts[0]].iter();
        constants
            .map(|v| (v.name, v.span))
            .chain(self.ever_bound.iter().copied())
    }

    /// Opens a scope.
    pub fn push(&mut self) {
        self.starts.push(self.vars.len());
    }

    /// Closes the innermost scope, returning its unused `let`s.
    pub fn pop(&mut self) -> Vec<(&'s str, Span)> {
        let start = self.starts.pop().unwrap_or(0);
        let unused = self.unused(start);
        for var in &self.vars[start..] {
            if let Some(stack) = self.index.get_mut(var.name) {
                stack.pop();
            }
        }
        self.vars.truncate(start);
        unused
    }

    /// The unused `let`s of the file scope, when the file is done.
    pub fn finish(&mut self) -> Vec<(&'s str, Span)> {
        let start = self.starts.first().copied().unwrap_or(0);
        self.unused(start)
    }

    fn unused(&self, start: usize) -> Vec<(&'s str, Span)> {
        let is_unused =
            |v: &Var<'_>| !v.used && !v.is_loop && !v.name.starts_with('_') && !v.span.is_empty();
        // The common case, once per loop iteration: nothing to report, nothing to allocate.
        if !self.vars[start..].iter().any(is_unused) {
            return Vec::new();
        }
        self.vars[start..]
            .iter()
            .filter(|v| is_unused(v))
            .map(|v| (v.name, v.span))
            .collect()
    }
}

/// A name that is not a variable.
#[derive(Clone, Debug)]
pub struct NameInfo<'s> {
    /// The name.
    pub text: &'s str,
    /// Index of the material declared with this name, once declared.
    pub material: Option<u32>,
    /// Whether an object (or another material, as its base) uses it as its material.
    pub used: bool,
    /// The first place it is written as a value: if no material has this name, the mistake is
    /// reported there, once.
    pub first_mention: Option<Span>,
    /// Whether a variable of this name had been bound, in a scope closed by then, at the first
    /// mention.
    pub bound_before: bool,
    /// Whether that first mention is the whole value of a `material:` property, so that an
    /// unknown name there is an unknown material rather than an unknown variable.
    pub mentioned_as_material: bool,
}

/// A name used where a value is needed, before the file said whether it is a material.
#[derive(Clone, Debug)]
pub struct NotAValue {
    /// The name's id.
    pub id: u32,
    /// Where it is used.
    pub span: Span,
    /// The loop iteration, if in a loop.
    pub note: Option<String>,
}

/// The names that are not variables, interned, with what is known of each.
#[derive(Default)]
pub struct Names<'s> {
    /// foldhash, not SipHash: a material name is hashed once per object, and foldhash's seed is
    /// still random per map, so no file can aim at collisions.
    ids: foldhash::HashMap<&'s str, u32>,
    /// By id.
    pub infos: Vec<NameInfo<'s>>,
    /// Uses where a value was needed, to be reported when the file is done.
    pub not_values: Vec<NotAValue>,
    /// The places in `not_values`, so a loop records each once.
    not_value_spans: HashSet<Span>,
    /// Materials offered as a did-you-mean: not reported as unused too.
    pub suggested: HashSet<&'s str>,
}

impl<'s> Names<'s> {
    /// The id of a name.
    pub fn intern(&mut self, name: &'s str) -> u32 {
        if let Some(&id) = self.ids.get(name) {
            return id;
        }
        let id = self.infos.len() as u32;
        self.infos.push(NameInfo {
            text: name,
            material: None,
            used: false,
            first_mention: None,
            bound_before: false,
            mentioned_as_material: false,
        });
        self.ids.insert(name, id);
        id
    }

    /// The id of a name, if it has one.
    pub fn id(&self, name: &str) -> Option<u32> {
        self.ids.get(name).copied()
    }

    /// The name of an id.
    pub fn text(&self, id: u32) -> &'s str {
        self.infos[id as usize].text
    }

    /// The material declared with this name, if one is (so far).
    pub fn material(&self, id: u32) -> Option<u32> {
        self.infos[id as usize].material
    }

    /// Notes the first place the name is written as a value, and whether a variable of this
    /// name had been bound by then (in a scope that has since closed).
    pub fn mention(&mut self, id: u32, span: Span, bound_before: impl FnOnce() -> bool) {
        let info = &mut self.infos[id as usize];
        if info.first_mention.is_none() {
            info.first_mention = Some(span);
            info.bound_before = bound_before();
        }
    }

    /// Notes a use of the name as a material; `span` is where it is written, if it is the
    /// whole value of a `material:` property.
    pub fn use_as_material(&mut self, id: u32, span: Option<Span>) {
        let info = &mut self.infos[id as usize];
        info.used = true;
        if let (Some(span), Some(first)) = (span, info.first_mention)
            && span == first
        {
            info.mentioned_as_material = true;
        }
    }

    /// Whether a use where a value was needed is already noted at this place.
    pub fn noted_not_a_value(&self, span: Span) -> bool {
        self.not_value_spans.contains(&span)
    }

    /// Notes a use of the name where a value was needed, once per place.
    pub fn not_a_value(&mut self, use_: NotAValue) {
        if self.not_value_spans.insert(use_.span) {
            self.not_values.push(use_);
        }
    }
}
