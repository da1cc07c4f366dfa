//! The command line: argument parsing in one place, printing and exit codes in one place.
//! Everything runs against injected streams, so tests drive it without a process.

mod check;
mod fmt;
mod import;
mod merge;
mod render;
#[cfg(feature = "viewer")]
mod view;

use std::ffi::OsString;
use std::io::{IsTerminal, Read, Write};
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand, ValueEnum};

use crate::diag::Style;
use crate::source::Source;

/// Exit status: the scene (or every scene) is fine.
pub const EXIT_OK: u8 = 0;
/// Exit status: a scene has errors.
pub const EXIT_SCENE_ERRORS: u8 = 1;
/// Exit status: bad usage or an I/O error.
pub const EXIT_USAGE: u8 = 2;

/// rayq: a scene-description language and a ray-queue raytracer.
#[derive(Parser, Debug)]
#[command(name = "rayq", version, about, propagate_version = true)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Check scene files and print every problem found.
    Check(CheckArgs),
    /// Render a scene, or a part of its frame, to an image file.
    Render(render::RenderArgs),
    /// Join parts of a frame rendered with `render --tile` or `--region` into the frame.
    Merge(merge::MergeArgs),
    /// Rewrite scene files in the canonical layout, keeping every comment.
    Fmt(FmtArgs),
    /// Write an NFF file (Haines' Standard Procedural Databases) as a scene file.
    Import(import::ImportArgs),
    /// Run the language server on standard input and output (for editors).
    Lsp,
    /// Open a window that renders a scene as it changes on disk.
    #[cfg(feature = "viewer")]
    View(ViewArgs),
}

/// `rayq check`
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Scene files to check (`-` reads standard input).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// How to print diagnostics.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    format: Format,
    /// Print what the front end produced, for debugging loops and lets.
    #[arg(long, value_enum)]
    dump: Option<Dump>,
    #[command(flatten)]
    front: FrontArgs,
}

/// `rayq fmt`
#[derive(clap::Args, Debug)]
pub struct FmtArgs {
    /// Scene files to format in place; a folder means every `.scene` file under it; `-` reads
    /// standard input and writes standard output.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Change nothing: print a unified diff of what would change, and exit 1 if anything would.
    #[arg(long)]
    check: bool,
}

/// `rayq view`
#[cfg(feature = "viewer")]
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// Scene file to view; it is reloaded whenever it changes.
    file: PathBuf,
    /// Where Save PNG (and Ctrl+S) writes; default: the scene's name with `.png`, in the
    /// current folder.
    #[arg(short, long)]
    output: Option<PathBuf>,
    #[command(flatten)]
    front: FrontArgs,
}

/// Front-end options shared by every command that reads a scene.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct FrontArgs {
    /// Most objects that loops may generate.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_limit, default_value_t = crate::limits::MAX_OBJECTS)]
    max_objects: u64,
    /// Most lights a scene may have.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_limit, default_value_t = crate::limits::MAX_LIGHTS)]
    max_lights: u64,
    /// Most planes a scene may have.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_limit, default_value_t = crate::limits::MAX_PLANES)]
    max_planes: u64,
    /// Most distinct materials written in place (`material: { … }`) a scene may have.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_limit, default_value_t = crate::limits::MAX_MATERIALS)]
    max_materials: u64,
    /// Most evaluation steps (items and expressions evaluated, loops included) checking may
    /// take.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_limit, default_value_t = crate::limits::MAX_STEPS)]
    max_steps: u64,
    /// Most errors (and warnings) printed.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_count, default_value_t = crate::diag::DEFAULT_CAP)]
    max_diagnostics: usize,
}

/// A limit: a whole number, 0 or more (negative ones reach here, so that this says so).
fn parse_limit(text: &str) -> Result<u64, String> {
    text.parse()
        .map_err(|_| format!("a limit is a whole number, 0 or more, found {text}"))
}

/// A count: as [`parse_limit`].
fn parse_count(text: &str) -> Result<usize, String> {
    let limit = parse_limit(text)?;
    usize::try_from(limit).map_err(|_| format!("{text} is too large"))
}

impl FrontArgs {
    fn options(&self) -> crate::CompileOptions {
        let mut options = crate::CompileOptions::default();
        options.limits.max_objects = self.max_objects;
        options.limits.max_iterations = self.max_objects;
        options.limits.max_lights = self.max_lights;
        options.limits.max_planes = self.max_planes;
        options.limits.max_steps = self.max_steps;
        options.limits.max_materials = self.max_materials;
        options.cap = self.max_diagnostics.max(1);
        options
    }
}

