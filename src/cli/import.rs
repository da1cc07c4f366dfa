//! `rayq import FILE.nff -o FILE.scene`: an NFF file as a scene file that renders the same.

use std::io::Write as _;
use std::path::PathBuf;

use super::{EXIT_OK, EXIT_SCENE_ERRORS, EXIT_USAGE, Io};

/// `rayq import`
#[derive(clap::Args, Debug)]
pub struct ImportArgs {
    /// The NFF file (`-` reads standard input).
    file: PathBuf,
    /// The scene file to write.
    #[arg(short, long)]
    output: PathBuf,
}

pub(super) fn run(args: &ImportArgs, io: &mut Io<'_>) -> u8 {
    let source = match super::read_source(&args.file, io) {
        Ok(source) => source,
        Err(message) => {
            super::io_error(io, &message);
            return EXIT_USAGE;
        }
    };
    let Some(nff) = super::read_nff(&source, io) else {
        let _ = writeln!(
            io.stderr,
            "{}: not imported; the output was not written",
            source.name()
        );
        return EXIT_SCENE_ERRORS;
    };
    let mut text = format!(
        "// Imported by `rayq import` from {}, as docs/language.md (\"NFF input\") maps NFF.\n",
        source.name()
    );
    // The warnings are printed by `read_nff`; the file keeps them as comments.
    for w in &nff.warnings {
        text.push_str(&format!("// Line {}: {}.\n", w.line, w.message));
    }
    text.push('\n');
    text.push_str(&crate::emit::scene_text(&nff.scene));
    // The canonical layout: long blocks one property a line. Emitted text always parses.
    let text = crate::fmt::format(&text).unwrap_or(text);
    let written = crate::atomic::write_file(&args.output, |out| out.write_all(text.as_bytes()));
    if let Err(e) = written {
        super::io_error(
            io,
            &format!("cannot write `{}`: {e}", args.output.display()),
        );
        return EXIT_USAGE;
    }
    EXIT_OK
}
