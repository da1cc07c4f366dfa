//! The evaluator: expressions to values, with operators and builtin functions typed, and a
//! diagnostic (never a panic or a NaN) for every way an expression can go wrong.

use glam::DVec3;

use crate::check::error::{CheckError, Domain};
use crate::check::report::Reporter;
use crate::check::scope::{Lookup, Names, NotAValue, Scope};
use crate::check::value::{Value, fmt_num, fmt_vec};
use crate::diag::closest;
use crate::source::Span;
use crate::syntax::ast::{BinOp, Expr, ExprKind, Ident};

/// A builtin function.
#[derive(Clone, Copy, Debug)]
pub struct Builtin {
    /// Its name.
    pub name: &'static str,
    /// The argument counts it takes.
    pub arity: &'static [usize],
    /// How it is called, for documentation and hover.
    pub signature: &'static str,
    /// What it does, in one line.
    pub doc: &'static str,
}

const fn builtin(
    name: &'static str,
    arity: &'static [usize],
    signature: &'static str,
    doc: &'static str,
) -> Builtin {
    Builtin {
        name,
        arity,
        signature,
        doc,
    }
}

/// The builtin functions: the one table that calls, did-you-mean, the documentation test and
/// the language server read.
pub const BUILTINS: &[Builtin] = &[
    builtin(
        "rgb",
        &[1, 3],
        "rgb(v) or rgb(r, g, b)",
        "A colour: a grey from a number, the components of a vector, or three numbers.",
    ),
    builtin("sin", &[1], "sin(x)", "Sine of an angle in radians."),
    builtin("cos", &[1], "cos(x)", "Cosine of an angle in radians."),
    builtin("tan", &[1], "tan(x)", "Tangent of an angle in radians."),
    builtin("asin", &[1], "asin(x)", "Arcsine in radians; x in [-1, 1]."),
    builtin(
        "acos",
        &[1],
        "acos(x)",
        "Arccosine in radians; x in [-1, 1].",
    ),
    builtin("atan", &[1], "atan(x)", "Arctangent in radians."),
    builtin(
        "atan2",
        &[2],
        "atan2(y, x)",
        "The angle of the point (x, y) in radians.",
    ),
    builtin("sqrt", &[1], "sqrt(x)", "Square root; x ≥ 0."),
    builtin(
        "abs",
        &[1],
        "abs(x)",
        "Absolute value of a number, or of each component of a vector.",
    ),
    builtin("exp", &[1], "exp(x)", "e to the power x."),
    builtin("ln", &[1], "ln(x)", "Natural logarithm; x > 0."),
    builtin("floor", &[1], "floor(x)", "The largest whole number ≤ x."),
    builtin("ceil", &[1], "ceil(x)", "The smallest whole number ≥ x."),
    builtin(
        "round",
        &[1],
        "round(x)",
        "The nearest whole number; halves away from 0.",
    ),
    builtin("radians", &[1], "radians(d)", "Degrees to radians."),
    builtin("degrees", &[1], "degrees(r)", "Radians to degrees."),
    builtin("pow", &[2], "pow(a, b)", "a to the power b."),
    builtin(
        "min",
        &[2],
        "min(a, b)",
        "The smaller of two numbers, vectors or colours (componentwise).",
    ),
    builtin(
        "max",
        &[2],
        "max(a, b)",
        "The larger of two numbers, vectors or colours (componentwise).",
    ),
    builtin(
        "mix",
        &[3],
        "mix(a, b, t)",
        "a + (b − a)·t, for two numbers, vectors or colours.",
    ),
    builtin("dot", &[2], "dot(a, b)", "The dot product of two vectors."),
    builtin(
        "cross",
        &[2],
        "cross(a, b)",
        "The cross product of two vectors.",
    ),
    builtin(
        "normalize",
        &[1],
        "normalize(v)",
        "The unit vector along v; v non-zero.",
    ),
    builtin("length", &[1], "length(v)", "The length of a vector."),
];

/// The builtin constants.
pub const CONSTANTS: &[(&str, f64)] = &[("pi", std::f64::consts::PI)];

/// An evaluated argument with its span.
type Arg = (Value, Span);

/// Evaluates expressions against the variables in scope, reporting what goes wrong.
pub struct Evaluator<'a, 's> {
    /// The variables.
    pub scope: &'a mut Scope<'s>,
    /// The names that are not variables.
    pub names: &'a mut Names<'s>,
    /// Where problems go.
    pub report: &'a mut Reporter<'s>,
}

