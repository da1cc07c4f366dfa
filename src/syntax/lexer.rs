//! The lexer: source text to tokens, with lexical errors as diagnostics, never as failures.
//!
//! `logos` does the matching. Malformed input (a stray character, a bad number, an unterminated
//! comment, a bad hex colour) is reported through [`LexError`] and turned into either nothing (the
//! parser never sees it) or an [`Token::Invalid`] placeholder that the grammar accepts wherever a
//! value may stand, so one typo does not derail the parse of the rest of the block.

use logos::Logos;

use crate::diag::{Code, Diag};
use crate::syntax::Span;
use crate::syntax::fused::{Fused, Run, Runs};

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
    /// `name:` (a property name and its colon) as one token, on the parser's fast path only
    /// (recognised by [`super::fused`], not by `logos`).
    Key(Fused<'s>),
    /// `name: value,` where the value is a plain (optionally signed) number, a name or a fused
    /// vector, as one token, on the parser's fast path only ([`super::fused`]). The comma is
    /// part of it: after a value it ends the property.
    Field(Fused<'s>),
    /// `name: value }`: the same as [`Token::Field`] for the last property of a block, the
    /// block's `}` included (the splitter reads it as that `}`).
    FieldEnd(Fused<'s>),
    /// A name: variable, material, property, light kind or function.
    #[regex(r"[A-Za-z_][A-Za-z0-9_]*")]
    Ident(&'s str),
    /// A number literal (finite: overflowing literals are reported and become `Invalid`).
    #[regex(r"[0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?", |lex| parse_number(lex.slice()), priority = 10)]
    #[regex(r"\.[0-9]+([eE][+-]?[0-9]+)?", |lex| parse_number(lex.slice()), priority = 10)]
    Number(f64),
    /// A block's last two to eight properties and its `}` as one token, on the parser's fast
    /// path only ([`super::fused`]); its fields wait in the lexer's [`super::fused::Runs`].
    /// The splitter reads it as that `}`.
    Fields(Run<'s>),
    /// `sphere {` (and `render`, `camera`, `plane`): a block's keyword and its `{` as one
    /// token, on the parser's fast path only ([`super::fused`]). The splitter reads it as the
    /// keyword that begins an item and as that `{`.
    Open(Fused<'s>),
    /// `(x, y, z)`: a parenthesised list of exactly three plain (no exponent), optionally signed
    /// number literals, as one token, on the parser's fast path only ([`super::fused`]).
    Vector(Fused<'s>),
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
            Token::Key(f) | Token::Field(f) | Token::FieldEnd(f) => {
                format!("the name `{}`", f.name())
            }
            Token::Open(f) => format!("`{}`", f.name()),
            Token::Fields(r) => {
                let mut names = r
                    .text
                    .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'));
                format!("the name `{}`", names.next().unwrap_or_default())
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
                | Token::Open(_)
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
    /// Whether fused tokens ([`super::fused`]) are handed out: the parser's fast path.
    fuse: bool,
    /// The fields of the [`Token::Fields`] handed out, for the grammar to build.
    runs: Runs<'s>,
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
            runs: Runs::default(),
        }
    }

    /// Starts lexing `source`, handing out the fused tokens of [`super::fused`] where they are.
    pub fn fused(source: &'s str) -> Self {
        Lexer {
            fuse: true,
            ..Lexer::new(source)
        }
    }

    /// The queue of the fields in the [`Token::Fields`] it hands out.
    pub fn runs(&self) -> Runs<'s> {
        self.runs.clone()
    }

    /// The next token, or `None` at the end. Lexical problems go to `report`.
    pub fn next_token(&mut self, report: &mut dyn FnMut(LexError)) -> Option<Spanned<'s>> {
        if let Some(held) = self.held.take() {
            return Some(held);
        }
        loop {
            // Fused tokens only where nothing is pending (a stray run is reported first).
            if self.fuse
                && self.stray.is_none()
                && let Some((skip, token, len)) =
                    super::fused::scan(self.inner.remainder(), &self.runs)
            {
                let start = self.inner.span().end + skip;
                self.inner.bump(skip + len);
                return Some((start, token, start + len));
            }
            let Some(result) = self.inner.next() else {
                return self.flush_stray(report);
            };
            let range = self.inner.span();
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

/// The keyword or name token for a word.
pub(crate) fn word(name: &str) -> Token<'_> {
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
    exact_decimal(text.as_bytes()).unwrap_or_else(|| text.parse().unwrap_or(f64::NAN))
}

/// The powers of ten the fast path divides by, 10^0 to 10^19 (at most 19 digits): all exact in
/// an `f64`, as every power up to 10^22 is (5^22 < 2^53).
const EXACT_POW10: [f64; 20] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19,
];

/// Clinger's fast path (W. D. Clinger, "How to Read Floating Point Numbers Accurately", PLDI
/// 1990, §4; the first step of Eisel–Lemire and of `f64::from_str` too): `digits.fraction`
/// with at most 19 digits in all and a significand below 2^53 is `m / 10^k` for an exact `m`
/// and an exact `10^k` (k ≤ 19 ≤ 22), and one IEEE division of exact operands is correctly
/// rounded, so the result is the one `from_str` gives. Scene files are full of such numbers (`0.5`,
/// `-894.418253`), and this is a quarter of `from_str`'s cost on them, which re-validates the
/// text the lexer already matched. Anything else (an exponent, more digits) is `None`.
#[inline]
fn exact_decimal(bytes: &[u8]) -> Option<f64> {
    // 19 digits cannot overflow a u64 (10^19 − 1 < 2^64); with more, the wrapped significand
    // is never used (`digits > 19` below).
    if bytes.is_empty() || bytes.len() > 20 {
        return None;
    }
    let mut significand = 0u64;
    let mut i = 0;
    while i < bytes.len() && bytes[i].is_ascii_digit() {
        significand = significand
            .wrapping_mul(10)
            .wrapping_add(u64::from(bytes[i] - b'0'));
        i += 1;
    }
    let whole_digits = i;
    let mut fraction_digits = 0;
    if i < bytes.len() {
        if bytes[i] != b'.' {
            return None;
        }
        i += 1;
        let fraction = i;
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            significand = significand
                .wrapping_mul(10)
                .wrapping_add(u64::from(bytes[i] - b'0'));
            i += 1;
        }
        if i < bytes.len() {
            return None;
        }
        fraction_digits = i - fraction;
    }
    let digits = whole_digits + fraction_digits;
    if digits == 0 || digits > 19 || significand > 1 << 53 {
        return None;
    }
    // In bounds: fraction_digits ≤ digits ≤ 19.
    Some(significand as f64 / EXACT_POW10[fraction_digits])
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
            tokens.push(match token {
                Token::Vector(f) => format!("vector {}", f.text),
                Token::Key(f) => format!("key {}", f.name()),
                Token::Field(f) => format!("field {}", f.text),
                Token::FieldEnd(f) => format!("end {}", f.text),
                other => format!("{other:?}"),
            });
        }
        assert_eq!(
            tokens,
            [
                "vector (1, -2, .5)",
                "key center",
                "Sphere",
                "Colon",
                "key material",
                "LParen",
                "Number(1.0)",
                "Comma",
                "Number(2.0)",
                "RParen",
                "field r: -2,",
                // Not followed by a comma: not fused.
                "key m",
                "Ident(\"x\")",
                "key k",
                "Number(1000.0)",
                "field k: x ,",
                "Ident(\"f\")",
                "Colon",
                "True",
                "Comma",
                "end m: y }",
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
        // Hand-checked values at the fast path's edges: 2^53 is exact, 2^53 + 1 rounds to even
        // (the general path), 0.1 is the double nearest a tenth, 19 digits (20 bytes) are the
        // most the fast path takes, and 20 leave it. The expected values are Rust's own float
        // literals, which are correctly rounded.
        assert_eq!(parse_number("9007199254740992"), 9007199254740992.0);
        assert_eq!(parse_number("9007199254740993"), 9007199254740992.0);
        assert_eq!(parse_number("0.1").to_bits(), 0x3FB999999999999A);
        assert_eq!(exact_decimal(b".0000000000000000001"), Some(1e-19));
        assert_eq!(exact_decimal(b"000000000000000000.5"), Some(0.5));
        assert_eq!(exact_decimal(b".00000000000000000001"), None);
        assert_eq!(parse_number(".00000000000000000001"), 1e-20);
        assert_eq!(parse_number("00000000000000000000000000.5"), 0.5);
        assert_eq!(exact_decimal(b"12.5e3"), None);
        // 20 digits: past the fast path (and past a u64), without overflowing.
        assert_eq!(exact_decimal(b"99999999999999999999"), None);
        assert_eq!(parse_number("99999999999999999999"), 1e20);
        assert_eq!(exact_decimal(b"."), None);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 2000, .. Default::default() })]
        /// The fast path gives `f64::from_str`'s bits wherever it answers, on decimals of every
        /// length around its limits.
        #[test]
        fn exact_decimals_agree_with_from_str(
            int in "[0-9]{0,20}",
            frac in proptest::option::of("[0-9]{0,20}"),
        ) {
            let text = match frac {
                Some(f) => format!("{int}.{f}"),
                None => int,
            };
            let expected: Result<f64, _> = text.parse();
            if let Some(value) = exact_decimal(text.as_bytes()) {
                proptest::prop_assert_eq!(value.to_bits(), expected.unwrap().to_bits(), "{}", text);
            }
        }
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
