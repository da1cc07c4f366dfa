//! The lexer: source text to tokens, with lexical errors reported, never failed on, and comments
//! and blank lines recorded in a side table ([`Trivia`]) for the formatter.
//!
//! `logos` does the matching. Malformed input (a stray character, a bad number, an unterminated
//! comment, a bad hex colour) is reported as a [`SyntaxError`] and turned into either nothing (the
//! parser never sees it) or a [`Token::Invalid`] placeholder that the grammar accepts wherever a
//! value may stand, so one typo does not derail the parse of the rest of the block.

use logos::Logos;

use crate::source::Span;
use crate::syntax::error::{BadNumber, SyntaxError};
use crate::syntax::trivia::{Trivia, Trivium};

/// A `#rrggbb` colour as 0..=255 components.
pub type Rgb8 = [u8; 3];

/// A token of the scene language. Identifier slices borrow from the source.
#[derive(Logos, Clone, Copy, Debug, PartialEq)]
pub enum Token<'s> {
    /// Spaces, tabs, line ends, form feeds and U+FEFF (a byte-order mark), skipped by [`Lexer`]
    /// after noting blank lines.
    #[regex(r"[ \t\r\n\f\u{FEFF}]+")]
    Whitespace,
    /// A `//` or `/* */` comment, skipped by [`Lexer`] after recording it; `false` if a block
    /// comment is never closed. Scanned by hand: logos's generated states for a comment regex
    /// recurse once per character, which overflows the stack on a long unterminated comment.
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
    /// `if`
    #[token("if")]
    If,
    /// `else`
    #[token("else")]
    Else,
    /// A name: variable, material, property, light kind or function.
    #[regex(r"[A-Za-z_][A-Za-z0-9_]*")]
    Ident(&'s str),
    /// A number literal (finite and, unless zero, not rounding to zero: other literals are
    /// reported and become `Invalid`).
    #[regex(r"[0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?", |lex| parse_number(lex.slice()), priority = 10)]
    #[regex(r"\.[0-9]+([eE][+-]?[0-9]+)?", |lex| parse_number(lex.slice()), priority = 10)]
    Number(f64),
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
    /// `%`
    #[token("%")]
    Percent,
    /// `==`
    #[token("==")]
    EqEq,
    /// `!=`
    #[token("!=")]
    NotEq,
    /// `<`
    #[token("<")]
    Less,
    /// `<=`
    #[token("<=")]
    LessEq,
    /// `>`
    #[token(">")]
    Greater,
    /// `>=`
    #[token(">=")]
    GreaterEq,
    /// `&&`
    #[token("&&")]
    AndAnd,
    /// `||`
    #[token("||")]
    OrOr,
    /// `!`
    #[token("!")]
    Bang,
    /// `[`
    #[token("[")]
    LBracket,
    /// `]`
    #[token("]")]
    RBracket,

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

/// Declares the keyword table and its lookup from one list.
macro_rules! keywords {
    ($($word:literal => $token:ident,)*) => {
        /// The keywords, each with its token: the one table of reserved words (item keywords
        /// first, the commonest first, as messages list them). The logos attributes on
        /// [`Token`] and the grammar's terminals name them too; a test checks they agree.
        pub const KEYWORDS: &[(&str, Token<'static>)] = &[$(($word, Token::$token),)*];

        /// The keyword token of a word, if it is one (a `match`, which the compiler turns into
        /// a switch on the length).
        pub fn keyword(word: &str) -> Option<Token<'static>> {
            match word {
                $($word => Some(Token::$token),)*
                _ => None,
            }
        }
    };
}

keywords! {
    "sphere" => Sphere,
    "plane" => Plane,
    "light" => Light,
    "material" => Material,
    "camera" => Camera,
    "render" => Render,
    "let" => Let,
    "for" => For,
    "in" => In,
    "if" => If,
    "else" => Else,
    "true" => True,
    "false" => False,
    "auto" => Auto,
}

impl Token<'_> {
    /// The fixed text of keyword and punctuation tokens (empty for the others).
    pub fn text(&self) -> &'static str {
        if let Some((word, _)) = KEYWORDS.iter().find(|(_, t)| t == self) {
            return word;
        }
        match self {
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
            Token::Percent => "%",
            Token::EqEq => "==",
            Token::NotEq => "!=",
            Token::Less => "<",
            Token::LessEq => "<=",
            Token::Greater => ">",
            Token::GreaterEq => ">=",
            Token::AndAnd => "&&",
            Token::OrOr => "||",
            Token::Bang => "!",
            Token::LBracket => "[",
            Token::RBracket => "]",
            _ => "",
        }
    }

    /// Whether this is a keyword.
    pub fn is_keyword(&self) -> bool {
        KEYWORDS.iter().any(|(_, t)| t == self)
    }

    /// Whether the token can end a value (a literal, a name, a closing bracket), so that what
    /// follows it may start something new.
    pub fn ends_value(&self) -> bool {
        matches!(
            self,
            Token::Number(_)
                | Token::Ident(_)
                | Token::Hex(_)
                | Token::True
                | Token::False
                | Token::Auto
                | Token::RParen
                | Token::RBracket
                | Token::RBrace
        )
    }

    /// Whether a value must follow the token: a unary or binary operator.
    pub fn is_operator(&self) -> bool {
        matches!(
            self,
            Token::Plus
                | Token::Minus
                | Token::Star
                | Token::Slash
                | Token::Percent
                | Token::EqEq
                | Token::NotEq
                | Token::Less
                | Token::LessEq
                | Token::Greater
                | Token::GreaterEq
                | Token::AndAnd
                | Token::OrOr
                | Token::Bang
        )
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
                | Token::If
        )
    }
}

