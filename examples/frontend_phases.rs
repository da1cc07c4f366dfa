//! Times the front-end phases separately on a generated scene (a profiling aid).
//! `cargo run --release --example frontend_phases -- FILE`

use std::time::Instant;

fn main() {
    let path = std::env::args().nth(1).expect("FILE");
    let text = std::fs::read_to_string(path).unwrap();
    let mb = text.len() as f64 / 1e6;
    for _ in 0..3 {
        let t = Instant::now();
        let mut lexer = rayq::syntax::lexer::Lexer::new(&text);
        let mut n = 0usize;
        while lexer.next_token(&mut |_| {}).is_some() {
            n += 1;
        }
        let lex = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut diags = rayq::diag::Diagnostics::default();
        let mut items = 0usize;
        rayq::syntax::parse_items(&text, &mut diags, |chunk| items += chunk.len());
        let parse = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let source = rayq::source::Source::new("f", text.clone());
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
