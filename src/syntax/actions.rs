//! The grammar's actions: the state they share ([`Ctx`]) and the nodes they build, with the
//! depth limits that keep every later pass from recursing without bound.

use std::cell::RefCell;
use std::convert::Infallible;
use std::rc::Rc;

use lalrpop_util::{ErrorRecovery, ParseError};

use crate::limits::{MAX_EXPR_DEPTH, MAX_LOOP_DEPTH};
use crate::source::Span;
use crate::syntax::ast::*;
use crate::syntax::error::SyntaxError;
use crate::syntax::lexer::Token;
use crate::syntax::parse_error;
use crate::syntax::split::Recent;

/// State the grammar actions share, for one item.
pub struct Ctx<'s> {
    /// The whole source (spans index it).
    source: &'s str,
    /// Problems found while building this item.
    pub errors: Vec<SyntaxError>,
    /// The tokens the splitter handed out last, for wording errors.
    recent: Rc<RefCell<Recent<'s>>>,
    /// Only the first too-deep expression of an item is reported.
    deep_reported: bool,
    /// The block of the last syntax error reported: later errors in the same block are
    /// usually the parser's recovery stumbling over the rest of the same mistake.
    error_block: Option<u32>,
}

type Recovery<'s> = ErrorRecovery<usize, Token<'s>, Infallible>;

impl<'s> Ctx<'s> {
    /// The context for one item of `source`.
    pub fn new(source: &'s str, recent: Rc<RefCell<Recent<'s>>>) -> Self {
        Ctx {
            source,
            errors: Vec::new(),
            recent,
            deep_reported: false,
            error_block: None,
        }
    }

