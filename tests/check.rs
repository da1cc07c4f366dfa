//! The front end on files: bundled scenes check clean; every malformed file in
//! tests/malformed/ gives the diagnostic its header names, at the line and column it names,
//! rendered as the snapshot shows.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use rayq::diag::{Code, Severity, Style, render_all_human, render_human, render_json};
use rayq::source::Source;
use rayq::{CompileOptions, compile};

fn files_in(dir: &str, ext: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    files.sort();
    files
}

fn load(path: &Path) -> Source {
    let bytes = std::fs::read(path).unwrap();
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    Source::from_bytes(name, bytes).unwrap()
}

#[test]
fn bundled_scenes_check_clean() {
    let mut checked = 0;
    for dir in ["scenes", "scenes/hard"] {
        if !Path::new(env!("CARGO_MANIFEST_DIR")).join(dir).exists() {
            continue;
        }
        for path in files_in(dir, "scene") {
            let source = load(&path);
            let compiled = compile(&source, &CompileOptions::default());
            let all = render_all_human(&compiled.diagnostics, &source, Style::Plain);
            assert!(compiled.scene.is_some(), "{}:\n{all}", path.display());
            // Clean, but for warnings a hard case names as its point (`// expect-warning:`).
            let mut expected: Vec<&str> = source
                .text()
                .lines()
                .filter_map(|l| l.strip_prefix("// expect-warning: "))
                .collect();
            let mut found: Vec<&str> = compiled
                .diagnostics
                .iter()
                .map(|d| d.code.as_str())
                .collect();
            expected.sort();
            found.sort();
            assert_eq!(found, expected, "{} is not clean:\n{all}", path.display());
            checked += 1;
        }
    }
    assert!(checked >= 2);
}

/// `// expect: rayq::check::unknown_property 3:12` lines at the top of a malformed file.
fn expectations(text: &str) -> Vec<(String, usize, usize)> {
    text.lines()
        .take_while(|l| l.starts_with("//"))
        .filter_map(|l| l.strip_prefix("// expect: "))
        .map(|rest| {
            let (code, at) = rest.trim().split_once(' ').expect("`CODE LINE:COL`");
            let (line, col) = at.split_once(':').expect("LINE:COL");
            (
                code.to_string(),
                line.parse().unwrap(),
                col.parse().unwrap(),
            )
        })
        .collect()
}

/// The default options, but for `// max-steps: N` or `// max-materials: N` lines at the top: a
/// file can reach those limits without taking seconds to check.
fn options_of(text: &str) -> CompileOptions {
    let mut options = CompileOptions::default();
    for line in text.lines().take_while(|l| l.starts_with("//")) {
        let Some((key, n)) = line.trim_start_matches("// ").split_once(": ") else {
            continue;
        };
        let limit = match key {
            "max-steps" => &mut options.limits.max_steps,
            "max-materials" => &mut options.limits.max_materials,
            _ => continue,
        };
        *limit = n.trim().parse().expect("a number");
    }
    options
}

#[test]
fn malformed_files_give_their_diagnostics() {
    let files = files_in("tests/malformed", "scene");
    assert!(files.len() >= 30, "only {} malformed files", files.len());
    let mut covered = BTreeSet::new();
    for path in &files {
        let source = load(path);
        let expected = expectations(source.text());
        assert!(
            !expected.is_empty(),
            "{}: no `// expect:` line",
            path.display()
        );
        let compiled = compile(&source, &options_of(source.text()));
        let diags: Vec<_> = compiled.diagnostics.iter().collect();
        for (code, line, col) in &expected {
            let found = diags.iter().any(|d| {
                d.code.as_str() == code
                    && d.primary_span().map(|s| source.line_col(s.start as usize))
                        == Some((*line, *col))
            });
            let all: Vec<String> = diags
                .iter()
                .map(|d| {
                    let at = d.primary_span().map(|s| source.line_col(s.start as usize));
                    format!("{} at {:?}", d.code, at)
                })
                .collect();
            assert!(
                found,
                "{}: no {code} at {line}:{col}; found {all:?}",
                path.display()
            );
            covered.insert(code.clone());
        }
        // A file whose problems are all warnings still renders.
        if diags.iter().all(|d| d.severity == Severity::Warning) {
            let mut scene = compiled.scene.clone().expect("only warnings: a scene");
            (scene.settings.width, scene.settings.height) = (8, 6);
            let image = rayq::render::render_image(&scene, &Default::default())
                .unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
            assert_eq!((image.width, image.height), (8, 6));
        }
        let rendered = format!(
            "{}\n---\n{}",
            source.text().replace('\u{FFFD}', "?"),
            render_all_human(&compiled.diagnostics, &source, Style::Plain)
        );
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        insta::with_settings!({
            snapshot_path => "snapshots/malformed",
            prepend_module_to_snapshot => false,
            omit_expression => true,
        }, {
            insta::assert_snapshot!(name, rendered);
        });
    }
    // Every code a scene file can produce has a malformed file of its own.
    // The NFF reader's codes come from `.nff` files, whose snapshots are in tests/nff.rs.
    let uncoverable = [
        "rayq::io::file_too_large",
        "rayq::io::out_of_memory",
        "rayq::nff::unsupported",
        "rayq::nff::malformed",
        "rayq::nff::polygon_as_plane",
    ];
    let missing: Vec<&str> = Code::ALL
        .iter()
        .map(|c| c.as_str())
        .filter(|c| !covered.contains(*c) && !uncoverable.contains(c))
        .collect();
    assert!(missing.is_empty(), "no malformed file for {missing:?}");
}

