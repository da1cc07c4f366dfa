//! Any bytes that make a scene, rendered at a tiny size: never a panic, abort or hang.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    rayq_fuzz_common::render(data);
});

#[path = "../common.rs"]
mod rayq_fuzz_common;
