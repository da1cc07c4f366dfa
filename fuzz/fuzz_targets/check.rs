//! Any bytes through the whole front end: a scene or diagnostics, never a panic, abort or hang.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    rayq_fuzz_common::check(data);
});

#[path = "../common.rs"]
mod rayq_fuzz_common;
