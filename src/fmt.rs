//! The formatter: one canonical layout for scene files, every comment kept.
//!
//! It prints the syntax tree and puts back the trivia — comments and blank lines — by position,
//! as gleam's formatter does with its comment table: before each token, the comments and blank
//! lines that come before it in the source are written out. A comment that stood on the same line
//! as code stays at the end of that line. Spacing is canonical (`name: value`, one space after
//! commas, four-space indent); a block stays on one line when it was on one line and still fits
//! in [`WIDTH`] columns, else it has one property a line; at most one blank line stands in a row,
//! between items and between properties. Parentheses are what the operators need, no more.

use crate::source::Span;
use crate::syntax::ast::{BinOp, Block, Expr, ExprKind, For, If, Item, ItemKind, Over};
use crate::syntax::lexer::{Lexer, Token};
use crate::syntax::{Parsed, SyntaxError, Trivium};

/// Lines are kept within this many columns where a block's layout can do it.
pub const WIDTH: usize = 100;

/// The formatted text of `source`, or its syntax errors (a file with syntax errors is not
/// formatted: its tree does not hold all of its text).
pub fn format(source: &str) -> Result<String, Vec<SyntaxError>> {
    let parsed = crate::syntax::parse(source);
    if !parsed.errors.is_empty() {
        return Err(parsed.errors);
    }
    Ok(format_parsed(source, &parsed))
}

/// The formatted text of a source parsed without errors.
pub fn format_parsed(source: &str, parsed: &Parsed<'_>) -> String {
    let trivia: Vec<Trivium> = parsed.trivia.iter().collect();
    let mut p = Printer::new(source, &trivia);
    p.items(&parsed.items, None);
    p.flush_trivia(source.len(), true);
    let mut out = p.out;
    while out.ends_with(['\n', ' ']) {
        out.pop();
    }
    if !out.is_empty() {
        out.push('\n');
    }
    out
}

/// Writes the tree out, with the trivia put back.
struct Printer<'t> {
    source: &'t str,
    trivia: &'t [Trivium],
    /// The next piece of trivia to put back.
    next: usize,
    out: String,
    indent: usize,
    /// A line comment was written: the next token starts a new line.
    break_pending: bool,
    /// A blank line is due before the next token (where blank lines may stand).
    blank_pending: bool,
    /// Where in the source the last token written ends.
    last_end: usize,
    /// Forbids line breaks: set while trying a block on one line.
    one_line: bool,
    /// Set when something needed a line break while `one_line` was set.
    broke: bool,
}

impl<'t> Printer<'t> {
    fn new(source: &'t str, trivia: &'t [Trivium]) -> Self {
        Printer {
            source,
            trivia,
            next: 0,
            out: String::new(),
            indent: 0,
            break_pending: false,
            blank_pending: false,
            last_end: 0,
            one_line: false,
            broke: false,
        }
    }

    fn column(&self) -> usize {
        self.out.len() - self.out.rfind('\n').map_or(0, |i| i + 1)
    }

    fn at_line_start(&self) -> bool {
        self.out.is_empty() || self.out.ends_with('\n')
    }

    /// Ends the line (unless at its start already).
    fn newline(&mut self) {
        if self.one_line {
            self.broke = true;
        }
        if !self.at_line_start() {
            // The space written after a block comment, say, does not end a line.
            while self.out.ends_with(' ') {
                self.out.pop();
            }
            self.out.push('\n');
        }
        self.break_pending = false;
    }

    /// Writes text, on a new indented line if one is due.
    fn write(&mut self, text: &str) {
        if self.break_pending {
            self.newline();
        }
        if self.at_line_start() {
            if self.blank_pending && !self.out.is_empty() {
                self.out.push('\n');
            }
            self.blank_pending = false;
            for _ in 0..self.indent {
                self.out.push_str("    ");
            }
        }
        self.out.push_str(text);
    }

    /// Writes a token of the source (its text or a canonical one) that begins at `at`, with the
    /// trivia before it put back first.
    fn token(&mut self, text: &str, at: usize, end: usize) {
        self.flush_trivia(at, false);
        self.write(text);
        self.last_end = self.last_end.max(end);
    }

