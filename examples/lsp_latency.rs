//! How long `rayq lsp` takes from a change to its diagnostics, driven in process as an editor
//! drives it: `cargo run --release --example lsp_latency [-- ROUNDS]`. For model1 and for the
//! 100,000-sphere benchmark file, each round sends a full-text `didChange` (the text with a
//! comment appended, so each version differs) and waits for `publishDiagnostics`; prints the
//! median, fastest and slowest. Also times a hover and a full semantic-tokens request.

#[path = "../benches/common/mod.rs"]
mod common;

use std::time::{Duration, Instant};

use lsp_server::{Connection, Message, Notification, Request, RequestId};
use serde_json::{Value, json};

const URI: &str = "file:///bench/scene.scene";

fn notify(client: &Connection, method: &str, params: Value) {
    let n = Notification::new(method.to_string(), params);
    client.sender.send(Message::Notification(n)).unwrap();
}

fn wait_for_diagnostics(client: &Connection) -> Value {
    loop {
        if let Message::Notification(n) = client.receiver.recv().unwrap()
            && n.method == "textDocument/publishDiagnostics"
        {
            return n.params;
        }
    }
}

fn request(client: &Connection, id: i32, method: &str, params: Value) -> Value {
    let id = RequestId::from(id);
    let r = Request::new(id.clone(), method.to_string(), params);
    client.sender.send(Message::Request(r)).unwrap();
    loop {
        if let Message::Response(r) = client.receiver.recv().unwrap()
            && r.id == id
        {
            return r.response_result.unwrap();
        }
    }
}

fn summary(name: &str, what: &str, mut times: Vec<Duration>) {
    times.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!(
        "{name:>14} {what:<16} median {:8.2} ms   fastest {:8.2} ms   slowest {:8.2} ms   ({} rounds)",
        ms(times[times.len() / 2]),
        ms(times[0]),
        ms(times[times.len() - 1]),
        times.len()
    );
}

fn measure(name: &str, text: &str, rounds: usize) {
    let (server, client) = Connection::memory();
    let handle = std::thread::spawn(move || rayq::lsp::serve(&server).unwrap());
    request(&client, 1, "initialize", json!({ "capabilities": {} }));
    notify(&client, "initialized", json!({}));
    notify(
        &client,
        "textDocument/didOpen",
        json!({ "textDocument": { "uri": URI, "languageId": "rayq", "version": 0, "text": text } }),
    );
    wait_for_diagnostics(&client);
    let mut changes = Vec::new();
    for round in 1..=rounds {
        let edited = format!("{text}// edit {round}\n");
        let start = Instant::now();
        notify(
            &client,
            "textDocument/didChange",
            json!({ "textDocument": { "uri": URI, "version": round },
                    "contentChanges": [{ "text": edited }] }),
        );
        let published = wait_for_diagnostics(&client);
        changes.push(start.elapsed());
        assert_eq!(published["version"], round);
    }
    summary(name, "change→diagnostics", changes);
    let mut hovers = Vec::new();
    let mut tokens = Vec::new();
    for round in 0..rounds {
        let start = Instant::now();
        request(
            &client,
            100 + round as i32,
            "textDocument/hover",
            json!({ "textDocument": { "uri": URI }, "position": { "line": 3, "character": 12 } }),
        );
        hovers.push(start.elapsed());
        let start = Instant::now();
        request(
            &client,
            10_000 + round as i32,
            "textDocument/semanticTokens/full",
            json!({ "textDocument": { "uri": URI } }),
        );
        tokens.push(start.elapsed());
    }
    summary(name, "hover", hovers);
    summary(name, "semantic tokens", tokens);
    request(&client, 99_999, "shutdown", Value::Null);
    notify(&client, "exit", Value::Null);
    handle.join().unwrap();
}

fn main() {
    let rounds = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(21);
    let model1 =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/model1.scene"))
            .unwrap();
    measure("model1", &model1, rounds);
    let field = common::sphere_field(100_000);
    println!(
        "(the 100,000-sphere file: {:.1} MB)",
        field.len() as f64 / 1e6
    );
    measure("100k spheres", &field, rounds.min(11));
}