/// The item keywords, for did-you-mean suggestions on garbage at the top level.
pub fn item_keywords() -> impl Iterator<Item = &'static str> {
    KEYWORDS
        .iter()
        .filter(|(_, t)| t.starts_item())
        .map(|(w, _)| *w)
}

/// A token with its byte span, as the parser consumes it.
pub type Spanned<'s> = (usize, Token<'s>, usize);

/// Wraps the `logos` lexer: skips or replaces malformed input and reports it, and records
/// comments and blank lines.
pub struct Lexer<'s> {
    inner: logos::Lexer<'s, Token<'s>>,
    /// Where the text lexed begins in the whole source: added to every span.
    base: usize,
    /// A stray-character run not yet reported, so that `@@@` gives one diagnostic, not three.
    stray: Option<std::ops::Range<usize>>,
    /// Comments and blank lines met so far.
    pub trivia: Trivia,
}

impl<'s> Lexer<'s> {
    /// Starts lexing `source` from byte `base` on.
    pub fn new(source: &'s str, base: usize) -> Self {
        let mut inner = Token::lexer(source);
        inner.bump(base);
        Lexer {
            inner,
            base,
            stray: None,
            trivia: Trivia::default(),
        }
    }

    /// Where lexing started.
    pub fn base(&self) -> usize {
        self.base
    }

    /// The next token, or `None` at the end. Lexical problems go to `report`.
    pub fn next_token(&mut self, report: &mut dyn FnMut(SyntaxError)) -> Option<Spanned<'s>> {
        loop {
            let Some(result) = self.inner.next() else {
                self.flush_stray(report);
                return None;
            };
            let range = self.inner.span();
            let span = Span::new(range.start, range.end);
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
                Token::Whitespace => {
                    let text = self.inner.slice();
                    // A blank line takes two line ends in one run of whitespace.
                    if text.len() >= 2 && line_ends(text) >= 2 {
                        self.trivia.push(Trivium::BlankLines(span));
                    }
                    continue;
                }
                Token::BadNumber => {
                    report(SyntaxError::BadNumber {
                        span,
                        text: self.inner.slice().to_string(),
                        problem: BadNumber::of(self.inner.slice()),
                    });
                    Token::Invalid
                }
                Token::Number(value) => match number_problem(value, self.inner.slice(), span) {
                    Some(problem) => {
                        report(problem);
                        Token::Invalid
                    }
                    None => Token::Number(value),
                },
                Token::BadHex => {
                    report(SyntaxError::BadHexColor {
                        span,
                        text: self.inner.slice().to_string(),
                    });
                    Token::Invalid
                }
                Token::Quoted => {
                    let text = self.inner.slice();
                    let inner = &text[1..text.len() - 1];
                    let is_name = inner.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
                        && inner.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
                    report(SyntaxError::Quoted {
                        span,
                        name: is_name.then(|| inner.to_string()),
                    });
                    if is_name {
                        Token::Ident(inner)
                    } else {
                        Token::Invalid
                    }
                }
                Token::Comment(closed) => {
                    self.trivia.push(Trivium::Comment(span));
                    if !closed {
                        report(SyntaxError::UnterminatedComment {
                            open: Span::new(range.start, range.start + 2),
                        });
                    } else if let Some(at) = self.inner.slice().find('\u{FFFD}') {
                        // Comments are text too: bad bytes in them are reported.
                        let text = self.inner.slice();
                        let start = range.start + at;
                        let len = text[at..]
                            .find(|c| c != '\u{FFFD}')
                            .unwrap_or(text.len() - at);
                        report(SyntaxError::InvalidUtf8 {
                            span: Span::new(start, start + len),
                        });
                    }
                    continue;
                }
                other => other,
            };
            self.flush_stray(report);
            return Some((range.start, token, range.end));
        }
    }

    /// Reports the pending stray run.
    fn flush_stray(&mut self, report: &mut dyn FnMut(SyntaxError)) {
        let Some(run) = self.stray.take() else {
            return;
        };
        let text = &self.inner.source()[run.clone()];
        let span = Span::new(run.start, run.end);
        report(if text.contains('\u{FFFD}') {
            SyntaxError::InvalidUtf8 { span }
        } else {
            SyntaxError::Stray {
                span,
                text: text.to_string(),
            }
        });
    }
}

