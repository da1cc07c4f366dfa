//! Every syntax error as a value, and [`SyntaxError::diag`], the one place that words them.
//!
//! The lexer, the splitter and the parser only decide *what* went wrong and where; the
//! sentences people read are all here, one arm per situation, grouped by code.

use crate::diag::{Code, Diag, closest};
use crate::limits::{MAX_BRACES, MAX_EXPR_DEPTH, MAX_LOOP_DEPTH, MAX_MINUS_RUN, MAX_PARENS};
use crate::source::Span;
use crate::syntax::lexer::{Token, item_keywords};

/// What is wrong with a malformed number literal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BadNumber {
    /// `1e`, `2.5e+`
    ExponentWithoutDigits,
    /// `1.2.3`
    TwoPoints,
    /// `3px`: the digits before the letters.
    LettersAfter {
        /// Bytes of digits before the first letter.
        digits: usize,
    },
}

impl BadNumber {
    /// Classifies the text of a [`Token::BadNumber`].
    pub fn of(text: &str) -> Self {
        if text.ends_with(['e', 'E', '+', '-']) {
            BadNumber::ExponentWithoutDigits
        } else if text.matches('.').count() > 1 {
            BadNumber::TwoPoints
        } else {
            BadNumber::LettersAfter {
                digits: text
                    .find(|c: char| c.is_ascii_alphabetic() || c == '_')
                    .unwrap_or(text.len()),
            }
        }
    }
}

/// What the parser found where it expected something else.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Found {
    /// A token, described in words ("a number", "the name `foo`", "`}`").
    Token(String),
    /// The end of the file.
    End,
}

/// Where a value was expected, for "expected a value for `radius`".
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ValueSite {
    /// After `name:`.
    Property(String),
    /// After `material:`.
    Material,
    /// After an operator.
    Operator(&'static str),
    /// After `=`.
    Equals,
    /// Anywhere else.
    Other,
}

/// What the parser expected, in the language's terms.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Expected {
    /// `radius 1`
    ColonAfterProperty {
        /// The property name.
        name: String,
    },
    /// `let x 1;`
    EqualsAfterLet {
        /// The bound name.
        name: String,
    },
    /// `let x = 1 2`
    SemicolonAfterLet,
    /// `for i 0..3`
    InAfterLoopVariable,
    /// `for i in 0 3`
    RangeDots,
    /// `sphere center`
    Brace {
        /// The token before, described.
        after: Option<String>,
    },
    /// `material { }`
    MaterialName,
    /// `light { }`
    LightKind,
    /// `for in`, `let =`
    NameAfter {
        /// The keyword, described.
        keyword: String,
    },
    /// `radius: }`
    Value(ValueSite),
    /// `sphere { 1 }`
    PropertyOrBrace {
        /// Whether a name or number was found (so the form of a property helps).
        help: bool,
    },
    /// `(1 2 3)`
    CommaOrParen,
    /// `spher { }`
    Item {
        /// The item keyword the found name is closest to.
        suggestion: Option<&'static str>,
    },
    /// Anything else: the expected tokens in words.
    Other(String),
}

