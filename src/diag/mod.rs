//! Diagnostics as values: every problem the front end finds, with a stable code, labelled spans
//! and help, collected (never thrown) and printed with miette or as JSON Lines.

mod code;
mod render;

pub use code::Code;
pub use render::{Style, more_line, render_all_human, render_human, render_json};

use crate::source::Span;

/// How bad a diagnostic is. Errors make `rayq check` exit 1; warnings do not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// The scene cannot be rendered.
    Error,
    /// The scene renders, but probably not as meant.
    Warning,
}

/// A labelled span of a diagnostic.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    /// Where.
    pub span: Span,
    /// What is wrong here (may be empty).
    pub text: String,
    /// The primary label marks the exact place of the problem; the others give context.
    pub primary: bool,
}

/// One problem found in a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Diag {
    /// Error or warning.
    pub severity: Severity,
    /// Stable code.
    pub code: Code,
    /// Short message: lowercase, no trailing period.
    pub message: String,
    /// The first label is the primary one.
    pub labels: Vec<Label>,
    /// What to type, when we can say.
    pub help: Option<String>,
    /// A replacement that would mend it (a did-you-mean), for editors to offer as a fix.
    pub fix: Option<Fix>,
}

/// Text to put in place of a span: what a did-you-mean suggests.
#[derive(Clone, Debug, PartialEq)]
pub struct Fix {
    /// What to replace.
    pub span: Span,
    /// The replacement.
    pub text: String,
}

impl Diag {
    /// A new error.
    pub fn error(code: Code, message: impl Into<String>) -> Self {
        Diag {
            severity: Severity::Error,
            code,
            message: shorten_quotes(message.into()),
            labels: Vec::new(),
            help: None,
            fix: None,
        }
    }

    /// A new warning.
    pub fn warning(code: Code, message: impl Into<String>) -> Self {
        Diag {
            severity: Severity::Warning,
            ..Diag::error(code, message)
        }
    }

    /// Adds a label; the first one added is primary.
    pub fn with_label(mut self, span: Span, text: impl Into<String>) -> Self {
        let primary = self.labels.is_empty();
        self.labels.push(Label {
            span,
            text: shorten_quotes(text.into()),
            primary,
        });
        self
    }

    /// Adds a help line.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(shorten_quotes(help.into()));
        self
    }

    /// Adds a help line if there is one.
    pub fn with_help_opt(mut self, help: Option<String>) -> Self {
        if let Some(help) = help {
            self.help = Some(shorten_quotes(help));
        }
        self
    }

    /// Adds a fix: `span` replaced by `text`.
    pub fn with_fix(mut self, span: Span, text: impl Into<String>) -> Self {
        self.fix = Some(Fix {
            span,
            text: text.into(),
        });
        self
    }

    /// Adds "did you mean `best`?" and its fix (replace `span` by `best`), if there is a `best`;
    /// otherwise the help `otherwise`, if any.
    pub fn with_did_you_mean(
        self,
        span: Span,
        best: Option<&str>,
        otherwise: Option<String>,
    ) -> Self {
        match best {
            Some(best) => self
                .with_help(format!("did you mean `{best}`?"))
                .with_fix(span, best),
            None => self.with_help_opt(otherwise),
        }
    }

    /// The primary span, if any.
    pub fn primary_span(&self) -> Option<Span> {
        self.labels.first().map(|l| l.span)
    }
}

/// The most diagnostics of each severity kept by default; the rest are only counted.
pub const DEFAULT_CAP: usize = crate::limits::MAX_DIAGNOSTICS;

/// Diagnostics collected over a run: syntax errors, then check errors, then warnings, each in
/// the order found, with a cap on how many are kept.
#[derive(Debug)]
pub struct Diagnostics {
    syntax: Vec<Diag>,
    semantic: Vec<Diag>,
    warnings: Vec<Diag>,
    cap: usize,
    dropped_errors: usize,
    dropped_warnings: usize,
}

