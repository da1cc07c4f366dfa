//! The fast path's contract, tested: where it reads an item, the plain path reads the identical
//! item, ending at the same byte, with no diagnostic; and a file reads the same with it or
//! without it — items, errors and trivia — on every bundled scene, every malformed file, random
//! edits of them and token soup.

use std::path::Path;

use proptest::prelude::*;

use super::*;
use crate::syntax::lexer::Lexer;

/// A whole source read with or without the fast path, as text: `Debug` tells `-0.0` from `0.0`,
/// which `PartialEq` does not.
fn read(source: &str, fast: bool) -> String {
    let mut items = Vec::new();
    let mut errors = Vec::new();
    let mut trivia = Trivia::default();
    Reader::new(source, &mut |e| errors.push(e), &mut trivia)
        .read_all(fast, |item| items.push(item));
    format!("{items:?}\n{errors:?}\n{trivia:?}")
}

fn assert_paths_agree(source: &str) {
    assert_eq!(read(source, true), read(source, false), "{source:?}");
}

/// Checks the contract at every byte where the fast path reads an item.
fn assert_contract(source: &str) -> usize {
    let mut taken = 0;
    for at in (0..source.len()).filter(|&i| source.is_char_boundary(i)) {
        let Some((item, end)) = fast::item(source, at) else {
            continue;
        };
        taken += 1;
        let mut plain = Vec::new();
        let mut errors = Vec::new();
        let mut trivia = Trivia::default();
        let plain_end = Reader::new(source, &mut |e| errors.push(e), &mut trivia)
            .plain_item(at, &mut |i| plain.push(i));
        let context = &source[at..end];
        assert!(errors.is_empty(), "{context:?}: {errors:?}");
        assert_eq!(plain_end, end, "{context:?}");
        assert_eq!(format!("{plain:?}"), format!("{:?}", [item]), "{context:?}");
        assert!(trivia.is_empty(), "{context:?}");
    }
    taken
}

/// Every scene file of the repository: the bundled scenes and the malformed ones.
fn files() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut texts = Vec::new();
    for dir in ["scenes", "scenes/hard", "tests/malformed"] {
        let mut paths: Vec<_> = std::fs::read_dir(root.join(dir))
            .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
            .unwrap_or_default();
        paths.sort();
        for path in paths {
            if path.extension().is_some_and(|e| e == "scene") {
                let bytes = std::fs::read(&path).unwrap_or_default();
                texts.push(String::from_utf8_lossy(&bytes).into_owned());
            }
        }
    }
    assert!(texts.len() >= 50, "only {} scene files", texts.len());
    texts
}

/// Pieces for random edits and token soup: what the fast path must tell apart from what it
/// reads (a digit before a name, a stray colon, a comment, a blank line, an exponent, ...).
const PIECES: &[&str] = &[
    "",
    " ",
    "\n",
    "\n\n",
    "\r",
    "\r\n",
    "\t",
    ",",
    ",,",
    ":",
    "(",
    ")",
    "{",
    "}",
    "-",
    "--",
    "1",
    "2.5",
    "e3",
    "1e-999",
    "1e999",
    "2radius",
    ".",
    "..",
    "x",
    "m",
    "é",
    "а",
    "*",
    "/",
    "/* c */",
    "//",
    "sphere",
    "material",
    "light",
    "let",
    "in",
    "true",
    "auto",
    ";",
    "\"",
    "@",
    "#ff8000",
    "#ff80",
    "(1, 2, 3)",
    "(1, 2)",
    "radius: 2",
    "center: (1, -2, 3)",
    "material: m",
    "\u{FEFF}",
    "\u{FFFD}",
    "if",
    "else",
    "%",
    "==",
    "<",
    ">=",
    "&&",
    "||",
    "!",
    "[",
    "]",
    "[1, 2]",
    "if c { 1 } else { 2 }",
    "{ diffuse: rgb(1) }",
    "m: glass",
];

/// A deterministic sequence of choices below `n` (`crate::test_rng`).
fn xorshift(seed: u64) -> impl FnMut(usize) -> usize {
    let mut rng = crate::test_rng::XorShift::new(seed);
    move |n| rng.below(n)
}

fn edit(text: &str, next: &mut impl FnMut(usize) -> usize) -> String {
    let mut text = text.to_string();
    for _ in 0..1 + next(3) {
        let mut at = next(text.len() + 1);
        while !text.is_char_boundary(at) {
            at -= 1;
        }
        let mut end = (at + next(4)).min(text.len());
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        text.replace_range(at..end, PIECES[next(PIECES.len())]);
    }
    text
}

#[test]
fn files_read_the_same_with_and_without_the_fast_path() {
    let mut taken = 0;
    for text in files() {
        assert_paths_agree(&text);
        taken += assert_contract(&text);
    }
    // The fast path does read the common blocks of the bundled scenes.
    assert!(taken >= 100, "the fast path read only {taken} items");
}

