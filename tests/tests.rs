//! The one integration-test binary (ripgrep style): its modules compile once.

mod numerics;
mod render;
mod scenes;