impl Default for Diagnostics {
    fn default() -> Self {
        Diagnostics::with_cap(DEFAULT_CAP)
    }
}

impl Diagnostics {
    /// An empty collection keeping up to `cap` errors and `cap` warnings.
    pub fn with_cap(cap: usize) -> Self {
        Diagnostics {
            syntax: Vec::new(),
            semantic: Vec::new(),
            warnings: Vec::new(),
            cap,
            dropped_errors: 0,
            dropped_warnings: 0,
        }
    }

    /// Records a lexical or syntax error.
    pub fn syntax(&mut self, diag: Diag) {
        self.syntax_with(|| diag);
    }

    /// Records a lexical or syntax error, worded only if it is kept (past the cap it is only
    /// counted, so that a flood of errors costs no wording).
    pub fn syntax_with(&mut self, diag: impl FnOnce() -> Diag) {
        if self.has_room(Severity::Error) {
            self.syntax.push(diag());
        } else {
            self.dropped_errors += 1;
        }
    }

    /// Whether one more diagnostic of this severity would be kept.
    pub fn has_room(&self, severity: Severity) -> bool {
        match severity {
            Severity::Error => self.syntax.len() + self.semantic.len() < self.cap,
            Severity::Warning => self.warnings.len() < self.cap,
        }
    }

    /// How many more diagnostics of this severity would be kept.
    pub fn room(&self, severity: Severity) -> usize {
        match severity {
            Severity::Error => self
                .cap
                .saturating_sub(self.syntax.len() + self.semantic.len()),
            Severity::Warning => self.cap.saturating_sub(self.warnings.len()),
        }
    }

    /// Counts a diagnostic that is not kept.
    pub fn count_dropped(&mut self, severity: Severity) {
        match severity {
            Severity::Error => self.dropped_errors += 1,
            Severity::Warning => self.dropped_warnings += 1,
        }
    }

    /// Records a check error or warning.
    pub fn push(&mut self, diag: Diag) {
        match diag.severity {
            Severity::Error if self.syntax.len() + self.semantic.len() < self.cap => {
                self.semantic.push(diag)
            }
            Severity::Error => self.dropped_errors += 1,
            Severity::Warning if self.warnings.len() < self.cap => self.warnings.push(diag),
            Severity::Warning => self.dropped_warnings += 1,
        }
    }

    /// Adds the diagnostics of a later stage (check after parse), keeping the caps.
    pub fn absorb(&mut self, later: Diagnostics) {
        let (errors, warnings) = later.dropped();
        for diag in later
            .syntax
            .into_iter()
            .chain(later.semantic)
            .chain(later.warnings)
        {
            self.push(diag);
        }
        self.dropped_errors += errors;
        self.dropped_warnings += warnings;
    }

    /// Whether any error (kept or dropped) was found.
    pub fn has_errors(&self) -> bool {
        self.error_count() > 0
    }

    /// Whether an error kept is about reading or holding the scene (`rayq::io::`), not about
    /// what it says: the command line exits 2 for those, as for other I/O errors.
    pub fn has_io_errors(&self) -> bool {
        self.iter()
            .any(|d| d.severity == Severity::Error && d.code.as_str().starts_with("rayq::io::"))
    }

    /// Whether any syntax error was found.
    pub fn has_syntax_errors(&self) -> bool {
        !self.syntax.is_empty()
    }

    /// All errors found, kept or not.
    pub fn error_count(&self) -> usize {
        self.syntax.len() + self.semantic.len() + self.dropped_errors
    }

    /// All warnings found, kept or not.
    pub fn warning_count(&self) -> usize {
        self.warnings.len() + self.dropped_warnings
    }

    /// Errors and warnings not kept because of the cap.
    pub fn dropped(&self) -> (usize, usize) {
        (self.dropped_errors, self.dropped_warnings)
    }

