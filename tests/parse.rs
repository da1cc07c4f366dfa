//! The parser on every construct of the language, and its recovery from broken input.

use rayq::diag::{Code, Diag};
use rayq::source::Span;
use rayq::syntax::ast::{BinOp, BlockKind, ExprKind, Item, ItemKind};

/// The items and the syntax diagnostics of a source.
fn parse(src: &str) -> (Vec<Item<'_>>, Vec<Diag>) {
    let parsed = rayq::syntax::parse(src);
    let diags = parsed.errors.iter().map(|e| e.diag()).collect();
    (parsed.items, diags)
}

fn items(src: &str) -> Vec<Item<'_>> {
    let (items, diags) = parse(src);
    assert!(diags.is_empty(), "{src}: {diags:#?}");
    items
}

fn codes(src: &str) -> Vec<Code> {
    parse(src).1.iter().map(|d| d.code).collect()
}

#[test]
fn blocks_with_and_without_commas() {
    let parsed = items("sphere { center: (0, 1, 2) radius: 1, material: glass, }");
    let ItemKind::Block(block) = &parsed[0].kind else {
        panic!()
    };
    assert_eq!(block.kind, BlockKind::Sphere);
    let names: Vec<&str> = block.properties.iter().map(|p| p.name.name).collect();
    assert_eq!(names, ["center", "radius", "material"]);
    assert!(matches!(block.properties[0].value.kind, ExprKind::Tuple(ref v) if v.len() == 3));
    assert!(matches!(
        block.properties[2].value.kind,
        ExprKind::Name("glass")
    ));
}

#[test]
fn every_item_keyword() {
    let src = "render { width: 8 } camera { eye: (0,0,-1), look_at: (0,0,0) } \
               material m { diffuse: #ff0000 } light spot { cutoff: 20 } \
               plane { normal: (0,1,0) } sphere { center: (0,0,0), radius: 1 } \
               let r = 2; for i in 0..3 { sphere { center: (i,0,0), radius: r } }";
    let parsed = items(src);
    assert_eq!(parsed.len(), 8);
    assert!(matches!(&parsed[0].kind, ItemKind::Block(b) if b.kind == BlockKind::Render));
    assert!(matches!(&parsed[1].kind, ItemKind::Block(b) if b.kind == BlockKind::Camera));
    assert!(matches!(&parsed[2].kind, ItemKind::Material { name, .. } if name.name == "m"));
    assert!(matches!(&parsed[3].kind, ItemKind::Light { kind, .. } if kind.name == "spot"));
    assert!(matches!(&parsed[4].kind, ItemKind::Block(b) if b.kind == BlockKind::Plane));
    assert!(matches!(&parsed[5].kind, ItemKind::Block(b) if b.kind == BlockKind::Sphere));
    assert!(matches!(&parsed[6].kind, ItemKind::Let { name, .. } if name.name == "r"));
    let ItemKind::For(f) = &parsed[7].kind else {
        panic!()
    };
    assert_eq!(f.var.name, "i");
    assert_eq!(f.body.len(), 1);
}

#[test]
fn precedence_and_associativity() {
    let parsed = items("let x = 1 - 2 - 3 * -4 / 5;");
    let ItemKind::Let { value, .. } = &parsed[0].kind else {
        panic!()
    };
    // ((1 - 2) - ((3 * -4) / 5))
    let ExprKind::Binary(BinOp::Sub, _, ops) = &value.kind else {
        panic!()
    };
    assert!(matches!(&ops[0].kind, ExprKind::Binary(BinOp::Sub, _, _)));
    let ExprKind::Binary(BinOp::Div, _, div) = &ops[1].kind else {
        panic!()
    };
    let ExprKind::Binary(BinOp::Mul, _, mul) = &div[0].kind else {
        panic!()
    };
    // A negative literal is one number node spanning its sign.
    assert_eq!(mul[1].kind, ExprKind::Number(-4.0));
    assert_eq!(mul[1].span, Span::new(20, 22));
    // A negated name stays a negation.
    let parsed = items("let y = -x;");
    let ItemKind::Let { value, .. } = &parsed[0].kind else {
        panic!()
    };
    assert!(matches!(&value.kind, ExprKind::Neg(_)));
}

#[test]
fn calls_parens_literals() {
    let parsed = items("let c = rgb(0.5) * mix(#000000, rgb(1, 1, 1), (0.25)) + rgb(-(1));");
    assert_eq!(parsed.len(), 1);
    let parsed = items("let b = true; let f = false; render { epsilon: auto }");
    assert_eq!(parsed.len(), 3);
}

