//! Syntax: the lexer, the grammar and its actions, and the syntax tree. Parsing never fails: it
//! yields the items it could build and reports the rest as [`SyntaxError`]s.
//!
//! A file is read one top-level item at a time, so memory holds one item's tree, not the
//! file's. Each item is read by the fast path ([`fast`]) if it is a simple block, otherwise by
//! the plain path: the lexer, the splitter ([`split`]), which hands the tokens of one item to the
//! generated LALRPOP parser, and the grammar's actions ([`actions`]). Either way the item, its
//! end and its diagnostics depend only on its text (and, for wording an error at its end, the
//! token after it), never on how the file around it was read.

pub mod actions;
pub mod ast;
pub mod error;
pub mod fast;
pub mod lexer;
mod parse_error;
mod segments;
pub mod split;
pub mod trivia;

use std::cell::RefCell;
use std::rc::Rc;

pub use error::SyntaxError;
pub use trivia::{Trivia, Trivium};

use crate::syntax::actions::Ctx;
use crate::syntax::ast::{Item, ItemKind};
use crate::syntax::split::{ItemTokens, Recent, Splitter};

lalrpop_util::lalrpop_mod!(
    #[allow(clippy::all, clippy::pedantic, unused, missing_docs)]
    grammar,
    "/scene.rs"
);

/// A whole source, parsed: its items, its syntax errors in source order, and its trivia.
#[derive(Debug)]
pub struct Parsed<'s> {
    /// The top-level items in order.
    pub items: Vec<Item<'s>>,
    /// Every syntax error, in source order.
    pub errors: Vec<SyntaxError>,
    /// Comments and blank lines.
    pub trivia: Trivia,
}

/// Parses a whole source, keeping every item (the formatter, the language server, tests).
pub fn parse(source: &str) -> Parsed<'_> {
    let mut items = Vec::new();
    let mut errors = Vec::new();
    let mut trivia = Trivia::default();
    parse_items(source, &mut |e| errors.push(e), &mut trivia, |item| {
        items.push(item)
    });
    Parsed {
        items,
        errors,
        trivia,
    }
}

/// Parses `source` one top-level item at a time, handing each to `each` as soon as it is built,
/// syntax errors to `errors` (in source order) and comments and blank lines to `trivia`.
pub fn parse_items<'s>(
    source: &'s str,
    errors: &mut dyn FnMut(SyntaxError),
    trivia: &mut Trivia,
    each: impl FnMut(Item<'s>),
) {
    let mut reader = Reader::new(source, errors, trivia);
    match segments::cuts(source) {
        Some(cuts) => segments::parse(&mut reader, cuts, each),
        None => reader.read_all(true, each),
    }
}

/// Reads a source item by item: what the one-thread reading and the segmented one share.
struct Reader<'a, 's> {
    parser: grammar::ChunkParser,
    source: &'s str,
    errors: &'a mut dyn FnMut(SyntaxError),
    trivia: &'a mut Trivia,
}

impl<'a, 's> Reader<'a, 's> {
    fn new(
        source: &'s str,
        errors: &'a mut dyn FnMut(SyntaxError),
        trivia: &'a mut Trivia,
    ) -> Self {
        Reader {
            parser: grammar::ChunkParser::new(),
            source,
            errors,
            trivia,
        }
    }

    /// Reads the whole source, with or without the fast path (tests compare the two).
    fn read_all(&mut self, fast: bool, mut each: impl FnMut(Item<'s>)) {
        let mut at = 0;
        loop {
            at = skip_whitespace(self.source, at, self.trivia);
            if at >= self.source.len() {
                return;
            }
            at = if fast {
                self.item(at, &mut each)
            } else {
                self.plain_item(at, &mut each)
            };
        }
    }

    /// Reads the item that begins at `at`, by the fast path if it can; returns where it ends.
    fn item(&mut self, at: usize, each: &mut impl FnMut(Item<'s>)) -> usize {
        match fast::item(self.source, at) {
            Some((item, end)) => {
                each(item);
                end
            }
            None => self.plain_item(at, each),
        }
    }

    /// Parses the item that begins at `at` on the plain path; returns where it ends.
    fn plain_item(&mut self, at: usize, each: &mut impl FnMut(Item<'s>)) -> usize {
        let source = self.source;
        let recent = Rc::new(RefCell::new(Recent::default()));
        let mut splitter = Splitter::new(source, at, recent.clone());
        if self.trivia.is_discarding() {
            splitter.lexer().trivia = Trivia::discarding();
        }
        let mut ctx = Ctx::new(source, recent);
        if splitter.has_token() {
            match self.parser.parse(&mut ctx, ItemTokens(&mut splitter)) {
                // After an item that failed outside its blocks, the rest is what the parser
                // recovered from its remains (a loop's body), not items of the file.
                Ok(items) => {
                    let mut ok = true;
                    for item in items {
                        if ok {
                            ok = !matches!(item.kind, ItemKind::Error);
                            each(item);
                        }
                    }
                }
                Err(error) => ctx.report(error),
            }
        }
        let mut end = splitter.end().min(source.len());
        if end <= at {
            // The splitter takes at least one token per item; never loop on the same byte.
            end = at + source[at..].chars().next().map_or(1, char::len_utf8);
        }
        // What the lexer met past the item's end, reading ahead, is met again with the next
        // item.
        let mut found: Vec<SyntaxError> = std::mem::take(&mut splitter.errors)
            .into_iter()
            .filter(|e| !e.is_lexical() || (e.span().start as usize) < end)
            .collect();
        // Nesting past the splitter's limits is also past the grammar's: report it once.
        let deep = found.iter().any(SyntaxError::is_nesting);
        found.extend(ctx.errors.into_iter().filter(|e| !(deep && e.is_nesting())));
        found.sort_by_key(|e| e.span().start);
        found.into_iter().for_each(&mut *self.errors);
        splitter.lexer().trivia.drain_before(end, self.trivia);
        end
    }
}

/// Skips a run of whitespace as the lexer would (noting it if it holds a blank line), so that
/// the fast path can look at what follows.
fn skip_whitespace(source: &str, at: usize, trivia: &mut Trivia) -> usize {
    let bytes = source.as_bytes();
    let mut end = at;
    let mut line_ends = 0;
    while end < bytes.len() {
        match bytes[end] {
            b' ' | b'\t' | 0x0c => end += 1,
            b'\n' => {
                line_ends += 1;
                end += 1;
            }
            b'\r' => {
                if bytes.get(end + 1) != Some(&b'\n') {
                    line_ends += 1;
                }
                end += 1;
            }
            // U+FEFF, which the lexer skips as whitespace too.
            0xEF if bytes[end..].starts_with("\u{FEFF}".as_bytes()) => end += 3,
            _ => break,
        }
    }
    if line_ends >= 2 {
        trivia.push(Trivium::BlankLines(crate::source::Span::new(at, end)));
    }
    end
}

#[cfg(test)]
mod tests;