/// A syntax error: lexical, structural (the splitter's) or grammatical.
#[derive(Clone, Debug, PartialEq)]
pub enum SyntaxError {
    /// `/* never closed`
    UnterminatedComment {
        /// The `/*`.
        open: Span,
    },
    /// `1e`, `3px`, `1.2.3`
    BadNumber {
        /// The literal.
        span: Span,
        /// Its text.
        text: String,
        /// What is wrong with it.
        problem: BadNumber,
    },
    /// `1e999`
    NumberTooLarge {
        /// The literal.
        span: Span,
    },
    /// `1e-999`: not zero, but rounds to zero.
    NumberTooSmall {
        /// The literal.
        span: Span,
    },
    /// `#fff`
    BadHexColor {
        /// The literal.
        span: Span,
        /// Its text.
        text: String,
    },
    /// `"glass"`
    Quoted {
        /// The quoted text.
        span: Span,
        /// The name inside, if it is one.
        name: Option<String>,
    },
    /// `@`, `é`, a Cyrillic `а`
    Stray {
        /// The run of stray characters.
        span: Span,
        /// Its text.
        text: String,
    },
    /// Bytes that were not UTF-8 (read as U+FFFD).
    InvalidUtf8 {
        /// The replacement characters.
        span: Span,
    },
    /// `sphere { };` — one or more `;` where an item should begin.
    StraySemicolon {
        /// The run of `;`.
        span: Span,
    },
    /// `sphere { } }`
    UnmatchedBrace {
        /// The `}`.
        span: Span,
    },
    /// `sphere { radius: 1` followed by another item.
    UnclosedBeforeItem {
        /// The `{` never closed.
        open: Span,
        /// The item keyword met inside it.
        next: Span,
        /// That keyword, described.
        next_text: String,
    },
    /// `sphere { radius: 1` at the end of the file.
    UnclosedAtEnd {
        /// The innermost `{` never closed.
        open: Span,
        /// Whether it opened a loop body.
        loop_body: bool,
        /// The end of the last token.
        end: Span,
    },
    /// `let x = 1` followed by another item, or at the end of the file.
    MissingSemicolon {
        /// Where the `;` belongs.
        at: Span,
        /// The next item's first token and its description; `None` at the end of the file.
        next: Option<(Span, String)>,
    },
    /// More than [`MAX_PARENS`] open parentheses, [`MAX_BRACES`] braces or [`MAX_MINUS_RUN`]
    /// signs in a row.
    TooManyOpen {
        /// Where the nesting past the limit begins.
        span: Span,
    },
    /// More than [`MAX_LOOP_DEPTH`] nested loops.
    LoopsTooDeep {
        /// The outermost loop dropped, up to its variable.
        span: Span,
    },
    /// An expression more than [`MAX_EXPR_DEPTH`] deep.
    ExpressionTooDeep {
        /// The outermost expression dropped.
        span: Span,
    },
    /// `center: <1, 2, 3>`: a vector in another language's brackets.
    AngleVector {
        /// The `<`.
        span: Span,
    },
    /// `radius: if big { 2 }`: an `if` that gives a value needs an `else`.
    MissingElse {
        /// The end of the `}` after which the `else` belongs.
        at: Span,
        /// The whole `if`.
        span: Span,
    },
    /// `let sphere = 1;`, `material for { }`
    ReservedWord {
        /// The keyword.
        span: Span,
        /// Its text.
        word: &'static str,
    },
    /// The grammar does not allow the token here.
    Unexpected {
        /// What it expected.
        expected: Expected,
        /// What it found.
        found: Found,
        /// The primary span.
        span: Span,
    },
}

impl SyntaxError {
    /// The primary span.
    pub fn span(&self) -> Span {
        match self {
            SyntaxError::UnterminatedComment { open: span }
            | SyntaxError::BadNumber { span, .. }
            | SyntaxError::NumberTooLarge { span }
            | SyntaxError::NumberTooSmall { span }
            | SyntaxError::BadHexColor { span, .. }
            | SyntaxError::Quoted { span, .. }
            | SyntaxError::Stray { span, .. }
            | SyntaxError::InvalidUtf8 { span }
            | SyntaxError::UnmatchedBrace { span }
            | SyntaxError::StraySemicolon { span }
            | SyntaxError::UnclosedBeforeItem { open: span, .. }
            | SyntaxError::UnclosedAtEnd { open: span, .. }
            | SyntaxError::MissingSemicolon { at: span, .. }
            | SyntaxError::TooManyOpen { span }
            | SyntaxError::LoopsTooDeep { span }
            | SyntaxError::ExpressionTooDeep { span }
            | SyntaxError::MissingElse { at: span, .. }
            | SyntaxError::AngleVector { span }
            | SyntaxError::ReservedWord { span, .. }
            | SyntaxError::Unexpected { span, .. } => *span,
        }
    }