    /// Writes punctuation the printer supplies (`,`, a space): no source position.
    fn punct(&mut self, text: &str) {
        self.write(text);
    }

    fn space(&mut self) {
        if !self.at_line_start() && !self.break_pending && !self.out.ends_with(' ') {
            self.out.push(' ');
        }
    }

    /// Puts back the trivia that begins before `at`. Blank lines are kept only where items or
    /// properties may be separated (`blanks`), at most one in a row.
    fn flush_trivia(&mut self, at: usize, blanks: bool) {
        while let Some(&trivium) = self.trivia.get(self.next) {
            let span = trivium.span();
            if span.start as usize >= at {
                break;
            }
            self.next += 1;
            match trivium {
                Trivium::BlankLines(_) => {
                    if blanks && !self.out.is_empty() && !self.one_line {
                        self.blank_pending = true;
                    }
                }
                Trivium::Comment(span) => self.comment(span),
            }
        }
    }

    fn comment(&mut self, span: Span) {
        let text = &self.source[span.range()];
        let text = text.trim_end_matches(['\r', '\n']);
        let same_line = !self.out.is_empty()
            && !self.break_pending
            && !self.source[self.last_end.min(span.start as usize)..span.start as usize]
                .contains(['\n', '\r']);
        if same_line && !self.at_line_start() {
            self.space();
            self.out.push_str(text);
        } else {
            self.newline();
            self.write(text);
        }
        self.last_end = self.last_end.max(span.end as usize);
        // A block comment may end in the middle of a line; a line comment ends the line.
        if text.starts_with("//") || text.contains('\n') {
            if self.one_line {
                self.broke = true;
            }
            self.break_pending = true;
        } else {
            self.out.push(' ');
        }
    }

