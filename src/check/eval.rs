//! The evaluator: expressions to values, with operators and builtin functions (`builtins`)
//! typed, and a diagnostic (never a panic or a NaN) for every way an expression can go wrong.

use std::rc::Rc;

use glam::DVec3;

use crate::check::block;
use crate::check::error::CheckError;
use crate::check::report::{Reporter, Sink};
use crate::check::schema::{self, MaterialBlock};
use crate::check::scope::{Lookup, Names, NotAValue, Scope};
use crate::check::value::{Type, Value, fmt_num, fmt_vec};
use crate::source::Span;
use crate::syntax::ast::{BinOp, Expr, ExprKind};

mod builtins;

pub use builtins::{BUILTINS, Builtin, CONSTANTS};

/// An evaluated argument with its span.
type Arg = (Value, Span);

/// How many list elements, loop iterations and evaluation steps are left, and whether a limit
/// was hit.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// Loop iterations and list elements left.
    pub iterations: u64,
    /// The limit they started from, for messages.
    pub limit: u64,
    /// Evaluation steps left: items and expressions evaluated.
    pub steps: u64,
    /// The limit they started from, for messages.
    pub step_limit: u64,
    /// Set once a limit is hit: nothing more is evaluated.
    pub exhausted: bool,
}

impl Budget {
    /// Takes one evaluation step, or reports the step limit at `span` (once: nothing is
    /// evaluated after it).
    pub fn step(&mut self, span: Span, report: &mut Reporter<'_>) -> bool {
        if self.exhausted {
            return false;
        }
        if self.steps == 0 {
            self.exhausted = true;
            report.report(CheckError::StepsOverLimit {
                span,
                limit: self.step_limit,
            });
            return false;
        }
        self.steps -= 1;
        true
    }
}

/// Evaluates expressions against the variables in scope, reporting what goes wrong.
pub struct Evaluator<'a, 's> {
    /// The variables.
    pub scope: &'a mut Scope<'s>,
    /// The names that are not variables.
    pub names: &'a mut Names<'s>,
    /// Where problems go.
    pub report: &'a mut Reporter<'s>,
    /// What lists may still take.
    pub budget: &'a mut Budget,
    /// Evaluating the branch of an `if` not taken, for its type only: problems that depend on
    /// values are not reported there.
    pub quiet: bool,
}

impl Sink for Evaluator<'_, '_> {
    fn problem(&mut self, problem: CheckError) {
        self.error(problem);
    }
}

