//! `rayq view FILE`: open the viewer window; exit 2 if the file or the window cannot be opened.

use std::path::PathBuf;

use super::{EXIT_OK, EXIT_USAGE, Io, ViewArgs};

pub(super) fn run(args: &ViewArgs, io: &mut Io<'_>) -> u8 {
    // A file that cannot be read at all is a usage error; one with errors still opens, so
    // that its diagnostics show in the window while it is fixed.
    if let Err(e) = std::fs::metadata(&args.file) {
        super::io_error(io, &format!("cannot read `{}`: {e}", args.file.display()));
        return EXIT_USAGE;
    }
    let output = args.output.clone().unwrap_or_else(|| {
        let stem = args.file.file_stem().unwrap_or_else(|| "rayq".as_ref());
        PathBuf::from(stem).with_extension("png")
    });
    match crate::viewer::run(args.file.clone(), args.front.options(), output, io.style) {
        Ok(()) => EXIT_OK,
        Err(message) => {
            super::io_error(io, &message);
            EXIT_USAGE
        }
    }
}
