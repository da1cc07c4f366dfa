//! A scene file's text with its name, byte spans into it, and the one convention for positions:
//! lines end at LF, CRLF or a lone CR (as the Language Server Protocol defines them); columns
//! count characters, from 1. Every report (miette's, JSON Lines) takes its positions from here.

use std::sync::OnceLock;

use miette::{MietteError, MietteSpanContents, SourceCode, SourceSpan, SpanContents};

use crate::limits::MAX_SOURCE_BYTES;

/// A byte range in the source. `u32` keeps the syntax tree small; sources are capped at 1 GiB.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Span {
    /// First byte.
    pub start: u32,
    /// One past the last byte.
    pub end: u32,
}

impl Span {
    /// A span from byte offsets.
    pub fn new(start: usize, end: usize) -> Self {
        Span {
            start: start as u32,
            end: end.max(start) as u32,
        }
    }

    /// An empty span at `at`.
    pub fn at(at: usize) -> Self {
        Span::new(at, at)
    }

    /// The length in bytes.
    pub fn len(self) -> usize {
        (self.end - self.start) as usize
    }

    /// Whether the span is empty.
    pub fn is_empty(self) -> bool {
        self.start == self.end
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }

    /// The span as a byte range.
    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.end as usize
    }

    /// The span as miette wants it.
    pub fn to_miette(self) -> SourceSpan {
        SourceSpan::new((self.start as usize).into(), self.len())
    }
}

/// Why a file could not be read as a scene.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SourceError {
    /// The file is larger than [`MAX_SOURCE_BYTES`].
    TooLarge {
        /// Its size in bytes (at least).
        bytes: u64,
    },
    /// Reading failed.
    Io(String),
}

impl std::fmt::Display for SourceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SourceError::TooLarge { bytes } => write!(
                f,
                "the file is {bytes} bytes; the limit is {MAX_SOURCE_BYTES} bytes"
            ),
            SourceError::Io(message) => f.write_str(message),
        }
    }
}

/// Reads at most [`MAX_SOURCE_BYTES`] from `reader`, refusing more (so a huge input costs no
/// more memory than the limit).
pub fn read_limited(
    mut reader: impl std::io::Read,
    size_hint: u64,
) -> Result<Vec<u8>, SourceError> {
    use std::io::Read;
    let limit = MAX_SOURCE_BYTES as u64;
    if size_hint > limit {
        return Err(SourceError::TooLarge { bytes: size_hint });
    }
    let no_memory = || SourceError::Io("not enough memory to read the file".into());
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(size_hint as usize)
        .map_err(|_| no_memory())?;
    // What fits the hint goes straight into place (a file's size is its hint). The rest (all
    // of standard input) is read in chunks and joined once its end is reached: a vector grown
    // by doubling would hold twice the limit before the limit could be told.
    (&mut reader)
        .take(size_hint)
        .read_to_end(&mut bytes)
        .map_err(|e| SourceError::Io(e.to_string()))?;
    let mut chunks: Vec<Vec<u8>> = Vec::new();
    let mut total = bytes.len() as u64;
    loop {
        let mut chunk = Vec::new();
        chunk.try_reserve_exact(CHUNK).map_err(|_| no_memory())?;
        let n = (&mut reader)
            .take(CHUNK as u64)
            .read_to_end(&mut chunk)
            .map_err(|e| SourceError::Io(e.to_string()))?;
        if n == 0 {
            break;
        }
        total += n as u64;
        if total > limit {
            return Err(SourceError::TooLarge { bytes: total });
        }
        chunks.push(chunk);
    }
    if !chunks.is_empty() {
        bytes
            .try_reserve_exact(total as usize - bytes.len())
            .map_err(|_| no_memory())?;
        for chunk in chunks {
            bytes.extend_from_slice(&chunk);
        }
    }
    Ok(bytes)
}

