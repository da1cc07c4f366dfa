//! The fast path's fused tokens, recognised by hand ahead of `logos`.
//!
//! Error-free scene files are mostly properties with a plain value: `center: (1.5, 0, -2),`,
//! `radius: 0.9,`, `material: glass }`. The parser's fast path takes each of those as one token
//! ([`Token::Field`] and friends) instead of five to nine. As `logos` regexes they cost a third
//! of the front end: the generated states for the long patterns ran at some 25 instructions a
//! byte, and every match was scanned again to take it apart. This scanner runs only on the fast
//! path, before `logos` at each token; where it finds no fused token the `logos` lexer goes on
//! from the same place, so every token it does not hand out is `logos`'s, diagnostics included.
//!
//! The forms, with `hws = [ \t]*`, `vws = [ \t\r\n\f]*` and a number
//! `-?([0-9]+(\.[0-9]+)?|\.[0-9]+)` (no exponent, so it cannot overflow within 255 bytes):
//! - [`Token::Field`]: `name hws : hws value hws ,`, the value a number, a name or a vector;
//! - [`Token::FieldEnd`]: the same ending in `}`, a block's last property;
//! - [`Token::Key`]: `name hws :`, where no field follows;
//! - [`Token::Open`]: `keyword vws {` for `render`, `camera`, `sphere` and `plane`;
//! - [`Token::Fields`]: two to eight fields separated by `vws`, the last a block's last, as one
//!   token (its fields queued in [`Runs`]);
//! - [`Token::Vector`]: `( vws number vws , vws number vws , vws number vws )`.
//!
//! A field or key is fused only where the name is a property name (not a keyword other than
//! `material`) and a name value not a keyword (`true`, `auto`); a token longer than
//! [`MAX_FUSED`] bytes never is. Where a field's shape matches but those rules refuse it, no
//! key is tried either: `logos` then reads the name, the colon and the rest as usual.

use crate::syntax::lexer::{Token, word};

/// The longest fused token: its numbers have well under 300 digits, so none overflows, and
/// every offset into it fits a `u8`.
pub const MAX_FUSED: usize = 255;

/// A fused token's text and where its parts are, as byte offsets into the text, so that the
/// grammar builds its nodes without scanning it again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fused<'s> {
    /// The whole token.
    pub text: &'s str,
    /// A field's or key's name ends here (0 for a vector).
    pub name_end: u8,
    /// A field's value (the whole text for a vector).
    pub value: (u8, u8),
    /// The numbers, each from its sign (if any) to its last digit: a vector's three, or a
    /// number value's one (first).
    pub numbers: [(u8, u8); 3],
}

/// A block's last properties, two or more fused fields and the closing `}` ([`Token::Fields`]).
/// The fields themselves go, in order, to the lexer's [`Runs`] queue, which the grammar empties
/// as it builds them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run<'s> {
    /// From the first field's name to the `}`.
    pub text: &'s str,
    /// How many fields it holds.
    pub count: u8,
}

/// The fields of [`Token::Fields`] tokens not yet built, each with its offset in its run: the
/// lexer appends, the grammar takes from the front, both in token order.
pub type Runs<'s> = std::rc::Rc<std::cell::RefCell<std::collections::VecDeque<(u8, Fused<'s>)>>>;

/// The most fields one run holds. In a block with more, the first fields are handed out one by
/// one until the rest fit in a run.
const MAX_RUN: usize = 8;

impl<'s> Fused<'s> {
    /// A field's or key's name.
    pub fn name(&self) -> &'s str {
        &self.text[..usize::from(self.name_end)]
    }

    /// A field's value as written.
    pub fn value_text(&self) -> &'s str {
        &self.text[usize::from(self.value.0)..usize::from(self.value.1)]
    }
}

/// A fused token found at the start of the text after whitespace: `(offset, token, length)`,
/// the offset being where it begins (past the whitespace).
pub fn scan<'s>(rest: &'s str, runs: &Runs<'s>) -> Option<(usize, Token<'s>, usize)> {
    let all = rest.as_bytes();
    let start = skip_whitespace(all);
    // Scanning only the first MAX_FUSED bytes, every offset fits a u8 and no token is longer.
    let text = &rest[start..];
    let window = &all[start..all.len().min(start + MAX_FUSED)];
    let first = *window.first()?;
    let (token, len) = if first == b'(' {
        let mut numbers = [(0, 0); 3];
        let end = vector(window, 0, &mut numbers)?;
        let fused = Fused {
            text: &text[..end],
            name_end: 0,
            value: (0, end as u8),
            numbers,
        };
        (Token::Vector(fused), end)
    } else if is_name_start(first) {
        match field_or_key(text, window)? {
            (Token::Field(f), len) => run(text, window, f, len, runs),
            other => other,
        }
    } else {
        return None;
    };
    Some((start, token, len))
}

