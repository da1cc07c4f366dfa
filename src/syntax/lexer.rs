//! The lexer: source text to tokens, with lexical errors as diagnostics, never as failures.
//!
//! `logos` does the matching. Malformed input (a stray character, a bad number, an unterminated
//! comment, a bad hex colour) is reported through [`LexError`] and turned into either nothing (the
//! parser never sees it) or an [`Token::Invalid`] placeholder that the grammar accepts wherever a
//! value may stand, so one typo does not derail the parse of the rest of the block.

use logos::Logos;

use crate::diag::{Code, Diag};
use crate::syntax::Span;

/// A `#rrggbb` colour as 0..=255 components.
pub type Rgb8 = [u8; 3];

/// A token of the scene language. Identifier slices borrow from the source.
#[derive(Logos, Clone, Copy, Debug, PartialEq)]
#[logos(skip r"[ \t\r\n\f\u{FEFF}]+")]
pub enum Token<'s> {
    /// A `//` or `/* */` comment, skipped by [`Lexer`]; `false` if a block comment is never
    /// closed. Scanned by hand: logos's generated states for a comment regex recurse once per
    /// character, which overflows the stack on a long unterminated comment.
    #[token("//", line_comment)]
    #[token("/*", block_comment)]
    Comment(bool),
    /// `render`
    #[token("render")]
    Render,
    /// `camera`
    #[token("camera")]
    Camera,
    /// `material`
    #[token("material")]
    Material,
    /// `light`
    #[token("light")]
    Light,
    /// `plane`
    #[token("plane")]
    Plane,
    /// `sphere`
    #[token("sphere")]
    Sphere,
    /// `let`
    #[token("let")]
    Let,
    /// `for`
    #[token("for")]
    For,
    /// `in`
    #[token("in")]
    In,
    /// `true`
    #[token("true")]
    True,
    /// `false`
    #[token("false")]
    False,
    /// `auto`
    #[token("auto")]
    Auto,
    /// `name:` (a property name and its colon) as one token, for the parser's fast path, which
    /// only keeps it whole where the name is not a keyword other than `material`; everywhere
    /// else [`Lexer`] hands out the name and the colon, as if it had not been fused.
    #[regex(r"[A-Za-z_][A-Za-z0-9_]*[ \t]*:", |lex| lex.slice())]
    Key(&'s str),
    /// `name: value,` where the value is a plain (optionally signed) number, a name or a fused
    /// vector, as one token, for the parser's fast path. The comma is part of it: after a value
    /// it ends the property, and no number or name token could run on into it. Only the fast
    /// path keeps it whole (and only where the name is a property name and the value not a
    /// keyword); everywhere else [`Lexer`] hands out its parts, as if it had not been fused.
    #[regex(r"[A-Za-z_][A-Za-z0-9_]*[ \t]*:[ \t]*(-?([0-9]+(\.[0-9]+)?|\.[0-9]+)|[A-Za-z_][A-Za-z0-9_]*|\([ \t\r\n\f]*-?([0-9]+(\.[0-9]+)?|\.[0-9]+)[ \t\r\n\f]*,[ \t\r\n\f]*-?([0-9]+(\.[0-9]+)?|\.[0-9]+)[ \t\r\n\f]*,[ \t\r\n\f]*-?([0-9]+(\.[0-9]+)?|\.[0-9]+)[ \t\r\n\f]*\))[ \t]*,", |lex| lex.slice())]
    Field(&'s str),
    /// `name: value }`: the same as [`Token::Field`] for the last property of a block, the
    /// block's `}` included (the splitter reads it as that `}`).
    #[regex(r"[A-Za-z_][A-Za-z0-9_]*[ \t]*:[ \t]*(-?([0-9]+(\.[0-9]+)?|\.[0-9]+)|[A-Za-z_][A-Za-z0-9_]*|\([ \t\r\n\f]*-?([0-9]+(\.[0-9]+)?|\.[0-9]+)[ \t\r\n\f]*,[ \t\r\n\f]*-?([0-9]+(\.[0-9]+)?|\.[0-9]+)[ \t\r\n\f]*,[ \t\r\n\f]*-?([0-9]+(\.[0-9]+)?|\.[0-9]+)[ \t\r\n\f]*\))[ \t]*\}", |lex| lex.slice())]
    FieldEnd(&'s str),
    /// A name: variable, material, property, light kind or function.
    #[regex(r"[A-Za-z_][A-Za-z0-9_]*")]
    Ident(&'s str),
    /// A number literal (finite: overflowing literals are reported and become `Invalid`).
    #[regex(r"[0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?", |lex| parse_number(lex.slice()), priority = 10)]
    #[regex(r"\.[0-9]+([eE][+-]?[0-9]+)?", |lex| parse_number(lex.slice()), priority = 10)]
    Number(f64),
    /// `(x, y, z)`: a parenthesised list of exactly three plain (no exponent), optionally signed
    /// number literals, as one token (the common case in scene files: a third of the tokens of a
    /// sphere). Only the parser's fast path keeps it whole; everywhere else [`Lexer`] hands out
    /// the seven or so tokens it is made of, exactly as if it had not been fused.
    #[regex(r"\([ \t\r\n\f]*-?([0-9]+(\.[0-9]+)?|\.[0-9]+)[ \t\r\n\f]*,[ \t\r\n\f]*-?([0-9]+(\.[0-9]+)?|\.[0-9]+)[ \t\r\n\f]*,[ \t\r\n\f]*-?([0-9]+(\.[0-9]+)?|\.[0-9]+)[ \t\r\n\f]*\)", |lex| lex.slice(), priority = 20)]
    Vector(&'s str),
    /// `#rrggbb`, as 0..=255 components.
    #[regex(r"#[0-9a-fA-F]{6}", |lex| parse_hex(lex.slice()), priority = 10)]
    Hex([u8; 3]),
    /// `{`
    #[token("{")]
    LBrace,
    /// `}`
    #[token("}")]
    RBrace,
    /// `(`
    #[token("(")]
    LParen,
    /// `)`
    #[token(")")]
    RParen,
    /// `,`
    #[token(",")]
    Comma,
    /// `:`
    #[token(":")]
    Colon,
    /// `;`
    #[token(";")]
    Semi,
    /// `=`
    #[token("=")]
    Eq,
    /// `..`
    #[token("..")]
    DotDot,
    /// `+`
    #[token("+")]
    Plus,
    /// `-`
    #[token("-")]
    Minus,
    /// `*`
    #[token("*")]
    Star,
    /// `/`
    #[token("/")]
    Slash,

    /// A malformed number such as `1e`, `3px` or `1.2.3` (reported, then passed on as `Invalid`).
    #[regex(r"[0-9]+(\.[0-9]+)?([eE][+-]?|([eE][+-]?[0-9]+)?[A-Za-z_][A-Za-z0-9_]*)")]
    #[regex(r"[0-9]+\.[0-9]+\.[0-9][0-9.]*")]
    BadNumber,
    /// `"text"`: the language has no strings; reported, then read as the name inside.
    #[regex(r#""[^"\n]*""#)]
    Quoted,
    /// A `#` not followed by exactly six hex digits.
    #[regex(r"#[0-9A-Za-z_]*")]
    BadHex,
    /// Stands for a malformed value that was already reported; the grammar accepts it as a value.
    Invalid,
}

impl Token<'_> {
    /// How the token reads in a message: "`sphere`", "a number", "the name `foo`".
    pub fn describe(&self) -> String {
        match self {
            Token::Ident(name) => format!("the name `{name}`"),
            Token::Number(_) => "a number".to_string(),
            Token::Hex(_) => "a colour".to_string(),
            Token::Invalid | Token::BadNumber | Token::BadHex => "an invalid value".to_string(),
            Token::Comment(_) => "a comment".to_string(),
            Token::Vector(_) => "`(`".to_string(),
            Token::Key(name) => format!("the name `{name}`"),
            Token::Field(text) | Token::FieldEnd(text) => {
                format!("the name `{}`", field_parts(text).0)
            }
            other => format!("`{}`", other.text()),
        }
    }

    /// The fixed text of keyword and punctuation tokens (empty for the others).
    pub fn text(&self) -> &'static str {
        match self {
            Token::Render => "render",
            Token::Camera => "camera",
            Token::Material => "material",
            Token::Light => "light",
            Token::Plane => "plane",
            Token::Sphere => "sphere",
            Token::Let => "let",
            Token::For => "for",
            Token::In => "in",
            Token::True => "true",
            Token::False => "false",
            Token::Auto => "auto",
            Token::LBrace => "{",
            Token::RBrace => "}",
            Token::LParen => "(",
            Token::RParen => ")",
            Token::Comma => ",",
            Token::Colon => ":",
            Token::Semi => ";",
            Token::Eq => "=",
            Token::DotDot => "..",
            Token::Plus => "+",
            Token::Minus => "-",
            Token::Star => "*",
            Token::Slash => "/",
            _ => "",
        }
    }

    /// Keywords that begin an item (`sphere`, `for`, ...): where the parser resynchronises.
    pub fn starts_item(&self) -> bool {
        matches!(
            self,
            Token::Render
                | Token::Camera
                | Token::Material
                | Token::Light
                | Token::Plane
                | Token::Sphere
                | Token::Let
                | Token::For
        )
    }
}

/// The item keywords, for did-you-mean suggestions on garbage at the top level.
pub const ITEM_KEYWORDS: &[&str] = &[
    "render", "camera", "material", "light", "plane", "sphere", "let", "for",
];

/// A token with its byte span, as the parser consumes it.
pub type Spanned<'s> = (usize, Token<'s>, usize);

/// Wraps the `logos` lexer: skips or replaces malformed input and reports it.
pub struct Lexer<'s> {
    inner: logos::Lexer<'s, Token<'s>>,
    /// A stray-character run not yet reported, so that `@@@` gives one diagnostic, not three.
    stray: Option<std::ops::Range<usize>>,
    /// A token read past the stray run, returned next.
    held: Option<Spanned<'s>>,
    /// A `<` or `[` was read as `(`: its closing partner is read as `)` without a second report.
    bracket_open: bool,
    /// Whether [`Token::Vector`] is handed out whole (the parser's fast path) or as its parts.
    fuse: bool,
    /// The rest of a [`Token::Vector`] taken apart, each with the problem to report when it is
    /// handed out (so diagnostics come in the same order as if it had never been fused).
    parts: std::collections::VecDeque<(Spanned<'s>, Option<LexError>)>,
}

/// The diagnostics a lexer found, handed out as they occur.
pub type LexError = Diag;

impl<'s> Lexer<'s> {
    /// Starts lexing `source`.
    pub fn new(source: &'s str) -> Self {
        Lexer {
            inner: Token::lexer(source),
            stray: None,
            held: None,
            bracket_open: false,
            fuse: false,
            parts: std::collections::VecDeque::new(),
        }
    }

    /// Starts lexing `source`, handing out plain vector literals as one [`Token::Vector`]
    /// (those whose numbers cannot overflow; the others are taken apart as usual).
    pub fn fused(source: &'s str) -> Self {
        Lexer {
            fuse: true,
            ..Lexer::new(source)
        }
    }

    /// The next token, or `None` at the end. Lexical problems go to `report`.
    pub fn next_token(&mut self, report: &mut dyn FnMut(LexError)) -> Option<Spanned<'s>> {
        if let Some(held) = self.held.take() {
            return Some(held);
        }
        if let Some((part, problem)) = self.parts.pop_front() {
            if let Some(problem) = problem {
                report(problem);
            }
            return Some(part);
        }
        loop {
            let Some(result) = self.inner.next() else {
                return self.flush_stray(report);
            };
            let mut range = self.inner.span();
            let Ok(token) = result else {
                // Extend the run of stray characters.
                match &mut self.stray {
                    Some(run) if run.end == range.start => run.end = range.end,
                    _ => {
                        self.flush_stray(report);
                        self.stray = Some(range);
                    }
                }
                continue;
            };
            let token = match token {
                Token::BadNumber => {
                    report(bad_number(self.inner.slice(), &range));
                    Token::Invalid
                }
                Token::Number(value) => {
                    let (token, problem) = number_token(value, &range);
                    if let Some(problem) = problem {
                        report(problem);
                    }
                    token
                }
                Token::Key(text) => {
                    let name = text[..text.len() - 1].trim_end_matches([' ', '\t']);
                    let word = word(name);
                    if self.fuse && matches!(word, Token::Ident(_) | Token::Material) {
                        Token::Key(name)
                    } else {
                        let colon = range.end - 1;
                        self.parts
                            .push_back(((colon, Token::Colon, colon + 1), None));
                        range = range.start..range.start + name.len();
                        word
                    }
                }
                Token::Field(text) | Token::FieldEnd(text) => {
                    let (name, value) = field_parts(text);
                    if self.fuse && field_fusable(name, &text[value.clone()]) {
                        token
                    } else {
                        let colon = range.start + text[..value.start].rfind(':').unwrap_or(0);
                        self.parts
                            .push_back(((colon, Token::Colon, colon + 1), None));
                        let at = range.start + value.start;
                        self.value_parts(&text[value], at);
                        let last = match token {
                            Token::Field(_) => Token::Comma,
                            _ => Token::RBrace,
                        };
                        let at = range.end - 1;
                        self.parts.push_back(((at, last, at + 1), None));
                        range = range.start..range.start + name.len();
                        word(name)
                    }
                }
                Token::Vector(text) if !self.fuse || !fusable(text) => {
                    split_vector(text, range.start, &mut self.parts);
                    let ((start, first, end), _) = self.parts.pop_front()?;
                    range = start..end;
                    first
                }
                Token::BadHex => {
                    let text = self.inner.slice();
                    let digits = &text[1..];
                    let help = if digits.len() == 3 && digits.chars().all(|c| c.is_ascii_hexdigit())
                    {
                        let doubled: String = digits.chars().flat_map(|c| [c, c]).collect();
                        format!("colours have six hex digits: write `#{doubled}`")
                    } else {
                        "write a colour as `#rrggbb`, for example `#ff8000`".to_string()
                    };
                    report(
                        Diag::error(Code::BadHexColor, format!("bad hex colour `{text}`"))
                            .with_label(span_of(&range), "expected `#` and six hex digits")
                            .with_help(help),
                    );
                    Token::Invalid
                }
                Token::Quoted => {
                    let text = self.inner.slice();
                    let inner = &text[1..text.len() - 1];
                    let is_name = inner.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
                        && inner.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
                    let mut diag =
                        Diag::error(Code::StrayCharacter, "the scene language has no strings")
                            .with_label(span_of(&range), "quotes are not part of the language");
                    if is_name {
                        diag = diag.with_help(format!("write the name without quotes: `{inner}`"));
                    }
                    report(diag);
                    if is_name {
                        Token::Ident(inner)
                    } else {
                        Token::Invalid
                    }
                }
                Token::Comment(true) => {
                    let text = self.inner.slice();
                    if let Some(at) = text.find('\u{FFFD}') {
                        let start = range.start + at;
                        let end = start
                            + text[at..]
                                .find(|c| c != '\u{FFFD}')
                                .unwrap_or(text.len() - at);
                        report(stray(self.inner.source(), start..end));
                    }
                    continue;
                }
                Token::Comment(false) => {
                    report(
                        Diag::error(Code::UnterminatedComment, "unterminated block comment")
                            .with_label(
                                span_of(&(range.start..range.start + 2)),
                                "this comment is never closed",
                            )
                            .with_help("close it with `*/`"),
                    );
                    continue;
                }
                other => other,
            };
            let current = (range.start, token, range.end);
            if self.stray.is_some()
                && let Some(replacement) = self.flush_stray(report)
            {
                self.held = Some(current);
                return Some(replacement);
            }
            return Some(current);
        }
    }

    /// The tokens of the value of a [`Token::Field`] taken apart, beginning at `start`.
    fn value_parts(&mut self, value: &'s str, start: usize) {
        match value.as_bytes().first() {
            Some(b'(') if self.fuse && fusable(value) => self
                .parts
                .push_back(((start, Token::Vector(value), start + value.len()), None)),
            Some(b'(') => split_vector(value, start, &mut self.parts),
            Some(b'-' | b'.' | b'0'..=b'9') => {
                let digits = value.trim_start_matches('-');
                let at = start + value.len() - digits.len();
                if at > start {
                    self.parts
                        .push_back(((start, Token::Minus, start + 1), None));
                }
                let range = at..at + digits.len();
                let (token, problem) = number_token(parse_number(digits), &range);
                self.parts
                    .push_back(((range.start, token, range.end), problem));
            }
            _ => self
                .parts
                .push_back(((start, word(value), start + value.len()), None)),
        }
    }

    /// Reports the pending stray run. A lone `<`, `>`, `[` or `]` is probably a vector
    /// written in another language's syntax: it is read as a parenthesis after one report.
    fn flush_stray(&mut self, report: &mut dyn FnMut(LexError)) -> Option<Spanned<'s>> {
        let run = self.stray.take()?;
        let text = &self.inner.source()[run.clone()];
        let paren = match text {
            "<" | "[" => Some(Token::LParen),
            ">" | "]" => Some(Token::RParen),
            _ => None,
        };
        match paren {
            Some(Token::RParen) if std::mem::take(&mut self.bracket_open) => {}
            Some(Token::LParen) => {
                self.bracket_open = true;
                report(stray(self.inner.source(), run.clone()));
            }
            _ => report(stray(self.inner.source(), run.clone())),
        }
        paren.map(|t| (run.start, t, run.end))
    }
}

