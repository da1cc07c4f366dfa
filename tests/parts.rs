//! Parts of a frame rendered by separate `rayq render --tile`/`--region` processes and joined by
//! `rayq merge`: the merged image equals the single render, pixel for pixel; merge refuses
//! parts that do not make up one frame; a large image renders in bounded memory.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rayq::render::output::exr::read_header;

/// Anti-aliased (4 samples), with reflection, refraction and shadows: every kind of ray crosses
/// the part borders.
const SCENE: &str = "render { width: 48, height: 250, samples: 4, max_depth: 4 }\n\
    camera { eye: (0, 1, -7), look_at: (0, 0, 0), fov: 50 }\n\
    light point { position: (4, 6, -5) }\n\
    material mirror { diffuse: rgb(0.2, 0.2, 0.3), reflectivity: 0.6 }\n\
    material glass { diffuse: rgb(0.1), transparency: 0.8, ior: 1.5 }\n\
    plane { normal: (0, 1, 0), offset: -1 }\n\
    sphere { center: (-0.6, 0, 0), radius: 1, material: mirror }\n\
    sphere { center: (0.8, 0.4, -1.5), radius: 0.6, material: glass }\n";

fn rayq(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rayq"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs rayq and asserts it exits `code`; returns its standard error.
fn expect(code: i32, args: &[&str]) -> String {
    let out = rayq(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "rayq {args:?}: {err}");
    err
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

struct Frame {
    dir: tempfile::TempDir,
    scene: PathBuf,
}

impl Frame {
    fn new(scene: &str) -> Frame {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("frame.scene");
        std::fs::write(&path, scene).unwrap();
        Frame { dir, scene: path }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// Renders parts `0..n` of `n` (each its own process) with `extra` arguments.
    fn parts(&self, n: u32, extra: &[&str]) -> Vec<PathBuf> {
        let set = extra.join("");
        (0..n)
            .map(|i| {
                let tile = format!("{i}/{n}");
                let args = [&["--tile", tile.as_str()], extra].concat();
                self.render(&format!("part{set}-{n}-{i}.exr"), &args)
            })
            .collect()
    }

    /// Merges `parts` into `name`; returns its path.
    fn merge(&self, parts: &[PathBuf], name: &str) -> PathBuf {
        let out = self.path(name);
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(|p| s(p)));
        args.extend(["-o", s(&out)]);
        expect(0, &args);
        out
    }

    /// Renders the scene with `extra` arguments into `name`; returns its path.
    fn render(&self, name: &str, extra: &[&str]) -> PathBuf {
        let out = self.path(name);
        let mut args = vec!["render", s(&self.scene), "-o", s(&out)];
        args.extend_from_slice(extra);
        expect(0, &args);
        out
    }

    fn full(&self, name: &str) -> PathBuf {
        self.render(name, &[])
    }
}

/// Decoded by the `image` crate: another decoder than the one merge reads parts with.
fn decoded_f32(path: &Path) -> Vec<f32> {
    image::open(path).unwrap().to_rgb32f().into_raw()
}

fn decoded_u8(path: &Path) -> Vec<u8> {
    image::open(path).unwrap().to_rgb8().into_raw()
}

#[test]
fn merged_parts_equal_the_single_render() {
    let frame = Frame::new(SCENE);
    let (png, exr) = (frame.full("full.png"), frame.full("full.exr"));
    let (png, exr) = (decoded_u8(&png), decoded_f32(&exr));
    assert_eq!(exr.len(), 3 * 48 * 250);
    // Not a blank image: the pixels compared below carry the scene.
    assert!(exr.iter().any(|&v| v > 0.2) && exr.iter().any(|&v| v != exr[0]));
    // 250 rows are 8 tile rows of 32: 7 parts are whole tile rows, 13 are more parts than tile
    // rows (whole pixel rows), 1 is the whole frame.
    for n in [1, 7, 13] {
        let parts = frame.parts(n, &[]);
        let merged_png = frame.merge(&parts, &format!("merged-{n}.png"));
        let merged_exr = frame.merge(&parts, &format!("merged-{n}.exr"));
        assert!(decoded_u8(&merged_png) == png, "{n} parts, PNG");
        let merged = decoded_f32(&merged_exr);
        let same_bits = merged
            .iter()
            .zip(&exr)
            .all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same_bits && merged.len() == exr.len(), "{n} parts, EXR");
    }
    // Part 3 of 7: tile rows ⌊8·3/7⌋ = 3 to ⌊8·4/7⌋ = 4, pixel rows 96 to 128; its display window
    // is the frame.
    let header = read_header(&frame.path("part-7-3.exr")).unwrap();
    assert_eq!(header.frame, (48, 250));
    let w = header.window;
    assert_eq!((w.x0, w.y0, w.x1, w.y1), (0, 96, 48, 128));
    let tag = header.tag.unwrap();
    assert_eq!(tag.samples, 4);
    assert_eq!(tag.version, env!("CARGO_PKG_VERSION"));
}

/// One-pixel strips, and rectangles that meet the frame's edges off the tile grid.
/// The same render is the same file, byte for byte, in every format: each process has its own
/// hash-map order, so five renders would show an attribute order taken from one.
#[test]
fn the_same_render_is_the_same_file() {
    let frame = Frame::new(&SCENE.replace("width: 48, height: 250", "width: 8, height: 6"));
    for format in ["exr", "png", "hdr", "ppm"] {
        let first = std::fs::read(frame.render(&format!("0.{format}"), &[])).unwrap();
        for k in 1..5 {
            let again = std::fs::read(frame.render(&format!("{k}.{format}"), &[])).unwrap();
            assert!(
                again == first,
                "render {k} to .{format} differs from the first"
            );
        }
    }
    let header = read_header(&frame.path("0.exr")).unwrap();
    let tag = header.tag.expect("the part attribute");
    assert_eq!(
        (tag.samples, tag.version.as_str()),
        (4, env!("CARGO_PKG_VERSION"))
    );
    assert_eq!(tag.scene.len(), 32, "{tag:?}");
}

#[test]
fn strips_and_regions_merge_exactly() {
    let scene = SCENE.replace("width: 48, height: 250", "width: 37, height: 20");
    let frame = Frame::new(&scene);
    let exr = decoded_f32(&frame.full("full.exr"));
    let strips = frame.parts(20, &[]);
    for strip in &strips {
        assert_eq!(read_header(strip).unwrap().window.height(), 1);
    }
    let merged = decoded_f32(&frame.merge(&strips, "strips.exr"));
    assert!(
        merged
            .iter()
            .zip(&exr)
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
    // Four rectangles cut at (5, 13): none on the 32-pixel tile grid.
    let regions = ["0,0,5,13", "5,0,37,13", "0,13,5,20", "5,13,37,20"];
    let parts: Vec<PathBuf> = regions
        .iter()
        .enumerate()
        .map(|(i, r)| frame.render(&format!("region-{i}.exr"), &["--region", r]))
        .collect();
    let merged = decoded_f32(&frame.merge(&parts, "regions.exr"));
    assert!(
        merged
            .iter()
            .zip(&exr)
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
    // A region written as PNG holds the region's pixels alone.
    let crop = frame.render("crop.png", &["--region", "5,13,37,20"]);
    let crop = image::open(&crop).unwrap();
    assert_eq!((crop.width(), crop.height()), (32, 7));
}

#[test]
fn merge_refuses_parts_that_do_not_make_one_frame() {
    let frame = Frame::new(SCENE);
    let seven = frame.parts(7, &[]);
    let out = frame.path("out.png");
    let merge = |parts: &[&PathBuf]| {
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(|p| s(p)));
        args.extend(["-o", s(&out)]);
        let err = expect(2, &args);
        assert!(!out.exists(), "{err}");
        err
    };
    // A missing part: its rows (part 3 of 7 is rows 96 to 128) are listed as a rectangle.
    let without_3: Vec<&PathBuf> = seven.iter().filter(|p| !s(p).ends_with("-3.exr")).collect();
    let err = merge(&without_3);
    assert!(
        err.contains("1536 pixels") && err.contains("0,96,48,128"),
        "{err}"
    );
    // Two missing parts, one at the bottom edge.
    let err = merge(&[&seven[0], &seven[2], &seven[3], &seven[4], &seven[5]]);
    assert!(
        err.contains("0,32,48,64") && err.contains("0,192,48,250"),
        "{err}"
    );
    // Overlapping parts: all seven plus one of thirteen.
    let thirteen = frame.parts(13, &[]);
    let mut overlapping: Vec<&PathBuf> = seven.iter().collect();
    overlapping.push(&thirteen[5]);
    let err = merge(&overlapping);
    assert!(err.contains("overlap"), "{err}");
    // The same part twice.
    let err = merge(&[&seven[0], &seven[0]]);
    assert!(err.contains("overlap"), "{err}");
    // A part of another scene (one setting differs) and of another size.
    let deeper = frame.parts(7, &["--max-depth", "3"]);
    let mut mixed: Vec<&PathBuf> = seven[..6].iter().collect();
    mixed.push(&deeper[6]);
    let err = merge(&mixed);
    assert!(
        err.contains("different renders") && err.contains("fingerprints"),
        "{err}"
    );
    let wider = frame.render("wider.exr", &["--tile", "6/7", "--width", "50"]);
    let mut mixed: Vec<&PathBuf> = seven[..6].iter().collect();
    mixed.push(&wider);
    let err = merge(&mixed);
    assert!(err.contains("48×250") && err.contains("50×250"), "{err}");
    // Not a part at all, and a file that is not there.
    let png = frame.full("full.png");
    let err = merge(&[&png]);
    assert!(err.contains("not an EXR"), "{err}");
    let err = merge(&[&frame.path("nowhere.exr")]);
    assert!(err.contains("nowhere.exr"), "{err}");
}

#[test]
fn part_arguments_are_checked() {
    let frame = Frame::new(SCENE);
    let out = frame.path("p.exr");
    let render = |extra: &[&str]| {
        let mut args = vec!["render", s(&frame.scene), "-o", s(&out)];
        args.extend_from_slice(extra);
        let err = expect(2, &args);
        assert!(!out.exists());
        err
    };
    assert!(render(&["--tile", "7/7"]).contains("7/7"));
    assert!(render(&["--tile", "0/251"]).contains("251 parts cannot split 250 rows"));
    assert!(render(&["--region", "0,0,49,10"]).contains("not inside the 48×250 frame"));
    assert!(render(&["--region", "4,4,4,10"]).contains("empty"));
    assert!(render(&["--tile", "0/2", "--region", "0,0,1,1"]).contains("cannot be used with"));
}

/// A 4096² image would need over 400 MB at once for its film (12 bytes a pixel), its float
/// rows (12) and its 8-bit rows (3); rendered in bands of 4 Mi pixels it stays far below. The
/// peak resident size is read from the running process (`VmHWM` only grows, and is gone once
/// the process has exited).
#[cfg(target_os = "linux")]
#[test]
fn a_large_image_renders_in_bounded_memory() {
    let frame = Frame::new(
        "camera { eye: (0, 0, -5), look_at: (0, 0, 0) }\n\
         light point { position: (5, 5, -5) }\n\
         sphere { center: (0, 0, 0), radius: 1 }\n",
    );
    let out = frame.path("big.ppm");
    let mut child = Command::new(env!("CARGO_BIN_EXE_rayq"))
        .args(["render", s(&frame.scene), "-o", s(&out)])
        .args(["--width", "4096", "--height", "4096", "--quiet"])
        .spawn()
        .unwrap();
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak_kib = 0u64;
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        let text = std::fs::read_to_string(&status_file).unwrap_or_default();
        if let Some(kib) = text
            .lines()
            .find_map(|l| l.strip_prefix("VmHWM:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        {
            peak_kib = peak_kib.max(kib);
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    assert!(status.success());
    assert!(peak_kib > 0, "no memory reading");
    assert!(peak_kib < 300_000, "peak resident {peak_kib} KiB");
    let bytes = std::fs::read(&out).unwrap();
    let header = b"P6\n4096 4096\n255\n";
    assert_eq!(&bytes[..header.len()], header);
    assert_eq!(bytes.len(), header.len() + 3 * 4096 * 4096);
}

/// Adaptive sampling across parts: strips cut through tile rows and rectangles off the tile
/// grid merge to the single render bit for bit, since a refinement decision at a part's edge
/// reads the centres beyond it.
#[test]
fn adaptive_parts_merge_exactly() {
    let scene = SCENE.replace("samples: 4", "samples: 16, adaptive: 0.04");
    let frame = Frame::new(&scene);
    let full = frame.path("full.exr");
    let err = expect(0, &["render", s(&frame.scene), "-o", s(&full), "--stats"]);
    assert!(err.contains("pixels refined (adaptive)"), "{err}");
    let exr = decoded_f32(&full);
    for parts in [
        frame.parts(13, &[]),
        ["0,0,19,101", "19,0,48,101", "0,101,48,250"]
            .iter()
            .enumerate()
            .map(|(i, r)| frame.render(&format!("a-region-{i}.exr"), &["--region", r]))
            .collect(),
    ] {
        let merged = decoded_f32(&frame.merge(&parts, "merged.exr"));
        assert!(
            merged.len() == exr.len()
                && merged
                    .iter()
                    .zip(&exr)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }
    // A part rendered with another threshold is another scene.
    let other = frame.render("other.exr", &["--tile", "0/13", "--adaptive", "0.2"]);
    let mut parts = frame.parts(13, &[]);
    parts[0] = other;
    let out = frame.path("refused.exr");
    let mut args = vec!["merge"];
    args.extend(parts.iter().map(|p| s(p)));
    args.extend(["-o", s(&out)]);
    let err = expect(2, &args);
    assert!(err.contains("scene"), "{err}");
}