/// Fields after the field `first` (of length `len`) at the start of `text`, up to the one that
/// ends the block: a [`Token::Fields`] whose fields go to `runs`, or else `first` alone.
fn run<'s>(
    text: &'s str,
    b: &[u8],
    first: Fused<'s>,
    len: usize,
    runs: &Runs<'s>,
) -> (Token<'s>, usize) {
    let mut fields = [(0u8, first); MAX_RUN];
    let mut count = 1;
    let mut at = len;
    while count < MAX_RUN {
        let next = skip(b, at, VWS);
        match field_or_key(&text[next..], &b[next..]) {
            Some((Token::Field(f), n)) => {
                fields[count] = (next as u8, f);
                count += 1;
                at = next + n;
            }
            Some((Token::FieldEnd(f), n)) => {
                fields[count] = (next as u8, f);
                count += 1;
                let end = next + n;
                runs.borrow_mut().extend(fields[..count].iter().copied());
                let run = Run {
                    text: &text[..end],
                    count: count as u8,
                };
                return (Token::Fields(run), end);
            }
            _ => break,
        }
    }
    (Token::Field(first), len)
}

/// What `logos` skips between tokens: ASCII whitespace and U+FEFF.
fn skip_whitespace(bytes: &[u8]) -> usize {
    let mut i = 0;
    loop {
        match bytes.get(i) {
            Some(b' ' | b'\t' | b'\r' | b'\n' | b'\x0c') => i += 1,
            Some(0xEF) if bytes.get(i + 1..i + 3) == Some(&[0xBB, 0xBF]) => i += 3,
            _ => return i,
        }
    }
}

/// A field, or else a key, at the start of `text`, whose first [`MAX_FUSED`] bytes are `b`.
/// Offsets below are into `b`, so they fit a `u8`.
fn field_or_key<'s>(text: &'s str, b: &[u8]) -> Option<(Token<'s>, usize)> {
    let name_end = name(b, 0);
    let colon = skip(b, name_end, HWS);
    if b.get(colon) != Some(&b':') {
        return open(text, b, name_end);
    }
    let property = matches!(word(&text[..name_end]), Token::Ident(_) | Token::Material);
    let value = skip(b, colon + 1, HWS);
    let mut numbers = [(0, 0); 3];
    if let Some((value_end, is_name)) = field_value(b, value, &mut numbers) {
        let end = skip(b, value_end, HWS);
        let last = b.get(end).copied();
        if matches!(last, Some(b',' | b'}')) {
            // A name value must not be a keyword (`true`, `auto`).
            let plain_value = !is_name || matches!(word(&text[value..value_end]), Token::Ident(_));
            if !(property && plain_value) {
                return None;
            }
            let len = end + 1;
            let fused = Fused {
                text: &text[..len],
                name_end: name_end as u8,
                value: (value as u8, value_end as u8),
                numbers,
            };
            return Some(match last {
                Some(b',') => (Token::Field(fused), len),
                _ => (Token::FieldEnd(fused), len),
            });
        }
    }
    let key = Fused {
        text: &text[..colon + 1],
        name_end: name_end as u8,
        value: (0, 0),
        numbers: [(0, 0); 3],
    };
    property.then_some((Token::Key(key), colon + 1))
}

/// `keyword {` for the four blocks whose keyword the `{` follows directly, the name (and so
/// the keyword) ending at `name_end`.
fn open<'s>(text: &'s str, b: &[u8], name_end: usize) -> Option<(Token<'s>, usize)> {
    // The brace first: it is one byte, and most names here are not followed by one.
    let brace = skip(b, name_end, VWS);
    if b.get(brace) != Some(&b'{')
        || !matches!(
            word(&text[..name_end]),
            Token::Render | Token::Camera | Token::Sphere | Token::Plane
        )
    {
        return None;
    }
    let len = brace + 1;
    let fused = Fused {
        text: &text[..len],
        name_end: name_end as u8,
        value: (0, 0),
        numbers: [(0, 0); 3],
    };
    Some((Token::Open(fused), len))
}

