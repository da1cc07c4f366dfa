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

    /// `material NAME { ... }` and `light KIND { ... }`: a keyword, a name, a block. A reserved
    /// word as the name was reported; the item is dropped.
    pub fn named_item(
        &mut self,
        kind: BlockKind,
        keyword: Span,
        name: Option<Ident<'s>>,
        props: Props<'s>,
        span: Span,
    ) -> Item<'s> {
        let Some(name) = name else {
            return Item {
                kind: ItemKind::Error,
                span,
            };
        };
        let block = block(kind, keyword, props);
        let kind = match kind {
            BlockKind::Light => ItemKind::Light { kind: name, block },
            _ => ItemKind::Material { name, block },
        };
        Item { kind, span }
    }

    /// `let NAME = EXPR;`
    pub fn let_item(&mut self, name: Option<Ident<'s>>, value: Expr<'s>, span: Span) -> Item<'s> {
        let kind = match name {
            Some(name) => ItemKind::Let { name, value },
            None => ItemKind::Error,
        };
        Item { kind, span }
    }

    /// `for VAR in START..END { BODY }`, with the nesting limit.
    pub fn for_item(
        &mut self,
        var: Option<Ident<'s>>,
        start: Expr<'s>,
        end: Expr<'s>,
        body: Vec<Item<'s>>,
        span: Span,
    ) -> Item<'s> {
        let Some(var) = var else {
            return Item {
                kind: ItemKind::Error,
                span,
            };
        };
        let inner = body
            .iter()
            .map(|item| match &item.kind {
                ItemKind::For(f) => f.depth,
                _ => 0,
            })
            .max()
            .unwrap_or(0);
        if inner >= MAX_LOOP_DEPTH {
            if inner == MAX_LOOP_DEPTH {
                self.errors.push(SyntaxError::LoopsTooDeep {
                    span: Span::new(span.start as usize, var.span.end as usize),
                });
            }
            // Keep the depth so enclosing loops are dropped silently too.
            return Item {
                kind: ItemKind::For(Box::new(For {
                    var,
                    start: Expr::leaf(ExprKind::Error, start.span),
                    end: Expr::leaf(ExprKind::Error, end.span),
                    body: Vec::new(),
                    depth: MAX_LOOP_DEPTH + 1,
                })),
                span,
            };
        }
        Item {
            kind: ItemKind::For(Box::new(For {
                var,
                start,
                end,
                body,
                depth: inner + 1,
            })),
            span,
        }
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

    /// `a op b`
    pub fn binary(
        &mut self,
        op: BinOp,
        op_span: Span,
        a: Expr<'s>,
        b: Expr<'s>,
        span: Span,
    ) -> Expr<'s> {
        let depth = a.depth.max(b.depth);
        self.node(ExprKind::Binary(op, op_span, Box::new([a, b])), span, depth)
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
        // Top-level errors are each in an item of their own; recovery already skips to the
        // next item keyword there.
        let repeat = block != u32::MAX && self.error_block == Some(block);
        self.error_block = Some(block);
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