    /// Items, one a line; `within` is the span of the braces around them, if any.
    fn items(&mut self, items: &[Item<'_>], within: Option<Span>) {
        for item in items {
            self.flush_trivia(item.span.start as usize, true);
            self.newline();
            self.item(item);
        }
        if let Some(braces) = within {
            self.flush_trivia(braces.end as usize - 1, false);
        }
    }

    fn item(&mut self, item: &Item<'_>) {
        let start = item.span.start as usize;
        match &item.kind {
            ItemKind::Block(block) => {
                self.token(block.kind.keyword(), start, block.keyword.end as usize);
                self.space();
                self.block(block, item.span);
            }
            ItemKind::Material { name, base, block } => {
                self.token("material", start, block.keyword.end as usize);
                self.space();
                self.token(name.name, name.span.start as usize, name.span.end as usize);
                if let Some(base) = base {
                    self.punct(":");
                    self.space();
                    self.token(base.name, base.span.start as usize, base.span.end as usize);
                }
                self.space();
                self.block(block, item.span);
            }
            ItemKind::Light { kind, block } => {
                self.token("light", start, block.keyword.end as usize);
                self.space();
                self.token(kind.name, kind.span.start as usize, kind.span.end as usize);
                self.space();
                self.block(block, item.span);
            }
            ItemKind::Let { name, value } => {
                self.token("let", start, start + 3);
                self.space();
                self.token(name.name, name.span.start as usize, name.span.end as usize);
                self.punct(" = ");
                self.indent += 1;
                self.expr(value, 0);
                self.flush_trivia(item.span.end as usize - 1, false);
                self.indent -= 1;
                self.punct(";");
                self.last_end = item.span.end as usize;
            }
            ItemKind::For(f) => self.for_loop(f, item.span),
            ItemKind::If(i) => self.if_item(i, item.span),
            ItemKind::Error => {
                // Not reached: files with syntax errors are not formatted.
                self.token(
                    &self.source[item.span.range()],
                    start,
                    item.span.end as usize,
                );
            }
        }
    }

    fn for_loop(&mut self, f: &For<'_>, span: Span) {
        let start = span.start as usize;
        self.token("for", start, start + 3);
        self.space();
        self.token(
            f.var.name,
            f.var.span.start as usize,
            f.var.span.end as usize,
        );
        self.punct(" in ");
        match &f.over {
            Over::Range(a, b) => {
                self.expr(a, 0);
                self.punct("..");
                self.expr(b, 0);
            }
            Over::List(list) => self.expr(list, 0),
        }
        let end = span.end as usize;
        let open = self.find(f.over.span().end as usize, end, Token::LBrace);
        self.body(&f.body, open, end);
    }

    /// `{`, items one a line, `}`: the braces at `open` and just before `end`.
    fn body(&mut self, items: &[Item<'_>], open: usize, end: usize) {
        self.space();
        self.token("{", open, open + 1);
        if items.is_empty() && !self.trivia_before(end) {
            self.punct(" }");
            self.last_end = end;
            return;
        }
        self.indent += 1;
        self.items(items, Some(Span::new(open, end)));
        self.indent -= 1;
        self.newline();
        self.token("}", end - 1, end);
    }

    /// Whether any comment lies between the last token written and `at`.
    fn trivia_before(&self, at: usize) -> bool {
        self.trivia[self.next..]
            .iter()
            .any(|t| matches!(t, Trivium::Comment(s) if (s.start as usize) < at))
    }

    /// Where the first `want` token in `from..to` begins, reading as the lexer reads (not
    /// inside a comment); `to` if there is none.
    fn find(&self, from: usize, to: usize, want: Token<'static>) -> usize {
        let mut lexer = Lexer::new(&self.source[..to], from);
        while let Some((start, token, _)) = lexer.next_token(&mut |_| {}) {
            if token == want {
                return start;
            }
        }
        to
    }

    fn if_item(&mut self, i: &If<'_>, span: Span) {
        let start = span.start as usize;
        let end = span.end as usize;
        self.token("if", start, start + 2);
        self.space();
        self.expr(&i.cond, 0);
        let open = self.find(i.cond.span.end as usize, end, Token::LBrace);
        let after_then = i
            .then
            .last()
            .map_or(open + 1, |item| item.span.end as usize);
        let close = self.find(after_then, end, Token::RBrace);
        self.body(&i.then, open, close + 1);
        let Some(otherwise) = &i.otherwise else {
            return;
        };
        let else_at = self.find(close + 1, end, Token::Else);
        self.space();
        self.token("else", else_at, else_at + 4);
        self.space();
        let open = self.find(else_at + 4, end, Token::LBrace);
        match otherwise.as_slice() {
            // `else if`: the nested `if` written on, not in braces.
            [nested] if (nested.span.start as usize) < open => self.item(nested),
            items => self.body(items, open, end),
        }
    }

    /// A property block: on one line if it was and fits, else one property a line.
    fn block(&mut self, block: &Block<'_>, span: Span) {
        let end = span.end as usize;
        let open = self.find(block.keyword.end as usize, end, Token::LBrace);
        let was_one_line = !self.source[open..end].contains(['\n', '\r']);
        if was_one_line {
            // Tried on a printer holding only the current line, so that the trial costs the
            // block's length, not the file's.
            let line_start = self.out.rfind('\n').map_or(0, |i| i + 1);
            let mut trial = Printer {
                out: self.out[line_start..].to_string(),
                one_line: true,
                broke: false,
                ..*self
            };
            let prefix = trial.out.len();
            trial.block_on_one_line(block, open, end);
            if !trial.broke && trial.column() <= WIDTH {
                self.out.push_str(&trial.out[prefix..]);
                self.next = trial.next;
                self.last_end = trial.last_end;
                self.break_pending = trial.break_pending;
                self.blank_pending = trial.blank_pending;
                return;
            }
        }
        self.token("{", open, open + 1);
        self.indent += 1;
        for property in &block.properties {
            self.flush_trivia(property.name.span.start as usize, true);
            self.newline();
            self.property(property);
        }
        self.flush_trivia(end - 1, false);
        self.indent -= 1;
        self.newline();
        self.token("}", end - 1, end);
    }

    fn block_on_one_line(&mut self, block: &Block<'_>, open: usize, end: usize) {
        self.token("{", open, open + 1);
        if block.properties.is_empty() {
            self.flush_trivia(end - 1, false);
            self.space();
            self.token("}", end - 1, end);
            return;
        }
        for (i, property) in block.properties.iter().enumerate() {
            if i > 0 {
                self.punct(",");
            }
            self.space();
            self.property(property);
        }
        self.flush_trivia(end - 1, false);
        self.space();
        self.token("}", end - 1, end);
    }

    fn property(&mut self, property: &crate::syntax::ast::Property<'_>) {
        let name = property.name;
        self.token(name.name, name.span.start as usize, name.span.end as usize);
        self.punct(":");
        self.space();
        self.expr(&property.value, 0);
    }

    /// An expression, in parentheses if its operator binds looser than `outer` needs.
    fn expr(&mut self, e: &Expr<'_>, outer: u8) {
        let level = level(e);
        let parens = level > outer && outer > 0;
        if parens {
            self.punct("(");
        }
        self.expr_inner(e);
        if parens {
            self.flush_trivia(e.span.end as usize, false);
            self.punct(")");
        }
    }

    fn expr_inner(&mut self, e: &Expr<'_>) {
        let start = e.span.start as usize;
        let end = e.span.end as usize;
        match &e.kind {
            ExprKind::Number(_) | ExprKind::Hex(_) => {
                // As written: the digits (and the sign folded into the literal) from the source.
                let (text, at) = self.literal(e.span);
                self.token(&text, at, end);
            }
            ExprKind::Bool(b) => {
                let at = self.first_token(e.span);
                self.token(if *b { "true" } else { "false" }, at, end)
            }
            ExprKind::Auto => {
                let at = self.first_token(e.span);
                self.token("auto", at, end)
            }
            ExprKind::Name(name) => {
                let at = self.first_token(e.span);
                self.token(name, at, end)
            }
            ExprKind::Tuple(items) => self.sequence("(", items, ")", e.span),
            ExprKind::List(items) => self.sequence("[", items, "]", e.span),
            ExprKind::Neg(inner) | ExprKind::Not(inner) => {
                let op = if matches!(e.kind, ExprKind::Neg(_)) {
                    "-"
                } else {
                    "!"
                };
                let at = self.first_token(e.span);
                self.token(op, at, at + 1);
                // `-(1)` stays a negation of a literal in parentheses: `-1` is one literal.
                if matches!(e.kind, ExprKind::Neg(_)) && matches!(inner.kind, ExprKind::Number(_)) {
                    self.punct("(");
                    self.expr_inner(inner);
                    self.punct(")");
                } else {
                    self.expr(inner, 2);
                }
            }
            ExprKind::Binary(op, op_span, operands) => {
                let level = binary_level(*op);
                let [a, b] = &**operands;
                self.expr(a, level);
                self.space();
                self.token(op.symbol(), op_span.start as usize, op_span.end as usize);
                self.space();
                // Left-associative: an operand of the same level on the right needs parentheses.
                self.expr(b, level - 1);
            }
            ExprKind::Call(call) => {
                let (name, args) = &**call;
                self.token(name.name, name.span.start as usize, name.span.end as usize);
                self.sequence("(", args, ")", Span::new(name.span.end as usize, end));
            }
            ExprKind::Index(operands, brackets) => {
                let [list, index] = &**operands;
                self.expr(list, 1);
                self.token("[", brackets.start as usize, brackets.start as usize + 1);
                self.expr(index, 0);
                self.flush_trivia(brackets.end as usize - 1, false);
                self.punct("]");
            }
            ExprKind::If(parts) => {
                let [cond, a, b] = &**parts;
                let at = self.first_token(e.span);
                self.token("if", at, at + 2);
                self.space();
                self.expr(cond, 0);
                self.punct(" { ");
                self.expr(a, 0);
                self.punct(" } else ");
                if matches!(b.kind, ExprKind::If(_)) {
                    self.expr(b, 0);
                } else {
                    self.punct("{ ");
                    self.expr(b, 0);
                    self.flush_trivia(end, false);
                    self.punct(" }");
                }
            }
            ExprKind::Material(block) => {
                // Its keyword is its `{`: the block starts there.
                let keyword_less = Block {
                    keyword: Span::at(block.keyword.start as usize),
                    ..(**block).clone()
                };
                self.block(&keyword_less, e.span);
            }
            ExprKind::Error => {
                self.token(&self.source[e.span.range()], start, end);
            }
        }
        self.last_end = self.last_end.max(end);
    }

    /// `(a, b, c)`, `[a, b]`, `(args)`.
    fn sequence(&mut self, open: &str, items: &[Expr<'_>], close: &str, span: Span) {
        let at = self.first_token(span).max(span.start as usize);
        self.token(open, at, at + 1);
        // A line comment inside breaks the line: what follows is indented one level deeper.
        self.indent += 1;
        for (i, item) in items.iter().enumerate() {
            if i > 0 {
                self.punct(",");
                self.space();
            }
            self.expr(item, 0);
        }
        self.flush_trivia(span.end as usize, false);
        self.indent -= 1;
        self.punct(close);
    }

    /// Where the first token of a span begins (after any parentheses of the source, which the
    /// printer writes itself).
    fn first_token(&self, span: Span) -> usize {
        let mut lexer = Lexer::new(&self.source[..span.end as usize], span.start as usize);
        while let Some((start, token, _)) = lexer.next_token(&mut |_| {}) {
            if token != Token::LParen {
                return start;
            }
        }
        span.start as usize
    }

    /// A number or colour literal's text as written (with a sign folded into it), and where
    /// it begins.
    fn literal(&self, span: Span) -> (String, usize) {
        let mut lexer = Lexer::new(&self.source[..span.end as usize], span.start as usize);
        let mut text = String::new();
        let mut at = None;
        while let Some((start, token, end)) = lexer.next_token(&mut |_| {}) {
            match token {
                Token::LParen | Token::RParen => {}
                _ => {
                    at.get_or_insert(start);
                    text.push_str(&self.source[start..end]);
                }
            }
        }
        (text, at.unwrap_or(span.start as usize))
    }
}

/// How loosely an expression binds: 0 for atoms and postfix forms, up to 7 for `||`.
fn level(e: &Expr<'_>) -> u8 {
    match &e.kind {
        ExprKind::Binary(op, _, _) => binary_level(*op),
        ExprKind::Neg(_) | ExprKind::Not(_) => 2,
        // A literal with a folded sign is a negation to the eye.
        ExprKind::Number(x) if x.is_sign_negative() => 2,
        _ => 1,
    }
}

fn binary_level(op: BinOp) -> u8 {
    match op {
        BinOp::Mul | BinOp::Div | BinOp::Rem => 3,
        BinOp::Add | BinOp::Sub => 4,
        BinOp::Eq | BinOp::Ne | BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => 5,
        BinOp::And => 6,
        BinOp::Or => 7,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fmt(text: &str) -> String {
        format(text).unwrap_or_else(|e| panic!("{text}: {e:?}"))
    }

    #[test]
    fn canonical_spacing() {
        assert_eq!(
            fmt("sphere{center:(0,1 ,2),radius:1   material:m}"),
            "sphere { center: (0, 1, 2), radius: 1, material: m }\n"
        );
        assert_eq!(fmt("let  x=1+2*3 ;"), "let x = 1 + 2 * 3;\n");
    }

    #[test]
    fn parentheses_are_what_the_operators_need() {
        assert_eq!(fmt("let x = (1 + 2) * 3;"), "let x = (1 + 2) * 3;\n");
        assert_eq!(fmt("let x = (1 * 2) + 3;"), "let x = 1 * 2 + 3;\n");
        assert_eq!(fmt("let x = 1 - (2 - 3);"), "let x = 1 - (2 - 3);\n");
        assert_eq!(fmt("let x = -(1);"), "let x = -(1);\n");
        assert_eq!(fmt("let x = - 1;"), "let x = -1;\n");
        assert_eq!(fmt("let x = -(a + 1);"), "let x = -(a + 1);\n");
    }
}