#[test]
fn json_lines_parse_back() {
    let text = "sphere { center: (0, 0, 0), raduis: 1 }\nlight pointt { }\n";
    let source = Source::new("j.scene", text);
    let compiled = compile(&source, &CompileOptions::default());
    let lines: Vec<String> = compiled
        .diagnostics
        .iter()
        .map(|d| render_json(d, &source))
        .collect();
    assert_eq!(lines.len(), 2);
    let first = parse_json(&lines[0]);
    assert_eq!(first.get("file").unwrap(), &Json::Str("j.scene".into()));
    assert_eq!(first.get("severity").unwrap(), &Json::Str("error".into()));
    assert_eq!(
        first.get("code").unwrap(),
        &Json::Str("rayq::check::unknown_property".into())
    );
    assert_eq!(
        first.get("help").unwrap(),
        &Json::Str("did you mean `radius`?".into())
    );
    let Json::Arr(labels) = first.get("labels").unwrap() else {
        panic!("labels is not an array")
    };
    let Json::Obj(label) = &labels[0] else {
        panic!()
    };
    let field = |k: &str| label.iter().find(|(key, _)| key == k).unwrap().1.clone();
    // `raduis` starts at byte 28 of line 1, column 29.
    assert_eq!(field("offset"), Json::Num(28.0));
    assert_eq!(field("length"), Json::Num(6.0));
    assert_eq!(field("line"), Json::Num(1.0));
    assert_eq!(field("column"), Json::Num(29.0));
    let second = parse_json(&lines[1]);
    let Json::Arr(labels) = second.get("labels").unwrap() else {
        panic!()
    };
    let Json::Obj(label) = &labels[0] else {
        panic!()
    };
    let line = label.iter().find(|(k, _)| k == "line").unwrap();
    assert_eq!(line.1, Json::Num(2.0));
}

/// A small JSON reader, so the test checks the output is JSON by another route than the
/// code that wrote it.
#[derive(Clone, Debug, PartialEq)]
enum Json {
    Null,
    Bool(bool),
    Num(f64),
    Str(String),
    Arr(Vec<Json>),
    Obj(Vec<(String, Json)>),
}