#[test]
fn spans_are_byte_ranges() {
    let src = "let abc = 12.5;";
    let parsed = items(src);
    let ItemKind::Let { name, value } = &parsed[0].kind else {
        panic!()
    };
    assert_eq!(
        &src[name.span.start as usize..name.span.end as usize],
        "abc"
    );
    assert_eq!(
        &src[value.span.start as usize..value.span.end as usize],
        "12.5"
    );
    assert_eq!(parsed[0].span.len(), src.len());
}

#[test]
fn material_is_also_a_property_name() {
    let parsed = items("sphere { material: m, center: (0,0,0), radius: 1 }");
    let ItemKind::Block(b) = &parsed[0].kind else {
        panic!()
    };
    assert_eq!(b.properties[0].name.name, "material");
}

#[test]
fn recovers_at_the_next_item_keyword() {
    let (parsed, diags) = parse("sphere { radius 1 }\nplane { normal: (0,1,0) }\nlight point { }");
    assert_eq!(diags.len(), 1);
    assert_eq!(diags[0].code, Code::UnexpectedToken);
    assert_eq!(parsed.len(), 3);
}

#[test]
fn unclosed_block_is_closed_at_the_next_item() {
    let src = "sphere { center: (0,0,0), radius: 1\nsphere { center: (1,0,0), radius: 1 }";
    let (parsed, diags) = parse(src);
    assert_eq!(
        diags.iter().map(|d| d.code).collect::<Vec<_>>(),
        [Code::UnclosedBlock]
    );
    // Both spheres survive, with their properties.
    assert_eq!(parsed.len(), 2);
    let ItemKind::Block(b) = &parsed[0].kind else {
        panic!()
    };
    assert_eq!(b.properties.len(), 2);
    // Primary label on the `{`, secondary on the next `sphere`.
    assert_eq!(diags[0].labels[0].span.start, 7);
    assert_eq!(
        diags[0].labels[1].span.start as usize,
        src.rfind("sphere").unwrap()
    );
}

#[test]
fn reports_every_syntax_error() {
    let src = "sphere { radius 1 }\nplane { normal (0,1,0) }\nlet = 3;\nfor i 0..2 { }\n";
    assert_eq!(codes(src).len(), 4);
}

#[test]
fn missing_semicolon_keeps_the_binding() {
    let (parsed, diags) = parse("let r = 2\nsphere { center: (0,0,0), radius: r }");
    assert_eq!(diags.len(), 1);
    assert!(matches!(parsed[0].kind, ItemKind::Let { .. }));
    assert_eq!(parsed.len(), 2);
}

#[test]
fn stray_closing_brace() {
    assert_eq!(codes("} sphere { }"), [Code::UnmatchedBrace]);
}

#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    let fine = format!("let x = {}1{};", "(".repeat(200), ")".repeat(200));
    assert!(parse(&fine).1.is_empty(), "parentheses alone add no depth");
    let deep = format!("let x = {}1{};", "(".repeat(100_000), ")".repeat(100_000));
    assert_eq!(codes(&deep), [Code::NestedTooDeeply]);
    let chain = format!("let x = 1{};", " + 1".repeat(100_000));
    assert_eq!(codes(&chain), [Code::NestedTooDeeply]);
    let neg = format!("let x = {}1;", "-".repeat(100_000));
    assert_eq!(codes(&neg), [Code::NestedTooDeeply]);
    let calls = format!("let x = {}1{};", "abs(".repeat(10_000), ")".repeat(10_000));
    assert_eq!(codes(&calls), [Code::NestedTooDeeply]);
    let loops = format!("{}{}", "for i in 0..1 { ".repeat(1000), "}".repeat(1000));
    assert_eq!(codes(&loops), [Code::NestedTooDeeply]);
}

#[test]
fn unclosed_nesting_does_not_grow_the_parser_stack() {
    // 20 MB of openers: each would be a parser stack entry of ~100 bytes without the limits.
    for opener in ["(", "{", "-", "for i in 0..1 {"] {
        let text = format!("let x = {}", opener.repeat(20_000_000 / opener.len()));
        let (items, diags) = parse(&text);
        assert!(items.len() <= 2);
        assert!(
            diags.iter().any(|d| d.code == Code::NestedTooDeeply),
            "{opener}"
        );
        assert!(diags.len() <= 4, "{opener}: {diags:#?}");
    }
}

#[test]
fn garbage_at_the_top_level() {
    let (parsed, diags) = parse("sphre { }");
    assert!(parsed.iter().all(|i| matches!(i.kind, ItemKind::Error)));
    assert_eq!(diags[0].code, Code::UnexpectedToken);
    assert_eq!(diags[0].help.as_deref(), Some("did you mean `sphere`?"));
}
