//! Completion. The context is read from the tokens before the cursor, not from the tree, so that
//! it works in the half-written text a user is typing: the innermost open brace says whether the
//! cursor is among items, in a block's properties or in a value.

use lsp_types::{CompletionItem, CompletionItemKind};

use crate::check::eval::{BUILTINS, CONSTANTS};
use crate::check::schema::{self, Schema};
use crate::check::value::Type;
use crate::lsp::analysis::{Analysis, NameKind};
use crate::lsp::hover::prop_detail;
use crate::syntax::lexer::{Lexer, Token};

/// What the innermost open brace holds.
#[derive(Clone, Copy, Debug)]
enum Frame {
    /// Items: the top level (`top`), or a loop or `if` body.
    Items { top: bool },
    /// A block's properties.
    Block(&'static Schema),
    /// Braces of an `if` expression inside a value.
    Value,
}

/// The completions at `offset`.
pub fn complete(analysis: &Analysis, offset: usize) -> Vec<CompletionItem> {
    let text = analysis.source.text();
    let offset = offset.min(text.len());
    if in_comment(text, offset) {
        return Vec::new();
    }
    let mut tokens = Vec::new();
    let mut lexer = Lexer::new(&text[..offset], 0);
    while let Some(token) = lexer.next_token(&mut |_| {}) {
        tokens.push(token);
    }
    // The word being typed is not context.
    if let Some(&(_, token, end)) = tokens.last()
        && end == offset
        && (matches!(token, Token::Ident(_)) || token.is_keyword())
    {
        tokens.pop();
    }
    let mut frames = vec![Frame::Items { top: true }];
    // The names set in each open block, and the property whose value the cursor may be in.
    let mut set: Vec<Vec<&str>> = vec![Vec::new()];
    let mut parens = vec![0i32];
    for (i, &(_, token, _)) in tokens.iter().enumerate() {
        let before = |back: usize| i.checked_sub(back).map(|j| tokens[j].1);
        match token {
            Token::LBrace => {
                let frame = match (frames.last(), before(1), before(2)) {
                    (_, Some(Token::Sphere), _) => Frame::Block(&schema::SPHERE),
                    (_, Some(Token::Plane), _) => Frame::Block(&schema::PLANE),
                    (_, Some(Token::Render), _) => Frame::Block(&schema::RENDER),
                    (_, Some(Token::Camera), _) => Frame::Block(&schema::CAMERA),
                    (_, Some(Token::Ident(kind)), Some(Token::Light)) => schema::LIGHT_KINDS
                        .iter()
                        .find(|(k, _)| *k == kind)
                        .map_or(Frame::Value, |(_, s)| Frame::Block(s)),
                    // `material NAME {` and `material NAME: BASE {`
                    (_, Some(Token::Ident(_)), Some(Token::Material)) => {
                        Frame::Block(&schema::MATERIAL)
                    }
                    (_, Some(Token::Ident(_)), Some(Token::Colon))
                        if matches!(before(4), Some(Token::Material)) =>
                    {
                        Frame::Block(&schema::MATERIAL)
                    }
                    // `material: {`, a material written in place.
                    (_, Some(Token::Colon), Some(Token::Material)) => {
                        Frame::Block(&schema::MATERIAL)
                    }
                    (Some(Frame::Items { .. }), _, _) => Frame::Items { top: false },
                    _ => Frame::Value,
                };
                frames.push(frame);
                set.push(Vec::new());
                parens.push(0);
            }
            Token::RBrace if frames.len() > 1 => {
                frames.pop();
                set.pop();
                parens.pop();
            }
            Token::LParen | Token::LBracket => *parens.last_mut().unwrap() += 1,
            Token::RParen | Token::RBracket => *parens.last_mut().unwrap() -= 1,
            Token::Colon if *parens.last().unwrap() == 0 => {
                match before(1) {
                    Some(Token::Ident(name)) => set.last_mut().unwrap().push(name),
                    // The property `material` is spelt as the keyword.
                    Some(Token::Material) => set.last_mut().unwrap().push("material"),
                    _ => {}
                }
            }
            _ => {}
        }
    }
    let previous = tokens.last().map(|t| t.1);
    let on_new_line = tokens
        .last()
        .is_some_and(|&(_, _, end)| text[end..offset].contains(['\n', '\r']));
    let depth0 = *parens.last().unwrap() == 0;
    match *frames.last().unwrap() {
        Frame::Block(schema) => {
            let name_position = depth0
                && (matches!(previous, Some(Token::LBrace | Token::Comma))
                    || (on_new_line && previous.is_some_and(|t| t.ends_value())));
            if name_position {
                return properties(schema, set.last().unwrap());
            }
            let property = set.last().unwrap().last().copied();
            let wants_material = property
                .and_then(|p| schema.props.iter().find(|r| r.name == p))
                .is_some_and(|r| r.ty == Type::Material);
            values(analysis, offset, wants_material)
        }
        Frame::Items { top } => match previous {
            Some(Token::Light) => light_kinds(),
            None | Some(Token::Semi | Token::LBrace | Token::RBrace) => item_keywords(top),
            _ if on_new_line && previous.is_some_and(|t| t.ends_value()) && depth0 => {
                item_keywords(top)
            }
            _ => values(analysis, offset, false),
        },
        Frame::Value => values(analysis, offset, false),
    }
}

/// Whether `offset` is inside a comment (where nothing is completed).
fn in_comment(text: &str, offset: usize) -> bool {
    let mut lexer = Lexer::new(text, 0);
    while let Some((start, _, _)) = lexer.next_token(&mut |_| {}) {
        if start >= offset {
            break;
        }
    }
    lexer
        .trivia
        .comments()
        .any(|c| (c.start as usize) < offset && offset < c.end as usize)
}

fn item(label: &str, kind: CompletionItemKind, detail: Option<String>) -> CompletionItem {
    CompletionItem {
        label: label.to_string(),
        kind: Some(kind),
        detail,
        ..CompletionItem::default()
    }
}

/// A block's properties not yet written.
fn properties(schema: &Schema, set: &[&str]) -> Vec<CompletionItem> {
    schema
        .props
        .iter()
        .filter(|p| !set.contains(&p.name))
        .map(|p| CompletionItem {
            insert_text: Some(format!("{}: ", p.name)),
            documentation: Some(lsp_types::Documentation::String(p.doc.to_string())),
            ..item(p.name, CompletionItemKind::PROPERTY, Some(prop_detail(p)))
        })
        .collect()
}

fn light_kinds() -> Vec<CompletionItem> {
    schema::LIGHT_KINDS
        .iter()
        .map(|(kind, _)| item(kind, CompletionItemKind::ENUM_MEMBER, None))
        .collect()
}

fn item_keywords(top: bool) -> Vec<CompletionItem> {
    crate::syntax::lexer::item_keywords()
        // `render`, `camera` and `material` are global: only at the top level.
        .filter(|k| top || !matches!(*k, "render" | "camera" | "material"))
        .map(|k| item(k, CompletionItemKind::KEYWORD, None))
        .collect()
}

/// What can stand in a value: visible variables, builtins and constants; materials where a
/// material is wanted.
fn values(analysis: &Analysis, offset: usize, wants_material: bool) -> Vec<CompletionItem> {
    let mut items = Vec::new();
    for d in analysis.visible_at(offset) {
        let kind = match d.kind {
            NameKind::Material if !wants_material => continue,
            NameKind::Material => CompletionItemKind::CLASS,
            NameKind::Let | NameKind::Loop => CompletionItemKind::VARIABLE,
        };
        let detail = analysis.values.get(&d.span).cloned();
        items.push(item(&d.name, kind, detail));
    }
    if wants_material {
        return items;
    }
    for (name, _) in CONSTANTS {
        items.push(item(name, CompletionItemKind::CONSTANT, None));
    }
    for b in BUILTINS {
        items.push(CompletionItem {
            documentation: Some(lsp_types::Documentation::String(b.doc.to_string())),
            ..item(
                b.name,
                CompletionItemKind::FUNCTION,
                Some(b.signature.to_string()),
            )
        });
    }
    items
}