/// A [`Token::Field`]'s or [`Token::FieldEnd`]'s name, and where its value is in it.
#[inline]
pub fn field_parts(text: &str) -> (&str, std::ops::Range<usize>) {
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
        i += 1;
    }
    let name_len = i;
    while i < bytes.len() && bytes[i] != b':' {
        i += 1;
    }
    i += 1;
    while i < bytes.len() && (bytes[i] == b' ' || bytes[i] == b'\t') {
        i += 1;
    }
    let start = i.min(bytes.len());
    // Back from the `,` or `}` over the whitespace before it.
    let mut end = bytes.len().saturating_sub(1).max(start);
    while end > start && (bytes[end - 1] == b' ' || bytes[end - 1] == b'\t') {
        end -= 1;
    }
    (text.get(..name_len).unwrap_or_default(), start..end)
}

/// Whether `name: value,` may be handed out as one [`Token::Field`]: the name is a property
/// name, the value not a keyword (`true`, `auto`), and a number certainly fits an `f64`.
fn field_fusable(name: &str, value: &str) -> bool {
    matches!(word(name), Token::Ident(_) | Token::Material)
        && fusable(value)
        && match value.as_bytes().first() {
            Some(b'(' | b'-' | b'.' | b'0'..=b'9') => true,
            _ => matches!(word(value), Token::Ident(_)),
        }
}