    /// Whether the lexer reports it (so it is tied to the text at its span, and found again
    /// whenever that text is lexed again).
    pub fn is_lexical(&self) -> bool {
        matches!(
            self,
            SyntaxError::UnterminatedComment { .. }
                | SyntaxError::BadNumber { .. }
                | SyntaxError::NumberTooLarge { .. }
                | SyntaxError::NumberTooSmall { .. }
                | SyntaxError::BadHexColor { .. }
                | SyntaxError::Quoted { .. }
                | SyntaxError::Stray { .. }
                | SyntaxError::InvalidUtf8 { .. }
        )
    }

    /// Whether it is about nesting too deep (reported once per item).
    pub fn is_nesting(&self) -> bool {
        matches!(
            self,
            SyntaxError::TooManyOpen { .. }
                | SyntaxError::LoopsTooDeep { .. }
                | SyntaxError::ExpressionTooDeep { .. }
        )
    }

    /// The diagnostic: code, message, labels and help, worded for people.
    pub fn diag(&self) -> Diag {
        match self {
            SyntaxError::UnterminatedComment { open } => {
                Diag::error(Code::UnterminatedComment, "unterminated block comment")
                    .with_label(*open, "this comment is never closed")
                    .with_help("close it with `*/`")
            }
            SyntaxError::BadNumber {
                span,
                text,
                problem,
            } => {
                let diag = Diag::error(Code::BadNumber, format!("malformed number `{text}`"));
                match problem {
                    BadNumber::ExponentWithoutDigits => diag
                        .with_label(*span, "the exponent has no digits")
                        .with_help("write an exponent like `1e-3`"),
                    BadNumber::TwoPoints => {
                        diag.with_label(*span, "a number has at most one decimal point")
                    }
                    BadNumber::LettersAfter { digits } => {
                        let number = &text[..(*digits).min(text.len())];
                        diag.with_label(*span, "letters directly after a number")
                            .with_help(format!(
                                "numbers have no units; write `{number}`, or put an operator between a number and a name"
                            ))
                    }
                }
            }
            SyntaxError::NumberTooLarge { span } => {
                Diag::error(Code::BadNumber, "number is too large")
                    .with_label(*span, "this does not fit in a 64-bit float")
            }
            SyntaxError::NumberTooSmall { span } => {
                Diag::error(Code::BadNumber, "number is too small")
                    .with_label(*span, "this is not zero, but a 64-bit float rounds it to 0")
                    .with_help("the smallest positive number is about 4.9e-324; write `0` for zero")
            }
            SyntaxError::BadHexColor { span, text } => {
                let digits = &text[1..];
                let help = if digits.len() == 3 && digits.chars().all(|c| c.is_ascii_hexdigit()) {
                    let doubled: String = digits.chars().flat_map(|c| [c, c]).collect();
                    format!("colours have six hex digits: write `#{doubled}`")
                } else {
                    "write a colour as `#rrggbb`, for example `#ff8000`".to_string()
                };
                Diag::error(Code::BadHexColor, format!("bad hex colour `{text}`"))
                    .with_label(*span, "expected `#` and six hex digits")
                    .with_help(help)
            }
            SyntaxError::Quoted { span, name } => {
                let diag = Diag::error(Code::StrayCharacter, "the scene language has no strings")
                    .with_label(*span, "quotes are not part of the language");
                match name {
                    Some(name) => diag
                        .with_help(format!("write the name without quotes: `{name}`"))
                        .with_fix(*span, name.clone()),
                    None => diag,
                }
            }
            SyntaxError::Stray { span, text } => stray(*span, text),
            SyntaxError::InvalidUtf8 { span } => Diag::error(Code::InvalidUtf8, "invalid UTF-8")
                .with_label(*span, "these bytes are not valid UTF-8")
                .with_help("scene files must be UTF-8 text"),
            SyntaxError::StraySemicolon { span } => {
                Diag::error(Code::UnexpectedToken, "stray `;`")
                    .with_label(*span, "no item ends here")
                    .with_help("only `let` items end with `;`; remove it")
            }
            SyntaxError::UnmatchedBrace { span } => {
                Diag::error(Code::UnmatchedBrace, "unmatched `}`")
                    .with_label(*span, "no `{` is open here")
                    .with_help("remove it, or add the `{` it was meant to close")
            }
            SyntaxError::UnclosedBeforeItem {
                open,
                next,
                next_text,
            } => Diag::error(Code::UnclosedBlock, "unclosed `{`")
                .with_label(*open, "this block is never closed")
                .with_label(*next, format!("expected `}}` before {next_text}"))
                .with_help("add `}` at the end of the block"),
            SyntaxError::UnclosedAtEnd {
                open,
                loop_body,
                end,
            } => Diag::error(Code::UnclosedBlock, "unclosed `{`")
                .with_label(
                    *open,
                    if *loop_body {
                        "this loop body is never closed"
                    } else {
                        "this block is never closed"
                    },
                )
                .with_label(*end, "the file ends after this")
                .with_help("add `}` at the end of the block"),
            SyntaxError::MissingSemicolon { at, next } => match next {
                Some((next, text)) => Diag::error(
                    Code::UnexpectedToken,
                    "expected `;` after the value of `let`",
                )
                .with_label(*at, "add `;` here")
                .with_label(*next, format!("the next item begins with {text}"))
                .with_fix(*at, ";"),
                None => Diag::error(Code::UnexpectedEof, "expected `;` after the value of `let`")
                    .with_label(*at, "add `;` here")
                    .with_fix(*at, ";"),
            },
            SyntaxError::TooManyOpen { span } => Diag::error(Code::NestedTooDeeply, "nested too deeply")
                .with_label(*span, "nesting past the limit begins here; the rest of it was skipped")
                .with_help(format!(
                    "at most {MAX_PARENS} parentheses, {MAX_BRACES} braces and {MAX_MINUS_RUN} signs in a row"
                )),
            SyntaxError::LoopsTooDeep { span } => {
                Diag::error(Code::NestedTooDeeply, "loops nested too deeply")
                    .with_label(*span, format!("more than {MAX_LOOP_DEPTH} nested `for` loops"))
            }
            SyntaxError::ExpressionTooDeep { span } => Diag::error(
                Code::NestedTooDeeply,
                "expression too long or nested too deeply",
            )
            .with_label(
                *span,
                format!("more than {MAX_EXPR_DEPTH} operators or calls in a chain"),
            )
            .with_help("split it into parts with `let`"),
            SyntaxError::AngleVector { span } => Diag::error(
                Code::UnexpectedToken,
                "expected a value, found `<`",
            )
            .with_label(*span, "vectors are not written in angle brackets")
            .with_help("write vectors as `(x, y, z)`"),
            SyntaxError::MissingElse { at, span } => Diag::error(
                Code::MissingElse,
                "an `if` that gives a value needs an `else`",
            )
            .with_label(*at, "expected `else { ... }` here")
            .with_label(*span, "this `if` gives a value")
            .with_help("add `else { VALUE }`: both branches give a value of one type"),
            SyntaxError::ReservedWord { span, word } => {
                Diag::error(Code::ReservedWord, format!("`{word}` is a reserved word"))
                    .with_label(*span, "a keyword cannot be used as a name")
                    .with_help(format!("choose another name, like `{word}_1` or `my_{word}`"))
            }
            SyntaxError::Unexpected {
                expected,
                found,
                span,
            } => unexpected(expected, found, *span),
        }
    }
}