impl Json {
    fn get(&self, key: &str) -> Option<&Json> {
        match self {
            Json::Obj(fields) => fields.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }
}

fn parse_json(text: &str) -> Json {
    let mut chars = text.chars().peekable();
    let value = json_value(&mut chars);
    assert!(chars.next().is_none(), "trailing text in {text}");
    value
}

fn json_value(it: &mut std::iter::Peekable<std::str::Chars<'_>>) -> Json {
    match it.peek().copied() {
        Some('{') => {
            it.next();
            let mut fields = Vec::new();
            if it.peek() == Some(&'}') {
                it.next();
                return Json::Obj(fields);
            }
            loop {
                let Json::Str(key) = json_value(it) else {
                    panic!("key")
                };
                assert_eq!(it.next(), Some(':'));
                fields.push((key, json_value(it)));
                match it.next() {
                    Some(',') => continue,
                    Some('}') => return Json::Obj(fields),
                    other => panic!("unexpected {other:?}"),
                }
            }
        }
        Some('[') => {
            it.next();
            let mut items = Vec::new();
            if it.peek() == Some(&']') {
                it.next();
                return Json::Arr(items);
            }
            loop {
                items.push(json_value(it));
                match it.next() {
                    Some(',') => continue,
                    Some(']') => return Json::Arr(items),
                    other => panic!("unexpected {other:?}"),
                }
            }
        }
        Some('"') => {
            it.next();
            let mut s = String::new();
            loop {
                match it.next().expect("unterminated string") {
                    '"' => return Json::Str(s),
                    '\\' => match it.next().unwrap() {
                        'n' => s.push('\n'),
                        't' => s.push('\t'),
                        'r' => s.push('\r'),
                        'u' => {
                            let hex: String = (0..4).map(|_| it.next().unwrap()).collect();
                            s.push(char::from_u32(u32::from_str_radix(&hex, 16).unwrap()).unwrap());
                        }
                        c => s.push(c),
                    },
                    c => {
                        assert!(c as u32 >= 0x20, "raw control character in string");
                        s.push(c)
                    }
                }
            }
        }
        Some('t') => {
            for c in "true".chars() {
                assert_eq!(it.next(), Some(c));
            }
            Json::Bool(true)
        }
        Some('f') => {
            for c in "false".chars() {
                assert_eq!(it.next(), Some(c));
            }
            Json::Bool(false)
        }
        Some('n') => {
            for c in "null".chars() {
                assert_eq!(it.next(), Some(c));
            }
            Json::Null
        }
        _ => {
            let mut s = String::new();
            while let Some(&c) = it.peek() {
                if c.is_ascii_digit() || c == '-' || c == '.' || c == 'e' || c == '+' {
                    s.push(c);
                    it.next();
                } else {
                    break;
                }
            }
            Json::Num(s.parse().unwrap_or_else(|_| panic!("bad number {s:?}")))
        }
    }
}

/// The line and column miette's header shows for a rendered diagnostic: `[name:L:C]`.
fn header_position(rendered: &str) -> (usize, usize) {
    let at = rendered.find("─[").expect("a header") + "─[".len();
    let inside = &rendered[at..at + rendered[at..].find(']').unwrap()];
    let mut parts = inside.rsplitn(3, ':');
    let column = parts.next().unwrap().parse().unwrap();
    let line = parts.next().unwrap().parse().unwrap();
    (line, column)
}

/// One convention for positions: lines end at LF, CRLF or a lone CR; columns count characters.
/// The human report and JSON agree, on long lines too. Expected positions counted by hand.
#[test]
fn human_and_json_positions_agree() {
    let long = format!(
        "{}sphere {{ center: (0, 0, 0), radius: 0 }}",
        " ".repeat(5000)
    );
    let cases: Vec<(String, (usize, usize))> = vec![
        // `/*é*/` is 5 characters (6 bytes), then 34 characters up to the `0`.
        ("/*é*/sphere { center: (0,0,0), radius: 0 }".into(), (1, 40)),
        // A lone CR ends line 1.
        (
            "light point { }\rsphere { center: (0,0,0), radius: 0 }".into(),
            (2, 35),
        ),
        (
            "light point { }\r\nsphere { center: (0,0,0), radius: 0 }".into(),
            (2, 35),
        ),
        // A tab is one column.
        ("\tsphere { center: (0,0,0), radius: 0 }".into(), (1, 36)),
        // Past 4 KB of line (5000 spaces, then 36 characters up to the `0`): the header shows
        // the label, not the start of the clipped piece.
        (long.clone(), (1, 5037)),
        ("😀😀 sphere { center: (0,0,0), radius: 0 }".into(), (1, 38)),
    ];
    for (text, expected) in cases {
        let source = Source::new("p.scene", text.as_str());
        let compiled = compile(&source, &CompileOptions::default());
        let diag = compiled
            .diagnostics
            .iter()
            .find(|d| d.code == Code::OutOfRange)
            .expect("radius: 0 is out of range");
        let json = parse_json(&render_json(diag, &source));
        let Some(Json::Arr(labels)) = json.get("labels") else {
            panic!()
        };
        let number = |key: &str| match labels[0].get(key) {
            Some(Json::Num(n)) => *n as usize,
            other => panic!("{key}: {other:?}"),
        };
        let from_json = (number("line"), number("column"));
        let human = render_human(diag, &source, Style::Plain);
        assert_eq!(from_json, expected, "{text:?}");
        assert_eq!(header_position(&human), expected, "{human}");
    }
}

/// Under the diagnostic cap, the errors shown are the first in the file and each still has its
/// suggestion; suggestions for the ones not shown are not worked out (each scans every name).
#[test]
fn shown_mistakes_keep_their_suggestions_under_the_cap() {
    let mut text = String::from("camera { eye: (0, 0, -5), look_at: (0, 0, 0) }\n");
    text.push_str("light point { position: (5, 5, -5) }\n");
    for i in 0..8 {
        text.push_str(&format!("material shiny{i} {{ diffuse: rgb(0.5) }}\n"));
    }
    for i in 0..8 {
        text.push_str(&format!(
            "sphere {{ center: ({i}, 0, 0), radius: 0.4, material: shinny{i} }}\n"
        ));
    }
    let source = Source::new("typos.scene", text);
    let options = CompileOptions {
        cap: 3,
        ..CompileOptions::default()
    };
    let compiled = compile(&source, &options);
    let errors: Vec<_> = compiled
        .diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .collect();
    assert_eq!(errors.len(), 3);
    for (i, e) in errors.iter().enumerate() {
        assert!(e.message.contains(&format!("shinny{i}")), "{}", e.message);
        let help = e.help.as_deref().unwrap_or_default();
        assert!(help.contains(&format!("shiny{i}")), "{help}");
    }
}
