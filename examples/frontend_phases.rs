//! Times the front-end phases separately on a generated scene (a profiling aid).
//! `cargo run --release --example frontend_phases -- FILE [lex|parse|compile] [RUNS]`
//!
//! With a phase, runs only that phase (for `valgrind --tool=callgrind`): `lex` runs the plain
//! path's lexer over the whole file, `parse` the parser (fast path and plain path), `compile`
//! everything.

use std::time::Instant;

fn lex(text: &str) -> usize {
    let mut lexer = rayq::syntax::lexer::Lexer::new(text, 0);
    let mut n = 0usize;
    while lexer.next_token(&mut |_| {}).is_some() {
        n += 1;
    }
    n
}

fn parse(text: &str) -> usize {
    let mut items = 0usize;
    let mut trivia = rayq::syntax::Trivia::default();
    rayq::syntax::parse_items(text, &mut |_| {}, &mut trivia, |_| items += 1);
    items
}

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("FILE");
    let phase = args.next();
    let runs: usize = args.next().and_then(|r| r.parse().ok()).unwrap_or(3);
    let text = std::fs::read_to_string(path).unwrap();
    let source = rayq::source::Source::new("f", text.clone());
    let mb = text.len() as f64 / 1e6;
    if let Some(phase) = phase {
        for _ in 0..runs {
            let t = Instant::now();
            let what = match phase.as_str() {
                "lex" => lex(&text),
                "parse" => parse(&text),
                _ => {
                    let c = rayq::compile(&source, &rayq::CompileOptions::default());
                    usize::from(c.scene.is_some())
                }
            };
            let s = t.elapsed().as_secs_f64();
            println!("{phase}: {:.1} ms ({:.0} MB/s) -> {what}", s * 1e3, mb / s);
        }
        return;
    }
    for _ in 0..runs {
        let t = Instant::now();
        let n = lex(&text);
        let lex = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let items = parse(&text);
        let parse = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let c = rayq::compile(&source, &rayq::CompileOptions::default());
        let all = t.elapsed().as_secs_f64();
        println!(
            "{n} tokens; lex {:.1} ms ({:.0} MB/s); lex+parse {:.1} ms; compile {:.1} ms ({:.0} MB/s) items {items} ok {}",
            lex * 1e3,
            mb / lex,
            parse * 1e3,
            all * 1e3,
            mb / all,
            c.scene.is_some()
        );
    }
}
