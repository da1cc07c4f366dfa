//! `rayq merge PARTS... -o OUT`: join parts of a frame into the frame, atomically.

use std::path::PathBuf;

use super::{EXIT_OK, EXIT_USAGE, Io};
use crate::render::bands::BAND_PIXELS;
use crate::render::merge::{MergedBands, plan};
use crate::render::output::write_bands;

/// `rayq merge`
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The parts: EXR files written by `rayq render --tile` or `--region`, in any order.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// The frame to write: `.png`, `.ppm`, `.exr` or `.hdr`.
    #[arg(short, long)]
    output: PathBuf,
}

/// Every failure is exit 2: a part missing, unreadable or from another render may be there
/// (or be rendered again) on a retry.
pub(super) fn run(args: &MergeArgs, io: &mut Io<'_>) -> u8 {
    let Some(format) = super::output_format(&args.output, io) else {
        return EXIT_USAGE;
    };
    let plan = match plan(&args.parts) {
        Ok(plan) => plan,
        Err(e) => {
            super::io_error(io, &format!("cannot merge: {e}"));
            return EXIT_USAGE;
        }
    };
    let mut bands = MergedBands::new(&plan, BAND_PIXELS);
    if let Err(e) = write_bands(&args.output, format, &plan.header, &mut bands) {
        super::io_error(
            io,
            &format!("cannot write `{}`: {e}", args.output.display()),
        );
        return EXIT_USAGE;
    }
    EXIT_OK
}