/// The end of a field's value beginning at `i` (a number, a name or a vector), and whether it
/// is a name; the numbers' ranges go to `numbers`.
fn field_value(b: &[u8], i: usize, numbers: &mut [(u8, u8); 3]) -> Option<(usize, bool)> {
    let first = *b.get(i)?;
    if first == b'(' {
        Some((vector(b, i, numbers)?, false))
    } else if is_name_start(first) {
        Some((name(b, i), true))
    } else {
        let end = number(b, i)?;
        numbers[0] = (i as u8, end as u8);
        Some((end, false))
    }
}

/// The end of the vector beginning with the `(` at `i`; its numbers' ranges go to `numbers`.
fn vector(b: &[u8], i: usize, numbers: &mut [(u8, u8); 3]) -> Option<usize> {
    let mut i = i + 1;
    for (slot, close) in numbers.iter_mut().zip([b',', b',', b')']) {
        let begin = skip(b, i, VWS);
        i = number(b, begin)?;
        *slot = (begin as u8, i as u8);
        i = skip(b, i, VWS);
        if b.get(i) != Some(&close) {
            return None;
        }
        i += 1;
    }
    Some(i)
}

/// The end of the number beginning at `i`: `-?([0-9]+(\.[0-9]+)?|\.[0-9]+)`, running as far as
/// `logos`'s number would (a `.` without a digit after it is not part of it).
fn number(b: &[u8], mut i: usize) -> Option<usize> {
    if i < b.len() && b[i] == b'-' {
        i += 1;
    }
    let int = i;
    i = digits(b, i);
    let whole = i > int;
    if i + 1 < b.len() && b[i] == b'.' && b[i + 1].is_ascii_digit() {
        i = digits(b, i + 2);
    } else if !whole {
        return None;
    }
    Some(i)
}

fn digits(b: &[u8], mut i: usize) -> usize {
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    i
}

/// Bytes that may continue a name: `[A-Za-z0-9_]`, by table (a name is a third of a field).
const NAME: [bool; 256] = {
    let mut table = [false; 256];
    let mut c = 0;
    while c < 256 {
        let b = c as u8;
        table[c] = b.is_ascii_alphanumeric() || b == b'_';
        c += 1;
    }
    table
};

fn is_name_start(b: u8) -> bool {
    b.is_ascii_alphabetic() || b == b'_'
}

/// The end of the name beginning at `i` (whose first byte is a letter or `_`).
fn name(b: &[u8], mut i: usize) -> usize {
    while i < b.len() && NAME[usize::from(b[i])] {
        i += 1;
    }
    i
}

/// `[ \t]`
const HWS: u8 = 1;
/// `[ \t\r\n\f]`
const VWS: u8 = 2;
/// Which whitespace sets each byte is in.
const SPACE: [u8; 256] = {
    let mut table = [0; 256];
    table[b' ' as usize] = HWS | VWS;
    table[b'\t' as usize] = HWS | VWS;
    table[b'\r' as usize] = VWS;
    table[b'\n' as usize] = VWS;
    table[0x0c] = VWS;
    table
};