/// Reads a file's bytes, refusing files over [`MAX_SOURCE_BYTES`] before reading them. The
/// error is a sentence for the user.
pub fn read_file(path: &std::path::Path) -> Result<Vec<u8>, String> {
    let name = path.display();
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read `{name}`: {e}"))?;
    let size = file.metadata().map(|m| m.len()).unwrap_or(0);
    read_limited(file, size).map_err(|e| match e {
        SourceError::Io(message) => format!("cannot read `{name}`: {message}"),
        too_large => format!("`{name}`: {too_large}"),
    })
}

/// A scene file: its display name and its text.
#[derive(Debug)]
pub struct Source {
    name: String,
    text: String,
    /// Line numbers at every [`CHECKPOINT`] bytes, built on first use, so that printing a
    /// diagnostic near the end of a 50 MB file does not rescan the whole file each time.
    checkpoints: OnceLock<Vec<u32>>,
    /// The text with every lone CR replaced by LF, if it has one: miette draws lines at LF and
    /// CRLF only, so this is what it is shown.
    display: OnceLock<Option<String>>,
    /// Where the text does not end in a line break: its last lines (from this byte) with one
    /// added, built on first use. miette draws a label only on a line it can see the end of, so
    /// a problem at the very end ("found the end of the file") is drawn from this copy.
    ending: OnceLock<(usize, String)>,
}

/// How much of an input of unknown length is read at a time.
const CHUNK: usize = 16 << 20;

/// Spacing of the line-number checkpoints, in bytes.
const CHECKPOINT: usize = 1 << 16;

/// A position in the text: 0-based line, and 0-based column in characters and in UTF-16 code
/// units (what the Language Server Protocol counts by default).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Position {
    /// 0-based line.
    pub line: usize,
    /// 0-based column in characters.
    pub column: usize,
    /// 0-based column in UTF-16 code units.
    pub utf16_column: usize,
    /// Byte offset of the start of the line.
    pub line_start: usize,
}

impl Source {
    /// A source from text already known to be UTF-8.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        Source {
            name: name.into(),
            text: text.into(),
            checkpoints: OnceLock::new(),
            display: OnceLock::new(),
            ending: OnceLock::new(),
        }
    }

    /// A source from raw bytes. Invalid UTF-8 is replaced by U+FFFD (which the lexer reports
    /// as `rayq::parse::invalid_utf8`); a file over [`MAX_SOURCE_BYTES`] gives an error.
    pub fn from_bytes(name: impl Into<String>, bytes: Vec<u8>) -> Result<Self, SourceError> {
        if bytes.len() > MAX_SOURCE_BYTES {
            return Err(SourceError::TooLarge {
                bytes: bytes.len() as u64,
            });
        }
        let text = match String::from_utf8(bytes) {
            Ok(text) => text,
            Err(err) => String::from_utf8_lossy(err.as_bytes()).into_owned(),
        };
        if text.len() > MAX_SOURCE_BYTES {
            // Replacement characters can grow the text past the limit.
            return Err(SourceError::TooLarge {
                bytes: text.len() as u64,
            });
        }
        Ok(Source::new(name, text))
    }

    /// The display name (a path, or `<stdin>`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let p = self.position(offset);
        (p.line + 1, p.column + 1)
    }

    /// The position of a byte offset (clamped to the text, and down to a character boundary).
    pub fn position(&self, offset: usize) -> Position {
        let offset = floor_char_boundary(&self.text, offset.min(self.text.len()));
        let line_start = line_start(self.text.as_bytes(), offset);
        let before = &self.text[line_start..offset];
        Position {
            line: self.line_index(offset),
            column: before.chars().count(),
            utf16_column: before.encode_utf16().count(),
            line_start,
        }
    }

    /// The byte offset of the start of 0-based `line`, or `None` past the last line.
    pub fn line_offset(&self, line: usize) -> Option<usize> {
        let checkpoints = self.checkpoints();
        let bytes = self.text.as_bytes();
        // The last checkpoint whose byte lies on `line` or before it.
        let slot = checkpoints
            .partition_point(|&l| l as usize <= line)
            .saturating_sub(1);
        let from = (slot * CHECKPOINT).min(bytes.len());
        let mut current = checkpoints.get(slot).copied().unwrap_or(0) as usize;
        let mut at = line_start(bytes, from);
        while current < line {
            at = next_line_start(bytes, at)?;
            current += 1;
        }
        Some(at)
    }

    /// 0-based line of a byte offset.
    fn line_index(&self, offset: usize) -> usize {
        let slot = offset / CHECKPOINT;
        let base = self.checkpoints().get(slot).copied().unwrap_or(0) as usize;
        let from = (slot * CHECKPOINT).min(offset);
        base + count_line_ends(self.text.as_bytes(), from, offset)
    }

    /// Line ends before byte `k * CHECKPOINT`, for every `k` up to the end of the text.
    fn checkpoints(&self) -> &[u32] {
        self.checkpoints.get_or_init(|| {
            let bytes = self.text.as_bytes();
            let mut lines = 0u32;
            let mut table = Vec::with_capacity(bytes.len() / CHECKPOINT + 1);
            table.push(0);
            let mut from = 0;
            while from + CHECKPOINT <= bytes.len() {
                lines += count_line_ends(bytes, from, from + CHECKPOINT) as u32;
                table.push(lines);
                from += CHECKPOINT;
            }
            table
        })
    }

    fn display_text(&self) -> &str {
        self.display
            .get_or_init(|| {
                has_lone_cr(self.text.as_bytes()).then(|| {
                    let mut bytes = self.text.clone().into_bytes();
                    for i in 0..bytes.len() {
                        if bytes[i] == b'\r' && bytes.get(i + 1) != Some(&b'\n') {
                            bytes[i] = b'\n';
                        }
                    }
                    // Only an ASCII byte was replaced by another.
                    String::from_utf8(bytes).unwrap_or_default()
                })
            })
            .as_deref()
            .unwrap_or(&self.text)
    }
}

