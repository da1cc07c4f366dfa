//! The checker's reporter: each problem once per place, and, inside loops, with the iteration
//! that first failed ("this is zero (when i = 0, j = 1)").

use std::collections::HashSet;

use crate::check::error::CheckError;
use crate::check::value::Value;
use crate::diag::{Code, Diagnostics, Severity};
use crate::source::Span;

/// Collects the checker's diagnostics.
pub struct Reporter<'s> {
    /// What was reported, capped.
    pub diags: Diagnostics,
    /// Problems already reported at a place, so a loop body reports each once.
    reported: HashSet<(Code, Span)>,
    /// The loop variables of the iterations being evaluated, innermost last.
    pub loops: Vec<(&'s str, Value)>,
    /// Errors found so far, each time one is found (a loop body's error once per iteration):
    /// what tells a loop that its body failed.
    pub failures: u64,
}

impl<'s> Reporter<'s> {
    /// A reporter keeping up to `cap` errors and `cap` warnings.
    pub fn new(cap: usize) -> Self {
        Reporter {
            diags: Diagnostics::with_cap(cap),
            reported: HashSet::new(),
            loops: Vec::new(),
            failures: 0,
        }
    }

    /// Whether an error would still be shown (so that its suggestions are worth working out).
    pub fn has_room(&self) -> bool {
        self.diags.has_room(Severity::Error)
    }

    /// How many more errors will be shown.
    pub fn room(&self) -> usize {
        self.diags.room(Severity::Error)
    }

    /// The iteration note for a problem found now: "(when i = 3)".
    pub fn note(&self) -> Option<String> {
        if self.loops.is_empty() {
            return None;
        }
        let when: Vec<String> = self
            .loops
            .iter()
            .map(|(name, value)| format!("{name} = {}", value.show()))
            .collect();
        Some(format!("(when {})", when.join(", ")))
    }

    /// Reports a problem found now, once per place.
    pub fn report(&mut self, problem: CheckError) {
        let note = if problem.is_warning() || problem.is_about_the_loop() {
            None
        } else {
            self.note()
        };
        self.report_with(problem, note);
    }

    /// Reports a problem with the note of the iteration where it was found (for problems
    /// decided when the file is done).
    pub fn report_with(&mut self, problem: CheckError, note: Option<String>) {
        let code = problem.code();
        if !problem.is_warning() {
            self.failures += 1;
        }
        if !self.reported.insert((code, problem.span())) {
            return;
        }
        // Past the cap a problem is only counted: a flood of them costs no wording.
        let severity = if problem.is_warning() {
            Severity::Warning
        } else {
            Severity::Error
        };
        if !self.diags.has_room(severity) {
            self.diags.count_dropped(severity);
            return;
        }
        let mut diag = problem.diag();
        debug_assert_eq!(diag.primary_span(), Some(problem.span()), "{code}");
        if let (Some(note), Some(label)) = (note, diag.labels.first_mut()) {
            let sep = if label.text.is_empty() { "" } else { " " };
            label.text = format!("{}{sep}{note}", label.text);
        }
        self.diags.push(diag);
    }
}

/// Where a problem goes: the reporter, or an evaluator (which drops what depends on values in a
/// branch not taken).
pub trait Sink {
    /// Reports a problem.
    fn problem(&mut self, problem: CheckError);
}

impl Sink for Reporter<'_> {
    fn problem(&mut self, problem: CheckError) {
        self.report(problem);
    }
}