    /// The kept diagnostics in print order: errors (syntax first), then warnings.
    pub fn iter(&self) -> impl Iterator<Item = &Diag> {
        self.syntax
            .iter()
            .chain(&self.semantic)
            .chain(&self.warnings)
    }

    /// The kept diagnostics in print order, owned.
    pub fn into_vec(self) -> Vec<Diag> {
        let mut all = self.syntax;
        all.extend(self.semantic);
        all.extend(self.warnings);
        all
    }
}

/// Most characters of source text quoted between backticks in a message, label or help:
/// a 100-kilobyte name or number is shown by its start, so no input makes a message long.
pub const MAX_QUOTED_CHARS: usize = 80;

/// `text` with each backticked quotation longer than [`MAX_QUOTED_CHARS`] cut to its start
/// and `…`.
fn shorten_quotes(text: String) -> String {
    let too_long =
        text.split('`').skip(1).step_by(2).any(|quoted| {
            quoted.len() > MAX_QUOTED_CHARS && quoted.chars().count() > MAX_QUOTED_CHARS
        });
    if !too_long {
        return text;
    }
    let mut out = String::with_capacity(text.len().min(4 * MAX_QUOTED_CHARS));
    for (i, part) in text.split('`').enumerate() {
        if i > 0 {
            out.push('`');
        }
        let quoted = i % 2 == 1;
        match part.char_indices().nth(MAX_QUOTED_CHARS) {
            Some((cut, _)) if quoted => {
                out.push_str(&part[..cut]);
                out.push('…');
            }
            _ => out.push_str(part),
        }
    }
    out
}

/// "did you mean `radius`?" — the closest candidate by Jaro-Winkler similarity, if close enough.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    closest(name, candidates).map(|best| format!("did you mean `{best}`?"))
}

/// The candidate closest to `name`, if any is similar enough to be worth suggesting.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    // 0.8 suggests `radius` for `raduis` and `radus` but not `color` for `center`;
    // picked by trying the misspellings in tests/check.
    let mut best: Option<(&str, f64)> = None;
    for candidate in candidates {
        let score = strsim::jaro_winkler(name, candidate);
        if score >= 0.8 && best.is_none_or(|(_, s)| score > s) {
            best = Some((candidate, score));
        }
    }
    best.map(|(c, _)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_quotations_are_cut_at_a_character() {
        let name = "é".repeat(100_000);
        let diag = Diag::error(Code::UnknownVariable, format!("unknown variable `{name}`"))
            .with_label(Span::new(0, 1), format!("`{name}` and `x`"));
        let shown = format!("`{}…`", "é".repeat(MAX_QUOTED_CHARS));
        assert_eq!(diag.message, format!("unknown variable {shown}"));
        assert_eq!(diag.labels[0].text, format!("{shown} and `x`"));
        let short = Diag::error(Code::UnknownVariable, "unknown variable `radius`");
        assert_eq!(short.message, "unknown variable `radius`");
    }

    #[test]
    fn codes_are_unique_and_namespaced() {
        let mut seen = std::collections::HashSet::new();
        for code in Code::ALL {
            assert!(seen.insert(code.as_str()), "{code} twice");
            assert!(code.as_str().starts_with("rayq::"));
        }
    }

    #[test]
    fn suggestions() {
        let props = ["center", "radius", "material"];
        assert_eq!(closest("raduis", props), Some("radius"));
        assert_eq!(closest("centre", props), Some("center"));
        assert_eq!(closest("colour", props), None);
    }

    #[test]
    fn cap_counts_the_rest() {
        let mut diags = Diagnostics::with_cap(2);
        for _ in 0..5 {
            diags.push(Diag::error(Code::OutOfRange, "x"));
        }
        diags.push(Diag::warning(Code::NoLights, "y"));
        assert_eq!(diags.iter().count(), 3);
        assert_eq!(diags.error_count(), 5);
        assert_eq!(diags.dropped(), (3, 0));
    }
}
