//! The fast path: a whole top-level item of the commonest form, read by hand.
//!
//! Generated scene files are mostly blocks of literal fields, `sphere { center: (x, y, z),
//! radius: r, material: m }`, and reading them through the lexer and the LR parser costs some
//! twenty tokens and as many parser steps each. [`item`] reads such a block in one pass, or
//! gives up. Its contract: where it returns an item, the plain path (lexer, splitter, grammar)
//! reading the same text gives the identical item, ending at the same byte, and no diagnostic.
//! It never reports anything itself; anything it does not know — a comment, an expression, a
//! blank line, a character out of place — makes it return `None`, and the plain path reads the
//! item. So the language is the lexer and the grammar alone; this only reads part of it sooner.

use crate::source::Span;
use crate::syntax::ast::{Block, BlockKind, Expr, ExprKind, Ident, Item, ItemKind, Property};
use crate::syntax::lexer::{
    Token, decimal_prefix, keyword, number_problem, parse_hex, parse_number,
};

/// The simple block item that begins at byte `at` of `text`, and the byte after its `}`.
pub fn item(text: &str, at: usize) -> Option<(Item<'_>, usize)> {
    let mut r = Reader {
        text,
        bytes: text.as_bytes(),
        at,
    };
    let start = at;
    let word = r.word()?;
    let keyword_span = Span::new(start, r.at);
    let (kind, name) = match keyword(word)? {
        Token::Render => (BlockKind::Render, None),
        Token::Camera => (BlockKind::Camera, None),
        Token::Sphere => (BlockKind::Sphere, None),
        Token::Plane => (BlockKind::Plane, None),
        kind @ (Token::Material | Token::Light) => {
            r.space()?;
            let name_start = r.at;
            let name = r.word()?;
            if keyword(name).is_some() {
                return None;
            }
            let block = if kind == Token::Material {
                BlockKind::Material
            } else {
                BlockKind::Light
            };
            (
                block,
                Some(Ident {
                    name,
                    span: Span::new(name_start, r.at),
                }),
            )
        }
        _ => return None,
    };
    r.space()?;
    r.expect(b'{')?;
    let mut properties = Vec::with_capacity(4);
    loop {
        r.space()?;
        if r.eat(b'}') {
            break;
        }
        properties.push(r.property()?);
        r.space()?;
        if r.eat(b',') {
            continue;
        }
        // Commas are optional: the next property or the `}`.
        match r.peek() {
            Some(b'}') => {}
            Some(b) if starts_name(b) => {}
            _ => return None,
        }
    }
    let span = Span::new(start, r.at);
    let block = Block {
        kind,
        keyword: keyword_span,
        properties,
        had_errors: false,
    };
    let kind = match (kind, name) {
        (BlockKind::Material, Some(name)) => ItemKind::Material {
            name,
            base: None,
            block,
        },
        (BlockKind::Light, Some(kind)) => ItemKind::Light { kind, block },
        _ => ItemKind::Block(block),
    };
    Some((Item { kind, span }, r.at))
}

/// A cursor over the source, every step of which either matches exactly what the lexer
/// would read there or gives up.
struct Reader<'s> {
    text: &'s str,
    bytes: &'s [u8],
    at: usize,
}

fn starts_name(b: u8) -> bool {
    b.is_ascii_alphabetic() || b == b'_'
}

/// The bytes that continue a name, `[A-Za-z0-9_]`, as a table: one load a byte.
static CONTINUES_NAME: [bool; 256] = {
    let mut table = [false; 256];
    let mut b = 0;
    while b < 256 {
        let c = b as u8;
        table[b] = c.is_ascii_alphanumeric() || c == b'_';
        b += 1;
    }
    table
};

fn continues_name(b: u8) -> bool {
    CONTINUES_NAME[usize::from(b)]
}

