//! The `rayq` command line: exit codes, streams and formats, in-process and as a process.

use std::path::PathBuf;
use std::process::Command;

use rayq::cli::{Io, run};
use rayq::diag::Style;

/// Runs the CLI in-process; returns (status, stdout, stderr).
fn rayq(args: &[&str], stdin: &str) -> (u8, String, String) {
    let mut input = stdin.as_bytes();
    let mut out = Vec::new();
    let mut err = Vec::new();
    let mut io = Io {
        stdin: &mut input,
        stdout: &mut out,
        stderr: &mut err,
        style: Style::Plain,
        terminal: false,
    };
    let mut argv = vec!["rayq"];
    argv.extend_from_slice(args);
    let status = run(argv.into_iter().map(Into::into), &mut io);
    (
        status,
        String::from_utf8(out).unwrap(),
        String::from_utf8(err).unwrap(),
    )
}

fn scene(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
        .display()
        .to_string()
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rayq-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn check_ok_exits_0() {
    let (status, _, err) = rayq(
        &["check", &scene("model1.scene"), &scene("model2.scene")],
        "",
    );
    assert_eq!(status, 0, "{err}");
    assert!(err.contains("model1.scene: ok"));
}

#[test]
fn check_errors_exit_1() {
    let (status, _, err) = rayq(&["check", "-"], "sphere { center: (0,0,0) }");
    assert_eq!(status, 1);
    assert!(err.contains("rayq::check::missing_property"), "{err}");
    assert!(err.contains("<stdin>: 1 error"), "{err}");
}

#[test]
fn warnings_alone_exit_0() {
    let (status, _, err) = rayq(&["check", "-"], "sphere { center: (0,0,0), radius: 1 }");
    assert_eq!(status, 0);
    assert!(err.contains("rayq::check::no_lights"), "{err}");
}

#[test]
fn usage_and_io_errors_exit_2() {
    assert_eq!(rayq(&["check"], "").0, 2);
    assert_eq!(rayq(&["frobnicate"], "").0, 2);
    let (status, _, err) = rayq(&["check", "/nonexistent/x.scene"], "");
    assert_eq!(status, 2);
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn help_exits_0() {
    let (status, out, _) = rayq(&["--help"], "");
    assert_eq!(status, 0);
    assert!(out.contains("check"));
}

#[test]
fn json_format_on_stdout() {
    let (status, out, _) = rayq(&["check", "--format", "json", "-"], "light pont { }\n");
    assert_eq!(status, 1);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1, "{out}");
    assert!(lines[0].starts_with('{') && lines[0].ends_with('}'));
    assert!(lines[0].contains("\"code\":\"rayq::check::unknown_light_kind\""));
    assert!(lines[0].contains("\"line\":1,\"column\":7"), "{}", lines[0]);
}

#[test]
fn dump_scene_shows_what_loops_made() {
    let src = "light point { position: (0, 5, 0) }\ncamera { eye: (0,0,-5), look_at: (0,0,0) }\n\
               for i in 0..3 { sphere { center: (i * 2, 0, 0), radius: 0.5 } }";
    let (status, out, err) = rayq(&["check", "--dump", "scene", "-"], src);
    assert_eq!(status, 0, "{err}");
    assert_eq!(out.matches("sphere {").count(), 3, "{out}");
    assert!(
        out.contains("sphere { center: (4, 0, 0), radius: 0.5, material: m0 }"),
        "{out}"
    );
    // Written in the scene language: it reads back to the same scene.
    let (status, again, err) = rayq(&["check", "--dump", "scene", "-"], &out);
    assert_eq!(status, 0, "{err}");
    assert_eq!(again, out);
    assert!(out.contains("light point { position: (0, 5, 0), ambient: rgb(0), diffuse: rgb(1)"));
}

#[test]
fn dump_scene_reads_back_to_the_same_bits_with_slanted_directions() {
    // Directions normalised on the first read are kept as they are on the second, so the
    // second dump is the first one byte for byte.
    let src = "light spot { position: (0, 5, 0), direction: (1, -3, 0.5), cutoff: 30 }\n\
               light directional { direction: (0.3, -1, 0.2) }\n\
               camera { eye: (0, 1, -5), look_at: (0, 0, 0) }\n\
               plane { normal: (1, 2, 3), offset: 0.7 }\n\
               plane { normal: (0, 1e300, 1e300), point: (0, -1, 0) }";
    let (status, out, err) = rayq(&["check", "--dump", "scene", "-"], src);
    assert_eq!(status, 0, "{err}");
    let (status, again, err) = rayq(&["check", "--dump", "scene", "-"], &out);
    assert_eq!(status, 0, "{err}");
    assert_eq!(again, out);
    // (1, 2, 3) / √14 with offset 0.7 / √14; (0, 1, 1) / √2 through (0, -1, 0).
    let n = 14f64.sqrt();
    let planes: Vec<Vec<f64>> = out
        .lines()
        .filter(|l| l.starts_with("plane"))
        .map(|l| {
            l.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
                .filter_map(|w| w.parse().ok())
                .collect()
        })
        .collect();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let expected = [[1.0 / n, 2.0 / n, 3.0 / n, 0.7 / n], [0.0, h, h, -h]];
    for (plane, expected) in planes.iter().zip(expected) {
        for (got, want) in plane.iter().zip(expected) {
            assert!((got - want).abs() < 1e-15, "{plane:?} vs {expected:?}");
        }
    }
    assert_eq!(planes.len(), 2);
}

#[test]
fn error_cap_says_how_many_more() {
    let src = "sphere { radius: -1, center: (0,0,0) }\n".repeat(60);
    let (status, _, err) = rayq(&["check", "--max-diagnostics", "5", "-"], &src);
    assert_eq!(status, 1);
    assert_eq!(err.matches("rayq::check::out_of_range").count(), 5);
    assert!(err.contains("55 more errors not shown"), "{err}");
}

#[test]
fn too_large_file_is_refused_before_reading() {
    let dir = temp_dir("large");
    let path = dir.join("huge.scene");
    let file = std::fs::File::create(&path).unwrap();
    // Sparse: takes no disk space.
    file.set_len((1u64 << 30) + 1).unwrap();
    let (status, _, err) = rayq(&["check", &path.display().to_string()], "");
    assert_eq!(status, 2);
    assert!(err.contains("the limit is"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn invalid_utf8_is_a_diagnostic() {
    let dir = temp_dir("utf8");
    let path = dir.join("bad.scene");
    std::fs::write(&path, b"let x = 1;\nlet y = \xff\xfe;\n").unwrap();
    let (status, _, err) = rayq(&["check", &path.display().to_string()], "");
    assert_eq!(status, 1);
    assert!(err.contains("rayq::parse::invalid_utf8"), "{err}");
    assert!(err.contains("bad.scene:2:9"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_binary_uses_the_same_exit_codes() {
    let exe = env!("CARGO_BIN_EXE_rayq");
    let ok = Command::new(exe)
        .args(["check", &scene("model1.scene")])
        .output()
        .unwrap();
    assert_eq!(ok.status.code(), Some(0));
    let bad = Command::new(exe)
        .args(["check", "-"])
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    // An empty scene is fine: nothing to complain about.
    assert_eq!(bad.status.code(), Some(0));
    let usage = Command::new(exe).arg("--bogus").output().unwrap();
    assert_eq!(usage.status.code(), Some(2));
}

const SMALL: &str = "render { width: 16, height: 12 }\n\
    camera { eye: (0, 0, -5), look_at: (0, 0, 0) }\n\
    light point { position: (5, 5, -5) }\n\
    sphere { center: (0, 0, 0), radius: 1 }\n";

#[test]
fn render_writes_png_ppm_exr_and_hdr() {
    let dir = temp_dir("render");
    let scene_path = dir.join("s.scene");
    std::fs::write(&scene_path, SMALL).unwrap();
    for ext in ["png", "ppm", "exr", "hdr"] {
        let out = dir.join(format!("out.{ext}"));
        let (status, _, err) = rayq(
            &[
                "render",
                &scene_path.display().to_string(),
                "-o",
                &out.display().to_string(),
            ],
            "",
        );
        assert_eq!(status, 0, "{ext}: {err}");
        let bytes = std::fs::read(&out).unwrap();
        // Each format's magic number, as its specification gives it.
        let magic: &[u8] = match ext {
            "png" => b"\x89PNG\r\n\x1a\n",
            "ppm" => b"P6",
            "exr" => &[0x76, 0x2f, 0x31, 0x01],
            _ => b"#?RADIANCE",
        };
        assert!(bytes.starts_with(magic), "{ext} magic");
    }
    // The PNG decodes to the flag-less size of the scene's render block.
    let png = image::open(dir.join("out.png")).unwrap();
    assert_eq!((png.width(), png.height()), (16, 12));
    // Only the outputs are in the folder: no temporary files left behind.
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["out.exr", "out.hdr", "out.png", "out.ppm", "s.scene"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_flags_override_the_scene() {
    let dir = temp_dir("flags");
    let out = dir.join("o.png");
    let (status, _, err) = rayq(
        &[
            "render",
            "-",
            "-o",
            &out.display().to_string(),
            "--width",
            "8",
            "--height",
            "4",
            "--stats",
        ],
        SMALL,
    );
    assert_eq!(status, 0, "{err}");
    let png = image::open(&out).unwrap();
    assert_eq!((png.width(), png.height()), (8, 4));
    // --stats counts one eye ray per pixel at 1 sample.
    assert!(err.contains("32 eye"), "{err}");
    assert!(err.contains("Mrays/s"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--isa baseline` writes the default's image byte for byte, and `--stats` names what ran.
#[test]
fn the_instruction_set_flag_changes_only_what_stats_names() {
    let dir = temp_dir("isa");
    let (best, baseline) = (dir.join("best.png"), dir.join("baseline.png"));
    let run = |out: &std::path::Path, extra: &[&str]| {
        let out = out.display().to_string();
        let mut args = vec!["render", "-", "-o", &out, "--stats"];
        args.extend_from_slice(extra);
        let (status, _, err) = rayq(&args, SMALL);
        assert_eq!(status, 0, "{err}");
        err
    };
    let err = run(&best, &[]);
    let avx2 = rayq::render::Isa::Best.uses_avx2();
    assert_eq!(err.contains("instructions: AVX2"), avx2, "{err}");
    let err = run(&baseline, &["--isa", "baseline"]);
    assert!(
        err.contains("instructions: baseline x86-64 (SSE2)"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&best).unwrap(),
        std::fs::read(&baseline).unwrap()
    );
    let out = dir.join("x.png").display().to_string();
    assert_eq!(
        rayq(&["render", "-", "-o", &out, "--isa", "avx512"], SMALL).0,
        2
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_broken_scene_exits_1_and_leaves_the_output_alone() {
    let dir = temp_dir("broken");
    let out = dir.join("keep.png");
    std::fs::write(&out, b"previous image").unwrap();
    let (status, _, err) = rayq(
        &["render", "-", "-o", &out.display().to_string()],
        "sphere { center: (0, 0, 0), radius: -1 }",
    );
    assert_eq!(status, 1);
    assert!(err.contains("rayq::check::out_of_range"), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), b"previous image");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_usage_errors_exit_2() {
    let dir = temp_dir("usage");
    let out = dir.join("x.png").display().to_string();
    assert_eq!(
        rayq(&["render", "-", "-o", &out, "--width", "0"], SMALL).0,
        2
    );
    assert_eq!(
        rayq(&["render", "-", "-o", &out, "--cutoff", "2"], SMALL).0,
        2
    );
    assert_eq!(
        rayq(&["render", "-", "-o", &out, "--epsilon", "-1"], SMALL).0,
        2
    );
    let (status, _, err) = rayq(&["render", "-", "-o", &out, "--adaptive", "1.5"], SMALL);
    assert_eq!(status, 2);
    assert!(
        err.contains("the adaptive threshold must be in [0, 1], found 1.5"),
        "{err}"
    );
    let (status, _, err) = rayq(
        &[
            "render",
            "-",
            "-o",
            &dir.join("x.gif").display().to_string(),
        ],
        SMALL,
    );
    assert_eq!(status, 2);
    assert!(err.contains("unknown image format"), "{err}");
    // An unwritable destination is an I/O error; nothing is left behind.
    let (status, _, _) = rayq(&["render", "-", "-o", "/nonexistent-dir/x.png"], SMALL);
    assert_eq!(status, 2);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The names in a folder, sorted: what a command left there.
fn names_in(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

const UNFORMATTED: &str = "sphere{center:(0,1 ,2),radius:1}// ball\n\n\n\nlet  x=1;\n";
const FORMATTED: &str = "sphere { center: (0, 1, 2), radius: 1 } // ball\n\nlet x = 1;\n";

#[test]
fn fmt_rewrites_in_place_and_leaves_formatted_files_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let messy = dir.path().join("messy.scene");
    let tidy = dir.path().join("sub").join("tidy.scene");
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    std::fs::write(&messy, UNFORMATTED).unwrap();
    std::fs::write(&tidy, FORMATTED).unwrap();
    let old = std::time::SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1_000_000);
    std::fs::File::options()
        .write(true)
        .open(&tidy)
        .unwrap()
        .set_modified(old)
        .unwrap();
    // A folder means every `.scene` file under it.
    let (status, out, err) = rayq(&["fmt", dir.path().to_str().unwrap()], "");
    assert_eq!((status, out.as_str(), err.as_str()), (0, "", ""));
    assert_eq!(std::fs::read_to_string(&messy).unwrap(), FORMATTED);
    assert_eq!(std::fs::metadata(&tidy).unwrap().modified().unwrap(), old);
    assert_eq!(names_in(dir.path()), ["messy.scene", "sub"]);
}

#[test]
fn fmt_check_prints_a_diff_and_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let messy = dir.path().join("messy.scene");
    std::fs::write(&messy, UNFORMATTED).unwrap();
    let path = messy.to_str().unwrap();
    let (status, out, _) = rayq(&["fmt", "--check", path], "");
    assert_eq!(status, 1);
    assert_eq!(std::fs::read_to_string(&messy).unwrap(), UNFORMATTED);
    let expected = format!(
        "--- {path}\n+++ {path} (formatted)\n@@ -1,5 +1,3 @@\n\
         -sphere{{center:(0,1 ,2),radius:1}}// ball\n\
         +sphere {{ center: (0, 1, 2), radius: 1 }} // ball\n \n\
         -\n-\n\
         -let  x=1;\n\
         +let x = 1;\n"
    );
    assert_eq!(out, expected);
    std::fs::write(&messy, FORMATTED).unwrap();
    assert_eq!(
        rayq(&["fmt", "--check", path], ""),
        (0, String::new(), String::new())
    );
}

#[test]
fn fmt_reads_standard_input_and_writes_standard_output() {
    assert_eq!(
        rayq(&["fmt", "-"], UNFORMATTED),
        (0, FORMATTED.to_string(), String::new())
    );
}

/// `fmt` shows as many syntax errors as `check` does (each is drawn from its line: thousands on
/// one long line took minutes to print).
#[test]
fn fmt_shows_the_first_fifty_syntax_errors() {
    let text = "let a = if true { 1 } else ".repeat(200) + "{ 2 };";
    let (status, _, err) = rayq(&["fmt", "-"], &text);
    assert_eq!(status, 1);
    assert_eq!(err.matches("rayq::parse::").count(), 50, "{err}");
    assert!(err.contains("\n149 more errors not shown\n"), "{err}");
    let (_, _, checked) = rayq(&["check", "-"], &text);
    assert!(
        checked.contains("\n149 more errors not shown\n"),
        "{checked}"
    );
}

#[test]
fn fmt_refuses_files_with_syntax_errors() {
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.scene");
    let text = "sphere { center: (0, 0, 0), radius: }\nlet  x=1;\n";
    std::fs::write(&broken, text).unwrap();
    let (status, out, err) = rayq(&["fmt", broken.to_str().unwrap()], "");
    assert_eq!((status, out.as_str()), (1, ""));
    assert!(err.contains("rayq::parse::"), "{err}");
    assert!(err.contains("1:37"), "{err}");
    assert!(
        err.ends_with("broken.scene: not formatted: it has syntax errors\n"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&broken).unwrap(), text);
    assert_eq!(names_in(dir.path()), ["broken.scene"]);
    // Missing files are I/O errors, and one bad file does not stop the others.
    let tidy = dir.path().join("tidy.scene");
    std::fs::write(&tidy, UNFORMATTED).unwrap();
    let missing = dir.path().join("missing.scene");
    let (status, _, err) = rayq(
        &["fmt", missing.to_str().unwrap(), tidy.to_str().unwrap()],
        "",
    );
    assert_eq!(status, 2, "{err}");
    assert_eq!(std::fs::read_to_string(&tidy).unwrap(), FORMATTED);
}

/// Under an address-space limit, a thousand threads asked for start no more than the machine
/// can use: never an abort. (A frame larger than memory renders in bands: `parts.rs`.)
#[cfg(target_os = "linux")]
#[test]
fn many_threads_under_a_memory_limit_do_not_abort() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("one.scene");
    std::fs::write(&scene_path, SMALL).unwrap();
    let out = dir.path().join("big.png");
    let run = |extra: &str| {
        Command::new("sh")
            .arg("-c")
            .arg(format!(
                "ulimit -v 2500000 && exec \"$0\" render \"$1\" -o \"$2\" {extra}"
            ))
            .arg(env!("CARGO_BIN_EXE_rayq"))
            .arg(&scene_path)
            .arg(&out)
            .output()
            .unwrap()
    };
    let threads = run("--width 640 --height 480 --threads 1000");
    assert_eq!(
        threads.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&threads.stderr)
    );
    assert!(out.exists());
}

#[test]
fn negative_numbers_reach_the_range_check() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("one.scene");
    std::fs::write(&scene_path, SMALL).unwrap();
    let out = dir.path().join("o.png");
    let (status, _, err) = rayq(
        &[
            "render",
            scene_path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--cutoff",
            "-1",
        ],
        "",
    );
    assert_eq!(status, 2);
    assert!(
        err.contains("the cutoff must be in [0, 1], found -1"),
        "{err}"
    );
    // Every option that takes a number or a part says what is wrong with a negative one,
    // rather than taking it for an option.
    for (option, value) in [
        ("--tile", "-1/3"),
        ("--region", "-1,0,5,5"),
        ("--max-objects", "-5"),
        ("--max-steps", "-5"),
        ("--max-diagnostics", "-1"),
    ] {
        let (status, _, err) = rayq(
            &[
                "render",
                scene_path.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                option,
                value,
            ],
            "",
        );
        assert_eq!(status, 2, "{option}: {err}");
        assert!(
            err.contains(&format!("invalid value '{value}' for '{option}")),
            "{err}"
        );
        assert!(!err.contains("tip: to pass"), "{err}");
        if option.starts_with("--max-") {
            assert!(
                err.contains("a limit is a whole number, 0 or more"),
                "{err}"
            );
        }
    }
}

/// SIGTERM while an image is being written removes the temporary and leaves no output.
#[cfg(target_os = "linux")]
#[test]
fn an_interrupted_write_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("empty.scene");
    std::fs::write(
        &scene_path,
        "render { background: rgb(0.5) }\ncamera { eye: (0, 0, -5), look_at: (0, 0, 0) }\n",
    )
    .unwrap();
    let out = dir.path().join("e.exr");
    let mut child = Command::new(env!("CARGO_BIN_EXE_rayq"))
        .args(["render", scene_path.to_str().unwrap(), "-o"])
        .arg(&out)
        .args(["--width", "4000", "--height", "4000", "--quiet"])
        .spawn()
        .unwrap();
    let temporary = || {
        names_in(dir.path())
            .into_iter()
            .any(|n| n.starts_with(rayq::atomic::TEMP_PREFIX))
    };
    let started = std::time::Instant::now();
    while !temporary() && started.elapsed() < std::time::Duration::from_secs(60) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    // Interrupted while writing (the write of 4000×4000 floats takes far longer than the wait).
    assert_eq!(status.code(), Some(130));
    assert_eq!(names_in(dir.path()), ["empty.scene"]);
}

/// Under an address-space limit, a scene whose spheres do not fit is "not enough memory", exit
/// 2 (retrying where more memory may be used can succeed), never an abort; the file is checked
/// up to the sphere that did not fit.
#[cfg(target_os = "linux")]
#[test]
fn spheres_beyond_memory_give_exit_2_not_an_abort() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("many.scene");
    std::fs::write(
        &scene_path,
        "camera { eye: (0, 0, -10), look_at: (0, 0, 0) }\n\
         light point { position: (5, 5, -5) }\n\
         for i in 0..3000 { for j in 0..3000 { sphere { center: (i, j, 0), radius: 0.4 } } }\n",
    )
    .unwrap();
    let out = dir.path().join("many.png");
    for command in ["check \"$1\"", "render \"$1\" -o \"$2\""] {
        let run = Command::new("sh")
            .arg("-c")
            .arg(format!("ulimit -v 600000 && exec \"$0\" {command}"))
            .arg(env!("CARGO_BIN_EXE_rayq"))
            .arg(&scene_path)
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{command}: {err}");
        assert!(err.contains("rayq::io::out_of_memory"), "{err}");
        assert!(err.contains("not enough memory to hold more than"), "{err}");
    }
    assert!(!out.exists());
}