/// Line ends (LF, CRLF or a lone CR) in a run of whitespace.
fn line_ends(text: &str) -> usize {
    let bytes = text.as_bytes();
    (0..bytes.len())
        .filter(|&i| match bytes[i] {
            b'\n' => true,
            b'\r' => bytes.get(i + 1) != Some(&b'\n'),
            _ => false,
        })
        .count()
}

/// Why a well-formed number literal cannot stand: too large for an f64, or so small that it
/// rounds to zero although it is not zero.
pub fn number_problem(value: f64, text: &str, span: Span) -> Option<SyntaxError> {
    if !value.is_finite() {
        return Some(SyntaxError::NumberTooLarge { span });
    }
    if value == 0.0 && mantissa_is_nonzero(text) {
        return Some(SyntaxError::NumberTooSmall { span });
    }
    None
}

/// Whether a literal's digits before its exponent are not all zero.
fn mantissa_is_nonzero(text: &str) -> bool {
    text.bytes()
        .take_while(|b| !matches!(b, b'e' | b'E'))
        .any(|b| matches!(b, b'1'..=b'9'))
}

fn line_comment<'s>(lex: &mut logos::Lexer<'s, Token<'s>>) -> bool {
    let rest = lex.remainder();
    // A line comment ends at LF or a lone CR (a CRLF ends at its CR).
    lex.bump(rest.find(['\n', '\r']).unwrap_or(rest.len()));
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
    match decimal_prefix(text.as_bytes()) {
        (len, Some(value)) if len == text.len() => value,
        _ => text.parse().unwrap_or(f64::NAN),
    }
}

/// The powers of ten the fast path divides by, 10^0 to 10^19 (at most 19 digits): all exact in
/// an `f64`, as every power up to 10^22 is (5^22 < 2^53).
const EXACT_POW10: [f64; 20] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19,
];

/// The longest prefix of `bytes` of the form `digits` or `digits.digits` (either `digits` may be
/// empty, but not both, and a point is taken only with a digit after it), and its value when
/// Clinger's fast path gives it.
///
/// Clinger's fast path (W. D. Clinger, "How to Read Floating Point Numbers Accurately", PLDI
/// 1990, §4; the first step of Eisel–Lemire and of `f64::from_str` too): `digits.fraction` with
/// at most 19 digits in all and a significand below 2^53 is `m / 10^k` for an exact `m` and an
/// exact `10^k` (k ≤ 19 ≤ 22), and one IEEE division of exact operands is correctly rounded, so
/// the result is the one `from_str` gives. Scene files are full of such numbers (`0.5`,
/// `-894.418253`), and `from_str` would validate the text again, which the lexer has already
/// matched. Anything longer is `None`.
#[inline]
pub(crate) fn decimal_prefix(bytes: &[u8]) -> (usize, Option<f64>) {
    let mut significand = 0u64;
    let mut i = 0;
    // Wrapping: past 19 digits the significand is never used (`digits > 19` below).
    while let Some(&b) = bytes.get(i).filter(|b| b.is_ascii_digit()) {
        significand = significand
            .wrapping_mul(10)
            .wrapping_add(u64::from(b - b'0'));
        i += 1;
    }
    let whole_digits = i;
    let mut fraction_digits = 0;
    if bytes.get(i) == Some(&b'.') && bytes.get(i + 1).is_some_and(u8::is_ascii_digit) {
        i += 1;
        while let Some(&b) = bytes.get(i).filter(|b| b.is_ascii_digit()) {
            significand = significand
                .wrapping_mul(10)
                .wrapping_add(u64::from(b - b'0'));
            i += 1;
            fraction_digits += 1;
        }
    }
    let digits = whole_digits + fraction_digits;
    let value = (digits > 0 && digits <= 19 && significand <= 1 << 53)
        // In bounds: fraction_digits ≤ digits ≤ 19.
        .then(|| significand as f64 / EXACT_POW10[fraction_digits]);
    (i, value)
}

/// [`decimal_prefix`]'s value for exactly `bytes`, if Clinger's fast path gives it.
#[cfg(test)]
fn exact_decimal(bytes: &[u8]) -> Option<f64> {
    match decimal_prefix(bytes) {
        (len, value) if len == bytes.len() => value,
        _ => None,
    }
}

