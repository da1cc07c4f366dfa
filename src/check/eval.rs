//! Expression evaluation: operators, builtin functions and their typing, with a diagnostic
//! (never a panic or a NaN) for every way an expression can go wrong.

use glam::DVec3;

use crate::check::Checker;
use crate::check::value::{Value, fmt_num, fmt_vec};
use crate::diag::{Code, Diag, closest};
use crate::syntax::Span;
use crate::syntax::ast::{BinOp, Expr, ExprKind, Ident};

/// The builtin functions, for did-you-mean and the documentation test.
pub const FUNCTIONS: &[&str] = &[
    "rgb",
    "sin",
    "cos",
    "tan",
    "asin",
    "acos",
    "atan",
    "atan2",
    "sqrt",
    "abs",
    "exp",
    "ln",
    "floor",
    "ceil",
    "round",
    "radians",
    "degrees",
    "pow",
    "min",
    "max",
    "mix",
    "dot",
    "cross",
    "normalize",
    "length",
];

/// The builtin constants.
pub const CONSTANTS: &[(&str, f64)] = &[("pi", std::f64::consts::PI)];

/// An evaluated argument with its span.
type Arg = (Value, Span);

impl<'s> Checker<'s> {
    /// Evaluates an expression. `None` means an error was reported (or the expression was
    /// already an error node), and the caller should stay quiet about it.
    pub(crate) fn eval(&mut self, expr: &Expr<'s>) -> Option<Value> {
        match &expr.kind {
            ExprKind::Number(x) => Some(Value::Number(*x)),
            ExprKind::Bool(b) => Some(Value::Bool(*b)),
            ExprKind::Auto => Some(Value::Auto),
            ExprKind::Hex([r, g, b]) => Some(Value::Color(
                DVec3::new(*r as f64, *g as f64, *b as f64) / 255.0,
            )),
            ExprKind::Name(name) => Some(self.lookup(name)),
            ExprKind::Tuple(items) => self.eval_tuple(items, expr.span),
            ExprKind::Neg(inner) => {
                let value = self.eval_operand(inner)?;
                match value {
                    Value::Number(x) => Some(Value::Number(-x)),
                    Value::Vector(v) => Some(Value::Vector(-v)),
                    Value::Color(c) => Some(Value::Color(-c)),
                    other => {
                        self.error(
                            Diag::error(
                                Code::TypeMismatch,
                                format!("cannot negate {}", other.describe()),
                            )
                            .with_label(inner.span, format!("this is {}", other.describe())),
                        );
                        None
                    }
                }
            }
            ExprKind::Binary(op, op_span, operands) => {
                let [a, b] = &**operands;
                let va = self.eval_operand(a);
                let vb = self.eval_operand(b);
                let (va, vb) = (va?, vb?);
                let value = self.binary(*op, (va, a.span), (vb, b.span), *op_span)?;
                self.finite(value, expr.span)
            }
            ExprKind::Call(call) => {
                let (func, args) = &**call;
                let mut values = Vec::with_capacity(args.len());
                let mut ok = true;
                for arg in args {
                    match self.eval_operand(arg) {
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

    /// Evaluates an operand of an operator or function: a name that is not a variable is an
    /// error here, since materials take no part in arithmetic.
    fn eval_operand(&mut self, expr: &Expr<'s>) -> Option<Value> {
        let value = self.eval(expr)?;
        if let Value::Name(id) = value {
            self.not_a_value(id, expr.span);
            return None;
        }
        Some(value)
    }

    /// Reports a material name (or an unknown name) where a value was needed.
    pub(crate) fn not_a_value(&mut self, id: u32, span: Span) {
        let name = self.name_text(id);
        if self.is_declared_material(id) {
            self.error(
                Diag::error(
                    Code::TypeMismatch,
                    format!("`{name}` is a material, not a value"),
                )
                .with_label(span, "a material name cannot be used in arithmetic"),
            );
        } else {
            let help = self.suggest_variable(name);
            self.error(
                Diag::error(Code::UnknownVariable, format!("unknown variable `{name}`"))
                    .with_label(span, "not defined by any `let` or `for` in scope")
                    .with_help_opt(help),
            );
        }
    }

    fn eval_tuple(&mut self, items: &[Expr<'s>], span: Span) -> Option<Value> {
        if items.len() != 3 {
            self.error(
                Diag::error(
                    Code::BadVector,
                    format!("a vector has 3 components, found {}", items.len()),
                )
                .with_label(span, "write vectors as `(x, y, z)`"),
            );
            return None;
        }
        let mut out = [0.0; 3];
        let mut ok = true;
        for (slot, item) in out.iter_mut().zip(items) {
            match self.eval_operand(item) {
                Some(Value::Number(x)) => *slot = x,
                Some(other) => {
                    self.error(
                        Diag::error(
                            Code::TypeMismatch,
                            format!("expected a number, found {}", other.describe()),
                        )
                        .with_label(item.span, "vector components are numbers"),
                    );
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
                self.error(
                    Diag::error(Code::DivisionByZero, "division by zero")
                        .with_label(sb, "this is zero")
                        .with_label(span, "divided here"),
                );
                return None;
            }
            (BinOp::Div, Number(x), Number(y)) => Number(x / y),
            (BinOp::Div, Vector(v), Number(y)) => Vector(v / y),
            (BinOp::Div, Color(c), Number(y)) => Color(c / y),
            (op, a, b) => {
                let verb = match op {
                    BinOp::Add => "add",
                    BinOp::Sub => "subtract",
                    BinOp::Mul => "multiply",
                    BinOp::Div => "divide",
                };
                let help = match (op, a, b) {
                    (BinOp::Mul, Vector(_), Vector(_)) => {
                        Some("use `dot(a, b)` or `cross(a, b)`".to_string())
                    }
                    (_, Vector(_), Color(_)) | (_, Color(_), Vector(_)) => {
                        Some("colors and vectors do not mix; write colors with `rgb(...)`".into())
                    }
                    (BinOp::Add | BinOp::Sub, Number(_), Vector(_) | Color(_))
                    | (BinOp::Add | BinOp::Sub, Vector(_) | Color(_), Number(_)) => {
                        Some("only values of one kind add up: write `(x, y, z)` or `rgb(v)`".into())
                    }
                    (BinOp::Div, Number(_), _) => {
                        Some("a number can only be divided by a number".into())
                    }
                    _ => None,
                };
                let what = if a.describe() == b.describe() {
                    format!("two {}s", a.describe().trim_start_matches("a "))
                } else {
                    format!("{} and {}", a.describe(), b.describe())
                };
                self.error(
                    Diag::error(Code::TypeMismatch, format!("cannot {verb} {what}"))
                        .with_label(span, format!("`{}` is not defined for these", op.symbol()))
                        .with_label(sa, format!("this is {}", a.describe()))
                        .with_label(sb, format!("this is {}", b.describe()))
                        .with_help_opt(help),
                );
                return None;
            }
        };
        Some(value)
    }

    fn call(&mut self, func: &Ident<'s>, args: &[Arg], span: Span) -> Option<Value> {
        use Value::*;
        let name = func.name;
        let arity: &[usize] = match name {
            "rgb" => &[1, 3],
            "atan2" | "pow" | "min" | "max" | "dot" | "cross" => &[2],
            "mix" => &[3],
            _ if FUNCTIONS.contains(&name) => &[1],
            _ => {
                let help = closest(name, FUNCTIONS.iter().copied())
                    .map(|f| format!("did you mean `{f}`?"));
                self.error(
                    Diag::error(Code::UnknownFunction, format!("unknown function `{name}`"))
                        .with_label(func.span, "no builtin has this name")
                        .with_help_opt(help.or_else(|| {
                            Some("see docs/language.md for the builtin functions".into())
                        })),
                );
                return None;
            }
        };
        if !arity.contains(&args.len()) {
            let wanted = match arity {
                [1, 3] => "1 or 3 arguments".to_string(),
                [1] => "1 argument".to_string(),
                [n] => format!("{n} arguments"),
                _ => "other arguments".to_string(),
            };
            let help = match name {
                "rgb" => Some("write `rgb(r, g, b)`, or `rgb(v)` for a grey".to_string()),
                "mix" => Some("write `mix(a, b, t)`".to_string()),
                _ => None,
            };
            self.error(
                Diag::error(
                    Code::WrongArgumentCount,
                    format!("`{name}` takes {wanted}, found {}", args.len()),
                )
                .with_label(
                    span,
                    format!("called with {} here", plural(args.len(), "argument")),
                )
                .with_help_opt(help),
            );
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
                    return self.domain(
                        *s,
                        "`normalize` of a zero vector has no direction",
                        "this is (0, 0, 0)",
                    );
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
                    return self.domain(
                        span,
                        "`pow` of a negative number to a fractional power is not a real number",
                        &format!("pow({}, {})", fmt_num(*a), fmt_num(*b)),
                    );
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
                        return self.domain(
                            *s,
                            &format!("`{name}` needs a value in [-1, 1], found {}", fmt_num(x)),
                            &format!("this is {}", fmt_num(x)),
                        );
                    }
                    "asin" => x.asin(),
                    "acos" => x.acos(),
                    "atan" => x.atan(),
                    "sqrt" if x < 0.0 => {
                        return self.domain(
                            *s,
                            &format!("`sqrt` of a negative number ({})", fmt_num(x)),
                            &format!("this is {}", fmt_num(x)),
                        );
                    }
                    "sqrt" => x.sqrt(),
                    "exp" => x.exp(),
                    "ln" if x <= 0.0 => {
                        return self.domain(
                            *s,
                            &format!("`ln` needs a positive number, found {}", fmt_num(x)),
                            &format!("this is {}", fmt_num(x)),
                        );
                    }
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

    fn bad_args(&mut self, name: &str, func: Span, args: &[Arg], wanted: &str) -> Option<Value> {
        let found: Vec<&str> = args.iter().map(|(v, _)| v.describe()).collect();
        let mut diag = Diag::error(
            Code::TypeMismatch,
            format!("`{name}` takes {wanted}, found {}", found.join(", ")),
        )
        .with_label(func, format!("`{name}` takes {wanted}"));
        for (value, arg_span) in args {
            diag = diag.with_label(*arg_span, format!("this is {}", value.describe()));
        }
        self.error(diag);
        None
    }

    fn domain(&mut self, span: Span, message: &str, label: &str) -> Option<Value> {
        self.error(Diag::error(Code::NonFinite, message.to_string()).with_label(span, label));
        None
    }

    /// Rejects infinite and NaN results at the expression that produced them.
    fn finite(&mut self, value: Value, span: Span) -> Option<Value> {
        let ok = match value {
            Value::Number(x) => x.is_finite(),
            Value::Vector(v) | Value::Color(v) => v.is_finite(),
            _ => true,
        };
        if ok {
            return Some(value);
        }
        let shown = match value {
            Value::Number(x) => fmt_num(x),
            Value::Vector(v) | Value::Color(v) => fmt_vec(v),
            _ => String::new(),
        };
        self.error(
            Diag::error(Code::NonFinite, "result is not a finite number")
                .with_label(span, format!("this evaluates to {shown}"))
                .with_help("every number in a scene must be finite"),
        );
        None
    }
}

fn plural(n: usize, word: &str) -> String {
    format!("{n} {word}{}", if n == 1 { "" } else { "s" })
}
