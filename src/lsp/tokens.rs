//! Semantic tokens (full): every keyword, number, operator and comment from the lexer, and every
//! name by what the analysis found it to be — a property, a variable, a loop variable, a
//! material, a builtin, a light kind.

use lsp_types::{SemanticToken, SemanticTokenModifier, SemanticTokenType, SemanticTokensLegend};

use crate::lsp::analysis::{Analysis, NameKind};
use crate::lsp::position::{Cursor, Encoding};
use crate::source::Span;
use crate::syntax::lexer::{Lexer, Token};

/// The token types, in legend order.
const TYPES: &[SemanticTokenType] = &[
    SemanticTokenType::KEYWORD,
    SemanticTokenType::COMMENT,
    SemanticTokenType::NUMBER,
    SemanticTokenType::OPERATOR,
    SemanticTokenType::PROPERTY,
    SemanticTokenType::VARIABLE,
    SemanticTokenType::PARAMETER,
    SemanticTokenType::FUNCTION,
    SemanticTokenType::CLASS,
    SemanticTokenType::ENUM_MEMBER,
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
enum Kind {
    Keyword,
    Comment,
    Number,
    Operator,
    Property,
    Variable,
    Parameter,
    Function,
    Class,
    EnumMember,
}

const DECLARATION: u32 = 1;
const DEFAULT_LIBRARY: u32 = 2;

/// The legend the server announces.
pub fn legend() -> SemanticTokensLegend {
    SemanticTokensLegend {
        token_types: TYPES.to_vec(),
        token_modifiers: vec![
            SemanticTokenModifier::DECLARATION,
            SemanticTokenModifier::DEFAULT_LIBRARY,
        ],
    }
}

/// Every semantic token of the document, encoded as the protocol wants (relative positions).
pub fn tokens(analysis: &Analysis, encoding: Encoding) -> Vec<SemanticToken> {
    let text = analysis.source.text();
    let mut found: Vec<(Span, Kind, u32)> = Vec::new();
    let mut lexer = Lexer::new(text, 0);
    while let Some((start, token, end)) = lexer.next_token(&mut |_| {}) {
        let kind = match token {
            t if t.is_keyword() => Kind::Keyword,
            Token::Number(_) | Token::Hex(_) => Kind::Number,
            t if t.is_operator() => Kind::Operator,
            Token::Eq | Token::DotDot => Kind::Operator,
            _ => continue,
        };
        found.push((Span::new(start, end), kind, 0));
    }
    for comment in lexer.trivia.comments() {
        // One token a line: not every client takes tokens over several lines.
        let mut start = comment.start as usize;
        for line in text[comment.range()].split_inclusive(['\n', '\r']) {
            let body = line.trim_end_matches(['\n', '\r']);
            if !body.is_empty() {
                found.push((Span::new(start, start + body.len()), Kind::Comment, 0));
            }
            start += line.len();
        }
    }
    for p in &analysis.properties {
        found.push((p.span, Kind::Property, 0));
    }
    let name_kind = |kind: NameKind| match kind {
        NameKind::Let => Kind::Variable,
        NameKind::Loop => Kind::Parameter,
        NameKind::Material => Kind::Class,
    };
    for d in &analysis.definitions {
        found.push((d.span, name_kind(d.kind), DECLARATION));
    }
    for r in &analysis.references {
        let kind = analysis.definitions[r.definition].kind;
        found.push((r.span, name_kind(kind), 0));
    }
    for &(span, _) in &analysis.calls {
        found.push((span, Kind::Function, DEFAULT_LIBRARY));
    }
    for &span in &analysis.constants {
        found.push((span, Kind::Variable, DEFAULT_LIBRARY));
    }
    for &span in &analysis.light_kinds {
        found.push((span, Kind::EnumMember, 0));
    }
    found.sort_by_key(|(span, _, _)| span.start);
    found.dedup_by_key(|(span, _, _)| span.start);
    let mut out = Vec::with_capacity(found.len());
    let (mut line, mut column) = (0, 0);
    let mut cursor = Cursor::new(text, encoding);
    for (span, kind, modifiers) in found {
        let start = cursor.position(span.start as usize);
        // Tokens lie on one line: the end's column is the start's plus the token's own length.
        let piece = &text[span.range()];
        let length = match encoding {
            Encoding::Utf16 => piece.encode_utf16().count(),
            Encoding::Utf8 => piece.len(),
        } as u32;
        let delta_line = start.line - line;
        let delta_start = if delta_line == 0 {
            start.character - column
        } else {
            start.character
        };
        out.push(SemanticToken {
            delta_line,
            delta_start,
            length,
            token_type: kind as u32,
            token_modifiers_bitset: modifiers,
        });
        (line, column) = (start.line, start.character);
    }
    out
}
