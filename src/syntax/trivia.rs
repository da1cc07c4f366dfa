//! Trivia: what the parser skips but a formatter must put back — comments and blank lines — kept
//! in a side table by their spans, as gleam's formatter keeps its comment table beside the AST.

use crate::source::Span;

/// One piece of trivia.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trivium {
    /// A `//` or `/* */` comment, delimiters included.
    Comment(Span),
    /// A run of whitespace holding at least one blank line (two or more line ends).
    BlankLines(Span),
}

impl Trivium {
    /// Where it is.
    pub fn span(self) -> Span {
        match self {
            Trivium::Comment(span) | Trivium::BlankLines(span) => span,
        }
    }
}

/// The trivia of a source, in source order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Trivia {
    items: Vec<Trivium>,
    /// Whether pieces are dropped rather than kept: the compiler has no use for them, and a
    /// file of short comments would otherwise cost several times its size.
    discard: bool,
}

impl Trivia {
    /// A table that keeps nothing.
    pub fn discarding() -> Self {
        Trivia {
            items: Vec::new(),
            discard: true,
        }
    }

    /// Whether this table keeps nothing.
    pub fn is_discarding(&self) -> bool {
        self.discard
    }

    /// Adds a piece (they arrive in source order).
    pub fn push(&mut self, trivium: Trivium) {
        if !self.discard {
            self.items.push(trivium);
        }
    }

    /// Every piece, in source order.
    pub fn iter(&self) -> impl Iterator<Item = Trivium> + '_ {
        self.items.iter().copied()
    }

    /// The comments' spans.
    pub fn comments(&self) -> impl Iterator<Item = Span> + '_ {
        self.iter().filter_map(|t| match t {
            Trivium::Comment(span) => Some(span),
            Trivium::BlankLines(_) => None,
        })
    }

    /// The blank-line runs' spans.
    pub fn blank_lines(&self) -> impl Iterator<Item = Span> + '_ {
        self.iter().filter_map(|t| match t {
            Trivium::BlankLines(span) => Some(span),
            Trivium::Comment(_) => None,
        })
    }

    /// Moves the pieces that start before `end` to `into`, dropping the rest (trivia a
    /// look-ahead read past an item, which is read again with the next item).
    pub fn drain_before(&mut self, end: usize, into: &mut Trivia) {
        into.items.extend(
            self.items
                .drain(..)
                .filter(|t| (t.span().start as usize) < end),
        );
    }

    /// The number of pieces.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}
