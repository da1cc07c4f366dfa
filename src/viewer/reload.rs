//! Live reload: the scene file, its last good scene, its diagnostics, and a watcher for changes.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, SystemTime};

use notify_debouncer_mini::notify::RecursiveMode;
use notify_debouncer_mini::{DebounceEventResult, DebouncedEventBatch, Debouncer, new_debouncer};

use crate::diag::{Diagnostics, Severity, Style, render_all_human};
use crate::scene::Scene;
use crate::source::Source;
use crate::{CompileOptions, compile};

/// One diagnostic as the window shows it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// 1-based line of the primary label (0 when the diagnostic has no place).
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// Whether it is an error (otherwise a warning).
    pub is_error: bool,
    /// `name:line:column: error[code]: message`, and the help after a newline if any.
    pub text: String,
}

/// What a (re)load found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Loaded {
    /// A new good scene replaced the last one.
    Scene,
    /// The file has errors (or cannot be read); the last good scene stays.
    Errors,
    /// The file's contents are what was loaded last time; nothing changed.
    Unchanged,
}

/// The scene file being viewed and the last scene it compiled to.
pub struct SceneFile {
    path: PathBuf,
    options: CompileOptions,
    /// The bytes of the last read, to ignore events that changed nothing.
    last_bytes: Option<Vec<u8>>,
    /// Modification time and length at the last read, for the polling fallback.
    last_stamp: Option<(SystemTime, u64)>,
    scene: Option<Scene>,
    generation: u64,
    problems: Vec<Problem>,
    report: String,
}

impl SceneFile {
    /// A file not read yet; call [`SceneFile::load`].
    pub fn new(path: impl Into<PathBuf>, options: CompileOptions) -> Self {
        SceneFile {
            path: path.into(),
            options,
            last_bytes: None,
            last_stamp: None,
            scene: None,
            generation: 0,
            problems: Vec::new(),
            report: String::new(),
        }
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The last good scene.
    pub fn scene(&self) -> Option<&Scene> {
        self.scene.as_ref()
    }

    /// Increases each time a new good scene is loaded.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The diagnostics of the latest read (errors and warnings), empty when it was clean.
    pub fn problems(&self) -> &[Problem] {
        &self.problems
    }

    /// The latest read's diagnostics as miette draws them (for standard error).
    pub fn report(&self) -> &str {
        &self.report
    }

    /// Whether the latest read had errors.
    pub fn has_errors(&self) -> bool {
        self.problems.iter().any(|p| p.is_error)
    }

    /// Whether the file's modification time or length differ from the last read; a cheap
    /// check for file systems where change notifications do not arrive.
    pub fn stamp_changed(&self) -> bool {
        stamp(&self.path) != self.last_stamp
    }

    /// Reads and compiles the file. On errors the last good scene stays and the diagnostics
    /// are kept, drawn with `style` into [`SceneFile::report`].
    pub fn load(&mut self, style: Style) -> Loaded {
        self.last_stamp = stamp(&self.path);
        let bytes = match crate::source::read_file(&self.path) {
            Ok(bytes) => bytes,
            Err(message) => {
                self.last_bytes = None;
                self.report = format!("error: {message}\n");
                self.problems = vec![Problem {
                    line: 0,
                    column: 0,
                    is_error: true,
                    text: message,
                }];
                return Loaded::Errors;
            }
        };
        if self.last_bytes.as_ref() == Some(&bytes) {
            return Loaded::Unchanged;
        }
        self.last_bytes = Some(bytes.clone());
        let name = self.path.display().to_string();
        let source = match Source::from_bytes(name, bytes) {
            Ok(source) => source,
            Err(error) => {
                self.report = format!("error: {error}\n");
                self.problems = vec![Problem {
                    line: 0,
                    column: 0,
                    is_error: true,
                    text: error.to_string(),
                }];
                return Loaded::Errors;
            }
        };
        let compiled = compile(&source, &self.options);
        self.problems = problems(&compiled.diagnostics, &source);
        self.report = render_all_human(&compiled.diagnostics, &source, style);
        match compiled.scene {
            Some(scene) => {
                self.scene = Some(scene);
                self.generation += 1;
                Loaded::Scene
            }
            None => Loaded::Errors,
        }
    }
}

/// Each kept diagnostic as a [`Problem`] with its line and column.
fn problems(diags: &Diagnostics, source: &Source) -> Vec<Problem> {
    diags
        .iter()
        .map(|d| {
            let (line, column) = d
                .primary_span()
                .map_or((0, 0), |s| source.line_col(s.start as usize));
            let kind = match d.severity {
                Severity::Error => "error",
                Severity::Warning => "warning",
            };
            let mut text = format!(
                "{}:{line}:{column}: {kind}[{}]: {}",
                source.name(),
                d.code,
                d.message
            );
            if let Some(help) = &d.help {
                text.push_str("\n    help: ");
                text.push_str(help);
            }
            Problem {
                line,
                column,
                is_error: d.severity == Severity::Error,
                text,
            }
        })
        .collect()
}

/// Modification time and length, if the file can be examined.
fn stamp(path: &Path) -> Option<(SystemTime, u64)> {
    let meta = std::fs::metadata(path).ok()?;
    Some((meta.modified().ok()?, meta.len()))
}

/// How long file events are collected before one reload: editors write a file in several
/// steps (truncate, write, rename), and one reload per save is enough.
const DEBOUNCE: Duration = Duration::from_millis(50);

/// Watches the scene file's folder and reports changes to the file.
///
/// The folder is watched, not the file, because many editors save by writing a new file and
/// renaming it over the old one, which ends a watch on the file itself.
pub struct Watcher {
    _debouncer: Debouncer<notify_debouncer_mini::notify::RecommendedWatcher>,
    changes: Receiver<()>,
}

impl Watcher {
    /// Starts watching `path`; `on_change` is also called (from the watcher's thread) on each
    /// change, so the window can wake up.
    pub fn new(path: &Path, on_change: impl Fn() + Send + 'static) -> Result<Self, String> {
        let file_name = path.file_name().map(|n| n.to_owned());
        let folder = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
            _ => PathBuf::from("."),
        };
        let (tx, changes) = mpsc::channel();
        let mut debouncer = new_debouncer(DEBOUNCE, move |result: DebounceEventResult| {
            let relevant = match result {
                Ok(DebouncedEventBatch::Events(events)) => events
                    .iter()
                    .any(|e| e.path.file_name() == file_name.as_deref()),
                // Events were missed: the file may have changed; a reload of an unchanged
                // file costs one read and is otherwise ignored.
                Ok(_) => true,
                Err(_) => false,
            };
            if relevant {
                let _ = tx.send(());
                on_change();
            }
        })
        .map_err(|e| format!("cannot watch `{}`: {e}", path.display()))?;
        debouncer
            .watcher()
            .watch(&folder, RecursiveMode::NonRecursive)
            .map_err(|e| format!("cannot watch `{}`: {e}", folder.display()))?;
        Ok(Watcher {
            _debouncer: debouncer,
            changes,
        })
    }

