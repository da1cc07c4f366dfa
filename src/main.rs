//! The `rayq` command: a thin shell over the library.

fn main() {}