/// The keyword or name token for a word.
fn word(name: &str) -> Token<'_> {
    match name {
        "render" => Token::Render,
        "camera" => Token::Camera,
        "material" => Token::Material,
        "light" => Token::Light,
        "plane" => Token::Plane,
        "sphere" => Token::Sphere,
        "let" => Token::Let,
        "for" => Token::For,
        "in" => Token::In,
        "true" => Token::True,
        "false" => Token::False,
        "auto" => Token::Auto,
        _ => Token::Ident(name),
    }
}

/// A number literal's token: overflowing literals parse to infinity, which no scene needs.
fn number_token<'s>(value: f64, range: &std::ops::Range<usize>) -> (Token<'s>, Option<LexError>) {
    if value.is_finite() {
        (Token::Number(value), None)
    } else {
        let problem = Diag::error(Code::BadNumber, "number is too large")
            .with_label(span_of(range), "this does not fit in a 64-bit float");
        (Token::Invalid, Some(problem))
    }
}

/// Whether a [`Token::Vector`] may be handed out whole: its numbers certainly fit in an `f64`
/// (they have no exponent, and not hundreds of digits), so lexing it apart would report nothing.
fn fusable(text: &str) -> bool {
    text.len() <= 256
}

/// The parts of a [`Token::Vector`] beginning at `start`: the tokens (and problems) the lexer
/// gives for that text when vectors are not fused. Its regex admits only `(`, `,`, `)`, `-`,
/// whitespace and number literals, so the parts can be told apart by their first byte.
fn split_vector<'s>(
    text: &'s str,
    start: usize,
    parts: &mut std::collections::VecDeque<(Spanned<'s>, Option<LexError>)>,
) {
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let single = match bytes[i] {
            b'(' => Some(Token::LParen),
            b')' => Some(Token::RParen),
            b',' => Some(Token::Comma),
            b'-' => Some(Token::Minus),
            b' ' | b'\t' | b'\r' | b'\n' | b'\x0c' => {
                i += 1;
                continue;
            }
            _ => None,
        };
        if let Some(token) = single {
            parts.push_back(((start + i, token, start + i + 1), None));
            i += 1;
            continue;
        }
        // A number runs to the next whitespace, `,` or `)`.
        let end = bytes[i..]
            .iter()
            .position(|b| matches!(b, b' ' | b'\t' | b'\r' | b'\n' | b'\x0c' | b',' | b')'))
            .map_or(bytes.len(), |n| i + n);
        let range = start + i..start + end;
        let (token, problem) = number_token(parse_number(&text[i..end]), &range);
        parts.push_back(((range.start, token, range.end), problem));
        i = end;
    }
}

