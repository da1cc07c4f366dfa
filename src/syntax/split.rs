//! The splitter: hands the parser the tokens of one top-level item, found by following the
//! braces, and mends what would otherwise derail it.
//!
//! Knowing the brace structure gives error recovery at every item keyword for free: a block
//! whose `}` is missing is closed where the next item begins, with one diagnostic that points at
//! both places; a `let` that lost its `;` gets one supplied; a `}` with nothing open is skipped.
//! It also caps how many `(`, `{` and `-` the parser's stack may hold, so no input can make it
//! grow with the file.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::convert::Infallible;
use std::rc::Rc;

use crate::limits::{MAX_BRACES, MAX_MINUS_RUN, MAX_PARENS};
use crate::source::Span;
use crate::syntax::error::{SyntaxError, describe};
use crate::syntax::lexer::{Lexer, Spanned, Token};

/// The last few tokens handed to the parser, so that an error can say what came before it
/// ("expected `:` after property name `radius`").
#[derive(Default)]
pub struct Recent<'s> {
    /// A ring of the last [`RECENT`] tokens, with the innermost open `{` (`u32::MAX`: none)
    /// each was read in.
    ring: [Option<(Spanned<'s>, u32)>; RECENT],
    /// Where the next token goes in `ring`.
    head: usize,
    /// The innermost open `{` now.
    pub block: u32,
    /// The token after the end of the item, if it was cut before it.
    pub next: Option<Spanned<'s>>,
}

const RECENT: usize = 8;

impl<'s> Recent<'s> {
    fn push(&mut self, token: Spanned<'s>, block: u32) {
        self.ring[self.head] = Some((token, block));
        self.head = (self.head + 1) % RECENT;
    }

    /// The ring from the newest token back.
    fn newest_first(&self) -> impl Iterator<Item = &(Spanned<'s>, u32)> {
        (1..=RECENT).filter_map(move |i| self.ring[(self.head + RECENT - i) % RECENT].as_ref())
    }

    /// The block a token (by its start) was read in.
    pub fn block_of(&self, start: usize) -> u32 {
        self.newest_first()
            .find(|((s, _, _), _)| *s == start)
            .map_or(self.block, |(_, b)| *b)
    }

    /// The tokens that end at or before `offset`, nearest first.
    pub fn before(&self, offset: usize) -> impl Iterator<Item = &Token<'s>> {
        self.newest_first()
            .filter(move |((_, _, end), _)| *end <= offset)
            .map(|((_, t, _), _)| t)
    }

    /// The span of the nearest token that ends at or before `offset`.
    pub fn span_before(&self, offset: usize) -> Option<Span> {
        self.newest_first()
            .find(|((_, _, end), _)| *end <= offset)
            .map(|((start, _, end), _)| Span::new(*start, *end))
    }
}

/// How many tokens the splitter may read ahead: `material` needs to see whether `:` follows.
const AHEAD: usize = 2;

/// What kind of braces a `{` opened.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Braces {
    /// A property block (`sphere { ... }`) or braces in an expression (a material written in
    /// place, the branches of an `if` that gives a value).
    Properties,
    /// A loop body (`for i in 0..3 { ... }`) or an `else` body.
    Items,
    /// The body of an `if` item, which an `else` may follow.
    IfBody,
}

/// A `for`, `if` or `else` item was begun and its body's `{` not yet met.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Header {
    /// The braces the body opens.
    body: Braces,
    /// The open parentheses and brackets where the header began: a `{` inside more of them
    /// belongs to an expression of the header.
    parens: u32,
}

/// Hands out the tokens of one top-level item.
pub struct Splitter<'s> {
    lexer: Lexer<'s>,
    source: &'s str,
    /// Real tokens read ahead.
    ahead: VecDeque<Spanned<'s>>,
    /// Tokens made up by the splitter (closing braces, a `;`) to hand out first.
    injected: VecDeque<Spanned<'s>>,
    /// The open braces: what they opened and where.
    open: Vec<(Braces, Span)>,
    /// A `for`, `if` or `else` item was begun and its body's `{` not yet met.
    header: Option<Header>,
    /// The `else` next is an item's (it follows an `if` item's body).
    else_item: bool,
    /// The item's first token.
    first: Option<Token<'s>>,
    /// Whether the item has had a `;` at depth 0 (for `let`).
    ended: bool,
    /// Whether the item has had an `=` at depth 0 (for `let`).
    equals: bool,
    /// The item is over.
    over: bool,
    /// Open parentheses in the item.
    parens: u32,
    /// Consecutive `-` tokens just handed out.
    minus_run: u32,
    /// Whether nesting past the splitter's limits was reported.
    deep_reported: bool,
    recent: Rc<RefCell<Recent<'s>>>,
    /// The last token handed out.
    last: Option<Spanned<'s>>,
    /// The end of the last token taken from the lexer (handed out or skipped).
    consumed: usize,
    /// The input ended.
    at_end: bool,
    /// Lexical and structural problems of the item.
    pub errors: Vec<SyntaxError>,
}

