//! Diagnostics as values: every problem the front end finds, with a stable code, labelled spans
//! and help, collected (never thrown) and printed with miette or as JSON Lines.

use std::fmt;

use miette::{Diagnostic, GraphicalReportHandler, GraphicalTheme, LabeledSpan, Severity as MSev};

use crate::source::Source;
use crate::syntax::Span;

/// How bad a diagnostic is. Errors make `rayq check` exit 1; warnings do not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// The scene cannot be rendered.
    Error,
    /// The scene renders, but probably not as meant.
    Warning,
}

macro_rules! codes {
    ($( $(#[$doc:meta])* $variant:ident = $text:literal, )*) => {
        /// The stable code of a diagnostic, printed as `rayq::stage::name`.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Code { $( $(#[$doc])* $variant, )* }

        impl Code {
            /// Every code, in documentation order.
            pub const ALL: &'static [Code] = &[$(Code::$variant,)*];

            /// The code as printed, e.g. `rayq::check::unknown_property`.
            pub fn as_str(self) -> &'static str {
                match self { $(Code::$variant => $text,)* }
            }
        }
    };
}

codes! {
    // Reading the file.
    /// The file is larger than the front end accepts.
    FileTooLarge = "rayq::io::file_too_large",
    // Lexing.
    /// `/*` with no `*/`.
    UnterminatedComment = "rayq::parse::unterminated_comment",
    /// `1e`, `3px`, `1.2.3`, or a literal too large for f64.
    BadNumber = "rayq::parse::bad_number",
    /// A character that no token starts with.
    StrayCharacter = "rayq::parse::stray_character",
    /// `#` not followed by six hex digits.
    BadHexColor = "rayq::parse::bad_hex_color",
    /// Bytes that are not UTF-8.
    InvalidUtf8 = "rayq::parse::invalid_utf8",
    // Parsing.
    /// A token the grammar does not allow here.
    UnexpectedToken = "rayq::parse::unexpected_token",
    /// The file ends in the middle of something.
    UnexpectedEof = "rayq::parse::unexpected_eof",
    /// A `{` whose `}` is missing.
    UnclosedBlock = "rayq::parse::unclosed_block",
    /// A `}` with no `{`.
    UnmatchedBrace = "rayq::parse::unmatched_brace",
    /// Expressions or loops nested beyond the documented limit.
    NestedTooDeeply = "rayq::parse::nested_too_deeply",
    // Checking.
    /// A property the block does not have.
    UnknownProperty = "rayq::check::unknown_property",
    /// `light` followed by something other than `point`, `spot` or `directional`.
    UnknownLightKind = "rayq::check::unknown_light_kind",
    /// A material name that no `material` block declares.
    UnknownMaterial = "rayq::check::unknown_material",
    /// A name that no `let` or `for` binds.
    UnknownVariable = "rayq::check::unknown_variable",
    /// A call to a function that does not exist.
    UnknownFunction = "rayq::check::unknown_function",
    /// A function called with the wrong number of arguments.
    WrongArgumentCount = "rayq::check::wrong_argument_count",
    /// The same property twice in one block.
    DuplicateProperty = "rayq::check::duplicate_property",
    /// Two materials with one name.
    DuplicateMaterial = "rayq::check::duplicate_material",
    /// Two `let`s of one name in one scope.
    DuplicateVariable = "rayq::check::duplicate_variable",
    /// A second `render` or `camera` block.
    DuplicateBlock = "rayq::check::duplicate_block",
    /// `render`, `camera` or `material` inside a `for` loop.
    MisplacedItem = "rayq::check::misplaced_item",
    /// A required property is missing.
    MissingProperty = "rayq::check::missing_property",
    /// Two properties that exclude each other (`offset` and `point`).
    ConflictingProperties = "rayq::check::conflicting_properties",
    /// A value of the wrong type.
    TypeMismatch = "rayq::check::type_mismatch",
    /// A parenthesised list that is neither one value nor a 3-vector.
    BadVector = "rayq::check::bad_vector",
    /// Division by zero.
    DivisionByZero = "rayq::check::division_by_zero",
    /// A result that is infinite or not a number.
    NonFinite = "rayq::check::non_finite",
    /// A value outside the range its property allows.
    OutOfRange = "rayq::check::out_of_range",
    /// A value that must be a whole number.
    NotInteger = "rayq::check::not_integer",
    /// A camera that cannot form an image.
    DegenerateCamera = "rayq::check::degenerate_camera",
    /// Loops that would generate more objects or iterations than the limit.
    TooManyObjects = "rayq::check::too_many_objects",
    // Warnings.
    /// A material no object uses.
    UnusedMaterial = "rayq::check::unused_material",
    /// A `let` whose value is never used.
    UnusedVariable = "rayq::check::unused_variable",
    /// A scene with no lights.
    NoLights = "rayq::check::no_lights",
    /// A scene with no camera block.
    NoCamera = "rayq::check::no_camera",
    /// A material whose reflectivity and transparency add up to more than 1.
    EnergyGain = "rayq::check::energy_gain",
    /// A light inside an opaque sphere.
    LightInsideObject = "rayq::check::light_inside_object",
    /// The eye inside an opaque sphere.
    EyeInsideObject = "rayq::check::eye_inside_object",
    /// A `for` range that runs zero times.
    EmptyRange = "rayq::check::empty_range",
}

impl fmt::Display for Code {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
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
}

impl Diag {
    /// A new error.
    pub fn error(code: Code, message: impl Into<String>) -> Self {
        Diag {
            severity: Severity::Error,
            code,
            message: message.into(),
            labels: Vec::new(),
            help: None,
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
            text: text.into(),
            primary,
        });
        self
    }

    /// Adds a help line.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// Adds a help line if there is one.
    pub fn with_help_opt(mut self, help: Option<String>) -> Self {
        if help.is_some() {
            self.help = help;
        }
        self
    }

    /// The primary span, if any.
    pub fn primary_span(&self) -> Option<Span> {
        self.labels.first().map(|l| l.span)
    }
}

/// The most diagnostics of each severity kept; the rest are only counted.
pub const DEFAULT_CAP: usize = 50;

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
        if self.syntax.len() + self.semantic.len() < self.cap {
            self.syntax.push(diag);
        } else {
            self.dropped_errors += 1;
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
    fn json_escapes() {
        let mut s = String::new();
        json_string(&mut s, "a\"b\\c\n\u{1}");
        assert_eq!(s, r#""a\"b\\c\n\u0001""#);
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
        assert_eq!(more_line(3, 0), "3 more errors not shown");
    }
}
