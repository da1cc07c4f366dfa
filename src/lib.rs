//! rayq: a scene-description language toolchain and a ray-queue raytracer.
//!
//! The stages, each its own module with narrow types between them:
//! `syntax` (lexer, grammar glue, AST) → `check` (evaluation, typing, diagnostics) →
//! `lower` (the checked program to a [`scene::Scene`]) → `render` → `cli`.

pub mod render;
pub mod scene;
