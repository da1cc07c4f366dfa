//! `rayq check FILE...`: print every problem in each scene; exit 1 if any has errors.

use super::{CheckArgs, Dump, EXIT_OK, EXIT_SCENE_ERRORS, EXIT_USAGE, Format, Io};
use crate::diag::{more_line, render_all_human, render_json};

pub(super) fn run(args: &CheckArgs, io: &mut Io<'_>) -> u8 {
    let options = args.front.options();
    let mut status = EXIT_OK;
    for path in &args.files {
        let source = match super::read_source(path, io) {
            Ok(source) => source,
            Err(message) => {
                super::io_error(io, &message);
                status = status.max(EXIT_USAGE);
                continue;
            }
        };
        if args.dump == Some(Dump::Ast) {
            let parsed = crate::syntax::parse(source.text());
            let _ = writeln!(io.stdout, "{:#?}", parsed.items);
        }
        let compiled = crate::compile(&source, &options);
        let diags = &compiled.diagnostics;
        match args.format {
            Format::Human => {
                let _ = write!(io.stderr, "{}", render_all_human(diags, &source, io.style));
                let _ = writeln!(io.stderr, "{}", summary(source.name(), diags));
            }
            Format::Json => {
                for diag in diags.iter() {
                    let _ = writeln!(io.stdout, "{}", render_json(diag, &source));
                }
                let (errors, warnings) = diags.dropped();
                if errors + warnings > 0 {
                    let _ = writeln!(io.stderr, "{}", more_line(errors, warnings));
                }
            }
        }
        if let (Some(Dump::Scene), Some(scene)) = (args.dump, &compiled.scene) {
            let _ = write!(io.stdout, "{}", crate::emit::scene_text(scene));
        }
        if diags.has_io_errors() {
            status = status.max(EXIT_USAGE);
        } else if diags.has_errors() {
            status = status.max(EXIT_SCENE_ERRORS);
        }
    }
    status
}

/// "model1.scene: ok", "broken.scene: 2 errors, 1 warning".
fn summary(name: &str, diags: &crate::diag::Diagnostics) -> String {
    let (e, w) = (diags.error_count(), diags.warning_count());
    let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    match (e, w) {
        (0, 0) => format!("{name}: ok"),
        (0, w) => format!("{name}: ok, {}", count(w, "warning")),
        (e, 0) => format!("{name}: {}", count(e, "error")),
        (e, w) => format!("{name}: {}, {}", count(e, "error"), count(w, "warning")),
    }
}
