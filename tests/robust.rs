//! The front end never panics, hangs or grows without bound: random token soup, random
//! mutations of the bundled scenes, binary garbage and huge inputs all end in a scene or in
//! at least one error.

use proptest::prelude::*;
use rayq::source::Source;
use rayq::{CompileOptions, compile};

/// Compiles, and checks what every input must give: diagnostics that point into the text and
/// print, or a scene that renders.
fn compiles_or_reports(text: &str) {
    let source = Source::new("p.scene", text);
    let compiled = compile(&source, &CompileOptions::default());
    for diag in compiled.diagnostics.iter() {
        // Every error says where it is; every label lies on characters of the text.
        if diag.severity == rayq::diag::Severity::Error {
            assert!(!diag.labels.is_empty(), "{diag:?}");
        }
        for label in &diag.labels {
            let range = label.span.range();
            assert!(range.end <= text.len(), "{diag:?}");
            assert!(text.is_char_boundary(range.start) && text.is_char_boundary(range.end));
        }
        // Printing must not panic either.
        let human = rayq::diag::render_human(diag, &source, rayq::diag::Style::Plain);
        assert!(human.contains(diag.code.as_str()));
        let _ = rayq::diag::render_json(diag, &source);
    }
    if let Some(mut scene) = compiled.scene {
        // Tiny and shallow: a mutated scene may ask for deep trees of rays.
        (scene.settings.width, scene.settings.height) = (4, 3);
        scene.settings.max_depth = scene.settings.max_depth.min(3);
        assert!(rayq::render::render_image(&scene, &Default::default()).is_ok());
    }
}

const TOKENS: &[&str] = &[
    "render",
    "camera",
    "material",
    "light",
    "plane",
    "sphere",
    "let",
    "for",
    "in",
    "true",
    "false",
    "auto",
    "point",
    "spot",
    "directional",
    "x",
    "i",
    "glass",
    "radius",
    "center",
    "normal",
    "offset",
    "eye",
    "look_at",
    "rgb",
    "sin",
    "pi",
    "0",
    "1",
    "-2.5",
    "1e9",
    "1e400",
    ".5",
    "#ff00aa",
    "#12",
    "{",
    "}",
    "(",
    ")",
    ",",
    ":",
    ";",
    "=",
    "..",
    "+",
    "-",
    "*",
    "/",
    "/*",
    "*/",
    "//",
    "\n",
    "@",
    "\"",
    "é",
    "\u{FFFD}",
    "if",
    "else",
    "%",
    "==",
    "<",
    "&&",
    "||",
    "!",
    "[",
    "]",
    "mod",
    "len",
];

fn scene_text(name: &str) -> String {
    std::fs::read_to_string(format!("{}/scenes/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, .. ProptestConfig::default() })]

    #[test]
    fn token_soup(tokens in prop::collection::vec(prop::sample::select(TOKENS), 0..200)) {
        compiles_or_reports(&tokens.join(" "));
    }

    #[test]
    fn glued_token_soup(tokens in prop::collection::vec(prop::sample::select(TOKENS), 0..200)) {
        compiles_or_reports(&tokens.concat());
    }

    #[test]
    fn mutated_scenes(
        which in 0..2usize,
        edits in prop::collection::vec((any::<prop::sample::Index>(), 0..4u8, prop::sample::select(TOKENS)), 1..8),
    ) {
        let mut text = scene_text(["model1.scene", "model2.scene"][which]);
        for (at, kind, token) in edits {
            let mut pos = at.index(text.len() + 1);
            while !text.is_char_boundary(pos) {
                pos -= 1;
            }
            match kind {
                0 => text.insert_str(pos, token),
                1 => {
                    // Delete up to 5 characters.
                    let end = text[pos..].char_indices().nth(5).map_or(text.len(), |(i, _)| pos + i);
                    text.replace_range(pos..end, "");
                }
                2 => {
                    let end = text[pos..].char_indices().nth(1).map_or(text.len(), |(i, _)| pos + i);
                    text.replace_range(pos..end, token);
                }
                _ => text.truncate(pos),
            }
        }
        compiles_or_reports(&text);
    }

    #[test]
    fn random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..2000)) {
        let source = Source::from_bytes("b.scene", bytes).unwrap();
        compiles_or_reports(source.text());
    }
}

#[test]
fn a_50_megabyte_file_of_garbage_is_reported_and_capped() {
    let mut state = 12345u64;
    let garbage: Vec<u8> = (0..50_000_000)
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 56) as u8
        })
        .collect();
    let source = Source::from_bytes("g.scene", garbage).unwrap();
    let compiled = compile(&source, &CompileOptions::default());
    assert!(compiled.diagnostics.has_errors());
    // Kept diagnostics are capped; the rest are only counted.
    assert!(compiled.diagnostics.iter().count() <= rayq::diag::DEFAULT_CAP * 2);
    assert!(compiled.diagnostics.error_count() > rayq::diag::DEFAULT_CAP);
}

