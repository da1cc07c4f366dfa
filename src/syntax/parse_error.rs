//! Turns the generated parser's errors into [`SyntaxError`]s in the language's terms: what was
//! expected here, read from LALRPOP's expected-token list and the tokens just before.
//!
//! LALRPOP's lists are hints (they may name tokens that would not actually be valid), so each
//! case looks for the token that decides it rather than for an exact list.

use std::convert::Infallible;

use lalrpop_util::ParseError;

use crate::source::Span;
use crate::syntax::error::{Expected, Found, SyntaxError, ValueSite, describe, item_suggestion};
use crate::syntax::lexer::Token;
use crate::syntax::split::Recent;

type Error<'s> = ParseError<usize, Token<'s>, Infallible>;

/// The innermost open block where the error is (`u32::MAX`: the top level).
pub fn block_of(error: &Error<'_>, recent: &Recent<'_>) -> u32 {
    match error {
        ParseError::UnrecognizedToken { token, .. } | ParseError::ExtraToken { token } => {
            recent.block_of(token.0)
        }
        _ => recent.block,
    }
}

/// The syntax error a parse error stands for, or `None` for one already reported (a brace the
/// splitter supplied for a block it reported unclosed).
pub fn classify(error: Error<'_>, recent: &Recent<'_>, source_len: usize) -> Option<SyntaxError> {
    match error {
        ParseError::UnrecognizedToken {
            token: (start, token, end),
            expected,
        } => {
            // A `}` or `;` the splitter supplied, and reported, for one that was missing.
            if matches!(token, Token::RBrace | Token::Semi) && start == end {
                return None;
            }
            Some(unexpected(
                start,
                &expected,
                Found::Token(describe(&token)),
                token,
                Span::new(start, end),
                recent,
            ))
        }
        ParseError::UnrecognizedEof { location, expected } => Some(match recent.next {
            Some((start, token, end)) => unexpected(
                location,
                &expected,
                Found::Token(describe(&token)),
                token,
                Span::new(start, end),
                recent,
            ),
            None => {
                let at = location.min(source_len);
                unexpected(
                    location,
                    &expected,
                    Found::End,
                    Token::Invalid,
                    Span::at(at),
                    recent,
                )
            }
        }),
        ParseError::InvalidToken { location } => Some(SyntaxError::Unexpected {
            expected: Expected::Other("a token".into()),
            found: Found::Token("an invalid token".into()),
            span: Span::new(location, location + 1),
        }),
        ParseError::ExtraToken {
            token: (start, token, end),
        } => Some(SyntaxError::Unexpected {
            expected: Expected::Other("the end of the item".into()),
            found: Found::Token(describe(&token)),
            span: Span::new(start, end),
        }),
        ParseError::User { error } => match error {},
    }
}

/// What was expected at `at`, from the expected-token list and the tokens before.
fn unexpected<'s>(
    at: usize,
    expected: &[String],
    found: Found,
    found_token: Token<'s>,
    span: Span,
    recent: &Recent<'s>,
) -> SyntaxError {
    let mut before = recent.before(at);
    let prev = before.next().copied();
    let prev2 = before.next().copied();
    let has = |name: &str| expected.iter().any(|e| e.trim_matches('"') == name);
    let expects_value = has("Num") && has("(");
    if found_token == Token::Semi && has("sphere") && has("let") {
        return SyntaxError::StraySemicolon { span };
    }
    let expected = if has(":") && matches!(prev, Some(Token::Ident(_) | Token::Material)) {
        let name = match prev {
            Some(Token::Ident(n)) => n,
            _ => "material",
        };
        Expected::ColonAfterProperty { name: name.into() }
    } else if has("=") && matches!(prev2, Some(Token::Let)) {
        let name = match prev {
            Some(Token::Ident(n)) => n,
            _ => "",
        };
        Expected::EqualsAfterLet { name: name.into() }
    } else if has(";") && !expects_value {
        Expected::SemicolonAfterLet
    } else if has("..") && !expects_value {
        Expected::RangeDots
    } else if has("{") && expected.len() <= 2 {
        Expected::Brace {
            after: prev.map(|p| describe(&p)),
        }
    } else if has("Name") && matches!(prev, Some(Token::Material)) && !has(":") {
        Expected::MaterialName
    } else if has("Name") && matches!(prev, Some(Token::Light)) {
        Expected::LightKind
    } else if has("Name") && matches!(prev, Some(Token::For | Token::Let)) {
        Expected::NameAfter {
            keyword: prev.map(|p| describe(&p)).unwrap_or_default(),
        }
    } else if has("in") && matches!((prev, prev2), (Some(Token::In), Some(Token::For))) {
        // `for in 0..3`: the name is missing, not the `in`.
        let at = recent.span_before(at).unwrap_or(span);
        return SyntaxError::Unexpected {
            expected: Expected::NameAfter {
                keyword: "`for`".into(),
            },
            found: Found::Token("`in`".into()),
            span: at,
        };
    } else if has("in") {
        Expected::InAfterLoopVariable
    } else if expects_value && found_token == Token::Less {
        return SyntaxError::AngleVector { span };
    } else if expects_value {
        Expected::Value(match (prev, prev2) {
            (Some(Token::Colon), Some(Token::Ident(name))) => ValueSite::Property(name.into()),
            (Some(Token::Colon), Some(Token::Material)) => ValueSite::Material,
            (Some(op), _) if op.is_operator() => ValueSite::Operator(op.text()),
            (Some(Token::Eq), _) => ValueSite::Equals,
            _ => ValueSite::Other,
        })
    } else if has("}") && has("Name") {
        Expected::PropertyOrBrace {
            help: matches!(found_token, Token::Ident(_) | Token::Number(_)),
        }
    } else if has(")") && has(",") {
        Expected::CommaOrParen
    } else if has("sphere") && has("let") {
        Expected::Item {
            suggestion: match found_token {
                Token::Ident(name) => item_suggestion(name),
                _ => None,
            },
        }
    } else {
        Expected::Other(expected_words(expected))
    };
    SyntaxError::Unexpected {
        expected,
        found,
        span,
    }
}

/// "`)`, `,` or a value", from LALRPOP's quoted terminal names.
fn expected_words(expected: &[String]) -> String {
    let mut words: Vec<String> = Vec::new();
    for name in expected {
        let word = match name.trim_matches('"') {
            "Name" => "a name".to_string(),
            "Num" => "a number".to_string(),
            "Hex" => "a colour".to_string(),
            "Invalid" => continue,
            other => format!("`{}`", other.trim_matches('\\').replace("\\\"", "")),
        };
        if !words.contains(&word) {
            words.push(word);
        }
    }
    match words.len() {
        0 => "something else".to_string(),
        1 => words.remove(0),
        n => format!("{} or {}", words[..n - 1].join(", "), words[n - 1]),
    }
}
