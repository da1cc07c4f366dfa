//! `rayq fmt`: the layout is canonical and changes nothing else — the same syntax tree apart
//! from spans, every comment kept in order — and formatting twice is formatting once.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use rayq::fmt::format;
use rayq::syntax::lexer::Lexer;
use rayq::syntax::parse;

/// The syntax tree of `text` with every span removed: `Span { start: 3, end: 9 }` and the
/// fields holding one read the same in any layout.
fn tree_without_spans(text: &str) -> String {
    let parsed = parse(text);
    assert!(parsed.errors.is_empty(), "{text}\n{:?}", parsed.errors);
    let tree = format!("{:?}", parsed.items);
    let mut out = String::with_capacity(tree.len());
    let mut rest = tree.as_str();
    while let Some(at) = rest.find("Span {") {
        out.push_str(&rest[..at]);
        let close = rest[at..].find('}').expect("a span's closing brace");
        out.push_str("Span");
        rest = &rest[at + close + 1..];
    }
    out.push_str(rest);
    out
}

/// The text of every comment, in order.
fn comments(text: &str) -> Vec<String> {
    parse(text)
        .trivia
        .comments()
        .map(|span| text[span.range()].trim_end().to_string())
        .collect()
}

/// Formats `text` and checks everything the formatter promises; returns the formatted text.
fn assert_formats(name: &str, text: &str) -> String {
    let once = format(text).unwrap_or_else(|e| panic!("{name}: {e:?}"));
    assert_eq!(
        tree_without_spans(&once),
        tree_without_spans(text),
        "{name}:\n{once}"
    );
    assert_eq!(comments(&once), comments(text), "{name}:\n{once}");
    let twice = format(&once).unwrap();
    assert_eq!(twice, once, "{name}: formatting is not idempotent");
    for (n, line) in once.lines().enumerate() {
        assert!(
            !line.ends_with([' ', '\t']),
            "{name}:{}: trailing space",
            n + 1
        );
        assert!(!line.starts_with('\t'), "{name}:{}: tab indent", n + 1);
    }
    assert!(!once.contains("\n\n\n"), "{name}: two blank lines in a row");
    once
}

fn scene_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            scene_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "scene") {
            out.push(path);
        }
    }
}

/// Every scene file in the repository that parses: the bundled scenes, the fixtures and the
/// malformed files whose problems lie past the parser.
fn corpus() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = Vec::new();
    for dir in ["scenes", "tests/fixtures", "tests/malformed"] {
        scene_files(&root.join(dir), &mut paths);
    }
    paths.sort();
    paths
        .into_iter()
        .filter_map(|p| {
            let text = String::from_utf8(std::fs::read(&p).unwrap()).ok()?;
            parse(&text)
                .errors
                .is_empty()
                .then(|| (p.display().to_string(), text))
        })
        .collect()
}

#[test]
fn bundled_scenes_are_formatted() {
    // `rayq fmt --check scenes/` in CI says the same; this says it with a diff-free message.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = Vec::new();
    scene_files(&root.join("scenes"), &mut paths);
    assert!(paths.len() >= 10);
    for path in paths {
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            format(&text).unwrap(),
            text,
            "{} is not formatted",
            path.display()
        );
    }
}

#[test]
fn every_parsed_file_keeps_its_tree_and_comments() {
    let corpus = corpus();
    assert!(corpus.len() > 60, "{} files", corpus.len());
    for (name, text) in &corpus {
        assert_formats(name, text);
    }
}

/// Where tokens begin and end in `text`: the places a comment may be put without changing
/// what the text says.
fn token_edges(text: &str) -> Vec<usize> {
    let mut edges = vec![0, text.len()];
    let mut lexer = Lexer::new(text, 0);
    while let Some((start, _, end)) = lexer.next_token(&mut |_| {}) {
        edges.push(start);
        edges.push(end);
    }
    edges.sort_unstable();
    edges.dedup();
    edges
}

const TRIVIA: &[&str] = &[
    " ",
    "\n",
    "\n\n",
    "\n\n\n\n",
    "// a line comment\n",
    "/* a block */",
    "/* two\n   lines */",
    "\t",
    "  // after code\n",
];

