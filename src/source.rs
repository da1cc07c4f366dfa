//! A scene file's text with its name, and the line/column arithmetic for printing diagnostics.

use std::sync::OnceLock;

use miette::{MietteError, MietteSpanContents, SourceCode, SourceSpan, SpanContents};

use crate::diag::{Code, Diag};
use crate::syntax::Span;

/// The largest scene file accepted, in bytes. Spans are `u32`; 1 GiB leaves headroom.
pub const MAX_SOURCE_BYTES: usize = 1 << 30;

/// Reads a file's bytes, refusing files over [`MAX_SOURCE_BYTES`] before reading them (so a
/// huge file costs no memory). The error is a sentence for the user.
pub fn read_limited(path: &std::path::Path) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let name = path.display();
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read `{name}`: {e}"))?;
    let limit = MAX_SOURCE_BYTES as u64;
    let size = file.metadata().map(|m| m.len()).unwrap_or(0);
    if size > limit {
        return Err(format!(
            "`{name}` is {size} bytes; the limit is {limit} bytes"
        ));
    }
    let mut bytes = Vec::with_capacity(size as usize);
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read `{name}`: {e}"))?;
    Ok(bytes)
}

/// A scene file: its display name and its text.
#[derive(Debug)]
pub struct Source {
    name: String,
    text: String,
    /// Line numbers at every `CHECKPOINT` bytes, built on first use, so that printing a
    /// diagnostic near the end of a 50 MB file does not rescan the whole file each time.
    checkpoints: OnceLock<Vec<u32>>,
}

/// Spacing of the line-number checkpoints, in bytes.
const CHECKPOINT: usize = 1 << 16;

impl Source {
    /// A source from text already known to be UTF-8.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        Source {
            name: name.into(),
            text: text.into(),
            checkpoints: OnceLock::new(),
        }
    }

    /// A source from raw bytes. Invalid UTF-8 is replaced by U+FFFD (which the lexer reports
    /// as `rayq::parse::invalid_utf8`); a file over [`MAX_SOURCE_BYTES`] gives an error.
    pub fn from_bytes(name: impl Into<String>, bytes: Vec<u8>) -> Result<Self, Diag> {
        if bytes.len() > MAX_SOURCE_BYTES {
            return Err(Diag::error(
                Code::FileTooLarge,
                format!(
                    "the file is {} bytes; the limit is {} bytes",
                    bytes.len(),
                    MAX_SOURCE_BYTES
                ),
            ));
        }
        let text = match String::from_utf8(bytes) {
            Ok(text) => text,
            Err(err) => String::from_utf8_lossy(err.as_bytes()).into_owned(),
        };
        if text.len() > MAX_SOURCE_BYTES {
            // Replacement characters can grow the text past the limit.
            return Err(Diag::error(
                Code::FileTooLarge,
                "the file is too large once its invalid UTF-8 is replaced",
            ));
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
        let offset = floor_char_boundary(&self.text, offset.min(self.text.len()));
        let line0 = self.line_index(offset);
        let line_start = self.text[..offset].rfind('\n').map_or(0, |i| i + 1);
        let column = self.text[line_start..offset].chars().count() + 1;
        (line0 + 1, column)
    }

    /// 0-based line of a byte offset.
    fn line_index(&self, offset: usize) -> usize {
        let checkpoints = self.checkpoints.get_or_init(|| {
            let bytes = self.text.as_bytes();
            let mut lines = 0u32;
            let mut table = Vec::with_capacity(bytes.len() / CHECKPOINT + 1);
            for chunk in bytes.chunks(CHECKPOINT) {
                table.push(lines);
                lines += count_newlines(chunk);
            }
            table
        });
        let slot = offset / CHECKPOINT;
        let base = checkpoints.get(slot).copied().unwrap_or(0) as usize;
        let from = (slot * CHECKPOINT).min(offset);
        base + count_newlines(&self.text.as_bytes()[from..offset]) as usize
    }
}

fn count_newlines(bytes: &[u8]) -> u32 {
    bytes.iter().filter(|&&b| b == b'\n').count() as u32
}

fn floor_char_boundary(text: &str, mut offset: usize) -> usize {
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

impl SourceCode for Source {
    /// Reads the lines around a span. miette's own `str` implementation scans from the start
    /// of the text for every label; this one scans only the window around the span and takes
    /// the line number from the checkpoints.
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        let text = self.text.as_str();
        let start = span.offset().min(text.len());
        let end = (span.offset() + span.len()).min(text.len());
        if span.offset() > text.len() {
            return Err(MietteError::OutOfBounds);
        }
        // The window: whole lines, from the context lines before the span to those after it.
        let line_start = |pos: usize| text[..pos].rfind('\n').map_or(0, |i| i + 1);
        let mut window_start = line_start(start);
        for _ in 0..context_lines_before {
            if window_start == 0 {
                break;
            }
            window_start = line_start(window_start - 1);
        }
        let mut window_end = end;
        for _ in 0..=context_lines_after {
            match text[window_end..].find('\n') {
                Some(i) => window_end += i + 1,
                None => {
                    window_end = text.len();
                    break;
                }
            }
        }
        if window_end - window_start > MAX_WINDOW {
            return Ok(Box::new(self.clipped(start, end)));
        }
        let window = &text[window_start..window_end];
        let local = SourceSpan::new((start - window_start).into(), end - start);
        let inner = window.read_span(&local, context_lines_before, context_lines_after)?;
        let data_start = inner.span().offset() + window_start;
        let first_line = self.line_index(window_start) + inner.line();
        Ok(Box::new(MietteSpanContents::new_named(
            self.name.clone(),
            inner.data(),
            SourceSpan::new(data_start.into(), inner.span().len()),
            first_line,
            inner.column(),
            inner.line_count(),
        )))
    }
}

/// Longest run of source text printed around one label; longer lines (minified files, binary
/// garbage) are cut to a piece of the line around the label.
const MAX_WINDOW: usize = 4096;
/// How much of a long line is shown before the label.
const CLIP_BEFORE: usize = 60;
/// Longest label underline on a long line.
pub const MAX_LABEL: usize = 160;

impl Source {
    /// A piece of one long line around `start..end`, with its true line and column.
    fn clipped(&self, start: usize, end: usize) -> MietteSpanContents<'_> {
        let text = self.text.as_str();
        let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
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
            &text.as_bytes()[from..to],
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

impl Span {
    /// The span as miette wants it.
    pub fn to_miette(self) -> SourceSpan {
        SourceSpan::new((self.start as usize).into(), self.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column() {
        let src = Source::new("t", "ab\ncdé\n\nx");
        assert_eq!(src.line_col(0), (1, 1));
        assert_eq!(src.line_col(3), (2, 1));
        assert_eq!(src.line_col(7), (2, 4)); // after `cdé`, é is two bytes, one column
        assert_eq!(src.line_col(9), (4, 1));
    }

    #[test]
    fn line_numbers_past_checkpoints() {
        let text = "x\n".repeat(100_000) + "y";
        let src = Source::new("t", text);
        assert_eq!(src.line_col(200_000), (100_001, 1));
        assert_eq!(src.line_col(CHECKPOINT + 2), (CHECKPOINT / 2 + 2, 1));
    }

    #[test]
    fn invalid_utf8_is_replaced() {
        let src = Source::from_bytes("t", vec![b'a', 0xff, b'b']).unwrap();
        assert_eq!(src.text(), "a\u{FFFD}b");
    }
}