/// The numbers of a fused [`Token::Vector`] (which [`fusable`] admitted) with their spans, and
/// the span of the `-` before each if it has one. `start` is where the token begins.
pub fn vector_numbers(text: &str, start: usize) -> [(f64, Span, Option<Span>); 3] {
    let bytes = text.as_bytes();
    let at = |i: usize| bytes.get(i).copied().unwrap_or(b')');
    let mut out = [(0.0, Span::default(), None); 3];
    // After the `(`: three times whitespace, an optional `-`, digits, whitespace, `,` or `)`.
    let mut i = 1;
    for slot in &mut out {
        while at(i).is_ascii_whitespace() {
            i += 1;
        }
        let minus = (at(i) == b'-').then(|| {
            i += 1;
            Span::new(start + i - 1, start + i)
        });
        let begin = i;
        while matches!(at(i), b'0'..=b'9' | b'.') {
            i += 1;
        }
        let digits = text.get(begin..i).unwrap_or_default();
        *slot = (
            parse_number(digits),
            Span::new(start + begin, start + i),
            minus,
        );
        while !matches!(at(i), b',' | b')') {
            i += 1;
        }
        i += 1;
    }
    out
}

fn line_comment<'s>(lex: &mut logos::Lexer<'s, Token<'s>>) -> bool {
    let rest = lex.remainder();
    lex.bump(rest.find('\n').unwrap_or(rest.len()));
    true
}

