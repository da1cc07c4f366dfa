//! Diagnostics drawn for people (miette's graphical report) and for tools (JSON Lines). Both
//! take every line and column from [`Source`], so they agree on every label.

use std::fmt;

use miette::{Diagnostic, GraphicalReportHandler, GraphicalTheme, LabeledSpan, Severity as MSev};

use super::{Diag, Diagnostics, Severity};
use crate::source::Source;

/// A diagnostic paired with its source, as miette wants to print it.
struct Report<'a> {
    diag: &'a Diag,
    source: &'a Source,
}

impl fmt::Debug for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.diag.fmt(f)
    }
}

impl fmt::Display for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.diag.message)
    }
}

impl std::error::Error for Report<'_> {}

impl Diagnostic for Report<'_> {
    fn code<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        Some(Box::new(self.diag.code.as_str()))
    }

    fn severity(&self) -> Option<MSev> {
        Some(match self.diag.severity {
            Severity::Error => MSev::Error,
            Severity::Warning => MSev::Warning,
        })
    }

    fn help<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        self.diag
            .help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        if self.diag.labels.is_empty() {
            None
        } else {
            Some(self.source)
        }
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        if self.diag.labels.is_empty() {
            return None;
        }
        Some(Box::new(self.diag.labels.iter().map(|label| {
            let text = (!label.text.is_empty()).then(|| label.text.clone());
            let span = self.source.clip_label(label.span).to_miette();
            if label.primary {
                LabeledSpan::new_primary_with_span(text, span)
            } else {
                LabeledSpan::new_with_span(text, span)
            }
        })))
    }
}

/// How diagnostics are drawn for people.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Unicode with ANSI colour (a terminal).
    Color,
    /// Unicode without colour (pipes, `NO_COLOR`, snapshots).
    Plain,
}

/// Renders one diagnostic with miette's graphical handler at a fixed width.
pub fn render_human(diag: &Diag, source: &Source, style: Style) -> String {
    let theme = match style {
        Style::Color => GraphicalTheme::unicode(),
        Style::Plain => GraphicalTheme::unicode_nocolor(),
    };
    let handler = GraphicalReportHandler::new_themed(theme)
        .with_width(100)
        .with_links(false);
    let mut out = String::new();
    let report = Report { diag, source };
    if handler.render_report(&mut out, &report).is_err() {
        // Rendering into a String cannot fail short of a bug in miette; fall back to the
        // message rather than lose the diagnostic.
        out = format!("{}: {}\n", diag.code, diag.message);
    }
    out
}

/// Renders all kept diagnostics for people, with an "N more" line for the dropped ones.
pub fn render_all_human(diags: &Diagnostics, source: &Source, style: Style) -> String {
    let mut out = String::new();
    for diag in diags.iter() {
        out.push_str(&render_human(diag, source, style));
        out.push('\n');
    }
    let (errors, warnings) = diags.dropped();
    if errors + warnings > 0 {
        out.push_str(&more_line(errors, warnings));
        out.push('\n');
    }
    out
}

/// "N more errors and M more warnings".
pub fn more_line(errors: usize, warnings: usize) -> String {
    let part = |n: usize, what: &str| format!("{n} more {what}{}", if n == 1 { "" } else { "s" });
    match (errors, warnings) {
        (0, w) => format!("{} not shown", part(w, "warning")),
        (e, 0) => format!("{} not shown", part(e, "error")),
        (e, w) => format!("{} and {} not shown", part(e, "error"), part(w, "warning")),
    }
}

/// One diagnostic as a JSON object on one line (JSON Lines), with 1-based line and column
/// (in characters) computed for every label.
pub fn render_json(diag: &Diag, source: &Source) -> String {
    let mut out = String::with_capacity(256);
    out.push('{');
    json_field(&mut out, "file", source.name());
    out.push(',');
    let severity = match diag.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
    };
    json_field(&mut out, "severity", severity);
    out.push(',');
    json_field(&mut out, "code", diag.code.as_str());
    out.push(',');
    json_field(&mut out, "message", &diag.message);
    out.push_str(",\"help\":");
    match &diag.help {
        Some(help) => json_string(&mut out, help),
        None => out.push_str("null"),
    }
    out.push_str(",\"labels\":[");
    for (i, label) in diag.labels.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        let (line, column) = source.line_col(label.span.start as usize);
        out.push('{');
        out.push_str(&format!(
            "\"offset\":{},\"length\":{},\"line\":{},\"column\":{},\"primary\":{},",
            label.span.start,
            label.span.len(),
            line,
            column,
            label.primary
        ));
        json_field(&mut out, "text", &label.text);
        out.push('}');
    }
    out.push_str("]}");
    out
}

fn json_field(out: &mut String, key: &str, value: &str) {
    json_string(out, key);
    out.push(':');
    json_string(out, value);
}

/// Writes a JSON string literal (RFC 8259 escaping).
fn json_string(out: &mut String, value: &str) {
    out.push('"');
    for c in value.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_escapes() {
        let mut s = String::new();
        json_string(&mut s, "a\"b\\c\n\u{1}");
        assert_eq!(s, r#""a\"b\\c\n\u0001""#);
    }

    #[test]
    fn more_lines() {
        assert_eq!(more_line(3, 0), "3 more errors not shown");
        assert_eq!(
            more_line(1, 2),
            "1 more error and 2 more warnings not shown"
        );
    }
}