fn skip(b: &[u8], mut i: usize, set: u8) -> usize {
    while i < b.len() && SPACE[usize::from(b[i])] & set != 0 {
        i += 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What the scanner found: offset, kind and text, name, value, numbers.
    type Scanned<'a> = (usize, &'static str, &'a str, &'a str, &'a str, Vec<&'a str>);

    fn scanned(text: &str) -> Option<Scanned<'_>> {
        let runs = Runs::default();
        let (at, token, len) = scan(text, &runs)?;
        let (kind, fused) = match token {
            Token::Field(f) => ("field", f),
            Token::FieldEnd(f) => ("end", f),
            Token::Key(f) => ("key", f),
            Token::Vector(f) => ("vector", f),
            Token::Open(f) => ("open", f),
            Token::Fields(r) => return Some((at, "fields", r.text, "", "", vec![])),
            other => panic!("{other:?}"),
        };
        assert_eq!(fused.text.len(), len);
        let count = match (kind, fused.value_text().as_bytes().first()) {
            ("vector", _) | (_, Some(b'(')) => 3,
            (_, Some(b'-' | b'.' | b'0'..=b'9')) => 1,
            _ => 0,
        };
        let numbers = fused.numbers[..count]
            .iter()
            .map(|&(a, b)| &fused.text[usize::from(a)..usize::from(b)])
            .collect();
        Some((
            at,
            kind,
            fused.text,
            fused.name(),
            fused.value_text(),
            numbers,
        ))
    }

    #[test]
    fn fused_forms_and_their_parts() {
        assert_eq!(
            scanned("  center: (1, -2.5, .5),"),
            Some((
                2,
                "field",
                "center: (1, -2.5, .5),",
                "center",
                "(1, -2.5, .5)",
                vec!["1", "-2.5", ".5"]
            ))
        );
        assert_eq!(
            scanned("\nmaterial : glass }"),
            Some((1, "end", "material : glass }", "material", "glass", vec![]))
        );
        assert_eq!(
            scanned("r: -2 ,x"),
            Some((0, "field", "r: -2 ,", "r", "-2", vec!["-2"]))
        );
        assert_eq!(
            scanned("eye: f(1)"),
            Some((0, "key", "eye:", "eye", "", vec![]))
        );
        assert_eq!(
            scanned("( 1 ,\n2, -3 )+"),
            Some((
                0,
                "vector",
                "( 1 ,\n2, -3 )",
                "",
                "( 1 ,\n2, -3 )",
                vec!["1", "2", "-3"]
            ))
        );
        assert_eq!(
            scanned("\nsphere \n {"),
            Some((1, "open", "sphere \n {", "sphere", "", vec![]))
        );
        assert_eq!(
            scanned("plane{"),
            Some((0, "open", "plane{", "plane", "", vec![]))
        );
        assert_eq!(
            scanned("\u{FEFF}x: 1,"),
            Some((3, "field", "x: 1,", "x", "1", vec!["1"]))
        );
    }

    #[test]
    fn runs_of_fields() {
        let runs = Runs::default();
        let text = " center: (1, 2, 3),\n  radius: 2,\tmaterial: m }";
        let (at, token, len) = scan(text, &runs).unwrap();
        assert_eq!(at, 1);
        let Token::Fields(run) = token else {
            panic!("{token:?}")
        };
        assert_eq!((run.text, run.count, len), (&text[1..], 3, text.len() - 1));
        let queued: Vec<(u8, &str)> = runs.borrow().iter().map(|(o, f)| (*o, f.text)).collect();
        // Offsets from the run's start, where each field's text is found in it.
        let at = |field: &str| text[1..].find(field).unwrap() as u8;
        assert_eq!(
            queued,
            [
                (0, "center: (1, 2, 3),"),
                (at("radius"), "radius: 2,"),
                (at("material"), "material: m }")
            ]
        );
        // A run broken by anything else is only its first field.
        let runs = Runs::default();
        for text in [
            "a: 1, b: f(2) }",
            "a: 1, b: 2, // c\n }",
            "a: 1, b: 2, c: 3",
        ] {
            let (_, token, _) = scan(text, &runs).unwrap();
            assert!(
                matches!(token, Token::Field(f) if f.text == "a: 1,"),
                "{text}"
            );
        }
        assert!(runs.borrow().is_empty());
    }

    #[test]
    fn what_is_left_to_logos() {
        for text in [
            "material glass {",
            "spheres {",
            "sphere (",
            "sphere: 1,",
            "f: true,",
            "f: auto }",
            "{",
            "(1, 2)",
            "(1, 2, 3, 4)",
            "(1e3, 2, 3)",
            "(- 1, 2, 3)",
            "// comment",
            "1.5",
        ] {
            assert_eq!(scanned(text), None, "{text}");
        }
        // Shapes that are not fields leave a key.
        for text in [
            "k: 1e3,",
            "k: 1.,",
            "k: 2.5abc,",
            "k: x\n,",
            "k: (1, 2, 3)x,",
            "k: 1 2,",
        ] {
            assert_eq!(
                scanned(text).map(|s| (s.1, s.2)),
                Some(("key", "k:")),
                "{text}"
            );
        }
        // Too long to fuse: the field is not found (a key is), and the vector is refused.
        let long = format!("k: {}.5,", "1".repeat(300));
        assert_eq!(scanned(&long).map(|s| (s.1, s.2)), Some(("key", "k:")));
        let long = format!("({}, 1, 1)", "1".repeat(300));
        assert_eq!(scanned(&long), None);
        let edge = format!("k: {},", "1".repeat(MAX_FUSED - 4));
        assert_eq!(scanned(&edge).map(|s| s.2.len()), Some(MAX_FUSED));
        let over = format!("k: {},", "1".repeat(MAX_FUSED - 3));
        assert_eq!(scanned(&over).map(|s| s.1), Some("key"));
    }
}
