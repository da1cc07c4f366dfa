//! The syntax tree: what the grammar builds. Every node has a span; names borrow the source.
//!
//! The tree mirrors the text and knows nothing of types or defaults; `check` gives it meaning.

use crate::source::Span;

/// A name with its place.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ident<'s> {
    /// The name as written.
    pub name: &'s str,
    /// Where it is written.
    pub span: Span,
}

/// A top-level or loop-body item.
#[derive(Clone, Debug, PartialEq)]
pub struct Item<'s> {
    /// What kind of item.
    pub kind: ItemKind<'s>,
    /// The whole item.
    pub span: Span,
}

/// The kinds of item.
#[derive(Clone, Debug, PartialEq)]
pub enum ItemKind<'s> {
    /// `render { ... }`, `camera { ... }`, `sphere { ... }`, `plane { ... }`.
    Block(Block<'s>),
    /// `material NAME { ... }`, or `material NAME: BASE { ... }`, which starts from `BASE`.
    Material {
        /// The material's name.
        name: Ident<'s>,
        /// The material it starts from, if any.
        base: Option<Ident<'s>>,
        /// Its properties.
        block: Block<'s>,
    },
    /// `light KIND { ... }`
    Light {
        /// `point`, `spot` or `directional` (checked later, so a typo gets did-you-mean).
        kind: Ident<'s>,
        /// Its properties.
        block: Block<'s>,
    },
    /// `let NAME = EXPR;`
    Let {
        /// The bound name.
        name: Ident<'s>,
        /// Its value.
        value: Expr<'s>,
    },
    /// `for NAME in START..END { ITEMS }` or `for NAME in LIST { ITEMS }`
    For(Box<For<'s>>),
    /// `if COND { ITEMS } else { ITEMS }`, the `else` optional.
    If(Box<If<'s>>),
    /// Something that did not parse; already reported.
    Error,
}

/// What a `for` loop runs over.
#[derive(Clone, Debug, PartialEq)]
pub enum Over<'s> {
    /// `START..END`: whole numbers, the end excluded.
    Range(Expr<'s>, Expr<'s>),
    /// A list's elements, in order.
    List(Expr<'s>),
}

impl<'s> Over<'s> {
    /// Where the range or the list is written.
    pub fn span(&self) -> Span {
        match self {
            Over::Range(start, end) => start.span.to(end.span),
            Over::List(list) => list.span,
        }
    }
}

/// A `for` loop.
#[derive(Clone, Debug, PartialEq)]
pub struct For<'s> {
    /// The loop variable.
    pub var: Ident<'s>,
    /// What it runs over.
    pub over: Over<'s>,
    /// The repeated items.
    pub body: Vec<Item<'s>>,
    /// Nesting depth of loops and conditionals, this one included (1 when outermost).
    pub depth: u16,
}

/// An `if` item.
#[derive(Clone, Debug, PartialEq)]
pub struct If<'s> {
    /// The condition.
    pub cond: Expr<'s>,
    /// The items when it holds.
    pub then: Vec<Item<'s>>,
    /// The items when it does not (an `else if` is an `if` item alone in here).
    pub otherwise: Option<Vec<Item<'s>>>,
    /// Nesting depth of loops and conditionals, this one included (1 when outermost).
    pub depth: u16,
}

impl<'s> ItemKind<'s> {
    /// The nesting depth of loops and conditionals of a `for` or `if` item (0 for others).
    pub fn depth(&self) -> u16 {
        match self {
            ItemKind::For(f) => f.depth,
            ItemKind::If(i) => i.depth,
            _ => 0,
        }
    }
}

/// Which keyword opened a block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlockKind {
    /// `render`
    Render,
    /// `camera`
    Camera,
    /// `sphere`
    Sphere,
    /// `plane`
    Plane,
    /// `material NAME`
    Material,
    /// `light KIND`
    Light,
}

impl BlockKind {
    /// The keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            BlockKind::Render => "render",
            BlockKind::Camera => "camera",
            BlockKind::Sphere => "sphere",
            BlockKind::Plane => "plane",
            BlockKind::Material => "material",
            BlockKind::Light => "light",
        }
    }
}

/// `{ name: value, ... }` after a keyword.
#[derive(Clone, Debug, PartialEq)]
pub struct Block<'s> {
    /// Which keyword opened it.
    pub kind: BlockKind,
    /// The keyword's span.
    pub keyword: Span,
    /// The properties in order. Malformed ones are left out (and were reported).
    pub properties: Vec<Property<'s>>,
    /// Whether a property failed to parse, so "missing property" would be noise.
    pub had_errors: bool,
}

/// `name: value`
#[derive(Clone, Debug, PartialEq)]
pub struct Property<'s> {
    /// The property name.
    pub name: Ident<'s>,
    /// The value.
    pub value: Expr<'s>,
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr<'s> {
    /// What it is.
    pub kind: ExprKind<'s>,
    /// Where it is.
    pub span: Span,
    /// Height of the tree below this node, capped at [`crate::limits::MAX_EXPR_DEPTH`].
    pub depth: u16,
}

// The parser's stack holds expressions by value: keep them small (see `ExprKind::Call`).
const _: () = assert!(size_of::<Expr<'static>>() <= 48);

/// The kinds of expression.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind<'s> {
    /// `1.5`
    Number(f64),
    /// `true`, `false`
    Bool(bool),
    /// `auto`
    Auto,
    /// `#rrggbb`
    Hex([u8; 3]),
    /// A variable or material name.
    Name(&'s str),
    /// `(x, y, z)`, or a list of another length (a type error, reported by `check`).
    Tuple(Vec<Expr<'s>>),
    /// `[a, b, c]`
    List(Vec<Expr<'s>>),
    /// `-x`
    Neg(Box<Expr<'s>>),
    /// `!x`
    Not(Box<Expr<'s>>),
    /// `a + b` and friends, with the operator's span.
    Binary(BinOp, Span, Box<[Expr<'s>; 2]>),
    /// `f(a, b)`. Boxed so that an expression is 48 bytes, not 72: the parser moves nodes by
    /// value on its stack, and calls are rare in scene files.
    Call(Box<(Ident<'s>, Vec<Expr<'s>>)>),
    /// `xs[i]`, with the span of the brackets.
    Index(Box<[Expr<'s>; 2]>, Span),
    /// `if COND { A } else { B }`: the condition and the two branches.
    If(Box<[Expr<'s>; 3]>),
    /// `{ diffuse: rgb(1, 0, 0), ... }`: a material written in place.
    Material(Box<Block<'s>>),
    /// Did not parse; already reported.
    Error,
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `%`
    Rem,
    /// `==`
    Eq,
    /// `!=`
    Ne,
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// `&&`
    And,
    /// `||`
    Or,
}

impl BinOp {
    /// The operator as written.
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Rem => "%",
            BinOp::Eq => "==",
            BinOp::Ne => "!=",
            BinOp::Lt => "<",
            BinOp::Le => "<=",
            BinOp::Gt => ">",
            BinOp::Ge => ">=",
            BinOp::And => "&&",
            BinOp::Or => "||",
        }
    }
}

impl<'s> Expr<'s> {
    /// A leaf node.
    pub fn leaf(kind: ExprKind<'s>, span: Span) -> Self {
        Expr {
            kind,
            span,
            depth: 0,
        }
    }

    /// Whether this is an error node (or one was found below it).
    pub fn is_error(&self) -> bool {
        matches!(self.kind, ExprKind::Error)
    }
}