/// Whether the byte at `i` ends a line: an LF, or a CR not followed by LF.
fn ends_line(bytes: &[u8], i: usize) -> bool {
    match bytes[i] {
        b'\n' => true,
        b'\r' => bytes.get(i + 1) != Some(&b'\n'),
        _ => false,
    }
}

/// Line ends in `bytes[from..to]`.
fn count_line_ends(bytes: &[u8], from: usize, to: usize) -> usize {
    let lf = bytes[from..to].iter().filter(|&&b| b == b'\n').count();
    let cr = (from..to)
        .filter(|&i| bytes[i] == b'\r' && bytes.get(i + 1) != Some(&b'\n'))
        .count();
    lf + cr
}

fn has_lone_cr(bytes: &[u8]) -> bool {
    (0..bytes.len()).any(|i| bytes[i] == b'\r' && bytes.get(i + 1) != Some(&b'\n'))
}

/// The start of the line holding byte `offset`.
fn line_start(bytes: &[u8], offset: usize) -> usize {
    let mut i = offset;
    while i > 0 {
        if ends_line(bytes, i - 1) {
            return i;
        }
        i -= 1;
    }
    0
}

/// The start of the line after the one holding `offset`, if there is one.
fn next_line_start(bytes: &[u8], offset: usize) -> Option<usize> {
    (offset..bytes.len())
        .find(|&i| ends_line(bytes, i))
        .map(|i| i + 1)
}

/// The end of the line holding `offset`, before its line end.
fn line_end(bytes: &[u8], offset: usize) -> usize {
    (offset..bytes.len())
        .find(|&i| bytes[i] == b'\n' || bytes[i] == b'\r')
        .unwrap_or(bytes.len())
}