impl<'s> Evaluator<'_, 's> {
    /// Reports a problem, unless it depends on values and this is a branch not taken.
    pub fn error(&mut self, problem: CheckError) {
        if !(self.quiet && problem.depends_on_values()) {
            self.report.report(problem);
        }
    }

    /// Evaluates an expression. `None` means an error was reported (or the expression was
    /// already an error node, or used a variable whose value failed), and the caller should
    /// stay quiet about it.
    pub fn eval(&mut self, expr: &Expr<'s>) -> Option<Value> {
        if !self.budget.step(expr.span, self.report) {
            return None;
        }
        match &expr.kind {
            ExprKind::Number(x) => Some(Value::Number(*x)),
            ExprKind::Bool(b) => Some(Value::Bool(*b)),
            ExprKind::Auto => Some(Value::Auto),
            ExprKind::Hex([r, g, b]) => Some(Value::Color(
                DVec3::new(f64::from(*r), f64::from(*g), f64::from(*b)) / 255.0,
            )),
            ExprKind::Name(name) => self.name(name, expr.span),
            ExprKind::Tuple(items) => self.tuple(items, expr.span),
            ExprKind::List(items) => self.list(items, expr.span),
            ExprKind::Neg(inner) => {
                let value = self.operand(inner)?;
                match value {
                    Value::Number(x) => Some(Value::Number(-x)),
                    Value::Vector(v) => Some(Value::Vector(-v)),
                    Value::Color(c) => Some(Value::Color(-c)),
                    other => {
                        self.error(CheckError::CannotNegate {
                            found: other.ty(),
                            span: inner.span,
                        });
                        None
                    }
                }
            }
            ExprKind::Not(inner) => match self.operand(inner)? {
                Value::Bool(b) => Some(Value::Bool(!b)),
                other => {
                    self.error(CheckError::CannotNot {
                        found: other.ty(),
                        span: inner.span,
                    });
                    None
                }
            },
            ExprKind::Binary(op @ (BinOp::And | BinOp::Or), op_span, operands) => {
                self.logic(*op, *op_span, operands)
            }
            ExprKind::Binary(op, op_span, operands) => {
                let [a, b] = &**operands;
                let va = self.operand(a);
                let vb = self.operand(b);
                let (va, vb) = (va?, vb?);
                let value = match op {
                    BinOp::Eq | BinOp::Ne | BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => {
                        let chained = matches!(
                            a.kind,
                            ExprKind::Binary(
                                BinOp::Eq
                                    | BinOp::Ne
                                    | BinOp::Lt
                                    | BinOp::Le
                                    | BinOp::Gt
                                    | BinOp::Ge,
                                ..
                            )
                        );
                        self.compare(*op, (va, a.span), (vb, b.span), *op_span, chained)?
                    }
                    _ => self.binary(*op, (va, a.span), (vb, b.span), *op_span)?,
                };
                self.finite(value, expr.span)
            }
            ExprKind::Call(call) => {
                let (func, args) = &**call;
                let mut values = Vec::with_capacity(args.len());
                let mut ok = true;
                for arg in args {
                    match self.operand(arg) {
                        Some(v) => values.push((v, arg.span)),
                        None => ok = false,
                    }
                }
                if !ok {
                    return None;
                }
                let value = self.call(func, &values, expr.span)?;
                self.finite(value, expr.span)
            }
            ExprKind::Index(operands, brackets) => self.index(operands, *brackets),
            ExprKind::If(parts) => self.choose(parts),
            ExprKind::Material(block) => {
                let slots = self.block::<{ schema::MATERIAL.props.len() }>(
                    block,
                    &schema::MATERIAL,
                    "a material written in place",
                )?;
                let b = MaterialBlock::read(&slots)?;
                let material = block::material(&b, block.keyword, self);
                Some(Value::Material(Rc::new(material)))
            }
            ExprKind::Error => None,
        }
    }

    /// A variable's value, or the name as a material reference.
    fn name(&mut self, name: &'s str, span: Span) -> Option<Value> {
        match self.scope.lookup(name) {
            Lookup::Value(value) => Some(value),
            Lookup::Poisoned => None,
            Lookup::Unbound => {
                let id = self.names.intern(name);
                let scope = &*self.scope;
                self.names.mention(id, span, || scope.was_bound(name));
                Some(Value::Name(id))
            }
        }
    }

    /// Evaluates an operand of an operator or function: a name that is not a variable is an
    /// error here, since materials take no part in arithmetic.
    fn operand(&mut self, expr: &Expr<'s>) -> Option<Value> {
        // The commonest operand, a vector's component, without the general match.
        if let ExprKind::Number(x) = expr.kind {
            return self
                .budget
                .step(expr.span, self.report)
                .then_some(Value::Number(x));
        }
        let value = self.eval(expr)?;
        match value {
            Value::Name(id) => {
                self.not_a_value(id, expr.span);
                None
            }
            Value::Material(_) => {
                self.error(CheckError::MaterialNotValue {
                    name: "a material written in place".into(),
                    span: expr.span,
                });
                None
            }
            value => Some(value),
        }
    }

    /// A material name (or an unknown name) where a value was needed. A material declared
    /// already is reported now; otherwise the file may still declare it, so what to say is
    /// decided when it is done.
    pub fn not_a_value(&mut self, id: u32, span: Span) {
        if self.names.material(id).is_some() {
            self.error(CheckError::MaterialNotValue {
                name: format!("`{}`", self.names.text(id)),
                span,
            });
            return;
        }
        // Once per place: the iteration note is worded only for the first.
        if self.names.noted_not_a_value(span) {
            return;
        }
        let note = self.report.note();
        self.names.not_a_value(NotAValue { id, span, note });
    }

    fn tuple(&mut self, items: &[Expr<'s>], span: Span) -> Option<Value> {
        if items.len() != 3 {
            self.error(CheckError::BadVector {
                count: items.len(),
                span,
            });
            return None;
        }
        let mut out = [0.0; 3];
        let mut ok = true;
        for (slot, item) in out.iter_mut().zip(items) {
            match self.operand(item) {
                Some(Value::Number(x)) => *slot = x,
                Some(other) => {
                    self.error(CheckError::ComponentNotNumber {
                        found: other.ty(),
                        span: item.span,
                    });
                    ok = false;
                }
                None => ok = false,
            }
        }
        ok.then_some(Value::Vector(DVec3::from_array(out)))
    }

    /// `[a, b, c]`: at least one element, all of one type; the elements count towards the
    /// iteration limit, so that no file builds lists without bound.
    fn list(&mut self, items: &[Expr<'s>], span: Span) -> Option<Value> {
        if items.is_empty() {
            self.error(CheckError::EmptyList { span });
            return None;
        }
        if !self.spend(items.len() as u64, span) {
            return None;
        }
        let mut values = Vec::with_capacity(items.len());
        let mut ok = true;
        for item in items {
            match self.eval(item) {
                Some(value) => values.push((value, item.span)),
                None => ok = false,
            }
        }
        let (first, first_span) = values.first().map(|(v, s)| (v.ty(), *s))?;
        if let Some((other, other_span)) = values.iter().find(|(v, _)| v.ty() != first) {
            self.error(CheckError::MixedList {
                first: (first, first_span),
                other: (other.ty(), *other_span),
            });
            return None;
        }
        ok.then(|| Value::List(values.into_iter().map(|(v, _)| v).collect()))
    }

    /// Takes `n` from the budget of iterations and list elements, or reports the limit.
    pub fn spend(&mut self, n: u64, span: Span) -> bool {
        if self.budget.exhausted {
            return false;
        }
        match self.budget.iterations.checked_sub(n) {
            Some(left) => {
                self.budget.iterations = left;
                true
            }
            None => {
                self.budget.exhausted = true;
                let limit = self.budget.limit;
                self.report.loops.clear();
                self.report
                    .report(CheckError::ListOverLimit { span, limit });
                false
            }
        }
    }

    /// `xs[i]`
    fn index(&mut self, operands: &[Expr<'s>; 2], brackets: Span) -> Option<Value> {
        let [list, index] = operands;
        let items = self.eval(list);
        let at = self.operand(index);
        let (items, at) = (items?, at?);
        let Value::List(items) = items else {
            self.error(CheckError::NotAList {
                found: items.ty(),
                span: list.span,
                need: "only a list can be indexed",
            });
            return None;
        };
        let Value::Number(i) = at else {
            self.error(CheckError::WrongType {
                property: "an index",
                expected: Type::Integer,
                found: at.ty(),
                shown: None,
                span: index.span,
            });
            return None;
        };
        if i.fract() != 0.0 {
            self.error(CheckError::IndexNotInteger {
                found: i,
                span: index.span,
            });
            return None;
        }
        if i < 0.0 || i >= items.len() as f64 {
            self.error(CheckError::IndexOutOfRange {
                index: i,
                len: items.len(),
                span: index.span.to(brackets),
                list: list.span,
            });
            return None;
        }
        Some(items[i as usize].clone())
    }

    /// `if c { a } else { b }`: the branch the condition picks, and the other evaluated for
    /// its type only (both, without a condition), so that both give one type whichever is
    /// taken.
    fn choose(&mut self, parts: &[Expr<'s>; 3]) -> Option<Value> {
        let [cond, then, otherwise] = parts;
        let holds = self.condition(cond);
        let a = self.quietly(holds != Some(true), then);
        let b = self.quietly(holds != Some(false), otherwise);
        if let (Some(va), Some(vb)) = (&a, &b)
            && va.ty() != vb.ty()
        {
            self.error(CheckError::BranchTypes {
                types: [va.ty(), vb.ty()],
                spans: [then.span, otherwise.span],
            });
            return None;
        }
        match holds? {
            true => a,
            false => b,
        }
    }

    /// Evaluates `expr`, quietly if `quiet` (for its type only).
    fn quietly(&mut self, quiet: bool, expr: &Expr<'s>) -> Option<Value> {
        let outer = self.quiet;
        self.quiet = outer || quiet;
        let value = self.eval(expr);
        self.quiet = outer;
        value
    }

    /// A condition's truth, or `None` if it is not a boolean (reported) or failed.
    pub fn condition(&mut self, cond: &Expr<'s>) -> Option<bool> {
        match self.operand(cond)? {
            Value::Bool(b) => Some(b),
            other => {
                self.error(CheckError::ConditionNotBool {
                    found: other.ty(),
                    span: cond.span,
                });
                None
            }
        }
    }

    /// `a && b`, `a || b`: the right operand is evaluated only where it decides the result; it
    /// is still checked for its type where it does not.
    fn logic(&mut self, op: BinOp, span: Span, operands: &[Expr<'s>; 2]) -> Option<Value> {
        let [a, b] = operands;
        let va = self.operand(a);
        let decided = matches!(
            (&va, op),
            (Some(Value::Bool(false)), BinOp::And) | (Some(Value::Bool(true)), BinOp::Or)
        );
        let outer = self.quiet;
        self.quiet = outer || decided;
        let vb = self.operand(b);
        self.quiet = outer;
        let va = va?;
        let vb = match vb {
            Some(vb) => vb,
            // Not needed: its value does not matter, only that it had no type error.
            None if decided => return Some(va),
            None => return None,
        };
        match (&va, &vb) {
            (Value::Bool(x), Value::Bool(y)) => Some(Value::Bool(match op {
                BinOp::And => *x && *y,
                _ => *x || *y,
            })),
            _ => {
                self.error(CheckError::BadLogic {
                    op: op.symbol(),
                    types: [va.ty(), vb.ty()],
                    span,
                    operands: [a.span, b.span],
                });
                None
            }
        }
    }

    /// `==`, `!=` on numbers, vectors, colours and booleans; `<`, `<=`, `>`, `>=` on numbers.
    fn compare(
        &mut self,
        op: BinOp,
        (a, sa): Arg,
        (b, sb): Arg,
        span: Span,
        chained: bool,
    ) -> Option<Value> {
        use Value::*;
        let equal = match (&a, &b) {
            (Number(x), Number(y)) => Some(x == y),
            (Vector(x), Vector(y)) | (Color(x), Color(y)) => Some(x == y),
            (Bool(x), Bool(y)) => Some(x == y),
            _ => None,
        };
        let result = match (op, &a, &b, equal) {
            (BinOp::Eq, _, _, Some(e)) => Some(e),
            (BinOp::Ne, _, _, Some(e)) => Some(!e),
            (BinOp::Lt, Number(x), Number(y), _) => Some(x < y),
            (BinOp::Le, Number(x), Number(y), _) => Some(x <= y),
            (BinOp::Gt, Number(x), Number(y), _) => Some(x > y),
            (BinOp::Ge, Number(x), Number(y), _) => Some(x >= y),
            _ => None,
        };
        match result {
            Some(r) => Some(Bool(r)),
            None => {
                self.error(CheckError::BadComparison {
                    op: op.symbol(),
                    types: [a.ty(), b.ty()],
                    span,
                    operands: [sa, sb],
                    chained,
                });
                None
            }
        }
    }

    /// `span` is the operator's.
    fn binary(&mut self, op: BinOp, (a, sa): Arg, (b, sb): Arg, span: Span) -> Option<Value> {
        use Value::*;
        let value = match (op, &a, &b) {
            (BinOp::Add, Number(x), Number(y)) => Number(x + y),
            (BinOp::Add, Vector(x), Vector(y)) => Vector(*x + *y),
            (BinOp::Add, Color(x), Color(y)) => Color(*x + *y),
            (BinOp::Sub, Number(x), Number(y)) => Number(x - y),
            (BinOp::Sub, Vector(x), Vector(y)) => Vector(*x - *y),
            (BinOp::Sub, Color(x), Color(y)) => Color(*x - *y),
            (BinOp::Mul, Number(x), Number(y)) => Number(x * y),
            (BinOp::Mul, Number(x), Vector(v)) | (BinOp::Mul, Vector(v), Number(x)) => {
                Vector(*x * *v)
            }
            (BinOp::Mul, Number(x), Color(c)) | (BinOp::Mul, Color(c), Number(x)) => Color(*x * *c),
            (BinOp::Mul, Color(x), Color(y)) => Color(*x * *y),
            (BinOp::Div | BinOp::Rem, Number(_) | Vector(_) | Color(_), Number(y)) if *y == 0.0 => {
                self.error(CheckError::DivisionByZero {
                    divisor: sb,
                    op: span,
                });
                return None;
            }
            (BinOp::Div, Number(x), Number(y)) => Number(x / y),
            (BinOp::Div, Vector(v), Number(y)) => Vector(*v / *y),
            (BinOp::Div, Color(c), Number(y)) => Color(*c / *y),
            (BinOp::Rem, Number(x), Number(y)) => Number(floored_rem(*x, *y)),
            _ => {
                self.error(CheckError::BadOperands {
                    op: op.symbol(),
                    types: [a.ty(), b.ty()],
                    span,
                    operands: [sa, sb],
                });
                return None;
            }
        };
        Some(value)
    }

    /// Rejects infinite and NaN results at the expression that produced them.
    fn finite(&mut self, value: Value, span: Span) -> Option<Value> {
        let shown = match value {
            Value::Number(x) if !x.is_finite() => fmt_num(x),
            Value::Vector(v) | Value::Color(v) if !v.is_finite() => fmt_vec(v),
            _ => return Some(value),
        };
        self.error(CheckError::NotFinite { shown, span });
        None
    }
}

/// The remainder of `x / y` with the sign of `y`: `x − y·floor(x / y)`, as GLSL's `mod` (the
/// OpenGL Shading Language 4.60 specification §8.3), so that `i % 2` is 0 or 1 for negative `i`
/// too. Computed from the exact truncated remainder (`fmod`); where adding `y` to a tiny
/// remainder of the other sign rounds to `y` itself, the largest number below `y` is taken, so
/// that the result is always within `[0, y)` (or `(y, 0]`).
pub fn floored_rem(x: f64, y: f64) -> f64 {
    let r = x % y;
    if r == 0.0 || (r < 0.0) == (y < 0.0) {
        return r;
    }
    let shifted = r + y;
    if shifted == y {
        if y > 0.0 { y.next_down() } else { y.next_up() }
    } else {
        shifted
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn remainders_have_the_sign_of_the_divisor() {
        // By hand: −7 = 3·(−3) + 2; 7 = (−3)·(−3) − 2; 5.5 = 2·2 + 1.5.
        assert_eq!(floored_rem(7.0, 3.0), 1.0);
        assert_eq!(floored_rem(-7.0, 3.0), 2.0);
        assert_eq!(floored_rem(7.0, -3.0), -2.0);
        assert_eq!(floored_rem(-7.0, -3.0), -1.0);
        assert_eq!(floored_rem(5.5, 2.0), 1.5);
        assert_eq!(floored_rem(-6.0, 3.0), 0.0);
        // A tiny negative remainder stays below the divisor.
        let r = floored_rem(-1e-20, 3.0);
        assert!(r < 3.0 && r > 2.999_999);
    }
}