fn block_comment<'s>(lex: &mut logos::Lexer<'s, Token<'s>>) -> bool {
    let rest = lex.remainder();
    match rest.find("*/") {
        Some(end) => {
            lex.bump(end + 2);
            true
        }
        None => {
            lex.bump(rest.len());
            false
        }
    }
}

/// Parses the text of a [`Token::Number`].
pub fn parse_number(text: &str) -> f64 {
    // The regex admits only forms that `f64::from_str` accepts (".5" included).
    text.parse().unwrap_or(f64::NAN)
}

/// Parses the text of a [`Token::Hex`] into 0..=255 components.
pub fn parse_hex(text: &str) -> [u8; 3] {
    let digits = text.trim_start_matches('#');
    let byte = |i: usize| u8::from_str_radix(digits.get(i..i + 2).unwrap_or("00"), 16).unwrap_or(0);
    [byte(0), byte(2), byte(4)]
}

fn span_of(range: &std::ops::Range<usize>) -> Span {
    Span::new(range.start, range.end)
}

fn bad_number(text: &str, range: &std::ops::Range<usize>) -> Diag {
    let diag = Diag::error(Code::BadNumber, format!("malformed number `{text}`"));
    let exponent_without_digits = text.ends_with(['e', 'E', '+', '-']);
    if exponent_without_digits {
        diag.with_label(span_of(range), "the exponent has no digits")
            .with_help("write an exponent like `1e-3`")
    } else if text.matches('.').count() > 1 {
        diag.with_label(span_of(range), "a number has at most one decimal point")
    } else {
        // Digits run into letters: `3px`, `2x`.
        let digits = text
            .find(|c: char| c.is_ascii_alphabetic() || c == '_')
            .unwrap_or(text.len());
        diag.with_label(span_of(range), "letters directly after a number")
            .with_help(format!(
                "numbers have no units; write `{}`, or put an operator between a number and a name",
                &text[..digits]
            ))
    }
}