#[test]
fn random_edits_read_the_same_with_and_without_the_fast_path() {
    let mut next = xorshift(0x2545_F491_4F6C_DD1D);
    let files = files();
    for round in 0..4000 {
        let text = edit(&files[round % files.len()], &mut next);
        assert_paths_agree(&text);
        if round % 8 == 0 {
            assert_contract(&text);
        }
    }
}

#[test]
fn fast_items_at_any_offset_keep_the_contract() {
    // A generated block per line, the fast path's case, edited at random.
    let mut next = xorshift(0x9E37_79B9_7F4A_7C15);
    let mut text = String::new();
    for i in 0..200 {
        text.push_str(&format!(
            "sphere {{ center: ({}.5, -{i}, .25e1) radius: {}, material: mat_{} }}\n",
            i % 17,
            i % 5 + 1,
            i % 3
        ));
    }
    for _ in 0..200 {
        let edited = edit(&text, &mut next);
        assert_contract(&edited);
        assert_paths_agree(&edited);
    }
}

#[test]
fn trivia_is_what_the_lexer_finds() {
    let mut next = xorshift(0x1234_5678_9ABC_DEF1);
    let files = files();
    for round in 0..1000 {
        let text = if round < files.len() {
            files[round].clone()
        } else {
            edit(&files[round % files.len()], &mut next)
        };
        let mut lexer = Lexer::new(&text, 0);
        while lexer.next_token(&mut |_| {}).is_some() {}
        assert_eq!(parse(&text).trivia, lexer.trivia, "{text:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, .. ProptestConfig::default() })]

    /// Token soup inside a block, the fast path's ground, and loose.
    #[test]
    fn token_soup_reads_the_same(
        keyword in prop::sample::select(&["sphere", "plane", "material m", "light point", "render", ""][..]),
        pieces in prop::collection::vec(prop::sample::select(PIECES), 0..40),
        glue in prop::collection::vec(prop::sample::select(&["", " ", "\n"][..]), 40),
    ) {
        let mut text = format!("{keyword} {{");
        for (piece, glue) in pieces.iter().zip(&glue) {
            text.push_str(piece);
            text.push_str(glue);
        }
        text.push('}');
        assert_paths_agree(&text);
        assert_contract(&text);
    }
}

/// A file large enough to be read in segments, with `bad` written at the start of the `n`th
/// sphere's line for each `(n, bad)`.
fn big(broken: &[(usize, &str)]) -> String {
    let mut text = String::from("material m { diffuse: rgb(0.5) }\n");
    for n in 0..12_000 {
        if let Some((_, bad)) = broken.iter().find(|(at, _)| *at == n) {
            text.push_str(bad);
        }
        let x = n as f64 * 0.5 - 300.0;
        text.push_str(&format!(
            "sphere {{ center: ({x:.3}, -1.25, {}), radius: 0.{}, material: m }}\n",
            n % 97,
            n % 9 + 1
        ));
    }
    text
}

#[test]
fn segments_read_what_one_thread_reads() {
    let cases: &[&[(usize, &str)]] = &[
        &[],
        &[(11_999, "sphere { radius: }\n")],
        &[(6_000, "sphere { center: (1, 2 }\n"), (9_000, "@@\n")],
        &[(1_500, "/*\n"), (4_000, "*/\n")],
        &[(2_500, "for i in 0..2 {\n"), (7_000, "}\n")],
        &[(3_000, "sphere {\n")],
        &[(5_000, "/* never closed\n")],
        &[(8_000, "let x = 1\n"), (8_001, "\n\n// a comment\n")],
    ];
    for broken in cases {
        let text = big(broken);
        let cuts = segments::starts(&text);
        assert!(cuts.len() > 4);
        let mut items = Vec::new();
        let mut errors = Vec::new();
        let mut trivia = Trivia::default();
        let mut push = |e| errors.push(e);
        let mut reader = Reader::new(&text, &mut push, &mut trivia);
        segments::parse(&mut reader, cuts, |item| items.push(item));
        let segmented = format!("{items:?}\n{errors:?}\n{trivia:?}");
        assert_eq!(segmented, read(&text, false), "{broken:?}");
    }
}

/// A panic on the handing-out thread (in the checker, say) propagates: the workers are told to
/// stop, and the scope that joins them returns.
#[test]
fn a_panic_while_handing_out_segments_is_not_a_hang() {
    let (done, finished) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let text = big(&[]);
        let result = std::panic::catch_unwind(|| {
            let mut errors = |_| {};
            let mut trivia = Trivia::default();
            let mut reader = Reader::new(&text, &mut errors, &mut trivia);
            let mut n = 0;
            segments::parse(&mut reader, segments::starts(&text), |_| {
                n += 1;
                assert!(n < 100, "a failing checker");
            });
        });
        let _ = done.send(result.is_err());
    });
    let panicked = finished
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("the reading returned");
    assert!(panicked);
}
