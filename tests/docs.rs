//! docs/language.md says what the code does: every block's table has a row per property with its
//! type, whether it is required, and a default that — written into a scene — gives the scene the
//! default gives; every diagnostic code and every builtin is documented.

use std::collections::BTreeSet;

use rayq::check::eval::BUILTINS;
use rayq::check::schema::{self, Schema};
use rayq::check::value::Type;
use rayq::diag::Code;
use rayq::scene::Scene;

fn docs() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/language.md")).unwrap()
}

/// The rows of the property table under the heading `### `heading``: name, type, default.
fn table(docs: &str, heading: &str) -> Vec<(String, String, String)> {
    let start = docs
        .find(&format!("### `{heading}`"))
        .unwrap_or_else(|| panic!("no section for `{heading}`"));
    docs[start..]
        .lines()
        .skip(1)
        .take_while(|l| !l.starts_with("### ") && !l.starts_with("## "))
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (
                cells[1].trim_matches('`').to_string(),
                cells[2].to_string(),
                cells[3].to_string(),
            )
        })
        .collect()
}

fn type_word(ty: Type) -> &'static str {
    match ty {
        Type::Number => "number",
        Type::Integer => "whole number",
        Type::Vector => "vector",
        Type::Color => "colour",
        Type::Bool => "boolean",
        Type::Material => "material name",
        Type::NumberOrAuto => "number or `auto`",
        Type::Auto => "`auto`",
        Type::List => "list",
    }
}

fn scene(text: &str) -> Scene {
    let (_, compiled) = rayq::compile_str("d.scene", text);
    compiled.scene.unwrap_or_else(|| {
        panic!(
            "{text}: {:?}",
            compiled.diagnostics.iter().collect::<Vec<_>>()
        )
    })
}

/// A scene with the block `{head} {{ {props} }}` and what it needs around it.
fn with_block(heading: &str, props: &str) -> String {
    let objects =
        "light point { position: (0, 9, 0) }\ncamera { eye: (0, 0, -5), look_at: (0, 0, 0) }\n";
    match heading {
        "render" => format!("render {{ {props} }}\n{objects}"),
        "camera" => format!(
            "camera {{ eye: (0, 0, -5), look_at: (0, 0, 1) {props} }}\nlight point {{ }}\nsphere {{ center: (0, 0, 9), radius: 1 }}"
        ),
        "material NAME" => format!(
            "material m {{ {props} }}\n{objects}sphere {{ center: (0, 0, 0), radius: 1, material: m }}"
        ),
        light if light.starts_with("light") => format!("{light} {{ {props} }}\n{objects}"),
        "plane" => format!("plane {{ normal: (0, 1, 0) {props} }}\n{objects}"),
        other => panic!("no scene for {other}"),
    }
}

#[test]
fn every_property_is_documented_as_the_code_has_it() {
    let docs = docs();
    let blocks: [(&str, Schema); 8] = [
        ("render", schema::RENDER),
        ("camera", schema::CAMERA),
        ("material NAME", schema::MATERIAL),
        ("light point", schema::POINT_LIGHT),
        ("light spot", schema::SPOT_LIGHT),
        ("light directional", schema::DIRECTIONAL_LIGHT),
        ("sphere", schema::SPHERE),
        ("plane", schema::PLANE),
    ];
    let mut defaults_checked = 0;
    for (heading, schema) in blocks {
        let rows = table(&docs, heading);
        let documented: BTreeSet<&str> = rows.iter().map(|(n, _, _)| n.as_str()).collect();
        let declared: BTreeSet<&str> = schema.props.iter().map(|p| p.name).collect();
        assert_eq!(documented, declared, "properties of `{heading}`");
        for (name, ty, default) in &rows {
            let prop = schema.props[schema.slot(name).unwrap()];
            assert_eq!(ty, type_word(prop.ty), "type of `{heading}.{name}`");
            assert_eq!(
                default == "**required**",
                prop.required,
                "`{heading}.{name}`"
            );
            // A default written as a value must mean what leaving the property out means.
            if let Some(value) = default.strip_prefix('`').and_then(|d| d.strip_suffix('`')) {
                let given = scene(&with_block(heading, &format!("{name}: {value}")));
                let unset = scene(&with_block(heading, ""));
                assert_eq!(
                    given, unset,
                    "default of `{heading}.{name}` is documented as {value}"
                );
                defaults_checked += 1;
            }
        }
    }
    assert!(defaults_checked >= 40, "{defaults_checked}");
}

#[test]
fn every_code_and_builtin_is_documented() {
    let docs = docs();
    for code in Code::ALL {
        assert!(
            docs.contains(&format!("| `{code}` |")),
            "{code} is not in the codes table"
        );
    }
    for builtin in BUILTINS {
        assert!(
            docs.contains(&format!("| `{}(", builtin.name))
                || docs.contains(&format!(", `{}(", builtin.name)),
            "{} is not in the functions table",
            builtin.name
        );
    }
}