impl<'s> Splitter<'s> {
    /// A splitter for the item that begins at byte `at` of `source`.
    pub fn new(source: &'s str, at: usize, recent: Rc<RefCell<Recent<'s>>>) -> Self {
        Splitter {
            lexer: Lexer::new(source, at),
            source,
            ahead: VecDeque::with_capacity(AHEAD),
            injected: VecDeque::new(),
            open: Vec::new(),
            header: None,
            else_item: false,
            first: None,
            ended: false,
            equals: false,
            over: false,
            parens: 0,
            minus_run: 0,
            deep_reported: false,
            recent,
            last: None,
            consumed: at,
            at_end: false,
            errors: Vec::new(),
        }
    }

    /// Whether any token is left before the end of the input.
    pub fn has_token(&mut self) -> bool {
        self.peek(0).is_some()
    }

    /// Where the item ends: after the last token taken from the lexer, or at the end of the
    /// input if there was none (only trivia, or problems the lexer reported, were left).
    pub fn end(&self) -> usize {
        if self.consumed == self.lexer.base() && self.at_end && self.ahead.is_empty() {
            self.source.len()
        } else {
            self.consumed
        }
    }

    /// The lexer, for its trivia.
    pub fn lexer(&mut self) -> &mut Lexer<'s> {
        &mut self.lexer
    }

    /// The `n`th real token ahead, reading from the lexer as needed.
    fn peek(&mut self, n: usize) -> Option<Spanned<'s>> {
        while self.ahead.len() <= n {
            let errors = &mut self.errors;
            let Some(token) = self.lexer.next_token(&mut |e| errors.push(e)) else {
                self.at_end = true;
                return None;
            };
            self.ahead.push_back(token);
        }
        self.ahead.get(n).copied()
    }

    /// Takes the next real token.
    fn pop(&mut self) {
        if let Some((_, _, end)) = self.ahead.pop_front() {
            self.consumed = end;
        }
    }

    /// The next token of the item, or `None` where the item ends.
    pub fn next_token(&mut self) -> Option<Spanned<'s>> {
        let block = self.innermost();
        let token = self.next_token_inner();
        if token.is_some() {
            self.last = token;
        }
        let mut recent = self.recent.borrow_mut();
        if let Some(token) = token {
            recent.push(token, block);
        }
        recent.block = self.innermost();
        token
    }

    fn innermost(&self) -> u32 {
        self.open.last().map_or(u32::MAX, |(_, span)| span.start)
    }

    fn next_token_inner(&mut self) -> Option<Spanned<'s>> {
        loop {
            if let Some(token) = self.injected.pop_front() {
                return Some(token);
            }
            if self.over {
                // What follows, for wording an error at the item's end ("found `sphere`").
                let next = self.peek(0);
                self.recent.borrow_mut().next = next;
                return None;
            }
            let Some(token) = self.peek(0) else {
                return self.end_of_input();
            };
            let (start, kind, end) = token;
            match self.open.last().copied() {
                None => {
                    let item_if = kind != Token::If || self.item_level_if();
                    if kind.starts_item() && self.first.is_some() && !self.names_next() && item_if {
                        return self.cut_before(token);
                    }
                    if kind == Token::Semi && self.first.is_none() {
                        // A run of `;` before an item (`sphere { };`) is one mistake.
                        self.pop();
                        let mut end = end;
                        while let Some((_, Token::Semi, next_end)) = self.peek(0) {
                            self.pop();
                            end = next_end;
                        }
                        self.errors.push(SyntaxError::StraySemicolon {
                            span: Span::new(start, end),
                        });
                        continue;
                    }
                    if kind == Token::RBrace {
                        self.pop();
                        self.errors.push(SyntaxError::UnmatchedBrace {
                            span: Span::new(start, end),
                        });
                        continue;
                    }
                }
                Some((Braces::Properties, _)) if self.begins_item_here(kind) => {
                    return self.close_unclosed(token);
                }
                _ => {}
            }
            self.pop();
            self.first.get_or_insert(kind);
            // The parser's stack grows with every open `(`, `{` and prefix `-`; past these
            // limits the nested part is skipped (and reported), so no input can make it grow
            // without bound. The grammar's own depth limits are lower, so nothing valid is lost.
            self.minus_run = if kind == Token::Minus {
                self.minus_run + 1
            } else {
                0
            };
            match kind {
                Token::LParen if self.parens >= MAX_PARENS => {
                    // `f(...)` stays a call: stand in `(Invalid)` for the skipped part.
                    let skipped = self.skip_nested(token);
                    self.injected.push_back(skipped);
                    self.injected
                        .push_back((skipped.2, Token::RParen, skipped.2));
                    return Some((start, Token::LParen, end));
                }
                Token::LBrace if self.open.len() >= MAX_BRACES => {
                    let skipped = self.skip_nested(token);
                    // Stand in an empty block for the skipped one, keeping the braces balanced.
                    self.injected
                        .push_back((skipped.2, Token::RBrace, skipped.2));
                    return Some((skipped.0, Token::LBrace, skipped.0 + 1));
                }
                Token::Minus if self.minus_run > MAX_MINUS_RUN => {
                    self.too_deep(Span::new(start, end));
                    continue;
                }
                Token::LBracket if self.parens >= MAX_PARENS => {
                    let skipped = self.skip_nested(token);
                    self.injected.push_back(skipped);
                    self.injected
                        .push_back((skipped.2, Token::RBracket, skipped.2));
                    return Some((start, Token::LBracket, end));
                }
                Token::LParen | Token::LBracket => self.parens += 1,
                Token::RParen | Token::RBracket => self.parens = self.parens.saturating_sub(1),
                _ => {}
            }
            match kind {
                Token::LBrace => {
                    let braces = match self.header {
                        Some(header) if header.parens == self.parens => {
                            self.header = None;
                            header.body
                        }
                        _ => Braces::Properties,
                    };
                    self.open.push((braces, Span::new(start, end)));
                }
                Token::RBrace => {
                    let closed = self.open.pop();
                    // An `if` item's body: an `else` may continue the item.
                    self.else_item = matches!(closed, Some((Braces::IfBody, _)))
                        && matches!(self.peek(0), Some((_, Token::Else, _)));
                    // A `let` ends at its `;`, whatever braces its value has.
                    if self.open.is_empty() && !self.else_item && self.first != Some(Token::Let) {
                        self.over = true;
                    }
                }
                Token::For => self.begin_header(Braces::Items),
                Token::If if self.item_level_if() => self.begin_header(Braces::IfBody),
                Token::Else if std::mem::take(&mut self.else_item) => {
                    // `else { ... }`, or `else if`, whose `if` begins a header of its own.
                    self.begin_header(Braces::Items);
                }
                Token::Eq if self.open.is_empty() && self.parens == 0 => self.equals = true,
                Token::Semi if self.open.is_empty() => {
                    self.ended = true;
                    self.over = true;
                }
                _ => {}
            }
            return Some(token);
        }
    }

    fn begin_header(&mut self, body: Braces) {
        self.header = Some(Header {
            body,
            parens: self.parens,
        });
    }

    /// Whether an `if` here begins an item, not an expression: at the start of an item, or
    /// after an item's `else`.
    fn item_level_if(&self) -> bool {
        match self.last {
            None => true,
            Some((_, last, _)) => {
                matches!(last, Token::LBrace | Token::RBrace | Token::Semi)
                    && !matches!(self.open.last(), Some((Braces::Properties, _)))
                    || last == Token::Else && self.header.is_some()
            }
        }
    }

    /// Whether the last token handed out binds the name that follows (`let`, `for`, or
    /// `material` as an item keyword), so that a keyword next is a (reserved) name, not the
    /// start of another item.
    fn names_next(&self) -> bool {
        let Some((_, last, _)) = self.last else {
            return false;
        };
        match last {
            Token::Let | Token::For => true,
            Token::Material => self.first == Some(Token::Material) && self.open.is_empty(),
            _ => false,
        }
    }

    /// Skips from an opening `(` or `{` to its partner (or to where the item must end),
    /// returning one `Invalid` token in its place.
    fn skip_nested(&mut self, open: Spanned<'s>) -> Spanned<'s> {
        let mut depth = 1u32;
        let mut end = open.2;
        while let Some((_, kind, token_end)) = self.peek(0) {
            let closes = match kind {
                Token::LParen | Token::LBrace | Token::LBracket => {
                    depth += 1;
                    false
                }
                Token::RParen | Token::RBrace | Token::RBracket => {
                    depth -= 1;
                    depth == 0
                }
                other if other.starts_item() && open.1 == Token::LParen => break,
                _ => false,
            };
            self.pop();
            end = token_end;
            if closes {
                break;
            }
        }
        self.too_deep(Span::new(open.0, open.2));
        (open.0, Token::Invalid, end)
    }

    fn too_deep(&mut self, span: Span) {
        if !std::mem::replace(&mut self.deep_reported, true) {
            self.errors.push(SyntaxError::TooManyOpen { span });
        }
    }

    /// Whether `kind`, met inside a property block, must begin a new item (so the block was
    /// never closed). `material` followed by `:` is the property, not the item.
    fn begins_item_here(&mut self, kind: Token<'s>) -> bool {
        // `material: sphere` is a (wrong) value, not a block that lost its `}`.
        if matches!(self.last, Some((_, Token::Colon, _))) {
            return false;
        }
        match kind {
            // `let` and `if` inside a block are values gone wrong, not items.
            Token::Let | Token::If => false,
            Token::Material => !matches!(self.peek(1), Some((_, Token::Colon, _))),
            other => other.starts_item(),
        }
    }

    /// The next item begins at `token`; end this one first.
    fn cut_before(&mut self, token: Spanned<'s>) -> Option<Spanned<'s>> {
        self.over = true;
        if self.first == Some(Token::Let) && !self.ended && self.value_ended() {
            // `let x = 1` followed by an item: supply the `;` so the binding is kept.
            let at = self.last_end();
            self.errors.push(SyntaxError::MissingSemicolon {
                at: Span::at(at),
                next: Some((Span::new(token.0, token.2), describe(&token.1))),
            });
            return Some((at, Token::Semi, at));
        }
        self.recent.borrow_mut().next = Some(token);
        None
    }

    /// Whether the last token can end a `let`'s value, so that a `let` cut there lost only
    /// its `;` (after `let x`, `let x =`, `1 +` or `(1, 2` more than that is missing, and the
    /// parser says what).
    fn value_ended(&self) -> bool {
        self.equals && self.parens == 0 && self.last.is_some_and(|(_, token, _)| token.ends_value())
    }

    /// A property block is still open where `token` begins a new item: close it (and any
    /// enclosing property blocks) there, with one diagnostic.
    fn close_unclosed(&mut self, token: Spanned<'s>) -> Option<Spanned<'s>> {
        let at = self.last_end();
        let mut first_open = None;
        while let Some((Braces::Properties, open)) = self.open.last().copied() {
            self.open.pop();
            first_open = Some(open);
            self.injected.push_back((at, Token::RBrace, at));
        }
        if let Some(open) = first_open {
            self.errors.push(SyntaxError::UnclosedBeforeItem {
                open,
                next: Span::new(token.0, token.2),
                next_text: describe(&token.1),
            });
        }
        if self.open.is_empty() {
            self.over = true;
            self.recent.borrow_mut().next = Some(token);
        }
        self.injected.pop_front()
    }

    /// The input ended: close whatever is open.
    fn end_of_input(&mut self) -> Option<Spanned<'s>> {
        let at = self.source.len();
        if self.first == Some(Token::Let) && !self.ended && !self.over && self.value_ended() {
            self.ended = true;
            self.over = true;
            let end = self.last_end();
            self.errors.push(SyntaxError::MissingSemicolon {
                at: Span::at(end),
                next: None,
            });
            return Some((end, Token::Semi, end));
        }
        let comment_ate_it = self
            .errors
            .iter()
            .any(|e| matches!(e, SyntaxError::UnterminatedComment { .. }));
        if let Some(&(braces, innermost)) = self.open.last() {
            if !comment_ate_it {
                let end = self.last_end();
                self.errors.push(SyntaxError::UnclosedAtEnd {
                    open: innermost,
                    loop_body: braces != Braces::Properties,
                    end: Span::at(end),
                });
            }
            for _ in 0..self.open.len() {
                self.injected.push_back((at, Token::RBrace, at));
            }
            self.open.clear();
            self.over = true;
            return self.injected.pop_front();
        }
        self.over = true;
        None
    }

    fn last_end(&self) -> usize {
        self.last.map_or(self.lexer.base(), |t| t.2)
    }
}

/// The tokens of one item, as the generated parser wants them.
pub struct ItemTokens<'a, 's>(pub &'a mut Splitter<'s>);

impl<'s> Iterator for ItemTokens<'_, 's> {
    type Item = Result<Spanned<'s>, Infallible>;

    fn next(&mut self) -> Option<Self::Item> {
        self.0.next_token().map(Ok)
    }
}