fn stray(source: &str, run: std::ops::Range<usize>) -> Diag {
    let text = &source[run.clone()];
    if text.contains('\u{FFFD}') {
        return Diag::error(Code::InvalidUtf8, "invalid UTF-8")
            .with_label(span_of(&run), "these bytes are not valid UTF-8")
            .with_help("scene files must be UTF-8 text");
    }
    let shown: String = text.chars().take(16).collect();
    let (message, label) = if text.chars().count() == 1 {
        (
            format!("stray character `{}`", shown.escape_default()),
            "not part of the scene language",
        )
    } else {
        (
            format!("stray characters `{}`", shown.escape_default()),
            "not part of the scene language",
        )
    };
    let mut diag = Diag::error(Code::StrayCharacter, message).with_label(span_of(&run), label);
    diag = match text {
        "." => diag.with_help("write numbers with a digit after the point, like `1.0`"),
        "'" => diag.with_help("the scene language has no strings; names are written bare"),
        "<" | ">" | "[" | "]" => {
            diag.with_help("write vectors as `(x, y, z)`; read here as a parenthesis")
        }
        "#" => diag.with_help("write a colour as `#rrggbb`"),
        _ => diag,
    };
    diag
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lex(src: &str) -> (Vec<Token<'_>>, Vec<Diag>) {
        let mut lexer = Lexer::new(src);
        let mut diags = Vec::new();
        let mut tokens = Vec::new();
        while let Some((_, t, _)) = lexer.next_token(&mut |d| diags.push(d)) {
            tokens.push(t);
        }
        (tokens, diags)
    }

    /// `word`, the fast path's keyword table, must say what the logos lexer says for every
    /// word: each keyword, and words that only begin or end like one.
    #[test]
    fn word_agrees_with_the_lexer() {
        let words = [
            "render",
            "camera",
            "material",
            "light",
            "plane",
            "sphere",
            "let",
            "for",
            "in",
            "true",
            "false",
            "auto",
            "renders",
            "inside",
            "falsey",
            "x",
            "mat_1",
            "_lighting",
        ];
        for w in words {
            let (tokens, diags) = lex(w);
            assert!(diags.is_empty(), "{w}");
            assert_eq!(tokens, vec![word(w)], "{w}");
        }
    }

    #[test]
    fn keywords_names_and_punctuation() {
        let (tokens, diags) = lex("sphere { center: (0, 1.5, -2) } spheres");
        assert!(diags.is_empty());
        assert_eq!(
            tokens,
            vec![
                Token::Sphere,
                Token::LBrace,
                Token::Ident("center"),
                Token::Colon,
                Token::LParen,
                Token::Number(0.0),
                Token::Comma,
                Token::Number(1.5),
                Token::Comma,
                Token::Minus,
                Token::Number(2.0),
                Token::RParen,
                Token::RBrace,
                Token::Ident("spheres"),
            ]
        );
    }

    #[test]
    fn fused_tokens_fall_back_to_their_parts() {
        let (tokens, diags) = lex("(1, 2) (1, 2, 3, 4) f(1, 2, 3) center: x :");
        assert!(diags.is_empty());
        let n = Token::Number;
        assert_eq!(
            tokens,
            vec![
                Token::LParen,
                n(1.0),
                Token::Comma,
                n(2.0),
                Token::RParen,
                Token::LParen,
                n(1.0),
                Token::Comma,
                n(2.0),
                Token::Comma,
                n(3.0),
                Token::Comma,
                n(4.0),
                Token::RParen,
                Token::Ident("f"),
                Token::LParen,
                n(1.0),
                Token::Comma,
                n(2.0),
                Token::Comma,
                n(3.0),
                Token::RParen,
                Token::Ident("center"),
                Token::Colon,
                Token::Ident("x"),
                Token::Colon,
            ]
        );
        let mut lexer = Lexer::fused(
            "(1, -2, .5) center : sphere: material: (1, 2) r: -2, m: x\n k: 1e3 k: x , f: true, m: y }",
        );
        let mut tokens = Vec::new();
        while let Some((_, token, _)) = lexer.next_token(&mut |_| {}) {
            tokens.push(token);
        }
        assert_eq!(
            tokens,
            vec![
                Token::Vector("(1, -2, .5)"),
                Token::Key("center"),
                Token::Sphere,
                Token::Colon,
                Token::Key("material"),
                Token::LParen,
                n(1.0),
                Token::Comma,
                n(2.0),
                Token::RParen,
                Token::Field("r: -2,"),
                // Not followed by a comma: not fused.
                Token::Key("m"),
                Token::Ident("x"),
                Token::Key("k"),
                n(1000.0),
                Token::Field("k: x ,"),
                Token::Ident("f"),
                Token::Colon,
                Token::True,
                Token::Comma,
                Token::FieldEnd("m: y }"),
            ]
        );
    }

    #[test]
    fn ranges_are_not_numbers() {
        let (tokens, diags) = lex("0..10 1.5..3 .5");
        assert!(diags.is_empty());
        assert_eq!(
            tokens,
            vec![
                Token::Number(0.0),
                Token::DotDot,
                Token::Number(10.0),
                Token::Number(1.5),
                Token::DotDot,
                Token::Number(3.0),
                Token::Number(0.5),
            ]
        );
    }

    #[test]
    fn number_values() {
        assert_eq!(parse_number("1.5e3"), 1500.0);
        assert_eq!(parse_number(".25"), 0.25);
        assert_eq!(parse_number("7"), 7.0);
    }

    #[test]
    fn comments_are_skipped() {
        let (tokens, diags) = lex("// a\n/* b * c ** / */ let /**/ x");
        assert!(diags.is_empty());
        assert_eq!(tokens, vec![Token::Let, Token::Ident("x")]);
    }

    #[test]
    fn unterminated_comment_is_reported_once() {
        let (tokens, diags) = lex("let /* never closed\n sphere {");
        assert_eq!(tokens, vec![Token::Let]);
        assert_eq!(diags.len(), 1);
        assert_eq!(diags[0].code, Code::UnterminatedComment);
        assert_eq!(diags[0].labels[0].span, Span::new(4, 6));
    }

    #[test]
    fn bad_numbers_become_invalid_tokens() {
        for src in ["1e", "3px", "1.2.3", "2.5e+", "1e999"] {
            let (tokens, diags) = lex(src);
            assert_eq!(tokens, vec![Token::Invalid], "{src}");
            assert_eq!(diags.len(), 1, "{src}");
            assert_eq!(diags[0].code, Code::BadNumber, "{src}");
        }
    }

    #[test]
    fn hex_colours() {
        let (tokens, diags) = lex("#FF8000 #ff80 #gg0000");
        assert_eq!(
            tokens,
            vec![Token::Hex([255, 128, 0]), Token::Invalid, Token::Invalid]
        );
        assert_eq!(diags.len(), 2);
        assert!(diags.iter().all(|d| d.code == Code::BadHexColor));
        assert_eq!(parse_hex("#FF8000"), [255, 128, 0]);
    }

    #[test]
    fn stray_runs_are_merged() {
        let (tokens, diags) = lex("let @@@ x $");
        assert_eq!(tokens, vec![Token::Let, Token::Ident("x")]);
        assert_eq!(diags.len(), 2);
        assert_eq!(diags[0].labels[0].span, Span::new(4, 7));
        assert_eq!(diags[1].labels[0].span, Span::new(10, 11));
    }

    #[test]
    fn replacement_characters_read_as_invalid_utf8() {
        let (_, diags) = lex("let \u{FFFD}\u{FFFD} x");
        assert_eq!(diags.len(), 1);
        assert_eq!(diags[0].code, Code::InvalidUtf8);
    }
}
