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
//! `-?([0-9]+(\.[0-9]+)?|\.[0-9]+)` (no exponent, so it cannot overflow within 256 bytes):
//! - [`Token::Field`]: `name hws : hws value hws ,`, the value a number, a name or a vector;
//! - [`Token::FieldEnd`]: the same ending in `}`, a block's last property;
//! - [`Token::Key`]: `name hws :`, where no field follows;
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
pub fn scan(rest: &str) -> Option<(usize, Token<'_>, usize)> {
    let bytes = rest.as_bytes();
    let start = skip_whitespace(bytes);
    let at = *bytes.get(start)?;
    let mut numbers = [(0, 0); 3];
    let (token, len) = if at == b'(' {
        let end = vector(bytes, start, &mut numbers)?;
        let len = end - start;
        let text = rest.get(start..end)?;
        let fused = Fused {
            text,
            name_end: 0,
            value: (0, offset(len)?),
            numbers: relative(numbers, start)?,
        };
        (Token::Vector(fused), len)
    } else if is_name_start(at) {
        field_or_key(rest, start)?
    } else {
        return None;
    };
    (len <= MAX_FUSED).then_some((start, token, len))
}

/// `at` as an offset into a fused token (`None` past [`MAX_FUSED`]).
fn offset(at: usize) -> Option<u8> {
    u8::try_from(at).ok()
}

/// Number ranges made relative to the token's start.
fn relative(numbers: [(usize, usize); 3], start: usize) -> Option<[(u8, u8); 3]> {
    let mut out = [(0, 0); 3];
    for (o, (a, b)) in out.iter_mut().zip(numbers) {
        *o = (
            offset(a.saturating_sub(start))?,
            offset(b.saturating_sub(start))?,
        );
    }
    Some(out)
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

/// A field, or else a key, whose name begins at `start`.
fn field_or_key(rest: &str, start: usize) -> Option<(Token<'_>, usize)> {
    let bytes = rest.as_bytes();
    let name_end = name(bytes, start);
    let colon = skip(bytes, name_end, HWS);
    if bytes.get(colon) != Some(&b':') {
        return None;
    }
    let property = matches!(
        word(&rest[start..name_end]),
        Token::Ident(_) | Token::Material
    );
    let value = skip(bytes, colon + 1, HWS);
    let mut numbers = [(0, 0); 3];
    if let Some((value_end, is_name)) = field_value(bytes, value, &mut numbers) {
        let end = skip(bytes, value_end, HWS);
        let last = bytes.get(end).copied();
        if matches!(last, Some(b',' | b'}')) {
            let len = end + 1 - start;
            // A name value must not be a keyword (`true`, `auto`).
            let plain_value = !is_name || matches!(word(&rest[value..value_end]), Token::Ident(_));
            let fusable = property && len <= MAX_FUSED && plain_value;
            if !fusable {
                return None;
            }
            let fused = Fused {
                text: &rest[start..end + 1],
                name_end: offset(name_end - start)?,
                value: (offset(value - start)?, offset(value_end - start)?),
                numbers: relative(numbers, start)?,
            };
            return Some(match last {
                Some(b',') => (Token::Field(fused), len),
                _ => (Token::FieldEnd(fused), len),
            });
        }
    }
    let key = Fused {
        text: &rest[start..colon + 1],
        name_end: offset(name_end - start)?,
        value: (0, 0),
        numbers: [(0, 0); 3],
    };
    property.then_some((Token::Key(key), colon + 1 - start))
}

/// The end of a field's value beginning at `i` (a number, a name or a vector), and whether it
/// is a name; the numbers' ranges go to `numbers`.
fn field_value(bytes: &[u8], i: usize, numbers: &mut [(usize, usize); 3]) -> Option<(usize, bool)> {
    let first = *bytes.get(i)?;
    if first == b'(' {
        Some((vector(bytes, i, numbers)?, false))
    } else if is_name_start(first) {
        Some((name(bytes, i), true))
    } else {
        let end = number(bytes, i)?;
        numbers[0] = (i, end);
        Some((end, false))
    }
}

/// The end of the vector beginning with the `(` at `i`; its numbers' ranges go to `numbers`.
fn vector(bytes: &[u8], i: usize, numbers: &mut [(usize, usize); 3]) -> Option<usize> {
    let mut i = i + 1;
    for (k, close) in [b',', b',', b')'].into_iter().enumerate() {
        let begin = skip(bytes, i, VWS);
        i = number(bytes, begin)?;
        numbers[k] = (begin, i);
        i = skip(bytes, i, VWS);
        if bytes.get(i) != Some(&close) {
            return None;
        }
        i += 1;
    }
    Some(i)
}

/// The end of the number beginning at `i`: `-?([0-9]+(\.[0-9]+)?|\.[0-9]+)`, not followed by
/// another digit or a `.` and digit (which `logos` would read on into).
fn number(bytes: &[u8], i: usize) -> Option<usize> {
    let mut i = i + usize::from(bytes.get(i) == Some(&b'-'));
    let int = digits(bytes, i);
    let whole = int > i;
    i = int;
    if bytes.get(i) == Some(&b'.') {
        let frac = digits(bytes, i + 1);
        if frac > i + 1 {
            i = frac;
        } else if !whole {
            return None;
        }
        // `1.` is the number `1` and a stray `.`: the field's shape ends at the `.` anyway.
    } else if !whole {
        return None;
    }
    Some(i)
}

fn digits(bytes: &[u8], mut i: usize) -> usize {
    while bytes.get(i).is_some_and(u8::is_ascii_digit) {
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
fn name(bytes: &[u8], mut i: usize) -> usize {
    while bytes.get(i).is_some_and(|&c| NAME[usize::from(c)]) {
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

fn skip(bytes: &[u8], mut i: usize, set: u8) -> usize {
    while bytes
        .get(i)
        .is_some_and(|&c| SPACE[usize::from(c)] & set != 0)
    {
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
        let (at, token, len) = scan(text)?;
        let (kind, fused) = match token {
            Token::Field(f) => ("field", f),
            Token::FieldEnd(f) => ("end", f),
            Token::Key(f) => ("key", f),
            Token::Vector(f) => ("vector", f),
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
            scanned("\u{FEFF}x: 1,"),
            Some((3, "field", "x: 1,", "x", "1", vec!["1"]))
        );
    }

    #[test]
    fn what_is_left_to_logos() {
        for text in [
            "sphere {",
            "material glass {",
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
        // Too long to fuse: the field is refused whole, and so is the vector.
        let long = format!("k: {}.5,", "1".repeat(300));
        assert_eq!(scanned(&long), None);
        let long = format!("({}, 1, 1)", "1".repeat(300));
        assert_eq!(scanned(&long), None);
        let edge = format!("k: {},", "1".repeat(MAX_FUSED - 4));
        assert_eq!(scanned(&edge).map(|s| s.2.len()), Some(MAX_FUSED));
        let over = format!("k: {},", "1".repeat(MAX_FUSED - 3));
        assert_eq!(scanned(&over), None);
    }
}