    /// `render`/`camera`/`sphere`/`plane` blocks.
    pub fn block_item(
        &mut self,
        (kind, keyword): (BlockKind, Span),
        props: Props<'s>,
        span: Span,
    ) -> Item<'s> {
        Item {
            kind: ItemKind::Block(block(kind, keyword, props)),
            span,
        }
    }

    /// `material NAME { ... }` or `material NAME: BASE { ... }`. A reserved word as the name
    /// was reported; the item is dropped.
    pub fn material_item(
        &mut self,
        keyword: Span,
        name: Option<Ident<'s>>,
        base: Option<Ident<'s>>,
        props: Props<'s>,
        span: Span,
    ) -> Item<'s> {
        let kind = match name {
            Some(name) => ItemKind::Material {
                name,
                base,
                block: block(BlockKind::Material, keyword, props),
            },
            None => ItemKind::Error,
        };
        Item { kind, span }
    }

    /// `light KIND { ... }`
    pub fn light_item(
        &mut self,
        keyword: Span,
        kind: Ident<'s>,
        props: Props<'s>,
        span: Span,
    ) -> Item<'s> {
        Item {
            kind: ItemKind::Light {
                kind,
                block: block(BlockKind::Light, keyword, props),
            },
            span,
        }
    }

    /// `let NAME = EXPR;`
    pub fn let_item(&mut self, name: Option<Ident<'s>>, value: Expr<'s>, span: Span) -> Item<'s> {
        let kind = match name {
            Some(name) => ItemKind::Let { name, value },
            None => ItemKind::Error,
        };
        Item { kind, span }
    }

    /// `for VAR in ... { BODY }`, with the nesting limit.
    pub fn for_item(
        &mut self,
        var: Option<Ident<'s>>,
        over: Over<'s>,
        body: Vec<Item<'s>>,
        span: Span,
    ) -> Item<'s> {
        let Some(var) = var else {
            return Item {
                kind: ItemKind::Error,
                span,
            };
        };
        let header = Span::new(span.start as usize, var.span.end as usize);
        let depth = self.nested(body.iter(), header);
        let (over, body) = if depth > MAX_LOOP_DEPTH {
            // Dropped: keep only the depth, so that enclosing items are dropped quietly too.
            let span = over.span();
            (Over::List(Expr::leaf(ExprKind::Error, span)), Vec::new())
        } else {
            (over, body)
        };
        Item {
            kind: ItemKind::For(Box::new(For {
                var,
                over,
                body,
                depth,
            })),
            span,
        }
    }

    /// `if COND { ITEMS } else { ITEMS }`, with the nesting limit.
    pub fn if_item(
        &mut self,
        (cond, then, otherwise): (Expr<'s>, Vec<Item<'s>>, Option<Vec<Item<'s>>>),
        span: Span,
    ) -> Item<'s> {
        let header = Span::new(span.start as usize, cond.span.end as usize);
        let depth = self.nested(then.iter().chain(otherwise.iter().flatten()), header);
        let (cond, then, otherwise) = if depth > MAX_LOOP_DEPTH {
            // Dropped, as a loop past the limit is.
            (Expr::leaf(ExprKind::Error, cond.span), Vec::new(), None)
        } else {
            (cond, then, otherwise)
        };
        Item {
            kind: ItemKind::If(Box::new(If {
                cond,
                then,
                otherwise,
                depth,
            })),
            span,
        }
    }

    /// The nesting depth of a loop or conditional around `inner`; past the limit it is reported
    /// once, at the innermost item dropped, and the items around it are dropped quietly.
    fn nested<'a>(&mut self, inner: impl Iterator<Item = &'a Item<'s>>, header: Span) -> u16
    where
        's: 'a,
    {
        let deepest = inner.map(|item| item.kind.depth()).max().unwrap_or(0);
        if deepest == MAX_LOOP_DEPTH {
            self.errors.push(SyntaxError::LoopsTooDeep { span: header });
        }
        (deepest + 1).min(MAX_LOOP_DEPTH + 1)
    }

    /// A keyword where a name is bound: reported, and no name.
    pub fn reserved(&mut self, word: &'static str, span: Span) -> Option<Ident<'s>> {
        self.errors.push(SyntaxError::ReservedWord { span, word });
        None
    }

    /// `-e`. A number literal written right after the sign (`-2.5`, `- 2.5`) makes one negative
    /// number node, not two: a third of a generated scene's numbers are negative, and a boxed
    /// negation would be an allocation each. Anything else, a literal in parentheses included, is a
    /// negation, which counts towards the depth limit like every other operator.
    pub fn neg(&mut self, e: Expr<'s>, span: Span) -> Expr<'s> {
        if let ExprKind::Number(x) = e.kind
            && self
                .source
                .as_bytes()
                .get(e.span.start as usize)
                .is_some_and(|b| b.is_ascii_digit() || *b == b'.')
        {
            return Expr::leaf(ExprKind::Number(-x), span);
        }
        let depth = e.depth;
        self.node(ExprKind::Neg(Box::new(e)), span, depth)
    }

    /// `!e`
    pub fn not(&mut self, e: Expr<'s>, span: Span) -> Expr<'s> {
        let depth = e.depth;
        self.node(ExprKind::Not(Box::new(e)), span, depth)
    }

    /// `a op b`, the operator at `op_span`.
    pub fn binary(
        &mut self,
        (op, op_span): (BinOp, Span),
        a: Expr<'s>,
        b: Expr<'s>,
        span: Span,
    ) -> Expr<'s> {
        let depth = a.depth.max(b.depth);
        self.node(ExprKind::Binary(op, op_span, Box::new([a, b])), span, depth)
    }

    /// `xs[i]`, the brackets at `brackets`.
    pub fn index(&mut self, list: Expr<'s>, i: Expr<'s>, brackets: Span, span: Span) -> Expr<'s> {
        let depth = list.depth.max(i.depth);
        self.node(ExprKind::Index(Box::new([list, i]), brackets), span, depth)
    }

    /// `[a, b, c]`
    pub fn list(&mut self, items: Vec<Expr<'s>>, span: Span) -> Expr<'s> {
        let depth = items.iter().map(|a| a.depth).max().unwrap_or(0);
        self.node(ExprKind::List(items), span, depth)
    }

    /// `{ name: value, ... }` written where a value goes: a material; `brace` is its `{`.
    pub fn material_value(&mut self, props: Props<'s>, brace: Span, span: Span) -> Expr<'s> {
        let depth = props.list.iter().map(|p| p.value.depth).max().unwrap_or(0);
        let block = block(BlockKind::Material, brace, props);
        self.node(ExprKind::Material(Box::new(block)), span, depth)
    }

    /// `if c { a } else { b }`
    pub fn if_expr(&mut self, c: Expr<'s>, a: Expr<'s>, b: Expr<'s>, span: Span) -> Expr<'s> {
        let depth = c.depth.max(a.depth).max(b.depth);
        self.node(ExprKind::If(Box::new([c, a, b])), span, depth)
    }

    /// `if c { a }` where a value is needed: reported, after the `}`, where the `else` belongs.
    pub fn missing_else(&mut self, at: Span, span: Span) -> Expr<'s> {
        self.errors.push(SyntaxError::MissingElse { at, span });
        Expr::leaf(ExprKind::Error, span)
    }

    /// `f(args)`
    pub fn call(&mut self, f: Ident<'s>, args: Vec<Expr<'s>>, span: Span) -> Expr<'s> {
        let depth = args.iter().map(|a| a.depth).max().unwrap_or(0);
        self.node(ExprKind::Call(Box::new((f, args))), span, depth)
    }

    /// `(a)` is `a`; `(x, y, z)` is a vector; other lengths are left for `check` to report.
    pub fn tuple(&mut self, mut items: Vec<Expr<'s>>, span: Span) -> Expr<'s> {
        if items.len() == 1 {
            let mut inner = items
                .pop()
                .unwrap_or_else(|| Expr::leaf(ExprKind::Error, span));
            // Parentheses are not nodes, but their span is the value's.
            inner.span = span;
            return inner;
        }
        let depth = items.iter().map(|a| a.depth).max().unwrap_or(0);
        self.node(ExprKind::Tuple(items), span, depth)
    }

    /// A node above children of height `below`, or an error node past the depth limit.
    fn node(&mut self, kind: ExprKind<'s>, span: Span, below: u16) -> Expr<'s> {
        if below >= MAX_EXPR_DEPTH {
            if !std::mem::replace(&mut self.deep_reported, true) {
                self.errors.push(SyntaxError::ExpressionTooDeep { span });
            } else if let Some(SyntaxError::ExpressionTooDeep { span: reported }) = self
                .errors
                .iter_mut()
                .rev()
                .find(|e| matches!(e, SyntaxError::ExpressionTooDeep { .. }))
            {
                // Widen the report to the outermost expression that was dropped.
                *reported = reported.to(span);
            }
            return Expr {
                kind: ExprKind::Error,
                span,
                depth: MAX_EXPR_DEPTH,
            };
        }
        Expr {
            kind,
            span,
            depth: below + 1,
        }
    }

    /// Records a syntax error the parser recovered from.
    pub fn recover(&mut self, recovery: Recovery<'s>) {
        self.report(recovery.error);
    }

    /// Records a parse error: the first of each innermost block, in the language's terms.
    pub fn report(&mut self, error: ParseError<usize, Token<'s>, Infallible>) {
        let recent = self.recent.borrow();
        let block = parse_error::block_of(&error, &recent);
        // An error outside any block leaves the rest of the item unreadable: what follows
        // in it (a loop's body, its `}`) is the same mistake seen again.
        let repeat = self.error_block == Some(u32::MAX)
            || block != u32::MAX && self.error_block == Some(block);
        if self.error_block != Some(u32::MAX) {
            self.error_block = Some(block);
        }
        if repeat {
            return;
        }
        if let Some(problem) = parse_error::classify(error, &recent, self.source.len()) {
            self.errors.push(problem);
        }
    }
}

/// A block's properties as the grammar collects them.
pub struct Props<'s> {
    /// The properties that parsed, in order.
    pub list: Vec<Property<'s>>,
    /// Whether one failed to parse (and was reported).
    pub had_errors: bool,
}

impl<'s> Props<'s> {
    /// Room for a typical block's properties, so that the vector does not grow.
    pub fn new() -> Self {
        Props {
            list: Vec::with_capacity(4),
            had_errors: false,
        }
    }

    /// Adds a property, or notes one that failed to parse.
    pub fn push(&mut self, property: Option<Property<'s>>) {
        match property {
            Some(p) => self.list.push(p),
            None => self.had_errors = true,
        }
    }
}

impl Default for Props<'_> {
    fn default() -> Self {
        Props::new()
    }
}

fn block<'s>(kind: BlockKind, keyword: Span, props: Props<'s>) -> Block<'s> {
    Block {
        kind,
        keyword,
        properties: props.list,
        had_errors: props.had_errors,
    }
}
