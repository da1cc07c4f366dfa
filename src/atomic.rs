//! Writing a file so that no failure loses or clobbers anything: the content goes to a new
//! temporary file beside the target — created exclusively, under a random name, so it cannot be
//! a link someone planted — which is renamed over the target only once complete. On any error the
//! temporary is removed and an existing target is left as it was.
//!
//! Temporaries are named `.rayq-XXXXXX.tmp`: short, so they fit wherever the target's name fits,
//! and recognisable if a killed process leaves one behind. Every temporary being written is
//! listed, so that Ctrl-C or SIGTERM removes it before the process ends
//! ([`remove_on_interrupt`]); only SIGKILL, which no process can catch, can leave one.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporaries being written now.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Lists a temporary for as long as it lives.
struct Listed(PathBuf);

impl Listed {
    fn new(path: &Path) -> Self {
        lock().push(path.to_path_buf());
        Listed(path.to_path_buf())
    }
}

impl Drop for Listed {
    fn drop(&mut self) {
        let mut live = lock();
        if let Some(i) = live.iter().position(|p| *p == self.0) {
            live.swap_remove(i);
        }
    }
}

fn lock() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    // A panic while the list was held leaves it as consistent as ever: a vector of paths.
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Installs the handler that, on Ctrl-C or SIGTERM, removes every temporary being written and
/// ends the process with the shell's status for the signal (130). Returns whether it could be
/// installed (only one handler per process can be).
pub fn remove_on_interrupt() -> bool {
    ctrlc::set_handler(|| {
        // Held until the process ends, so no new temporary is listed after these go.
        let live = lock();
        for path in live.iter() {
            let _ = std::fs::remove_file(path);
        }
        std::process::exit(130);
    })
    .is_ok()
}

/// The prefix of every temporary file rayq writes.
pub const TEMP_PREFIX: &str = ".rayq-";
/// The suffix of every temporary file rayq writes.
pub const TEMP_SUFFIX: &str = ".tmp";

/// Writes `path` with what `write` puts in a buffered writer (which can seek, as the EXR encoder
/// needs), atomically.
pub fn write_file<E: From<io::Error>>(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&mut File>) -> Result<(), E>,
) -> Result<(), E> {
    let dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(TEMP_PREFIX).suffix(TEMP_SUFFIX);
    // What a newly created file gets: read and write for all, less the umask, which the kernel
    // applies at creation (tempfile's own default is for the owner only).
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    let mut tmp = builder
        .tempfile_in(dir)
        .map_err(|e| cannot_create_in(dir, &e))?;
    let _listed = Listed::new(tmp.path());
    // A file rewritten in place (`rayq fmt`, an image rendered again) keeps its permissions.
    if let Ok(existing) = std::fs::metadata(path) {
        tmp.as_file().set_permissions(existing.permissions())?;
    }
    {
        let mut out = BufWriter::new(tmp.as_file_mut());
        write(&mut out)?;
        out.flush()?;
    }
    tmp.as_file().sync_all()?;
    // Dropping `tmp` on an error above removed it; a failed rename removes it too.
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

/// A temporary that could not be created, said of the folder: `tempfile` words the error with
/// the temporary's own random name, which the user never asked for.
fn cannot_create_in(dir: &Path, e: &io::Error) -> io::Error {
    // `tempfile` appends ` at path "…"` to the system's own words.
    let text = e.to_string();
    let cause = text.split(" at path \"").next().unwrap_or(&text);
    io::Error::new(
        e.kind(),
        format!("cannot create a file in `{}`: {cause}", dir.display()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn a_replaced_file_keeps_its_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("script.scene");
        std::fs::write(&path, "old").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_file::<io::Error>(&path, |w| w.write_all(b"new")).unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o640);
    }

    /// A missing folder is named as the place the file could not go, not by a temporary's
    /// random name.
    #[test]
    fn a_missing_folder_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("nowhere").join("out.txt");
        let e = write_file::<io::Error>(&path, |w| w.write_all(b"new")).unwrap_err();
        let text = e.to_string();
        assert_eq!(e.kind(), io::ErrorKind::NotFound);
        assert!(text.starts_with("cannot create a file in `"), "{text}");
        assert!(text.contains("nowhere`: "), "{text}");
        assert!(!text.contains(TEMP_PREFIX), "{text}");
    }

    #[test]
    fn replaces_the_target_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        std::fs::write(&path, "old").unwrap();
        write_file::<io::Error>(&path, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_failed_write_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        std::fs::write(&path, "old").unwrap();
        let result = write_file(&path, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("failed"))
        });
        assert!(result.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_link_is_replaced_not_followed() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim.txt");
        std::fs::write(&victim, "precious").unwrap();
        let path = dir.path().join("out.txt");
        std::os::unix::fs::symlink(&victim, &path).unwrap();
        write_file::<io::Error>(&path, |w| w.write_all(b"image")).unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
        assert!(
            !std::fs::symlink_metadata(&path)
                .unwrap()
                .file_type()
                .is_symlink()
        );
    }
}