/// "expected X after Y, found Z".
fn unexpected(expected: &Expected, found: &Found, span: Span) -> Diag {
    let found_text = match found {
        Found::Token(text) => text.clone(),
        Found::End => "the end of the file".to_string(),
    };
    let code = match found {
        Found::End => Code::UnexpectedEof,
        Found::Token(_) => Code::UnexpectedToken,
    };
    let found_label = format!("found {found_text}");
    let (message, label, help): (String, String, Option<String>) = match expected {
        Expected::ColonAfterProperty { name } => (
            format!("expected `:` after property name `{name}`"),
            "expected `:` here".into(),
            Some(format!("write `{name}: value`")),
        ),
        Expected::EqualsAfterLet { name } => (
            format!("expected `=` after `let {name}`"),
            "expected `=` here".into(),
            Some(format!("write `let {name} = value;`")),
        ),
        Expected::SemicolonAfterLet => (
            "expected `;` after the value of `let`".into(),
            "expected `;` here".into(),
            None,
        ),
        Expected::InAfterLoopVariable => (
            "expected `in` after the loop variable".into(),
            "expected `in` here".into(),
            Some("write `for i in 0..10 { ... }`".into()),
        ),
        Expected::RangeDots => (
            "expected `..` between the bounds of the range".into(),
            "expected `..` here".into(),
            Some("write `for i in 0..10 { ... }`".into()),
        ),
        Expected::Brace { after } => {
            let after = after
                .as_ref()
                .map_or(String::new(), |a| format!(" after {a}"));
            (
                format!("expected `{{`{after}"),
                "expected `{` here".into(),
                None,
            )
        }
        Expected::MaterialName => (
            "expected a material name after `material`".into(),
            "expected a name here".into(),
            Some("write `material glass { ... }`".into()),
        ),
        Expected::LightKind => (
            "expected a light kind after `light`".into(),
            "expected `point`, `spot` or `directional` here".into(),
            None,
        ),
        Expected::NameAfter { keyword } => (
            format!("expected a name after {keyword}"),
            "expected a name here".into(),
            None,
        ),
        Expected::Value(site) => {
            let what = match site {
                ValueSite::Property(name) => format!("expected a value for `{name}`"),
                ValueSite::Material => "expected a material name".to_string(),
                ValueSite::Operator(op) => format!("expected a value after `{op}`"),
                ValueSite::Equals => "expected a value after `=`".to_string(),
                ValueSite::Other => "expected a value".to_string(),
            };
            (what, found_label, None)
        }
        Expected::PropertyOrBrace { help } => (
            "expected a property or `}`".into(),
            found_label,
            help.then(|| "properties are written `name: value`".to_string()),
        ),
        Expected::CommaOrParen => ("expected `,` or `)`".into(), found_label, None),
        Expected::Item { suggestion } => {
            let keywords: Vec<String> = item_keywords().map(|k| format!("`{k}`")).collect();
            let list = format!(
                "items begin with {} or {}",
                keywords[..keywords.len() - 1].join(", "),
                keywords[keywords.len() - 1]
            );
            return Diag::error(code, format!("expected an item, found {found_text}"))
                .with_label(span, found_label)
                .with_did_you_mean(span, *suggestion, Some(list));
        }
        Expected::Other(words) => (format!("expected {words}"), found_label, None),
    };
    Diag::error(code, format!("{message}, found {found_text}"))
        .with_label(span, label)
        .with_help_opt(help)
}