/// `offset` moved down to a character boundary.
pub fn floor_char_boundary(text: &str, mut offset: usize) -> usize {
    offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

/// Longest run of source text printed around one label; longer lines (minified files, binary
/// garbage) are cut to a piece of the line around the label.
const MAX_WINDOW: usize = 4096;

/// Lines kept before the end of a text without a final line break, for drawing a label there
/// (miette asks for one or two lines of context).
const ENDING_LINES: usize = 4;
/// How much of a long line is shown before the label.
const CLIP_BEFORE: usize = 60;
/// Longest label underline on a long line.
pub const MAX_LABEL: usize = 160;

impl SourceCode for Source {
    /// Reads the lines around a span, numbering lines and columns by this module's convention
    /// (miette's own `str` reader counts columns in bytes and scans from the start of the text
    /// for every label). With no context before, the contents start at the span, so that
    /// miette's header shows the span's own line and column.
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        let text = self.display_text();
        let bytes = text.as_bytes();
        if span.offset() > text.len() {
            return Err(MietteError::OutOfBounds);
        }
        let start = floor_char_boundary(text, span.offset());
        let end = floor_char_boundary(text, (span.offset() + span.len()).max(start));
        let position = self.position(start);
        if context_lines_before == 0 && context_lines_after == 0 {
            let to = floor_char_boundary(text, end.min(start + MAX_LABEL));
            return Ok(Box::new(MietteSpanContents::new_named(
                self.name.clone(),
                &bytes[start..to],
                SourceSpan::new(start.into(), to - start),
                position.line,
                position.column,
                1,
            )));
        }
        // Whole lines, from the context lines before the span to those after it.
        let mut window_start = position.line_start;
        for _ in 0..context_lines_before {
            if window_start == 0 {
                break;
            }
            window_start = line_start(bytes, window_start - 1);
        }
        if start == bytes.len() && !bytes.is_empty() && bytes.last() != Some(&b'\n') {
            let (from, ending) = self.ending.get_or_init(|| {
                let mut from = line_start(bytes, bytes.len());
                if bytes.len() - from > MAX_WINDOW {
                    // A long last line is drawn clipped, below, never copied.
                    return (usize::MAX, String::new());
                }
                for _ in 0..ENDING_LINES {
                    if from == 0 || bytes.len() - from > MAX_WINDOW {
                        break;
                    }
                    from = line_start(bytes, from - 1);
                }
                (from, format!("{}\n", &text[from..]))
            });
            if window_start >= *from {
                let shown = &ending.as_bytes()[window_start - from..];
                return Ok(Box::new(MietteSpanContents::new_named(
                    self.name.clone(),
                    shown,
                    SourceSpan::new(window_start.into(), shown.len()),
                    self.line_index(window_start),
                    0,
                    count_line_ends(shown, 0, shown.len()).max(1),
                )));
            }
        }
        let mut window_end = end;
        for _ in 0..=context_lines_after {
            match next_line_start(bytes, window_end) {
                Some(next) => window_end = next,
                None => {
                    window_end = bytes.len();
                    break;
                }
            }
        }
        if window_end - window_start > MAX_WINDOW {
            return Ok(Box::new(self.clipped(text, start, end)));
        }
        let lines = count_line_ends(bytes, window_start, window_end);
        Ok(Box::new(MietteSpanContents::new_named(
            self.name.clone(),
            &bytes[window_start..window_end],
            SourceSpan::new(window_start.into(), window_end - window_start),
            self.line_index(window_start),
            0,
            lines.max(1),
        )))
    }
}

