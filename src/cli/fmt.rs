//! `rayq fmt FILE...`: rewrite scene files in their canonical layout, or (`--check`) print what
//! would change. A file with syntax errors is left as it is and its diagnostics are printed.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::{EXIT_OK, EXIT_SCENE_ERRORS, EXIT_USAGE, FmtArgs, Io};
use crate::diag::{Diagnostics, render_all_human};

pub(super) fn run(args: &FmtArgs, io: &mut Io<'_>) -> u8 {
    let mut status = EXIT_OK;
    for path in &args.files {
        let files = match scene_files(path) {
            Ok(files) => files,
            Err(message) => {
                super::io_error(io, &message);
                status = status.max(EXIT_USAGE);
                continue;
            }
        };
        for file in files {
            status = status.max(one(&file, args.check, io));
        }
    }
    status
}

/// `path` itself, or for a folder every `.scene` file under it, in name order.
fn scene_files(path: &Path) -> Result<Vec<PathBuf>, String> {
    if path == Path::new("-") || !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut files = Vec::new();
    let mut folders = vec![path.to_path_buf()];
    while let Some(folder) = folders.pop() {
        let entries =
            std::fs::read_dir(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
        for entry in entries {
            let entry = entry.map_err(|e| format!("{}: {e}", folder.display()))?;
            let path = entry.path();
            let kind = entry
                .file_type()
                .map_err(|e| format!("{}: {e}", path.display()))?;
            if kind.is_dir() {
                folders.push(path);
            } else if path.extension().is_some_and(|e| e == "scene") {
                files.push(path);
            }
        }
    }
    files.sort();
    Ok(files)
}

/// Formats one file (or standard input); returns its exit status.
fn one(path: &Path, check: bool, io: &mut Io<'_>) -> u8 {
    let source = match super::read_source(path, io) {
        Ok(source) => source,
        Err(message) => {
            super::io_error(io, &message);
            return EXIT_USAGE;
        }
    };
    let text = source.text();
    let formatted = match crate::fmt::format(text) {
        Ok(formatted) => formatted,
        Err(errors) => {
            // As many as `check` shows: each is drawn from its line, so ten thousand errors
            // on one long line would take minutes to print.
            let mut diags = Diagnostics::default();
            for error in &errors {
                diags.syntax_with(|| error.diag());
            }
            let _ = write!(io.stderr, "{}", render_all_human(&diags, &source, io.style));
            let _ = writeln!(
                io.stderr,
                "{}: not formatted: it has syntax errors",
                source.name()
            );
            return EXIT_SCENE_ERRORS;
        }
    };
    let stdin = path == Path::new("-");
    if check {
        if formatted == text {
            return EXIT_OK;
        }
        let name = source.name();
        let diff = similar::TextDiff::from_lines(text, &formatted);
        let _ = write!(
            io.stdout,
            "{}",
            diff.unified_diff()
                .context_radius(3)
                .header(name, &format!("{name} (formatted)"))
        );
        return EXIT_SCENE_ERRORS;
    }
    if stdin {
        let _ = io.stdout.write_all(formatted.as_bytes());
        return EXIT_OK;
    }
    if formatted == text {
        // Untouched, so that its modification time still says when it was last edited.
        return EXIT_OK;
    }
    match crate::atomic::write_file::<std::io::Error>(path, |out| {
        out.write_all(formatted.as_bytes())
    }) {
        Ok(()) => EXIT_OK,
        Err(e) => {
            super::io_error(io, &format!("{}: {e}", path.display()));
            EXIT_USAGE
        }
    }
}
