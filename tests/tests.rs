//! Integration tests, by capability, as modules of one test binary so it compiles once.

mod adaptive;
mod check;
mod cli;
mod comments;
mod cuts;
mod docs;
mod fmt;
mod hard;
mod invariants;
mod language;
mod lights;
mod lsp;
mod nff;
mod numerics;
mod output;
mod parse;
mod parts;
mod refit;
mod render;
mod robust;
mod scenes;
mod shadows;
#[cfg(feature = "viewer")]
mod viewer;