impl<'s> Evaluator<'_, 's> {
    /// Evaluates an expression. `None` means an error was reported (or the expression was
    /// already an error node, or used a variable whose value failed), and the caller should
    /// stay quiet about it.
    pub fn eval(&mut self, expr: &Expr<'s>) -> Option<Value> {
        match &expr.kind {
            ExprKind::Number(x) => Some(Value::Number(*x)),
            ExprKind::Bool(b) => Some(Value::Bool(*b)),
            ExprKind::Auto => Some(Value::Auto),
            ExprKind::Hex([r, g, b]) => Some(Value::Color(
                DVec3::new(f64::from(*r), f64::from(*g), f64::from(*b)) / 255.0,
            )),
            ExprKind::Name(name) => self.name(name),
            ExprKind::Tuple(items) => self.tuple(items, expr.span),
            ExprKind::Neg(inner) => {
                let value = self.operand(inner)?;
                match value {
                    Value::Number(x) => Some(Value::Number(-x)),
                    Value::Vector(v) => Some(Value::Vector(-v)),
                    Value::Color(c) => Some(Value::Color(-c)),
                    other => {
                        self.report.report(CheckError::CannotNegate {
                            found: other.ty(),
                            span: inner.span,
                        });
                        None
                    }
                }
            }
            ExprKind::Binary(op, op_span, operands) => {
                let [a, b] = &**operands;
                let va = self.operand(a);
                let vb = self.operand(b);
                let (va, vb) = (va?, vb?);
                let value = self.binary(*op, (va, a.span), (vb, b.span), *op_span)?;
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
            ExprKind::Error => None,
        }
    }

    /// A variable's value, or the name as a material reference.
    fn name(&mut self, name: &'s str) -> Option<Value> {
        match self.scope.lookup(name) {
            Lookup::Value(value) => Some(value),
            Lookup::Poisoned => None,
            Lookup::Unbound => Some(Value::Name(self.names.intern(name))),
        }
    }

    /// Evaluates an operand of an operator or function: a name that is not a variable is an
    /// error here, since materials take no part in arithmetic.
    fn operand(&mut self, expr: &Expr<'s>) -> Option<Value> {
        let value = self.eval(expr)?;
        if let Value::Name(id) = value {
            self.not_a_value(id, expr.span);
            return None;
        }
        Some(value)
    }

    /// A material name (or an unknown name) where a value was needed. A material declared
    /// already is reported now; otherwise the file may still declare it, so what to say is
    /// decided when it is done.
    pub fn not_a_value(&mut self, id: u32, span: Span) {
        if self.names.material(id).is_some() {
            self.report.report(CheckError::MaterialNotValue {
                name: self.names.text(id).to_string(),
                span,
            });
            return;
        }
        if self.names.is_noted_not_a_value(span) {
            return;
        }
        let suggestion = self.scope.closest(self.names.text(id));
        let note = self.report.note();
        self.names.not_a_value(NotAValue {
            id,
            span,
            note,
            suggestion,
        });
    }

    fn tuple(&mut self, items: &[Expr<'s>], span: Span) -> Option<Value> {
        if items.len() != 3 {
            self.report.report(CheckError::BadVector {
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
                    self.report.report(CheckError::ComponentNotNumber {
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

    /// `span` is the operator's.
    fn binary(&mut self, op: BinOp, (a, sa): Arg, (b, sb): Arg, span: Span) -> Option<Value> {
        use Value::*;
        let value = match (op, a, b) {
            (BinOp::Add, Number(x), Number(y)) => Number(x + y),
            (BinOp::Add, Vector(x), Vector(y)) => Vector(x + y),
            (BinOp::Add, Color(x), Color(y)) => Color(x + y),
            (BinOp::Sub, Number(x), Number(y)) => Number(x - y),
            (BinOp::Sub, Vector(x), Vector(y)) => Vector(x - y),
            (BinOp::Sub, Color(x), Color(y)) => Color(x - y),
            (BinOp::Mul, Number(x), Number(y)) => Number(x * y),
            (BinOp::Mul, Number(x), Vector(v)) | (BinOp::Mul, Vector(v), Number(x)) => {
                Vector(x * v)
            }
            (BinOp::Mul, Number(x), Color(c)) | (BinOp::Mul, Color(c), Number(x)) => Color(x * c),
            (BinOp::Mul, Color(x), Color(y)) => Color(x * y),
            (BinOp::Div, Number(_) | Vector(_) | Color(_), Number(0.0)) => {
                self.report.report(CheckError::DivisionByZero {
                    divisor: sb,
                    op: span,
                });
                return None;
            }
            (BinOp::Div, Number(x), Number(y)) => Number(x / y),
            (BinOp::Div, Vector(v), Number(y)) => Vector(v / y),
            (BinOp::Div, Color(c), Number(y)) => Color(c / y),
            (op, a, b) => {
                self.report.report(CheckError::BadOperands {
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

    fn call(&mut self, func: &Ident<'s>, args: &[Arg], span: Span) -> Option<Value> {
        use Value::*;
        let Some(builtin) = BUILTINS.iter().find(|b| b.name == func.name) else {
            self.report.report(CheckError::UnknownFunction {
                name: func.name.to_string(),
                span: func.span,
                suggestion: closest(func.name, BUILTINS.iter().map(|b| b.name)),
            });
            return None;
        };
        let name = builtin.name;
        if !builtin.arity.contains(&args.len()) {
            let wanted = match builtin.arity {
                [1, 3] => "1 or 3 arguments",
                [1] => "1 argument",
                [2] => "2 arguments",
                _ => "3 arguments",
            };
            self.report.report(CheckError::WrongArgumentCount {
                function: name,
                wanted,
                found: args.len(),
                span,
            });
            return None;
        }
        let value = match (name, args) {
            ("rgb", [(Number(v), _)]) => Color(DVec3::splat(*v)),
            ("rgb", [(Vector(v), _)]) => Color(*v),
            ("rgb", [(Number(r), _), (Number(g), _), (Number(b), _)]) => {
                Color(DVec3::new(*r, *g, *b))
            }
            ("dot", [(Vector(a), _), (Vector(b), _)]) => Number(a.dot(*b)),
            ("cross", [(Vector(a), _), (Vector(b), _)]) => Vector(a.cross(*b)),
            ("length", [(Vector(v), _)]) => Number(v.length()),
            ("normalize", [(Vector(v), s)]) => {
                let len = v.length();
                if len == 0.0 || !len.is_finite() {
                    return self.domain(Domain::NormalizeZero, *s);
                }
                Vector(*v / len)
            }
            ("abs", [(Number(x), _)]) => Number(x.abs()),
            ("abs", [(Vector(v), _)]) => Vector(v.abs()),
            ("min", [(Number(a), _), (Number(b), _)]) => Number(a.min(*b)),
            ("max", [(Number(a), _), (Number(b), _)]) => Number(a.max(*b)),
            ("min", [(Vector(a), _), (Vector(b), _)]) => Vector(a.min(*b)),
            ("max", [(Vector(a), _), (Vector(b), _)]) => Vector(a.max(*b)),
            ("min", [(Color(a), _), (Color(b), _)]) => Color(a.min(*b)),
            ("max", [(Color(a), _), (Color(b), _)]) => Color(a.max(*b)),
            ("mix", [(a, _), (b, _), (Number(t), _)]) => match (a, b) {
                (Number(a), Number(b)) => Number(a + (b - a) * t),
                (Vector(a), Vector(b)) => Vector(a.lerp(*b, *t)),
                (Color(a), Color(b)) => Color(a.lerp(*b, *t)),
                _ => {
                    return self.bad_args(
                        name,
                        func.span,
                        args,
                        "two values of one kind and a number",
                    );
                }
            },
            ("pow", [(Number(a), _), (Number(b), _)]) => {
                let r = a.powf(*b);
                if r.is_nan() {
                    return self.domain(Domain::Pow(*a, *b), span);
                }
                Number(r)
            }
            ("atan2", [(Number(y), _), (Number(x), _)]) => Number(y.atan2(*x)),
            (_, [(Number(x), s)]) if !matches!(name, "length" | "normalize" | "rgb" | "abs") => {
                let x = *x;
                let r = match name {
                    "sin" => x.sin(),
                    "cos" => x.cos(),
                    "tan" => x.tan(),
                    "asin" | "acos" if !(-1.0..=1.0).contains(&x) => {
                        return self.domain(Domain::NotUnit(name, x), *s);
                    }
                    "asin" => x.asin(),
                    "acos" => x.acos(),
                    "atan" => x.atan(),
                    "sqrt" if x < 0.0 => return self.domain(Domain::SqrtNegative(x), *s),
                    "sqrt" => x.sqrt(),
                    "exp" => x.exp(),
                    "ln" if x <= 0.0 => return self.domain(Domain::LnNotPositive(x), *s),
                    "ln" => x.ln(),
                    "floor" => x.floor(),
                    "ceil" => x.ceil(),
                    "round" => x.round(),
                    "radians" => x.to_radians(),
                    "degrees" => x.to_degrees(),
                    _ => return self.bad_args(name, func.span, args, "other arguments"),
                };
                Number(r)
            }
            _ => {
                let wanted = match name {
                    "rgb" => "numbers, or one vector",
                    "dot" | "cross" => "two vectors",
                    "length" | "normalize" => "a vector",
                    "min" | "max" => "two values of one kind",
                    "abs" => "a number or a vector",
                    _ => "numbers",
                };
                return self.bad_args(name, func.span, args, wanted);
            }
        };
        Some(value)
    }

    fn bad_args(
        &mut self,
        function: &'static str,
        span: Span,
        args: &[Arg],
        wanted: &'static str,
    ) -> Option<Value> {
        self.report.report(CheckError::BadArguments {
            function,
            wanted,
            span,
            args: args.iter().map(|(v, s)| (v.ty(), *s)).collect(),
        });
        None
    }

    fn domain(&mut self, domain: Domain, span: Span) -> Option<Value> {
        self.report.report(CheckError::Domain { domain, span });
        None
    }

    /// Rejects infinite and NaN results at the expression that produced them.
    fn finite(&mut self, value: Value, span: Span) -> Option<Value> {
        let shown = match value {
            Value::Number(x) if !x.is_finite() => fmt_num(x),
            Value::Vector(v) | Value::Color(v) if !v.is_finite() => fmt_vec(v),
            _ => return Some(value),
        };
        self.report.report(CheckError::NotFinite { shown, span });
        None
    }
}