impl<'s> Reader<'s> {
    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.at).copied()
    }

    fn eat(&mut self, b: u8) -> bool {
        if self.peek() == Some(b) {
            self.at += 1;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, b: u8) -> Option<()> {
        self.eat(b).then_some(())
    }

    /// Skips spaces, tabs, line ends and form feeds; gives up at a blank line (which the lexer
    /// records as trivia) and at a comment. Anything else ends the run, as U+FEFF (which the
    /// lexer would skip) does: no step of the reader takes it.
    fn space(&mut self) -> Option<()> {
        let rest = &self.bytes[self.at..];
        let n = rest
            .iter()
            .position(|&b| !matches!(b, b' ' | b'\t' | b'\n' | b'\r' | 0x0c))
            .unwrap_or(rest.len());
        // A blank line takes two line ends (LF, or a CR not before an LF).
        if n >= 2 {
            let run = &rest[..n];
            let ends = (0..n)
                .filter(|&i| run[i] == b'\n' || (run[i] == b'\r' && run.get(i + 1) != Some(&b'\n')))
                .count();
            if ends >= 2 {
                return None;
            }
        }
        if rest.get(n) == Some(&b'/') {
            return None;
        }
        self.at += n;
        Some(())
    }

    /// A name as the lexer reads it (`[A-Za-z_][A-Za-z0-9_]*`, ending where a name must end).
    fn word(&mut self) -> Option<&'s str> {
        let start = self.at;
        let rest = &self.bytes[start..];
        if !starts_name(*rest.first()?) {
            return None;
        }
        let len = rest
            .iter()
            .position(|&b| !continues_name(b))
            .unwrap_or(rest.len());
        // Anything but ASCII after a name is a character the lexer would report.
        if rest.get(len).is_some_and(|b| !b.is_ascii()) {
            return None;
        }
        self.at += len;
        Some(&self.text[start..self.at])
    }

    /// `name: value`: a name (not a keyword, but `material`), a colon, a simple value.
    fn property(&mut self) -> Option<Property<'s>> {
        let start = self.at;
        let name = self.word()?;
        if keyword(name).is_some_and(|k| k != Token::Material) {
            return None;
        }
        let name = Ident {
            name,
            span: Span::new(start, self.at),
        };
        self.space()?;
        self.expect(b':')?;
        self.space()?;
        let value = self.value()?;
        Some(Property { name, value })
    }

    /// A signed number, a name, `true`, `false`, `auto`, a `#rrggbb` colour or a vector of
    /// three signed numbers.
    fn value(&mut self) -> Option<Expr<'s>> {
        let start = self.at;
        match self.peek()? {
            b'(' => {
                self.at += 1;
                let mut parts = Vec::with_capacity(3);
                for i in 0..3 {
                    self.space()?;
                    parts.push(self.signed()?);
                    self.space()?;
                    if i < 2 {
                        self.expect(b',')?;
                    }
                }
                if self.eat(b',') {
                    self.space()?;
                }
                self.expect(b')')?;
                Some(Expr {
                    kind: ExprKind::Tuple(parts),
                    span: Span::new(start, self.at),
                    depth: 1,
                })
            }
            b'#' => {
                let digits = self.bytes.get(start + 1..start + 7)?;
                if !digits.iter().all(u8::is_ascii_hexdigit)
                    || self
                        .bytes
                        .get(start + 7)
                        .is_some_and(|&b| continues_name(b))
                {
                    return None;
                }
                self.at = start + 7;
                let rgb = parse_hex(&self.text[start..self.at]);
                Some(Expr::leaf(ExprKind::Hex(rgb), Span::new(start, self.at)))
            }
            b if starts_name(b) => {
                let word = self.word()?;
                let kind = match keyword(word) {
                    None => ExprKind::Name(word),
                    Some(Token::True) => ExprKind::Bool(true),
                    Some(Token::False) => ExprKind::Bool(false),
                    Some(Token::Auto) => ExprKind::Auto,
                    Some(_) => return None,
                };
                Some(Expr::leaf(kind, Span::new(start, self.at)))
            }
            _ => self.signed(),
        }
    }

    /// A number literal, with a `-` written right before it: one number node, as the grammar's
    /// action folds a sign into the literal after it.
    fn signed(&mut self) -> Option<Expr<'s>> {
        let start = self.at;
        let negative = self.eat(b'-');
        let x = self.number()?;
        let x = if negative { -x } else { x };
        Some(Expr::leaf(ExprKind::Number(x), Span::new(start, self.at)))
    }

    /// A number literal exactly as the lexer reads one, ending where the lexer would end it
    /// (before a space, `,`, `)` or `}`), and valid (finite, not underflowing).
    fn number(&mut self) -> Option<f64> {
        let start = self.at;
        let (len, simple) = decimal_prefix(&self.bytes[start..]);
        if len == 0 {
            return None;
        }
        self.at += len;
        let mut value = simple;
        if matches!(self.peek(), Some(b'e' | b'E')) {
            self.at += 1;
            if matches!(self.peek(), Some(b'+' | b'-')) {
                self.at += 1;
            }
            let digits = self.bytes[self.at..]
                .iter()
                .take_while(|b| b.is_ascii_digit())
                .count();
            if digits == 0 {
                return None;
            }
            self.at += digits;
            value = None;
        }
        match self.peek() {
            Some(b' ' | b'\t' | b'\n' | b'\r' | 0x0c | b',' | b')' | b'}') => {}
            _ => return None,
        }
        let text = &self.text[start..self.at];
        let x = value.unwrap_or_else(|| parse_number(text));
        number_problem(x, text, Span::default())
            .is_none()
            .then_some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_common_blocks() {
        let text = "sphere { center: (1, -2.5, .5e1), radius: 1 material: m }";
        let (sphere, end) = item(text, 0).expect("a sphere");
        assert_eq!(end, text.len());
        let ItemKind::Block(block) = sphere.kind else {
            panic!()
        };
        assert_eq!(block.properties.len(), 3);
        for text in [
            "material glass { diffuse: #ff8000, shininess: 40, }",
            "light point { position: (0, 10, 0) }",
            "render { width: 64, lighting: true, epsilon: auto }",
            "camera{eye:(0,0,-5),look_at:(0,0,0)}",
            "plane {\n  normal: (0, 1, 0)\n  offset: -1\n}",
        ] {
            assert!(
                item(text, 0).is_some_and(|(_, end)| end == text.len()),
                "{text}"
            );
        }
    }

    #[test]
    fn gives_up_on_anything_else() {
        for text in [
            "sphere { radius: 2 * 3 }",
            "sphere { radius: 1 // c\n }",
            "sphere { center: (0, 0, 0), 2radius: 1 }",
            "sphere { center: (0, 0, 0), : 1 }",
            "sphere { radius: 3px }",
            "sphere { radius: 1e-999 }",
            "sphere { radius: 1e999 }",
            "sphere { radius: 1. }",
            "sphere { radius: 1..2 }",
            "sphere { radius: - 1 }",
            "sphere { radius: --1 }",
            "sphere { radius: (1) }",
            "sphere { center: (1, 2) }",
            "sphere { material: m(1) }",
            "sphere { sphere: 1 }",
            "sphere { radius: in }",
            "sphere { a: 1,, b: 2 }",
            "sphere { , a: 1 }",
            "sphere { radius: 1\n\n }",
            "sphere { radiusé: 1 }",
            "sphere { color: #ff8000ff }",
            "spheres { }",
            "material for { }",
            "light { }",
            "let x = 1;",
            "sphere { radius: 1",
        ] {
            assert!(item(text, 0).is_none(), "{text}");
        }
    }
}
