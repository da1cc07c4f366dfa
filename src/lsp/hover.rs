//! Hover: what the checker knows of the word under the cursor, in Markdown — a property's type,
//! default, range and documentation (the schema rows the checker validates with), a variable's
//! value, a material's definition, a builtin's signature.

use crate::check::eval::CONSTANTS;
use crate::check::schema::{Prop, Schema};
use crate::lsp::analysis::{Analysis, NameKind};
use crate::source::Span;

/// The hover text at `offset` and the span it is about.
pub fn hover(analysis: &Analysis, offset: usize) -> Option<(Span, String)> {
    let inside = |s: Span| s.start as usize <= offset && offset <= s.end as usize;
    let text = analysis.source.text();
    if let Some(p) = analysis.properties.iter().find(|p| inside(p.span)) {
        let markdown = match p.row {
            Some(row) => describe_prop(p.schema, &p.schema.props[row]),
            None => format!(
                "`{}` is not a property of `{}`",
                &text[p.span.range()],
                p.schema.keyword
            ),
        };
        return Some((p.span, markdown));
    }
    if let Some(&(span, builtin)) = analysis.calls.iter().find(|(s, _)| inside(*s)) {
        let markdown = format!("```rayq\n{}\n```\n{}", builtin.signature, builtin.doc);
        return Some((span, markdown));
    }
    if let Some(&span) = analysis.constants.iter().find(|s| inside(**s)) {
        let name = &text[span.range()];
        let value = CONSTANTS.iter().find(|(c, _)| *c == name)?.1;
        return Some((span, format!("```rayq\n{name} = {value}\n```\nA constant.")));
    }
    let definition = analysis.definition_at(offset)?;
    let d = &analysis.definitions[definition];
    let span = analysis
        .occurrences(definition)
        .into_iter()
        .find(|s| inside(*s))?;
    let markdown = match d.kind {
        NameKind::Material => format!("```rayq\n{}\n```", &text[d.item.range()]),
        NameKind::Let | NameKind::Loop => {
            let what = if d.kind == NameKind::Let {
                "let"
            } else {
                "loop variable"
            };
            match analysis.values.get(&d.span) {
                Some(value) => format!("```rayq\n{} = {value}\n```\n{what}", d.name),
                None => format!("```rayq\n{}\n```\n{what} (no value: it has errors)", d.name),
            }
        }
    };
    Some((span, markdown))
}

/// A property's schema row in words: `radius`: a number, default 1, > 0, and its documentation.
pub fn describe_prop(schema: &Schema, prop: &Prop) -> String {
    let mut facts = vec![prop.ty.describe().to_string()];
    if prop.required {
        facts.push("required".to_string());
    }
    if let Some(default) = prop.default {
        facts.push(format!("default `{}`", default().show()));
    }
    let range = prop.range.describe();
    if !range.is_empty() {
        facts.push(range);
    }
    format!(
        "**{}** in `{}`: {}\n\n{}",
        prop.name,
        schema.keyword,
        facts.join(", "),
        prop.doc
    )
}

/// One line for completion details: the type and the default.
pub fn prop_detail(prop: &Prop) -> String {
    match prop.default {
        Some(default) => format!("{}, default {}", prop.ty.describe(), default().show()),
        None if prop.required => format!("{}, required", prop.ty.describe()),
        None => prop.ty.describe().to_string(),
    }
}
