//! Values and types of the scene language.

use std::rc::Rc;

use glam::DVec3;

use crate::scene::Material;

/// An evaluated value. Cheap to clone: lists and materials written in place are shared.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A finite number.
    Number(f64),
    /// A 3-vector of finite numbers.
    Vector(DVec3),
    /// An RGB colour.
    Color(DVec3),
    /// `true` or `false`.
    Bool(bool),
    /// `auto`
    Auto,
    /// A name that is not a variable: a material reference, resolved when the file is done
    /// (materials may be declared after their use). The number is the name's id.
    Name(u32),
    /// A material written in place (`{ diffuse: rgb(1, 0, 0) }`), defaults filled in.
    Material(Rc<Material>),
    /// `[a, b, c]`: values of one type, at least one.
    List(Rc<[Value]>),
}

/// A type, for messages and property schemas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    /// Any number.
    Number,
    /// A whole number.
    Integer,
    /// `(x, y, z)`
    Vector,
    /// `rgb(...)` or `#rrggbb`
    Color,
    /// `true`/`false`
    Bool,
    /// A material: a name, or one written in place.
    Material,
    /// A number or `auto`.
    NumberOrAuto,
    /// `auto` itself.
    Auto,
    /// A list.
    List,
}

impl Type {
    /// "a number", "a vector", ...
    pub fn describe(self) -> &'static str {
        match self {
            Type::Number => "a number",
            Type::Integer => "a whole number",
            Type::Vector => "a vector",
            Type::Color => "a color",
            Type::Bool => "a boolean",
            Type::Material => "a material",
            Type::NumberOrAuto => "a number or `auto`",
            Type::Auto => "`auto`",
            Type::List => "a list",
        }
    }

    /// "numbers", "vectors", ...: the plural, for "a list of numbers".
    pub fn plural(self) -> &'static str {
        match self {
            Type::Number | Type::Integer => "numbers",
            Type::Vector => "vectors",
            Type::Color => "colors",
            Type::Bool => "booleans",
            Type::Material => "materials",
            Type::NumberOrAuto | Type::Auto => "`auto`s",
            Type::List => "lists",
        }
    }
}

impl Value {
    /// Its type.
    pub fn ty(&self) -> Type {
        match self {
            Value::Number(_) => Type::Number,
            Value::Vector(_) => Type::Vector,
            Value::Color(_) => Type::Color,
            Value::Bool(_) => Type::Bool,
            Value::Auto => Type::Auto,
            Value::Name(_) | Value::Material(_) => Type::Material,
            Value::List(_) => Type::List,
        }
    }

    /// Its components, for hints that rewrite it (`rgb(1, 0, 0)` for a vector).
    pub fn components(&self) -> Option<[f64; 3]> {
        match *self {
            Value::Number(x) => Some([x; 3]),
            Value::Vector(v) | Value::Color(v) => Some(v.to_array()),
            _ => None,
        }
    }

    /// The value as scene text: `1.5`, `(1, 2, 3)`, `rgb(1, 0, 0)`, `true`, `auto`, `[1, 2]`.
    pub fn show(&self) -> String {
        match self {
            Value::Number(x) => fmt_num(*x),
            Value::Vector(v) => fmt_vec(*v),
            Value::Color(c) if c.x == c.y && c.y == c.z => format!("rgb({})", fmt_num(c.x)),
            Value::Color(c) => format!("rgb{}", fmt_vec(*c)),
            Value::Bool(b) => b.to_string(),
            Value::Auto => "auto".to_string(),
            Value::Name(_) | Value::Material(_) => "a material".to_string(),
            Value::List(items) => {
                let shown: Vec<String> = items.iter().take(8).map(Value::show).collect();
                let more = if items.len() > 8 { ", …" } else { "" };
                format!("[{}{more}]", shown.join(", "))
            }
        }
    }
}

/// Formats a number for a message: short, and in exponent form when very large or small.
pub fn fmt_num(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-4..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        // Round-trip shortest form; trim "-0".
        let s = format!("{x}");
        if s == "-0" { "0".to_string() } else { s }
    }
}

/// Formats a vector `(x, y, z)` for a message.
pub fn fmt_vec(v: DVec3) -> String {
    format!("({}, {}, {})", fmt_num(v.x), fmt_num(v.y), fmt_num(v.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_well() {
        assert_eq!(fmt_num(0.1), "0.1");
        assert_eq!(fmt_num(-3.0), "-3");
        assert_eq!(fmt_num(1e20), "1e20");
        assert_eq!(fmt_num(2.5e-7), "2.5e-7");
        assert_eq!(fmt_num(-0.0), "0");
    }

    #[test]
    fn lists_show_their_first_elements() {
        let list: Rc<[Value]> = (0..10).map(|i| Value::Number(f64::from(i))).collect();
        assert_eq!(Value::List(list).show(), "[0, 1, 2, 3, 4, 5, 6, 7, …]");
    }
}
