//! The builtin functions and constants: the one table that calls, did-you-mean, the
//! documentation test and the language server read, and the evaluation of a call, its
//! arguments typed and its domain checked.

use glam::DVec3;

use super::{Arg, Evaluator, floored_rem};
use crate::check::error::{CheckError, Domain};
use crate::check::value::Value;
use crate::diag::closest;
use crate::source::Span;
use crate::syntax::ast::Ident;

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
    builtin(
        "mod",
        &[2],
        "mod(a, b)",
        "The remainder a % b: a − b·floor(a / b), of the sign of b.",
    ),
    builtin("len", &[1], "len(xs)", "The number of elements of a list."),
];

/// The builtin constants.
pub const CONSTANTS: &[(&str, f64)] = &[("pi", std::f64::consts::PI)];

impl<'s> Evaluator<'_, 's> {
    pub(super) fn call(&mut self, func: &Ident<'s>, args: &[Arg], span: Span) -> Option<Value> {
        use Value::*;
        let Some(builtin) = BUILTINS.iter().find(|b| b.name == func.name) else {
            self.error(CheckError::UnknownFunction {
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
            self.error(CheckError::WrongArgumentCount {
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
            ("mod", [(Number(_), _), (Number(y), s)]) if *y == 0.0 => {
                self.error(CheckError::DivisionByZero {
                    divisor: *s,
                    op: func.span,
                });
                return None;
            }
            ("mod", [(Number(x), _), (Number(y), _)]) => Number(floored_rem(*x, *y)),
            ("len", [(List(items), _)]) => Number(items.len() as f64),
            (_, [(Number(x), s)])
                if !matches!(name, "length" | "normalize" | "rgb" | "abs" | "len") =>
            {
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
                    "len" => "a list",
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
        self.error(CheckError::BadArguments {
            function,
            wanted,
            span,
            args: args.iter().map(|(v, s)| (v.ty(), *s)).collect(),
        });
        None
    }

    fn domain(&mut self, domain: Domain, span: Span) -> Option<Value> {
        self.error(CheckError::Domain { domain, span });
        None
    }
}