/// How `check` prints diagnostics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Format {
    /// miette's graphical report, on standard error.
    Human,
    /// One JSON object per diagnostic per line, on standard output.
    Json,
}

/// What `check --dump` prints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Dump {
    /// The lowered scene.
    Scene,
    /// The syntax tree.
    Ast,
}

/// The process's streams, injectable for tests.
pub struct Io<'a> {
    /// Standard input.
    pub stdin: &'a mut dyn Read,
    /// Standard output.
    pub stdout: &'a mut dyn Write,
    /// Standard error.
    pub stderr: &'a mut dyn Write,
    /// How to draw diagnostics on standard error.
    pub style: Style,
    /// Whether standard error is a terminal (progress bars are drawn only there).
    pub terminal: bool,
}

/// Runs `rayq` with the real process streams.
pub fn main() -> std::process::ExitCode {
    // Without the handler an interrupted write would leave its temporary behind; every command
    // still works.
    crate::atomic::remove_on_interrupt();
    let terminal = std::io::stderr().is_terminal();
    let color = terminal && std::env::var_os("NO_COLOR").is_none();
    let mut stdin = std::io::stdin().lock();
    let mut stdout = std::io::stdout().lock();
    let mut stderr = std::io::stderr().lock();
    let mut io = Io {
        stdin: &mut stdin,
        stdout: &mut stdout,
        stderr: &mut stderr,
        style: if color { Style::Color } else { Style::Plain },
        terminal,
    };
    std::process::ExitCode::from(run(std::env::args_os(), &mut io))
}

/// Runs `rayq` with these arguments (the first is the program name); returns the exit status.
pub fn run(args: impl IntoIterator<Item = OsString>, io: &mut Io<'_>) -> u8 {
    let args = match Args::try_parse_from(args) {
        Ok(args) => args,
        Err(err) => {
            let text = if io.style == Style::Color {
                err.render().ansi().to_string()
            } else {
                err.render().to_string()
            };
            let status = if err.use_stderr() {
                EXIT_USAGE
            } else {
                EXIT_OK
            };
            let out: &mut dyn Write = if err.use_stderr() {
                io.stderr
            } else {
                io.stdout
            };
            let _ = write!(out, "{text}");
            return status;
        }
    };
    match args.command {
        Command::Check(args) => check::run(&args, io),
        Command::Fmt(args) => fmt::run(&args, io),
        Command::Merge(args) => merge::run(&args, io),
        Command::Import(args) => import::run(&args, io),
        Command::Lsp => match crate::lsp::run_stdio() {
            Ok(()) => EXIT_OK,
            Err(e) => {
                io_error(io, &format!("language server: {e}"));
                EXIT_USAGE
            }
        },
        Command::Render(args) => {
            let terminal = io.terminal;
            render::run(&args, io, terminal)
        }
        #[cfg(feature = "viewer")]
        Command::View(args) => view::run(&args, io),
    }
}

/// Reads a scene file (or standard input for `-`), refusing input over the size limit without
/// holding more of it than the limit.
fn read_source(path: &Path, io: &mut Io<'_>) -> Result<Source, String> {
    if path == Path::new("-") {
        let bytes = crate::source::read_limited(&mut *io.stdin, 0)
            .map_err(|e| format!("standard input: {e}"))?;
        return Source::from_bytes("<stdin>", bytes).map_err(|e| e.to_string());
    }
    let bytes = crate::source::read_file(path)?;
    Source::from_bytes(path.display().to_string(), bytes).map_err(|e| e.to_string())
}

/// Reads NFF text, printing its error or its warnings as diagnostics; `None` on an error.
fn read_nff(source: &Source, io: &mut Io<'_>) -> Option<crate::nff::Nff> {
    let nff = crate::nff::read(source.text());
    let mut diags = crate::diag::Diagnostics::with_cap(usize::MAX);
    match &nff {
        Ok(nff) => nff.warnings.iter().for_each(|w| diags.push(w.diag())),
        Err(e) => diags.push(e.diag()),
    }
    let _ = write!(
        io.stderr,
        "{}",
        crate::diag::render_all_human(&diags, source, io.style)
    );
    nff.ok()
}

/// The image format `path`'s extension names; `None` once the problem is printed.
fn output_format(path: &Path, io: &mut Io<'_>) -> Option<crate::render::output::Format> {
    let format = crate::render::output::Format::from_path(path);
    if format.is_none() {
        let unknown = crate::render::output::OutputError::UnknownExtension(path.to_owned());
        io_error(io, &unknown.to_string());
    }
    format
}

/// Prints an I/O or usage problem.
fn io_error(io: &mut Io<'_>, message: &str) {
    let _ = writeln!(io.stderr, "error: {message}");
}