/// Parses the text of a [`Token::Hex`] into 0..=255 components.
pub fn parse_hex(text: &str) -> [u8; 3] {
    let digits = text.trim_start_matches('#');
    let byte = |i: usize| u8::from_str_radix(digits.get(i..i + 2).unwrap_or("00"), 16).unwrap_or(0);
    [byte(0), byte(2), byte(4)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lex(src: &str) -> (Vec<Token<'_>>, Vec<SyntaxError>) {
        let mut lexer = Lexer::new(src, 0);
        let mut diags = Vec::new();
        let mut tokens = Vec::new();
        while let Some((_, t, _)) = lexer.next_token(&mut |d| diags.push(d)) {
            tokens.push(t);
        }
        (tokens, diags)
    }

    /// `keyword`, the table the fast path and the wording use, says what the logos lexer says
    /// for every word: each keyword, and words that only begin or end like one.
    #[test]
    fn the_keyword_table_agrees_with_the_lexer() {
        let words = [
            "renders",
            "inside",
            "falsey",
            "x",
            "mat_1",
            "_lighting",
            "Sphere",
        ];
        for (w, token) in KEYWORDS {
            let (tokens, diags) = lex(w);
            assert!(diags.is_empty(), "{w}");
            assert_eq!(tokens, vec![*token], "{w}");
            assert_eq!(keyword(w), Some(*token));
            assert_eq!(token.text(), *w);
        }
        for w in words {
            let (tokens, _) = lex(w);
            assert_eq!(tokens, vec![Token::Ident(w)], "{w}");
            assert_eq!(keyword(w), None);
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
    fn comments_are_skipped_and_recorded() {
        let src = "// a\n/* b * c ** / */ let /**/ x";
        let mut lexer = Lexer::new(src, 0);
        let mut tokens = Vec::new();
        while let Some((_, t, _)) = lexer.next_token(&mut |_| panic!()) {
            tokens.push(t);
        }
        assert_eq!(tokens, vec![Token::Let, Token::Ident("x")]);
        let comments: Vec<&str> = lexer.trivia.comments().map(|s| &src[s.range()]).collect();
        assert_eq!(comments, ["// a", "/* b * c ** / */", "/**/"]);
    }

    #[test]
    fn blank_lines_are_recorded() {
        let src = "let x = 1;\n\n  \r\nlet y = 2;\r\rz\nw";
        let mut lexer = Lexer::new(src, 0);
        while lexer.next_token(&mut |_| {}).is_some() {}
        let blanks: Vec<Span> = lexer.trivia.blank_lines().collect();
        // LF LF; CRLF; then CR CR (a lone CR ends a line); a single LF is no blank line.
        assert_eq!(blanks, [Span::new(10, 16), Span::new(26, 28)]);
    }

    #[test]
    fn lexing_can_start_inside_the_text() {
        let src = "ignored sphere";
        let mut lexer = Lexer::new(src, 8);
        let token = lexer.next_token(&mut |_| {});
        assert_eq!(token, Some((8, Token::Sphere, 14)));
    }

    #[test]
    fn unterminated_comment_is_reported_once() {
        let (tokens, diags) = lex("let /* never closed\n sphere {");
        assert_eq!(tokens, vec![Token::Let]);
        assert_eq!(
            diags,
            [SyntaxError::UnterminatedComment {
                open: Span::new(4, 6)
            }]
        );
    }

    #[test]
    fn bad_numbers_become_invalid_tokens() {
        for src in [
            "1e",
            "3px",
            "1.2.3",
            "2.5e+",
            "1e999",
            "1e-999",
            "0.001e-400",
        ] {
            let (tokens, diags) = lex(src);
            assert_eq!(tokens, vec![Token::Invalid], "{src}");
            assert_eq!(diags.len(), 1, "{src}");
        }
        // Zero written small is still zero; the smallest subnormal is a number.
        for src in ["0e-999", "0.000e-400", "0.0", "4.9e-324"] {
            let (tokens, diags) = lex(src);
            assert!(diags.is_empty(), "{src}");
            assert!(matches!(tokens[..], [Token::Number(_)]), "{src}");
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
        assert!(
            diags
                .iter()
                .all(|d| matches!(d, SyntaxError::BadHexColor { .. }))
        );
        assert_eq!(parse_hex("#FF8000"), [255, 128, 0]);
    }

    #[test]
    fn stray_runs_are_merged() {
        let (tokens, diags) = lex("let @@@ x $");
        assert_eq!(tokens, vec![Token::Let, Token::Ident("x")]);
        let spans: Vec<Span> = diags.iter().map(|d| d.span()).collect();
        assert_eq!(spans, [Span::new(4, 7), Span::new(10, 11)]);
    }

    #[test]
    fn replacement_characters_read_as_invalid_utf8() {
        let (_, diags) = lex("let \u{FFFD}\u{FFFD} x");
        assert_eq!(
            diags,
            [SyntaxError::InvalidUtf8 {
                span: Span::new(4, 10)
            }]
        );
    }
}
