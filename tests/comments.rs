//! One language: what the checker says depends on the text, never on how it was read. Comments
//! inserted between tokens (which send items from the fast path to the plain one) change no
//! diagnostic: the same codes, severities, messages, help, and label texts over the same source
//! text.

use std::path::Path;

use rayq::diag::Diag;
use rayq::source::Source;
use rayq::syntax::lexer::Lexer;
use rayq::{CompileOptions, compile};

fn scene_files() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut texts = Vec::new();
    for dir in ["scenes", "scenes/hard", "tests/malformed"] {
        let mut paths: Vec<_> = std::fs::read_dir(root.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "scene"))
            .collect();
        paths.sort();
        for path in paths {
            texts.push(String::from_utf8_lossy(&std::fs::read(path).unwrap()).into_owned());
        }
    }
    texts
}

/// The places between two tokens, as the lexer reads the text.
fn gaps(text: &str) -> Vec<usize> {
    let mut lexer = Lexer::new(text, 0);
    let mut ends = Vec::new();
    while let Some((_, _, end)) = lexer.next_token(&mut |_| {}) {
        ends.push(end);
    }
    ends.pop();
    ends
}

/// A diagnostic as compared: its text, and the source under each label with the inserted
/// comments taken out.
fn shape(diag: &Diag, text: &str, comments: &[&str]) -> String {
    let mut out = format!(
        "{:?} {} {} {:?}",
        diag.severity, diag.code, diag.message, diag.help
    );
    for label in &diag.labels {
        let mut under = text[label.span.range()].to_string();
        for c in comments {
            under = under.replace(c, "");
        }
        out.push_str(&format!(" [{} | {under}]", label.text));
    }
    out
}

fn diagnostics(text: &str, comments: &[&str]) -> Vec<String> {
    let source = Source::new("c.scene", text);
    let compiled = compile(&source, &CompileOptions::default());
    compiled
        .diagnostics
        .iter()
        .map(|d| shape(d, text, comments))
        .collect()
}

#[test]
fn comments_between_tokens_change_no_diagnostic() {
    const COMMENTS: [&str; 2] = [" /* note */ ", " // note\n"];
    let mut state = 0x0DDB_1A5E_5BAD_5EEDu64;
    let mut next = move |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n.max(1) as u64) as usize
    };
    let mut compared = 0;
    for text in scene_files() {
        let gaps = gaps(&text);
        for _ in 0..6 {
            let mut chosen: Vec<usize> = (0..1 + next(4)).map(|_| gaps[next(gaps.len())]).collect();
            chosen.sort_unstable();
            chosen.dedup();
            let mut commented = text.clone();
            for &at in chosen.iter().rev() {
                commented.insert_str(at, COMMENTS[next(2)]);
            }
            assert_eq!(
                diagnostics(&text, &[]),
                diagnostics(&commented, &COMMENTS),
                "{commented}"
            );
            compared += 1;
        }
    }
    assert!(compared >= 300, "{compared}");
}