/// How a token reads in a message: "`sphere`", "a number", "the name `foo`".
pub fn describe(token: &Token<'_>) -> String {
    match token {
        Token::Ident(name) => format!("the name `{name}`"),
        Token::Number(_) => "a number".to_string(),
        Token::Hex(_) => "a colour".to_string(),
        Token::Invalid | Token::BadNumber | Token::BadHex | Token::Quoted => {
            "an invalid value".to_string()
        }
        Token::Comment(_) => "a comment".to_string(),
        Token::Whitespace => "whitespace".to_string(),
        other => format!("`{}`", other.text()),
    }
}

/// The item keyword a garbage name most likely meant.
pub fn item_suggestion(name: &str) -> Option<&'static str> {
    closest(name, item_keywords())
}

/// A stray character, with its code point where it is not plain ASCII, and the ASCII character
/// it was probably meant to be when it only looks like one (a Cyrillic `а`, a typographic `−`).
fn stray(span: Span, text: &str) -> Diag {
    let chars: Vec<char> = text.chars().take(16).collect();
    let plain = |c: char| c.is_ascii_graphic();
    // Invisible characters are shown by code point only.
    let visible = |c: &char| {
        !c.is_control() && !c.is_whitespace() && !matches!(lookalike(*c), Some((Meant::Nothing, _)))
    };
    let shown: String = chars.iter().filter(|c| visible(c)).collect();
    let points: Vec<String> = chars
        .iter()
        .filter(|c| !plain(**c))
        .take(4)
        .map(|c| format!("U+{:04X}", *c as u32))
        .collect();
    let what = if chars.len() == 1 {
        "stray character"
    } else {
        "stray characters"
    };
    let message = match (shown.is_empty(), points.is_empty()) {
        (_, true) => format!("{what} `{shown}`"),
        (true, false) => format!("{what} {}", points.join(" ")),
        (false, false) => format!("{what} `{shown}` ({})", points.join(" ")),
    };
    let diag = Diag::error(Code::StrayCharacter, message)
        .with_label(span, "not part of the scene language");
    if let Some((c, (meant, name))) = chars.iter().find_map(|&c| lookalike(c).map(|l| (c, l))) {
        let replacement: Option<String> = text
            .chars()
            .map(|c| lookalike(c).map(|(meant, _)| meant.text()))
            .collect();
        let point = c as u32;
        let help = match meant {
            Meant::Char(ascii) => format!(
                "`{c}` is {name} (U+{point:04X}), which looks like `{ascii}`: type `{ascii}` instead"
            ),
            Meant::Space => format!(
                "this is {name} (U+{point:04X}), which looks like a space but is not one: type an \
                 ordinary space instead"
            ),
            Meant::Nothing => {
                format!("this is {name} (U+{point:04X}), which is invisible: delete it")
            }
        };
        let diag = diag.with_help(help);
        return match replacement {
            Some(text) => diag.with_fix(span, text),
            None => diag,
        };
    }
    match text {
        "." => diag.with_help("write numbers with a digit after the point, like `1.0`"),
        "'" => diag.with_help("the scene language has no strings; names are written bare"),
        "#" => diag.with_help("write a colour as `#rrggbb`"),
        _ => diag,
    }
}