    /// Whether the file changed since the last call.
    pub fn changed(&self) -> bool {
        let mut any = false;
        while self.changes.try_recv().is_ok() {
            any = true;
        }
        any
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "render { width: 8, height: 6 }
camera { eye: (0, 0, -5), look_at: (0, 0, 0) }
sphere { center: (0, 0, 0), radius: 1 }
";

    /// A fresh folder holding `scene.scene`; it goes when the guard is dropped.
    fn temp_file(name: &str, text: &str) -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::Builder::new()
            .prefix(&format!("rayq-reload-{name}-"))
            .tempdir()
            .unwrap();
        let path = dir.path().join("scene.scene");
        std::fs::write(&path, text).unwrap();
        (dir, path)
    }

    #[test]
    fn a_broken_file_keeps_the_last_good_scene() {
        let (_dir, path) = temp_file("broken", GOOD);
        let mut file = SceneFile::new(&path, CompileOptions::default());
        assert_eq!(file.load(Style::Plain), Loaded::Scene);
        let good = file.scene().unwrap().clone();
        assert!(!file.has_errors(), "{:?}", file.problems());

        std::fs::write(&path, GOOD.replace("radius: 1", "radius: ")).unwrap();
        assert_eq!(file.load(Style::Plain), Loaded::Errors);
        assert_eq!(file.scene(), Some(&good));
        assert_eq!(file.generation(), 1);
        let p = &file.problems()[0];
        assert!(p.is_error);
        assert_eq!(p.line, 3, "{p:?}");
        assert!(p.text.contains(":3:"), "{}", p.text);
        assert!(
            file.report().contains("scene.scene:3:"),
            "{}",
            file.report()
        );

        // Fixing the file resumes.
        std::fs::write(&path, GOOD.replace("radius: 1", "radius: 2")).unwrap();
        assert_eq!(file.load(Style::Plain), Loaded::Scene);
        assert!(!file.has_errors());
        assert_eq!(file.scene().unwrap().spheres[0].radius, 2.0);
        assert_eq!(file.generation(), 2);
        assert_eq!(file.load(Style::Plain), Loaded::Unchanged);
    }

    #[test]
    fn a_missing_file_is_a_problem_not_a_panic() {
        let mut file = SceneFile::new("/nonexistent/rayq/x.scene", CompileOptions::default());
        assert_eq!(file.load(Style::Plain), Loaded::Errors);
        assert!(file.scene().is_none());
        assert!(file.problems()[0].text.contains("cannot read"));
    }

    #[test]
    fn the_watcher_reports_a_change() {
        let (_dir, path) = temp_file("watch", GOOD);
        let watcher = Watcher::new(&path, || {}).unwrap();
        std::thread::sleep(Duration::from_millis(100));
        std::fs::write(&path, GOOD.replace("radius: 1", "radius: 3")).unwrap();
        let deadline = std::time::Instant::now() + Duration::from_secs(10);
        while !watcher.changed() {
            assert!(std::time::Instant::now() < deadline, "no change reported");
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}
