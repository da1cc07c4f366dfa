//! `rayq lsp`, driven in process as an editor drives it: initialize, open, change, requests,
//! shutdown, exit — with exact ranges and contents.

use std::thread::JoinHandle;

use lsp_server::{Connection, Message, Notification, Request, RequestId};
use serde_json::{Value, json};

struct Client {
    connection: Connection,
    server: Option<JoinHandle<()>>,
    next_id: i32,
    /// Notifications received while waiting for a response.
    notifications: Vec<Notification>,
}

const URI: &str = "file:///work/t.scene";

impl Client {
    /// A server started with these client capabilities (`general.positionEncodings`, say).
    fn start(capabilities: Value) -> Client {
        let (server, connection) = Connection::memory();
        let handle = std::thread::spawn(move || rayq::lsp::serve(&server).unwrap());
        let mut client = Client {
            connection,
            server: Some(handle),
            next_id: 0,
            notifications: Vec::new(),
        };
        let init = client.request(
            "initialize",
            json!({ "processId": null, "rootUri": null, "capabilities": capabilities }),
        );
        assert_eq!(init["serverInfo"]["name"], "rayq");
        client.notify("initialized", json!({}));
        client
    }

    fn notify(&self, method: &str, params: Value) {
        let n = Notification::new(method.to_string(), params);
        self.connection
            .sender
            .send(Message::Notification(n))
            .unwrap();
    }

    /// The response to a request: `Ok(result)` or `Err(message)`.
    fn try_request(&mut self, method: &str, params: Value) -> Result<Value, String> {
        self.next_id += 1;
        let id = RequestId::from(self.next_id);
        let request = Request::new(id.clone(), method.to_string(), params);
        self.connection
            .sender
            .send(Message::Request(request))
            .unwrap();
        loop {
            match self.connection.receiver.recv().unwrap() {
                Message::Response(r) if r.id == id => {
                    return r.response_result.map_err(|e| e.message);
                }
                Message::Notification(n) => self.notifications.push(n),
                other => panic!("unexpected {other:?}"),
            }
        }
    }

    fn request(&mut self, method: &str, params: Value) -> Value {
        self.try_request(method, params)
            .unwrap_or_else(|e| panic!("{method}: {e}"))
    }

    /// The next diagnostics published.
    fn diagnostics(&mut self) -> Value {
        if let Some(i) = self
            .notifications
            .iter()
            .position(|n| n.method == "textDocument/publishDiagnostics")
        {
            return self.notifications.remove(i).params;
        }
        match self.connection.receiver.recv().unwrap() {
            Message::Notification(n) if n.method == "textDocument/publishDiagnostics" => n.params,
            other => panic!("unexpected {other:?}"),
        }
    }

    fn open(&mut self, text: &str) -> Value {
        self.notify(
            "textDocument/didOpen",
            json!({ "textDocument": { "uri": URI, "languageId": "rayq", "version": 1, "text": text } }),
        );
        self.diagnostics()
    }

    fn change(&mut self, version: i32, text: &str) -> Value {
        self.notify(
            "textDocument/didChange",
            json!({ "textDocument": { "uri": URI, "version": version },
                    "contentChanges": [{ "text": text }] }),
        );
        self.diagnostics()
    }

    /// A request about a position in the document.
    fn at(&mut self, method: &str, line: u32, character: u32, extra: Value) -> Value {
        let mut params = json!({
            "textDocument": { "uri": URI },
            "position": { "line": line, "character": character },
        });
        if let (Some(p), Value::Object(extra)) = (params.as_object_mut(), extra) {
            p.extend(extra);
        }
        self.request(method, params)
    }

    fn stop(mut self) {
        assert_eq!(self.request("shutdown", Value::Null), Value::Null);
        self.notify("exit", Value::Null);
        self.server.take().unwrap().join().unwrap();
    }
}

fn default_client() -> Client {
    Client::start(json!({}))
}