/// What a lookalike character was meant to be.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Meant {
    /// An ASCII character it looks like.
    Char(char),
    /// An ordinary space.
    Space,
    /// Nothing: an invisible character.
    Nothing,
}

impl Meant {
    fn text(self) -> String {
        match self {
            Meant::Char(c) => c.to_string(),
            Meant::Space => " ".to_string(),
            Meant::Nothing => String::new(),
        }
    }
}

/// Characters that look like what a scene needs, with their names: letters of other scripts
/// that share a glyph with a Latin one (Unicode's confusables.txt lists these), typographic
/// forms that word processors substitute, fullwidth forms that input methods type, spaces that
/// are not U+0020, and invisible characters that copying from the web brings along.
fn lookalike(c: char) -> Option<(Meant, &'static str)> {
    let char = |ascii, name| Some((Meant::Char(ascii), name));
    match c {
        'а' => char('a', "the Cyrillic letter a"),
        'е' => char('e', "the Cyrillic letter ie"),
        'о' => char('o', "the Cyrillic letter o"),
        'р' => char('p', "the Cyrillic letter er"),
        'с' => char('c', "the Cyrillic letter es"),
        'у' => char('y', "the Cyrillic letter u"),
        'х' => char('x', "the Cyrillic letter ha"),
        'і' => char('i', "the Cyrillic letter i"),
        'ј' => char('j', "the Cyrillic letter je"),
        'ѕ' => char('s', "the Cyrillic letter dze"),
        'А' => char('A', "the Cyrillic capital letter a"),
        'В' => char('B', "the Cyrillic capital letter ve"),
        'Е' => char('E', "the Cyrillic capital letter ie"),
        'К' => char('K', "the Cyrillic capital letter ka"),
        'М' => char('M', "the Cyrillic capital letter em"),
        'Н' => char('H', "the Cyrillic capital letter en"),
        'О' => char('O', "the Cyrillic capital letter o"),
        'Р' => char('P', "the Cyrillic capital letter er"),
        'С' => char('C', "the Cyrillic capital letter es"),
        'Т' => char('T', "the Cyrillic capital letter te"),
        'Х' => char('X', "the Cyrillic capital letter ha"),
        'ο' => char('o', "the Greek letter omicron"),
        'α' => char('a', "the Greek letter alpha"),
        'ν' => char('v', "the Greek letter nu"),
        'Α' => char('A', "the Greek capital letter alpha"),
        'Β' => char('B', "the Greek capital letter beta"),
        'Ε' => char('E', "the Greek capital letter epsilon"),
        'Κ' => char('K', "the Greek capital letter kappa"),
        'Μ' => char('M', "the Greek capital letter mu"),
        'Ν' => char('N', "the Greek capital letter nu"),
        'Ο' => char('O', "the Greek capital letter omicron"),
        'Τ' => char('T', "the Greek capital letter tau"),
        'Χ' => char('X', "the Greek capital letter chi"),
        '−' => char('-', "the minus sign"),
        '‐' | '‑' => char('-', "a hyphen"),
        '–' => char('-', "an en dash"),
        '—' => char('-', "an em dash"),
        '×' => char('*', "the multiplication sign"),
        '∗' => char('*', "the asterisk operator"),
        '÷' => char('/', "the division sign"),
        '∕' => char('/', "the division slash"),
        // U+FF01..U+FF5E are U+0021..U+007E in fullwidth form.
        '\u{FF01}'..='\u{FF5E}' => {
            char::from_u32(c as u32 - 0xFEE0).and_then(|ascii| char(ascii, "a fullwidth form"))
        }
        '\u{00A0}' | '\u{202F}' => Some((Meant::Space, "a no-break space")),
        '\u{2000}'..='\u{200A}' | '\u{205F}' => Some((Meant::Space, "a typographic space")),
        '\u{3000}' => Some((Meant::Space, "an ideographic space")),
        '\u{200B}' => Some((Meant::Nothing, "a zero-width space")),
        '\u{200C}' | '\u{200D}' => Some((Meant::Nothing, "a zero-width joiner")),
        '\u{2060}' => Some((Meant::Nothing, "a word joiner")),
        '\u{00AD}' => Some((Meant::Nothing, "a soft hyphen")),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_ascii_shows_its_code_point() {
        let d = SyntaxError::Stray {
            span: Span::new(0, 2),
            text: "é".into(),
        }
        .diag();
        assert_eq!(d.message, "stray character `é` (U+00E9)");
        let d = SyntaxError::Stray {
            span: Span::new(0, 1),
            text: "\u{7}".into(),
        }
        .diag();
        assert_eq!(d.message, "stray character U+0007");
    }

    #[test]
    fn confusables_say_what_they_look_like() {
        let d = SyntaxError::Stray {
            span: Span::new(1, 3),
            text: "а".into(),
        }
        .diag();
        assert_eq!(d.message, "stray character `а` (U+0430)");
        assert_eq!(
            d.help.as_deref(),
            Some("`а` is the Cyrillic letter a (U+0430), which looks like `a`: type `a` instead")
        );
        assert_eq!(d.fix.map(|f| f.text), Some("a".to_string()));
    }

    fn stray_diag(text: &str) -> Diag {
        SyntaxError::Stray {
            span: Span::new(0, text.len()),
            text: text.into(),
        }
        .diag()
    }

    #[test]
    fn fullwidth_forms_map_to_ascii() {
        // U+FF0B is `+` + 0xFEE0.
        let d = stray_diag("＋");
        assert_eq!(d.fix.map(|f| f.text), Some("+".to_string()));
        assert!(d.help.unwrap().contains("fullwidth form (U+FF0B)"));
        assert_eq!(
            stray_diag("（１").fix.map(|f| f.text),
            Some("(1".to_string())
        );
    }

    #[test]
    fn spaces_and_invisibles_are_named_not_shown() {
        let d = stray_diag("\u{a0}");
        assert_eq!(d.message, "stray character U+00A0");
        assert_eq!(
            d.help.as_deref(),
            Some(
                "this is a no-break space (U+00A0), which looks like a space but is not one: \
                 type an ordinary space instead"
            )
        );
        assert_eq!(d.fix.map(|f| f.text), Some(" ".to_string()));
        let d = stray_diag("\u{200b}");
        assert_eq!(d.message, "stray character U+200B");
        assert_eq!(
            d.help.as_deref(),
            Some("this is a zero-width space (U+200B), which is invisible: delete it")
        );
        assert_eq!(d.fix.map(|f| f.text), Some(String::new()));
    }
}
