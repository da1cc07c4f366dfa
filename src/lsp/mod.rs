//! `rayq lsp`: a language server on standard input and output.
//!
//! One thread, synchronous, on rust-analyzer's `lsp-server` transport. Each change of a document
//! is analysed once ([`analysis::Analysis`]: one parse and one check, as `rayq check` does) and
//! its diagnostics published; requests read that analysis. Full-document sync.

// `lsp_types::Uri`, the key of the protocol's own `WorkspaceEdit::changes`, caches its parsed
// parts in a `Cell`; its hash and equality read only the string, which never changes.
#![allow(clippy::mutable_key_type)]

pub mod analysis;
pub mod complete;
pub mod edit;
pub mod hover;
pub mod position;
pub mod tokens;

use std::collections::HashMap;
use std::error::Error;

use lsp_server::{Connection, ErrorCode, Message, Notification, Request, Response};
use lsp_types::notification::Notification as _;
use lsp_types::{self as lsp, Uri};
use serde_json::Value;

use crate::diag::{Diag, Severity};
use analysis::{Analysis, OutlineKind};
use position::{Encoding, range};

/// What can go wrong in the transport (a closed stream, a malformed message).
pub type Failure = Box<dyn Error + Send + Sync>;

/// Runs the server on standard input and output until the client says `exit`.
pub fn run_stdio() -> Result<(), Failure> {
    let (connection, io_threads) = Connection::stdio();
    serve(&connection)?;
    drop(connection);
    io_threads.join()?;
    Ok(())
}

/// Serves one client on `connection`: the handshake, then every message until `exit`.
pub fn serve(connection: &Connection) -> Result<(), Failure> {
    let (id, params) = connection.initialize_start()?;
    let params: lsp::InitializeParams = serde_json::from_value(params)?;
    let encoding = negotiate(&params);
    let result = lsp::InitializeResult {
        capabilities: capabilities(encoding),
        server_info: Some(lsp::ServerInfo {
            name: "rayq".to_string(),
            version: Some(env!("CARGO_PKG_VERSION").to_string()),
        }),
    };
    connection.initialize_finish(id, serde_json::to_value(result)?)?;
    let mut server = Server {
        connection,
        encoding,
        documents: HashMap::new(),
    };
    for message in &connection.receiver {
        match message {
            Message::Request(request) => {
                if connection.handle_shutdown(&request)? {
                    return Ok(());
                }
                let response = server.request(request);
                connection.sender.send(Message::Response(response))?;
            }
            // `exit` without `shutdown` first: the client is gone either way.
            Message::Notification(notification) if notification.method == "exit" => {
                return Ok(());
            }
            Message::Notification(notification) => server.notification(notification)?,
            Message::Response(_) => {}
        }
    }
    Ok(())
}

/// UTF-8 when the client offers it (it saves converting), else UTF-16, which every client
/// must accept (LSP 3.17, `PositionEncodingKind`).
fn negotiate(params: &lsp::InitializeParams) -> Encoding {
    let offered = params
        .capabilities
        .general
        .as_ref()
        .and_then(|g| g.position_encodings.as_ref());
    match offered {
        Some(kinds) if kinds.contains(&lsp::PositionEncodingKind::UTF8) => Encoding::Utf8,
        _ => Encoding::Utf16,
    }
}

fn capabilities(encoding: Encoding) -> lsp::ServerCapabilities {
    lsp::ServerCapabilities {
        position_encoding: Some(match encoding {
            Encoding::Utf8 => lsp::PositionEncodingKind::UTF8,
            Encoding::Utf16 => lsp::PositionEncodingKind::UTF16,
        }),
        text_document_sync: Some(lsp::TextDocumentSyncCapability::Kind(
            lsp::TextDocumentSyncKind::FULL,
        )),
        hover_provider: Some(lsp::HoverProviderCapability::Simple(true)),
        definition_provider: Some(lsp::OneOf::Left(true)),
        references_provider: Some(lsp::OneOf::Left(true)),
        rename_provider: Some(lsp::OneOf::Right(lsp::RenameOptions {
            prepare_provider: Some(true),
            work_done_progress_options: Default::default(),
        })),
        completion_provider: Some(lsp::CompletionOptions {
            trigger_characters: Some(vec![":".to_string(), " ".to_string()]),
            ..Default::default()
        }),
        document_symbol_provider: Some(lsp::OneOf::Left(true)),
        semantic_tokens_provider: Some(
            lsp::SemanticTokensServerCapabilities::SemanticTokensOptions(
                lsp::SemanticTokensOptions {
                    legend: tokens::legend(),
                    full: Some(lsp::SemanticTokensFullOptions::Bool(true)),
                    range: None,
                    work_done_progress_options: Default::default(),
                },
            ),
        ),
        document_formatting_provider: Some(lsp::OneOf::Left(true)),
        code_action_provider: Some(lsp::CodeActionProviderCapability::Simple(true)),
        ..Default::default()
    }
}