/// The (line, character) of the `n`th occurrence of `needle` in `text`, in UTF-16 units.
fn find(text: &str, needle: &str, n: usize) -> (u32, u32) {
    let offset = text.match_indices(needle).nth(n).expect(needle).0;
    let before = &text[..offset];
    let line = before.matches('\n').count() as u32;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].encode_utf16().count() as u32)
}

fn range(start: (u32, u32), end: (u32, u32)) -> Value {
    json!({ "start": { "line": start.0, "character": start.1 },
            "end": { "line": end.0, "character": end.1 } })
}

const SCENE: &str = "\
camera { eye: (0, 1, -6), look_at: (0, 0, 0) }
light point { position: (2, 5, -3) }
material glass { diffuse: rgb(0.1), transparency: 0.9, ior: 1.5 }
let r = 2 * 0.25;
for i in 0..3 {
    let x = i - 1;
    sphere { center: (x, r, 0), radius: r, material: glass }
}
";

#[test]
fn diagnostics_are_those_of_check_with_utf16_ranges() {
    let mut client = default_client();
    // An emoji (2 UTF-16 units, 4 bytes) and a CJK character (1 unit, 3 bytes) before the typo.
    let text = "camera { eye: (0, 1, -6), look_at: (0, 0, 0) }\nlight point { position: (0, 5, 0) }\n\
                sphere { /* 😀中 */ center: (0, 0, 0), raduis: 1 }\n";
    let published = client.open(text);
    assert_eq!(published["uri"], URI);
    assert_eq!(published["version"], 1);
    let diagnostics = published["diagnostics"].as_array().unwrap();
    let (_, compiled) = rayq::compile_str("t.scene", text);
    let expected: Vec<&str> = compiled
        .diagnostics
        .iter()
        .map(|d| d.code.as_str())
        .collect();
    let codes: Vec<&str> = diagnostics
        .iter()
        .map(|d| d["code"].as_str().unwrap())
        .collect();
    assert_eq!(codes, expected);
    let typo = &diagnostics[0];
    assert_eq!(typo["code"], "rayq::check::unknown_property");
    assert_eq!(typo["source"], "rayq");
    assert_eq!(typo["severity"], 1);
    // "sphere { /* " is 12 units, "😀中" 3, " */ center: (0, 0, 0), " 23.
    assert_eq!(typo["range"], range((2, 38), (2, 44)));
    assert_eq!(
        typo["message"],
        "unknown property `raduis` in `sphere`: not a property of this block\nhelp: did you mean `radius`?"
    );
    // A change is checked again, and its version published.
    let published = client.change(2, SCENE);
    assert_eq!(published["version"], 2);
    assert_eq!(published["diagnostics"], json!([]));
    client.stop();
}