/// Expressions written with every parenthesis, for the formatter to keep only the needed ones.
fn expr() -> impl Strategy<Value = String> {
    let leaf = prop::sample::select(&["1", "2.5", "x", "-3", "pi", "0.25", "true", "false"][..])
        .prop_map(str::to_string);
    leaf.prop_recursive(5, 40, 3, |inner| {
        let op = prop::sample::select(
            &[
                "+", "-", "*", "/", "%", "==", "!=", "<", "<=", ">", ">=", "&&", "||",
            ][..],
        );
        prop_oneof![
            (inner.clone(), op, inner.clone()).prop_map(|(a, op, b)| format!("({a} {op} {b})")),
            inner.clone().prop_map(|a| format!("-({a})")),
            inner.clone().prop_map(|a| format!("!({a})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("min({a}, {b})")),
            (inner.clone(), inner.clone(), inner.clone())
                .prop_map(|(c, a, b)| format!("if {c} {{ {a} }} else {{ {b} }}")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("[{a}, {b}][{b}]")),
            (inner.clone(), inner.clone(), inner).prop_map(|(a, b, c)| format!("({a}, {b}, {c})")),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]

    /// A bundled scene with comments and blank lines put between tokens at random.
    #[test]
    fn scenes_with_trivia_anywhere(
        which in any::<prop::sample::Index>(),
        insertions in prop::collection::vec(
            (any::<prop::sample::Index>(), prop::sample::select(TRIVIA)), 1..24),
    ) {
        let corpus = corpus();
        let (name, text) = &corpus[which.index(corpus.len())];
        let edges = token_edges(text);
        let mut at: Vec<(usize, &str)> =
            insertions.iter().map(|(i, t)| (edges[i.index(edges.len())], *t)).collect();
        at.sort_by_key(|a| std::cmp::Reverse(a.0));
        let mut edited = text.clone();
        for (pos, trivium) in at {
            edited.insert_str(pos, trivium);
        }
        // A line comment just before the end of a line comment's line is still one comment;
        // skip texts where an insertion landed inside another comment's reach.
        prop_assume!(parse(&edited).errors.is_empty());
        prop_assume!(comments(&edited).len() == comments(text).len()
            + insertions.iter().filter(|(_, t)| t.contains("/")).count());
        assert_formats(name, &edited);
    }

    /// Precedence and associativity: the parentheses the formatter keeps are the ones needed.
    #[test]
    fn expressions_keep_their_meaning(e in expr()) {
        let text = format!("let x = 1;\nlet y = {e};\n");
        let once = assert_formats("expression", &text);
        // Nothing longer than it has to be: no `((`, no parentheses around a lone name.
        prop_assert!(!once.contains("((x))") && !once.contains("(x)"), "{once}");
    }
}

#[test]
fn tricky_layouts() {
    let cases = [
        (
            "comments_in_blocks_and_vectors",
            "sphere { // the ball\n  center: (0, /* x */ 1, 2 // z next\n, 3), radius: 1 /* r */ }\n",
        ),
        (
            "long_one_line_block_breaks",
            "material glass { ambient: rgb(0), diffuse: rgb(0.05), specular: rgb(1), shininess: 120, transparency: 0.9, ior: 1.5 }\n",
        ),
        (
            "multi_line_block_stays_broken",
            "sphere {\n  center: (0, 0, 0), radius: 1\n}\n",
        ),
        (
            "nested_loops",
            "for i in 0..3 { for j in 0..3 {\nsphere { center: (i, 0, j), radius: 0.4 }\n\n\n\n// next\nif (i + j) % 2 == 0 { plane { normal: (0, 1, 0) } } else { light point { position: (i, 5, j) } }\n} }\n",
        ),
        (
            "blank_lines_kept_one",
            "\n\n// head\n\n\n\nlet a = 1;\n\n\n\nlet b = 2; // b\n\n\n",
        ),
        (
            "inline_material_and_else_if",
            "let m = if a > 1 { glass } else if a < 0 { chrome } else { felt };\nsphere { radius: 1, material: { diffuse: rgb(1), shininess: 4 } }\n",
        ),
    ];
    for (name, text) in cases {
        let formatted = format(text).unwrap_or_else(|e| panic!("{name}: {e:?}"));
        // Same checks as everywhere, then the layout itself, reviewed once by eye.
        if parse(text).errors.is_empty() {
            assert_formats(name, text);
        }
        insta::assert_snapshot!(name, format!("{text}\n---\n{formatted}"));
    }
}
