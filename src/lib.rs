//! rayq: a scene-description language toolchain and a ray-queue raytracer.
//!
//! The stages, each its own module with narrow types between them:
//! `syntax` (lexer, grammar glue, AST) → `check` (evaluation, typing, diagnostics) →
//! `lower` (the checked program to a [`scene::Scene`]) → `render` → `cli` and, behind the
//! `viewer` feature, `viewer`.

pub mod atomic;
pub mod check;
pub mod cli;
pub mod diag;
pub mod emit;
pub mod fmt;
pub mod limits;
pub mod lower;
pub mod lsp;
pub mod nff;
pub mod render;
pub mod scene;
pub mod source;
pub mod syntax;
#[cfg(test)]
mod test_rng;
#[cfg(feature = "viewer")]
pub mod viewer;

/// mimalloc, for every binary that links rayq (the `rayq` command, tests, benchmarks): the
/// threaded parse builds syntax trees on one thread that another thread checks and frees, which
/// glibc's malloc serialises on its arenas' locks (ARCHITECTURE.md, "Memory"). Embedders who
/// bring their own allocator turn the `mimalloc` feature off.
#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use check::{Checker, Limits};
use diag::{DEFAULT_CAP, Diagnostics};
use scene::Scene;
use source::Source;

/// Options of the front end.
#[derive(Clone, Copy, Debug)]
pub struct CompileOptions {
    /// Loop limits.
    pub limits: Limits,
    /// Most errors (and, separately, warnings) kept.
    pub cap: usize,
}

impl Default for CompileOptions {
    fn default() -> Self {
        CompileOptions {
            limits: Limits::default(),
            cap: DEFAULT_CAP,
        }
    }
}

/// The result of the front end: the scene if there were no errors, and every diagnostic.
#[derive(Debug)]
pub struct Compiled {
    /// `Some` exactly when no error was found.
    pub scene: Option<Scene>,
    /// Syntax errors, check errors, then warnings.
    pub diagnostics: Diagnostics,
}

/// Runs the whole front end: lex, parse, check and lower, one top-level item at a time.
pub fn compile(source: &Source, options: &CompileOptions) -> Compiled {
    let mut diagnostics = Diagnostics::with_cap(options.cap);
    let bytes = source.text().len();
    if bytes > limits::MAX_SOURCE_BYTES {
        // Spans are 32-bit offsets; `Source::from_bytes` refuses such text, `Source::new` cannot.
        let too_large = source::SourceError::TooLarge {
            bytes: bytes as u64,
        };
        diagnostics.push(diag::Diag::error(
            diag::Code::FileTooLarge,
            too_large.to_string(),
        ));
        return Compiled {
            scene: None,
            diagnostics,
        };
    }
    let mut checker = Checker::new(options.limits, options.cap);
    checker.expect_source_len(bytes);
    let mut trivia = syntax::Trivia::discarding();
    syntax::parse_items(
        source.text(),
        &mut |error| diagnostics.syntax_with(|| error.diag()),
        &mut trivia,
        |item| checker.check_item(&item),
    );
    let (checked, check_diags) = checker.finish(diagnostics.has_syntax_errors());
    diagnostics.absorb(check_diags);
    let scene = (!diagnostics.has_errors()).then(|| lower::lower(checked));
    Compiled { scene, diagnostics }
}

/// Compiles text (for tests and tools): the source is named `name`.
pub fn compile_str(name: &str, text: &str) -> (Source, Compiled) {
    let source = Source::new(name, text);
    let compiled = compile(&source, &CompileOptions::default());
    (source, compiled)
}