#[test]
fn utf8_positions_when_the_client_offers_them() {
    let mut client =
        Client::start(json!({ "general": { "positionEncodings": ["utf-8", "utf-16"] } }));
    let text = "// é😀\nsphere { center: (0, 0, 0), raduis: 1 }\n";
    let published = client.open(text);
    let typo = published["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["code"] == "rayq::check::unknown_property")
        .unwrap()
        .clone();
    assert_eq!(typo["range"], range((1, 28), (1, 34)));
    // Hover at a byte column: `center` starts at byte 9 of its line.
    let hover = client.at("textDocument/hover", 1, 10, json!({}));
    assert!(
        hover["contents"]["value"]
            .as_str()
            .unwrap()
            .starts_with("**center** in `sphere`")
    );
    client.stop();
}

#[test]
fn a_secondary_label_is_related_information() {
    let mut client = default_client();
    let text = "let a = 1;\nlet a = 2;\n";
    let published = client.open(text);
    let duplicate = published["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["code"] == "rayq::check::duplicate_variable")
        .unwrap()
        .clone();
    assert_eq!(duplicate["range"], range((1, 4), (1, 5)));
    let related = &duplicate["relatedInformation"][0];
    assert_eq!(related["location"]["uri"], URI);
    assert_eq!(related["location"]["range"], range((0, 4), (0, 5)));
    client.stop();
}

#[test]
fn hover_shows_schema_rows_values_materials_and_builtins() {
    let mut client = default_client();
    client.open(SCENE);
    let hover = |client: &mut Client, needle: &str, n: usize| {
        let (line, character) = find(SCENE, needle, n);
        let h = client.at("textDocument/hover", line, character + 1, json!({}));
        h["contents"]["value"].as_str().unwrap_or("").to_string()
    };
    let radius = hover(&mut client, "radius", 0);
    assert!(
        radius == "**radius** in `sphere`: a number, required, > 0, ≤ 1e18\n\nRadius.",
        "{radius}"
    );
    // 2 * 0.25, evaluated.
    assert_eq!(hover(&mut client, "r = ", 0), "```rayq\nr = 0.5\n```\nlet");
    // x = i - 1 over i = 0, 1, 2.
    assert_eq!(
        hover(&mut client, "x, r", 0),
        "```rayq\nx = -1 … 1 (3 values)\n```\nlet"
    );
    assert_eq!(
        hover(&mut client, "glass }", 0),
        "```rayq\nmaterial glass { diffuse: rgb(0.1), transparency: 0.9, ior: 1.5 }\n```"
    );
    let rgb = hover(&mut client, "rgb", 0);
    assert!(
        rgb.starts_with("```rayq\nrgb(v) or rgb(r, g, b)\n```\nA colour"),
        "{rgb}"
    );
    client.stop();
}

#[test]
fn definitions_references_and_rename() {
    let mut client = default_client();
    client.open(SCENE);
    // `r` used in the sphere: its definition is on line 3.
    let (line, character) = find(SCENE, "radius: r", 0);
    let definition = client.at("textDocument/definition", line, character + 8, json!({}));
    assert_eq!(definition["uri"], URI);
    assert_eq!(definition["range"], range((3, 4), (3, 5)));
    let references = client.at(
        "textDocument/references",
        3,
        4,
        json!({ "context": { "includeDeclaration": true } }),
    );
    let lines: Vec<(u64, u64)> = references
        .as_array()
        .unwrap()
        .iter()
        .map(|l| {
            (
                l["range"]["start"]["line"].as_u64().unwrap(),
                l["range"]["start"]["character"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(lines, [(3, 4), (6, 25), (6, 40)]);
    // The loop variable and the material.
    let (line, character) = find(SCENE, "i - 1", 0);
    let definition = client.at("textDocument/definition", line, character, json!({}));
    assert_eq!(definition["range"], range((4, 4), (4, 5)));
    let (line, character) = find(SCENE, "glass }", 0);
    let definition = client.at("textDocument/definition", line, character, json!({}));
    assert_eq!(definition["range"], range((2, 9), (2, 14)));
    // Rename the material everywhere.
    let edit = client.at(
        "textDocument/rename",
        2,
        10,
        json!({ "newName": "crystal" }),
    );
    let edits = edit["changes"][URI].as_array().unwrap();
    assert_eq!(edits.len(), 2);
    assert_eq!(edits[0]["range"], range((2, 9), (2, 14)));
    assert!(edits.iter().all(|e| e["newText"] == "crystal"));
    let prepared = client.at("textDocument/prepareRename", 3, 4, json!({}));
    assert_eq!(prepared, range((3, 4), (3, 5)));
    client.stop();
}

#[test]
fn rename_refuses_reserved_words_bad_names_and_collisions() {
    let mut client = default_client();
    client.open(SCENE);
    let mut refused = |new_name: &str| {
        let params = json!({
            "textDocument": { "uri": URI },
            "position": { "line": 3, "character": 4 },
            "newName": new_name,
        });
        client
            .try_request("textDocument/rename", params)
            .unwrap_err()
    };
    assert_eq!(
        refused("sphere"),
        "`sphere` is reserved: it cannot be a name"
    );
    assert_eq!(refused("sin"), "`sin` is reserved: it cannot be a name");
    assert!(refused("2r").starts_with("`2r` is not a name"));
    // `x` and `i` are visible where `r` is used; `glass` is a material used there.
    assert_eq!(
        refused("x"),
        "`x` is already a name here: renaming would mix them up"
    );
    assert_eq!(
        refused("i"),
        "`i` is already a name here: renaming would mix them up"
    );
    assert_eq!(
        refused("glass"),
        "`glass` is already a name here: renaming would mix them up"
    );
    client.stop();
}

fn labels(items: &Value) -> Vec<String> {
    let items = items.as_array().unwrap();
    items
        .iter()
        .map(|i| i["label"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn completion_follows_the_context() {
    let mut client = default_client();
    let text = "material glass { ior: 1.5 }\nlet k = 3;\nsphere { center: (0, 0, 0),  }\n\nlight \nsphere { radius: k, material:  }\nfor j in 0..2 { let z = 1; sphere { radius: j +  } }\n";
    client.open(text);
    // In a sphere with `center` set: the other properties, with type and default.
    let (line, character) = find(text, ",  }", 0);
    let items = client.at("textDocument/completion", line, character + 2, json!({}));
    assert_eq!(labels(&items), ["radius", "material"]);
    assert_eq!(items[0]["detail"], "a number, required");
    assert_eq!(items[1]["detail"], "a material");
    // After `light`: the kinds.
    let items = client.at("textDocument/completion", 4, 6, json!({}));
    assert_eq!(labels(&items), ["point", "spot", "directional"]);
    // At the top level: item keywords.
    let items = client.at("textDocument/completion", 3, 0, json!({}));
    let keywords = labels(&items);
    assert!(keywords.contains(&"sphere".to_string()) && keywords.contains(&"material".to_string()));
    // After `material:`: the materials and variables, nothing else.
    let (line, character) = find(text, "material:  }", 0);
    let items = client.at("textDocument/completion", line, character + 10, json!({}));
    assert_eq!(labels(&items), ["k", "glass"]);
    // In an expression inside a loop: visible variables, then `pi` and the builtins.
    let (line, character) = find(text, "j +  }", 0);
    let names = labels(&client.at("textDocument/completion", line, character + 4, json!({})));
    assert_eq!(&names[..4], ["j", "k", "z", "pi"]);
    assert!(names.contains(&"sqrt".to_string()) && !names.contains(&"glass".to_string()));
    client.stop();
}

#[test]
fn outline_is_hierarchical() {
    let mut client = default_client();
    client.open(SCENE);
    let symbols = client.request(
        "textDocument/documentSymbol",
        json!({ "textDocument": { "uri": URI } }),
    );
    let names: Vec<&str> = symbols
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["camera", "light point", "glass", "r", "for i"]);
    let for_loop = &symbols[4];
    assert_eq!(for_loop["range"], range((4, 0), (7, 1)));
    assert_eq!(for_loop["selectionRange"], range((4, 4), (4, 5)));
    let children: Vec<&str> = for_loop["children"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(children, ["x", "sphere"]);
    assert_eq!(for_loop["children"][1]["detail"], "(x, r, 0)");
    client.stop();
}

#[test]
fn semantic_tokens_classify_every_name() {
    let mut client = default_client();
    let text = "// hi\nlet a = sin(pi);\nsphere { radius: a }\n";
    client.open(text);
    let tokens = client.request(
        "textDocument/semanticTokens/full",
        json!({ "textDocument": { "uri": URI } }),
    );
    let data: Vec<u64> = tokens["data"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    // Decoded: (line, column, length, type, modifiers), types in the legend's order
    // (keyword 0, comment 1, number 2, operator 3, property 4, variable 5, parameter 6,
    // function 7, class 8, enumMember 9); modifiers declaration 1, defaultLibrary 2.
    let mut decoded = Vec::new();
    let (mut line, mut column) = (0, 0);
    for t in data.chunks(5) {
        if t[0] > 0 {
            column = 0;
        }
        line += t[0];
        column += t[1];
        decoded.push((line, column, t[2], t[3], t[4]));
    }
    assert_eq!(
        decoded,
        [
            (0, 0, 5, 1, 0),  // // hi
            (1, 0, 3, 0, 0),  // let
            (1, 4, 1, 5, 1),  // a, declared
            (1, 6, 1, 3, 0),  // =
            (1, 8, 3, 7, 2),  // sin
            (1, 12, 2, 5, 2), // pi
            (2, 0, 6, 0, 0),  // sphere
            (2, 9, 6, 4, 0),  // radius
            (2, 17, 1, 5, 0), // a
        ]
    );
    client.stop();
}

#[test]
fn formatting_and_quick_fixes() {
    let mut client = default_client();
    let text = "sphere{center:(0,0,0),raduis:1}\n";
    client.open(text);
    let edits = client.request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": URI }, "options": { "tabSize": 4, "insertSpaces": true } }),
    );
    assert_eq!(edits[0]["range"], range((0, 0), (1, 0)));
    assert_eq!(edits[0]["newText"], rayq::fmt::format(text).unwrap());
    let actions = client.request(
        "textDocument/codeAction",
        json!({ "textDocument": { "uri": URI }, "range": range((0, 24), (0, 24)),
                "context": { "diagnostics": [] } }),
    );
    let action = &actions[0];
    assert_eq!(action["title"], "replace `raduis` with `radius`");
    assert_eq!(action["kind"], "quickfix");
    let edit = &action["edit"]["changes"][URI][0];
    assert_eq!(edit["range"], range((0, 22), (0, 28)));
    assert_eq!(edit["newText"], "radius");
    client.stop();
}

#[test]
fn the_parsed_parts_of_a_broken_file_still_work() {
    let mut client = default_client();
    let text = "let a = 2;\nsphere { center: (0, 0 }\nsphere { radius: a }\n";
    let published = client.open(text);
    let codes: Vec<&str> = published["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["code"].as_str().unwrap())
        .collect();
    assert!(
        codes.iter().any(|c| c.starts_with("rayq::parse::")),
        "{codes:?}"
    );
    let hover = client.at("textDocument/hover", 2, 10, json!({}));
    assert!(
        hover["contents"]["value"]
            .as_str()
            .unwrap()
            .starts_with("**radius**")
    );
    let definition = client.at("textDocument/definition", 2, 17, json!({}));
    assert_eq!(definition["range"], range((0, 4), (0, 5)));
    // No formatting of a file with syntax errors.
    let edits = client.request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": URI }, "options": { "tabSize": 4, "insertSpaces": true } }),
    );
    assert_eq!(edits, Value::Null);
    client.stop();
}

#[test]
fn completion_in_half_typed_text() {
    let mut client = default_client();
    // The user is typing: the sphere is not closed, and the inline material is half written.
    let text = "material glass { ior: 1.5 }\nsphere { center: (0, 0, 0), material: { diffuse: rgb(1), spec\n";
    let published = client.open(text);
    assert!(!published["diagnostics"].as_array().unwrap().is_empty());
    let (line, character) = find(text, "spec", 0);
    let names = labels(&client.at("textDocument/completion", line, character + 4, json!({})));
    // A material's properties, less `diffuse`, which is set; the client filters by the prefix.
    assert!(names.contains(&"specular".to_string()), "{names:?}");
    assert!(!names.contains(&"diffuse".to_string()) && !names.contains(&"radius".to_string()));
    // Inside a comment, nothing.
    let text = "// sphere { rad\n";
    client.change(2, text);
    assert_eq!(
        client.at("textDocument/completion", 0, 14, json!({})),
        json!([])
    );
    client.stop();
}