struct Server<'c> {
    connection: &'c Connection,
    encoding: Encoding,
    documents: HashMap<Uri, Analysis>,
}

/// A request's failure, as the protocol reports it.
struct Refusal(ErrorCode, String);

impl Server<'_> {
    fn notification(&mut self, notification: Notification) -> Result<(), Failure> {
        use lsp::notification::{DidChangeTextDocument, DidCloseTextDocument, DidOpenTextDocument};
        match notification.method.as_str() {
            DidOpenTextDocument::METHOD => {
                let params: lsp::DidOpenTextDocumentParams =
                    serde_json::from_value(notification.params)?;
                let doc = params.text_document;
                self.update(doc.uri, doc.text, Some(doc.version))?;
            }
            DidChangeTextDocument::METHOD => {
                let params: lsp::DidChangeTextDocumentParams =
                    serde_json::from_value(notification.params)?;
                // Full sync: the last change holds the whole text.
                if let Some(change) = params.content_changes.into_iter().last() {
                    let doc = params.text_document;
                    self.update(doc.uri, change.text, Some(doc.version))?;
                }
            }
            DidCloseTextDocument::METHOD => {
                let params: lsp::DidCloseTextDocumentParams =
                    serde_json::from_value(notification.params)?;
                self.documents.remove(&params.text_document.uri);
                self.publish(params.text_document.uri, Vec::new(), None)?;
            }
            _ => {}
        }
        Ok(())
    }

    /// Analyses a new version of a document and publishes its diagnostics.
    fn update(&mut self, uri: Uri, text: String, version: Option<i32>) -> Result<(), Failure> {
        let name = uri
            .path()
            .as_str()
            .rsplit('/')
            .next()
            .unwrap_or("")
            .to_string();
        let analysis = Analysis::new(&name, text);
        let diagnostics = analysis
            .diagnostics
            .iter()
            .map(|d| self.diagnostic(&uri, &analysis, d))
            .collect();
        self.documents.insert(uri.clone(), analysis);
        self.publish(uri, diagnostics, version)
    }

    fn publish(
        &self,
        uri: Uri,
        diagnostics: Vec<lsp::Diagnostic>,
        version: Option<i32>,
    ) -> Result<(), Failure> {
        let params = lsp::PublishDiagnosticsParams {
            uri,
            diagnostics,
            version,
        };
        let notification = Notification::new(
            lsp::notification::PublishDiagnostics::METHOD.to_string(),
            params,
        );
        self.connection
            .sender
            .send(Message::Notification(notification))?;
        Ok(())
    }

    /// A diagnostic as the protocol carries it: the message and help of `rayq check`, the
    /// primary label's range, the other labels as related information.
    fn diagnostic(&self, uri: &Uri, analysis: &Analysis, d: &Diag) -> lsp::Diagnostic {
        let source = &analysis.source;
        let span = d.primary_span().unwrap_or_default();
        let mut message = d.message.clone();
        if let Some(label) = d.labels.iter().find(|l| l.primary && !l.text.is_empty()) {
            message = format!("{message}: {}", label.text);
        }
        if let Some(help) = &d.help {
            message = format!("{message}\nhelp: {help}");
        }
        let related: Vec<lsp::DiagnosticRelatedInformation> = d
            .labels
            .iter()
            .filter(|l| !l.primary)
            .map(|l| lsp::DiagnosticRelatedInformation {
                location: lsp::Location::new(uri.clone(), range(source, l.span, self.encoding)),
                message: l.text.clone(),
            })
            .collect();
        lsp::Diagnostic {
            range: range(source, span, self.encoding),
            severity: Some(match d.severity {
                Severity::Error => lsp::DiagnosticSeverity::ERROR,
                Severity::Warning => lsp::DiagnosticSeverity::WARNING,
            }),
            code: Some(lsp::NumberOrString::String(d.code.as_str().to_string())),
            source: Some("rayq".to_string()),
            message,
            related_information: (!related.is_empty()).then_some(related),
            ..Default::default()
        }
    }

    fn request(&mut self, request: Request) -> Response {
        let id = request.id.clone();
        match self.answer(request) {
            Ok(result) => Response::new_ok(id, result),
            Err(Refusal(code, message)) => Response::new_err(id, code as i32, message),
        }
    }

    fn document(&self, uri: &Uri) -> Result<&Analysis, Refusal> {
        self.documents.get(uri).ok_or_else(|| {
            Refusal(
                ErrorCode::InvalidParams,
                format!("{} is not open", uri.as_str()),
            )
        })
    }

    /// The document and byte offset of a text-document position.
    fn at(&self, at: &lsp::TextDocumentPositionParams) -> Result<(&Analysis, usize), Refusal> {
        let analysis = self.document(&at.text_document.uri)?;
        let offset = position::offset(&analysis.source, at.position, self.encoding);
        Ok((analysis, offset))
    }

    fn answer(&mut self, request: Request) -> Result<Value, Refusal> {
        use lsp::request::*;
        let enc = self.encoding;
        let json = |v: Result<Value, serde_json::Error>| {
            v.map_err(|e| Refusal(ErrorCode::InternalError, e.to_string()))
        };
        macro_rules! params {
            ($t:ty) => {
                serde_json::from_value::<$t>(request.params.clone())
                    .map_err(|e| Refusal(ErrorCode::InvalidParams, e.to_string()))?
            };
        }
        match request.method.as_str() {
            HoverRequest::METHOD => {
                let p = params!(lsp::HoverParams);
                let (a, offset) = self.at(&p.text_document_position_params)?;
                let hover = hover::hover(a, offset).map(|(span, markdown)| lsp::Hover {
                    contents: lsp::HoverContents::Markup(lsp::MarkupContent {
                        kind: lsp::MarkupKind::Markdown,
                        value: markdown,
                    }),
                    range: Some(range(&a.source, span, enc)),
                });
                json(serde_json::to_value(hover))
            }
            GotoDefinition::METHOD => {
                let p = params!(lsp::GotoDefinitionParams);
                let uri = p.text_document_position_params.text_document.uri.clone();
                let (a, offset) = self.at(&p.text_document_position_params)?;
                let location = a.definition_at(offset).map(|d| {
                    let span = a.definitions[d].span;
                    lsp::GotoDefinitionResponse::Scalar(lsp::Location::new(
                        uri,
                        range(&a.source, span, enc),
                    ))
                });
                json(serde_json::to_value(location))
            }
            References::METHOD => {
                let p = params!(lsp::ReferenceParams);
                let uri = p.text_document_position.text_document.uri.clone();
                let (a, offset) = self.at(&p.text_document_position)?;
                let locations: Option<Vec<lsp::Location>> = a.definition_at(offset).map(|d| {
                    let mut spans = a.occurrences(d);
                    if !p.context.include_declaration {
                        spans.remove(0);
                    }
                    spans
                        .into_iter()
                        .map(|s| lsp::Location::new(uri.clone(), range(&a.source, s, enc)))
                        .collect()
                });
                json(serde_json::to_value(locations))
            }
            PrepareRenameRequest::METHOD => {
                let p = params!(lsp::TextDocumentPositionParams);
                let (a, offset) = self.at(&p)?;
                let answer = edit::prepare(a, offset).map(|(_, span)| {
                    lsp::PrepareRenameResponse::Range(range(&a.source, span, enc))
                });
                json(serde_json::to_value(answer))
            }
            Rename::METHOD => {
                let p = params!(lsp::RenameParams);
                let uri = p.text_document_position.text_document.uri.clone();
                let (a, offset) = self.at(&p.text_document_position)?;
                let spans = edit::rename(a, offset, &p.new_name)
                    .map_err(|e| Refusal(ErrorCode::InvalidRequest, e.to_string()))?;
                let edits = spans
                    .into_iter()
                    .map(|s| lsp::TextEdit::new(range(&a.source, s, enc), p.new_name.clone()))
                    .collect();
                let changes = HashMap::from([(uri, edits)]);
                json(serde_json::to_value(lsp::WorkspaceEdit::new(changes)))
            }
            Completion::METHOD => {
                let p = params!(lsp::CompletionParams);
                let (a, offset) = self.at(&p.text_document_position)?;
                let items = complete::complete(a, offset);
                json(serde_json::to_value(lsp::CompletionResponse::Array(items)))
            }
            DocumentSymbolRequest::METHOD => {
                let p = params!(lsp::DocumentSymbolParams);
                let a = self.document(&p.text_document.uri)?;
                let symbols = a.outline.iter().map(|o| symbol(a, o, enc)).collect();
                json(serde_json::to_value(lsp::DocumentSymbolResponse::Nested(
                    symbols,
                )))
            }
            SemanticTokensFullRequest::METHOD => {
                let p = params!(lsp::SemanticTokensParams);
                let a = self.document(&p.text_document.uri)?;
                let data = tokens::tokens(a, enc);
                json(serde_json::to_value(lsp::SemanticTokens {
                    result_id: None,
                    data,
                }))
            }
            Formatting::METHOD => {
                let p = params!(lsp::DocumentFormattingParams);
                let a = self.document(&p.text_document.uri)?;
                let text = a.source.text();
                // A file with syntax errors is not formatted; its diagnostics say why.
                let edits = crate::fmt::format(text).ok().map(|formatted| {
                    if formatted == text {
                        return Vec::new();
                    }
                    let whole = crate::source::Span::new(0, text.len());
                    vec![lsp::TextEdit::new(range(&a.source, whole, enc), formatted)]
                });
                json(serde_json::to_value(edits))
            }
            CodeActionRequest::METHOD => {
                let p = params!(lsp::CodeActionParams);
                let uri = p.text_document.uri.clone();
                let a = self.document(&uri)?;
                let wanted = position::span(&a.source, p.range, enc);
                let actions: Vec<lsp::CodeActionOrCommand> = a
                    .diagnostics
                    .iter()
                    .filter_map(|d| {
                        let fix = d.fix.as_ref()?;
                        let span = d.primary_span().unwrap_or(fix.span);
                        let touches = span.start <= wanted.end && wanted.start <= span.end;
                        touches.then(|| {
                            lsp::CodeActionOrCommand::CodeAction(self.quick_fix(&uri, a, d))
                        })
                    })
                    .collect();
                json(serde_json::to_value(actions))
            }
            _ => Err(Refusal(
                ErrorCode::MethodNotFound,
                format!("rayq lsp does not answer `{}`", request.method),
            )),
        }
    }

    /// The fix a diagnostic carries, as a quick fix: "replace `raduis` with `radius`".
    fn quick_fix(&self, uri: &Uri, a: &Analysis, d: &Diag) -> lsp::CodeAction {
        let fix = d.fix.as_ref().expect("only diagnostics with a fix");
        let old = &a.source.text()[fix.span.range()];
        let title = match (old.is_empty(), fix.text.is_empty()) {
            (true, _) => format!("insert `{}`", fix.text),
            (false, true) => format!("delete `{old}`"),
            (false, false) => format!("replace `{old}` with `{}`", fix.text),
        };
        let edit = lsp::TextEdit::new(range(&a.source, fix.span, self.encoding), fix.text.clone());
        lsp::CodeAction {
            title,
            kind: Some(lsp::CodeActionKind::QUICKFIX),
            diagnostics: Some(vec![self.diagnostic(uri, a, d)]),
            edit: Some(lsp::WorkspaceEdit::new(HashMap::from([(
                uri.clone(),
                vec![edit],
            )]))),
            is_preferred: Some(true),
            ..Default::default()
        }
    }
}

#[allow(deprecated)] // `DocumentSymbol::deprecated` must still be written.
fn symbol(a: &Analysis, o: &analysis::Outline, enc: Encoding) -> lsp::DocumentSymbol {
    let kind = match o.kind {
        OutlineKind::Settings => lsp::SymbolKind::MODULE,
        OutlineKind::Material => lsp::SymbolKind::CLASS,
        OutlineKind::Light => lsp::SymbolKind::EVENT,
        OutlineKind::Object => lsp::SymbolKind::OBJECT,
        OutlineKind::Let => lsp::SymbolKind::VARIABLE,
        OutlineKind::Control => lsp::SymbolKind::NAMESPACE,
    };
    lsp::DocumentSymbol {
        name: o.name.clone(),
        detail: o.detail.clone(),
        kind,
        tags: None,
        deprecated: None,
        range: range(&a.source, o.span, enc),
        selection_range: range(&a.source, o.selection, enc),
        children: (!o.children.is_empty())
            .then(|| o.children.iter().map(|c| symbol(a, c, enc)).collect()),
    }
}