#[test]
fn a_50_megabyte_valid_file_checks() {
    let mut text = String::from(
        "light point { position: (0, 10, 0) }\ncamera { eye: (0, 0, -9), look_at: (0, 0, 0) }\n",
    );
    let mut n = 0;
    while text.len() < 50_000_000 {
        // Each sphere unlike the one before it (a copy would be dropped, and warned).
        n += 1;
        text.push_str(&format!(
            "sphere {{ center: (1.5, 2.5, {}), radius: 0.5 }}\n",
            n % 1000
        ));
    }
    let source = Source::new("big.scene", text);
    let compiled = compile(&source, &CompileOptions::default());
    let scene = compiled.scene.expect("valid");
    assert!(scene.spheres.len() > 1_000_000);
}

#[test]
fn huge_loops_are_refused_without_running() {
    let src = "light point { }\nfor i in 0..1000000000 { sphere { center: (i, 0, 0), radius: 1 } }";
    let (_, compiled) = rayq::compile_str("l.scene", src);
    let codes: Vec<_> = compiled.diagnostics.iter().map(|d| d.code).collect();
    assert_eq!(codes, [rayq::diag::Code::TooManyObjects]);
    // Nested loops that pass the per-loop check are stopped by the running count.
    let nested = "light point { }\nfor i in 0..100000 { for j in 0..1000 { sphere { center: (i, j, 0), radius: 1 } } }";
    let options = CompileOptions {
        limits: rayq::check::Limits {
            max_objects: 50_000,
            max_iterations: 1_000_000,
            ..rayq::check::Limits::default()
        },
        ..CompileOptions::default()
    };
    let compiled = compile(&Source::new("n.scene", nested), &options);
    let codes: Vec<_> = compiled.diagnostics.iter().map(|d| d.code).collect();
    assert_eq!(codes, [rayq::diag::Code::TooManyObjects]);
    // Loops that make nothing are bounded by iterations.
    let empty = "for i in 0..100000 { for j in 0..100000 { let x = i * j; } }";
    let (_, compiled) = rayq::compile_str("e.scene", empty);
    assert!(
        compiled
            .diagnostics
            .iter()
            .any(|d| d.code == rayq::diag::Code::TooManyObjects)
    );
}

/// Every item and every expression evaluated is a step, so a loop's cost is bounded however much
/// its body does: counted by hand, `for` 1 + its bounds 2 + ten iterations × (`let` 1 + `i + 1`
/// 3) = 43 steps.
#[test]
fn checking_stops_at_the_step_limit() {
    let text = "for i in 0..10 { let _a = i + 1; }";
    let codes = |max_steps| {
        let mut options = CompileOptions::default();
        options.limits.max_steps = max_steps;
        let compiled = compile(&Source::new("s.scene", text.to_string()), &options);
        compiled
            .diagnostics
            .iter()
            .map(|d| d.code)
            .collect::<Vec<_>>()
    };
    use rayq::diag::Code;
    assert!(!codes(43).contains(&Code::TooManySteps));
    assert_eq!(codes(42), [Code::TooManySteps]);
    // Reaching it mid-body is not a reason to call the body's variables unused.
    let chain = "let a = 1;\nfor i in 0..1000 { let b = a + i; let _c = b; }";
    let mut options = CompileOptions::default();
    options.limits.max_steps = 100;
    let compiled = compile(&Source::new("c.scene", chain.to_string()), &options);
    let codes: Vec<_> = compiled.diagnostics.iter().map(|d| d.code).collect();
    assert_eq!(codes, [Code::TooManySteps]);
}

/// A loop body that failed once is not run again: its error is reported once, with the
/// iteration that failed, and the other ten million iterations cost nothing.
#[test]
fn a_failed_loop_body_runs_once() {
    let text = "for i in 0..9999999 { let _a = flor(i); }\nfor j in 0..5 { let _b = 1 / (j - 3); }";
    let mut checker = rayq::check::Checker::new(Default::default(), 50);
    checker.observe_bindings();
    let parsed = rayq::syntax::parse(text);
    for item in &parsed.items {
        checker.check_item(item);
    }
    let observed = checker.take_observed();
    let count = |name: &str| {
        let at = text.find(&format!("for {name}")).unwrap() + 4;
        observed
            .iter()
            .find(|(span, _)| span.start as usize == at)
            .map(|(_, o)| o.count)
    };
    // `i` was bound once; `j` ran 0, 1, 2 and failed at 3.
    assert_eq!(count("i"), Some(1));
    assert_eq!(count("j"), Some(4));
    let (_, diags) = checker.finish(false);
    let codes: Vec<_> = diags.iter().map(|d| d.code.as_str()).collect();
    assert_eq!(
        codes,
        [
            "rayq::check::unknown_function",
            "rayq::check::division_by_zero"
        ]
    );
}

#[path = "../fuzz/common.rs"]
mod fuzz_common;

/// Every file in `tests/crashers/` goes through the fuzz targets' own steps (`fuzz/common.rs`):
/// checked, and rendered at 8×6, with no panic. The folder holds minimised crashers from
/// `cargo fuzz` and reproducers of inputs that once aborted or ran for hours.
#[test]
fn crashers_replay_without_a_panic() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/crashers");
    let mut replayed = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        let started = std::time::Instant::now();
        fuzz_common::render(&data);
        replayed += 1;
        // The fuzzer's own timeout for one input; a hang would trip it.
        assert!(
            started.elapsed().as_secs() < 10,
            "{} took {:?}",
            path.display(),
            started.elapsed()
        );
    }
    assert!(replayed >= 4, "only {replayed} files in {}", dir.display());
}
