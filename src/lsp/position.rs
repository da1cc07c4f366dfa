//! Positions as the Language Server Protocol counts them: a 0-based line and a column in UTF-16
//! code units by default, or in bytes when the client offers UTF-8 (LSP 3.17,
//! `general.positionEncodings`). Lines end at LF, CRLF or a lone CR, as the protocol says and as
//! `rayq check` counts them.

use lsp_types::{Position, Range};

use crate::source::{Source, Span};

/// How columns are counted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// UTF-16 code units: every client understands it.
    Utf16,
    /// Bytes of UTF-8: the text's own offsets.
    Utf8,
}

/// The protocol position of a byte offset.
pub fn position(source: &Source, offset: usize, encoding: Encoding) -> Position {
    let p = source.position(offset);
    let column = match encoding {
        Encoding::Utf16 => p.utf16_column,
        Encoding::Utf8 => offset.min(source.text().len()) - p.line_start,
    };
    Position::new(p.line as u32, column as u32)
}

/// The protocol range of a span.
pub fn range(source: &Source, span: Span, encoding: Encoding) -> Range {
    Range::new(
        position(source, span.start as usize, encoding),
        position(source, span.end as usize, encoding),
    )
}

/// The byte offset of a protocol position. A column past the end of its line means the line's
/// end, and a line past the last means the end of the text (as the protocol asks); a column in
/// the middle of a character means its start.
pub fn offset(source: &Source, at: Position, encoding: Encoding) -> usize {
    let text = source.text();
    let Some(start) = source.line_offset(at.line as usize) else {
        return text.len();
    };
    let line = &text[start..];
    let line = &line[..line.find(['\n', '\r']).unwrap_or(line.len())];
    let want = at.character as usize;
    let mut units = 0;
    for (i, c) in line.char_indices() {
        let next = units
            + match encoding {
                Encoding::Utf16 => c.len_utf16(),
                Encoding::Utf8 => c.len_utf8(),
            };
        if next > want {
            return start + i;
        }
        units = next;
    }
    start + line.len()
}

/// The span of a protocol range.
pub fn span(source: &Source, range: Range, encoding: Encoding) -> Span {
    let start = offset(source, range.start, encoding);
    let end = offset(source, range.end, encoding).max(start);
    Span::new(start, end)
}

/// Positions of offsets in increasing order, each found from the last: a whole document's
/// tokens in time proportional to its length.
pub struct Cursor<'t> {
    text: &'t str,
    encoding: Encoding,
    offset: usize,
    line: u32,
    line_start: usize,
}

impl<'t> Cursor<'t> {
    /// A cursor at the start of `text`.
    pub fn new(text: &'t str, encoding: Encoding) -> Self {
        Cursor {
            text,
            encoding,
            offset: 0,
            line: 0,
            line_start: 0,
        }
    }

    /// The position of `offset`, which is no less than the last one asked for and not inside a
    /// CRLF pair.
    pub fn position(&mut self, offset: usize) -> Position {
        let offset = offset.clamp(self.offset, self.text.len());
        let bytes = self.text.as_bytes();
        for i in self.offset..offset {
            let ends_line = match bytes[i] {
                b'\n' => true,
                b'\r' => bytes.get(i + 1) != Some(&b'\n'),
                _ => false,
            };
            if ends_line {
                self.line += 1;
                self.line_start = i + 1;
            }
        }
        self.offset = offset;
        let before = &self.text[self.line_start..offset];
        let column = match self.encoding {
            Encoding::Utf16 => before.encode_utf16().count(),
            Encoding::Utf8 => before.len(),
        };
        Position::new(self.line, column as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_in_utf16_and_utf8() {
        // "é" is 2 bytes and 1 unit; "😀" 4 bytes and 2 units; "中" 3 bytes and 1 unit;
        // "e\u{301}" (e and a combining acute) 3 bytes and 2 units.
        let text = "// é😀中e\u{301}x\r\nlet a = 1;\rb";
        let source = Source::new("t", text);
        let x = text.find('x').unwrap();
        assert_eq!(
            position(&source, x, Encoding::Utf16),
            Position::new(0, 3 + 1 + 2 + 1 + 2)
        );
        assert_eq!(
            position(&source, x, Encoding::Utf8),
            Position::new(0, x as u32)
        );
        for encoding in [Encoding::Utf16, Encoding::Utf8] {
            // Every offset but the one inside the CRLF pair, which is no place in the text.
            for (i, _) in text
                .char_indices()
                .filter(|&(i, _)| !text[..i].ends_with('\r'))
            {
                assert_eq!(offset(&source, position(&source, i, encoding), encoding), i);
            }
        }
        // CRLF and a lone CR each end a line.
        let b = text.find('b').unwrap();
        assert_eq!(position(&source, b, Encoding::Utf16), Position::new(2, 0));
        // Inside a surrogate pair: the character's start; past the line's end: its end.
        let smiley = text.find('😀').unwrap();
        assert_eq!(
            offset(&source, Position::new(0, 5), Encoding::Utf16),
            smiley
        );
        assert_eq!(
            offset(&source, Position::new(1, 99), Encoding::Utf16),
            text.rfind('\r').unwrap()
        );
        assert_eq!(
            offset(&source, Position::new(9, 0), Encoding::Utf16),
            text.len()
        );
        // The cursor agrees with the one-off lookup.
        for encoding in [Encoding::Utf16, Encoding::Utf8] {
            let mut cursor = Cursor::new(text, encoding);
            for (i, _) in text
                .char_indices()
                .filter(|&(i, _)| !text[..i].ends_with('\r'))
            {
                assert_eq!(cursor.position(i), position(&source, i, encoding), "{i}");
            }
        }
    }
}
