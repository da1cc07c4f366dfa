//! Integration tests, by capability, as modules of one test binary so it compiles once.

mod check;
mod cli;
mod parse;
mod robust;