impl Source {
    /// A piece of one long line around `start..end`, with its true line and column.
    fn clipped<'a>(&self, text: &'a str, start: usize, end: usize) -> MietteSpanContents<'a> {
        let bytes = text.as_bytes();
        let line_start = line_start(bytes, start);
        let line_end = line_end(bytes, start);
        let from = floor_char_boundary(text, start.saturating_sub(CLIP_BEFORE).max(line_start));
        let to = floor_char_boundary(
            text,
            (end.max(start) + CLIP_BEFORE)
                .min(line_end)
                .max(start.min(line_end)),
        );
        let column = text[line_start..from].chars().count();
        MietteSpanContents::new_named(
            self.name.clone(),
            &bytes[from..to],
            SourceSpan::new(from.into(), to - from),
            self.line_index(from),
            column,
            1,
        )
    }

    /// Shortens a label on a very long line so it prints in one screen.
    pub fn clip_label(&self, span: Span) -> Span {
        let (start, end) = (span.start as usize, span.end as usize);
        if end - start <= MAX_LABEL {
            return span;
        }
        Span::new(
            start,
            floor_char_boundary(&self.text, (start + MAX_LABEL).min(self.text.len())),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_of_unknown_length_is_read_whole() {
        // Past the hint and over several chunks, as standard input is read.
        let len = 2 * CHUNK + 12_345;
        let bytes = read_limited(std::io::Read::take(std::io::repeat(7), len as u64), 100).unwrap();
        assert_eq!(bytes.len(), len);
        assert!(bytes.iter().all(|&b| b == 7));
        let short = read_limited(&b"sphere { }"[..], 0).unwrap();
        assert_eq!(short, b"sphere { }");
    }

    #[test]
    fn line_and_column() {
        let src = Source::new("t", "ab\ncdé\n\nx");
        assert_eq!(src.line_col(0), (1, 1));
        assert_eq!(src.line_col(3), (2, 1));
        assert_eq!(src.line_col(7), (2, 4)); // after `cdé`, é is two bytes, one column
        assert_eq!(src.line_col(9), (4, 1));
    }

    #[test]
    fn lines_end_at_lf_crlf_and_lone_cr() {
        // "a" LF "b" CRLF "c" CR "d": four lines.
        let src = Source::new("t", "a\nb\r\nc\rd");
        assert_eq!(src.line_col(0), (1, 1));
        assert_eq!(src.line_col(2), (2, 1));
        // The LF of a CRLF belongs to the line it ends.
        assert_eq!(src.line_col(4), (2, 3));
        assert_eq!(src.line_col(5), (3, 1));
        assert_eq!(src.line_col(7), (4, 1));
        assert_eq!(src.line_offset(3), Some(7));
        assert_eq!(src.line_offset(4), None);
    }

    #[test]
    fn utf16_columns() {
        // 😀 is one character, two UTF-16 units, four bytes.
        let src = Source::new("t", "x😀y");
        let p = src.position(5);
        assert_eq!((p.column, p.utf16_column), (2, 3));
    }

    #[test]
    fn line_numbers_past_checkpoints() {
        let text = "x\n".repeat(100_000) + "y";
        let src = Source::new("t", text);
        assert_eq!(src.line_col(200_000), (100_001, 1));
        assert_eq!(src.line_col(CHECKPOINT + 2), (CHECKPOINT / 2 + 2, 1));
        assert_eq!(src.line_offset(100_000), Some(200_000));
        assert_eq!(src.line_offset(CHECKPOINT / 2 + 1), Some(CHECKPOINT + 2));
    }

    #[test]
    fn a_crlf_across_a_checkpoint_is_one_line_end() {
        let mut text = "x".repeat(CHECKPOINT - 1);
        text.push_str("\r\ny");
        let src = Source::new("t", text);
        assert_eq!(src.line_col(CHECKPOINT + 1), (2, 1));
    }

    #[test]
    fn invalid_utf8_is_replaced() {
        let src = Source::from_bytes("t", vec![b'a', 0xff, b'b']).unwrap();
        assert_eq!(src.text(), "a\u{FFFD}b");
    }

    /// A label at the very end of a text without a final line break is drawn (from the copy of
    /// its last lines); after a long last line, it is drawn from the clipped line, not copied.
    #[test]
    fn a_label_at_the_end_is_drawn_without_a_final_line_break() {
        use crate::diag::{Code, Diag, Style, render_human};
        let draw = |text: &str| {
            let src = Source::new("t", text);
            let diag = Diag::error(Code::UnexpectedEof, "the end")
                .with_label(Span::at(text.len()), "here");
            let out = render_human(&diag, &src, Style::Plain);
            (
                out,
                src.ending.get().map(|(from, copy)| (*from, copy.len())),
            )
        };
        for text in ["a\nb\nlight point", "light point", "x\r\ny"] {
            let (out, ending) = draw(text);
            assert!(out.contains("╰── here"), "{text:?}: {out}");
            assert!(ending.is_some_and(|(_, len)| len <= text.len() + 1));
        }
        let long = format!("a\n{}", "x".repeat(3 * MAX_WINDOW));
        let (out, ending) = draw(&long);
        assert!(out.contains("the end"), "{out}");
        assert_eq!(ending, Some((usize::MAX, 0)), "nothing copied");
    }
}
