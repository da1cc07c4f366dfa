//! Grammar glue: cuts the token stream into top-level items, runs the generated LALRPOP parser
//! on each, and words its errors for people.
//!
//! Parsing item by item keeps memory proportional to a chunk of items rather than the file (a
//! 100,000-sphere scene never holds more than a few segments' trees, see [`parse_items`]), and
//! gives error recovery at every item keyword for free: the splitter knows the brace structure, so a block whose `}` is
//! missing is closed where the next item begins, with one diagnostic that points at both places.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::convert::Infallible;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

use lalrpop_util::{ErrorRecovery, ParseError};

use crate::diag::{Code, Diag, Diagnostics, did_you_mean};
use crate::syntax::Span;
use crate::syntax::ast::*;
use crate::syntax::fused::{Fused, Run, Runs};
use crate::syntax::lexer::{ITEM_KEYWORDS, Lexer, Spanned, Token, parse_number, word};

lalrpop_util::lalrpop_mod!(
    #[allow(clippy::all, clippy::pedantic, unused, missing_docs)]
    grammar,
    "/scene.rs"
);

/// Parses a whole source, collecting every item (tests, `--dump ast`).
pub fn parse(source: &str) -> (Vec<Item<'_>>, Vec<Diag>) {
    let mut diags = Diagnostics::with_cap(usize::MAX);
    let mut items = Vec::new();
    parse_items(source, &mut diags, |chunk| items.extend_from_slice(chunk));
    (items, diags.into_vec())
}

/// Parses `source` one top-level item at a time, handing each to `each` (a chunk at a time) as
/// soon as it is built.
/// Lexical and syntax errors go to `diags` in source order.
///
/// Two fast paths come first, each trusted only where it met no problem at all: vector
/// literals lexed as one token ([`Token::Vector`]), and, for large sources, segments of the
/// file parsed in parallel. At the first sign of trouble (any diagnostic, or a segment that does
/// not end where an item ends) the source is parsed again from the start exactly as it always
/// was, skipping the items already handed out, so diagnostics and their wording never depend
/// on the fast paths: an error-free prefix parses to the same items either way.
pub fn parse_items<'s>(
    source: &'s str,
    diags: &mut Diagnostics,
    mut each: impl FnMut(&[Item<'s>]),
) {
    let delivered = match segment_cuts(source) {
        Some(cuts) => parse_parallel(source, &cuts, &mut each),
        None => {
            let mut delivered = 0;
            let clean = parse_clean(source, 0, &AtomicBool::new(false), |items| {
                delivered += items.len();
                each(&items);
            });
            (!clean).then_some(delivered)
        }
    };
    if let Some(skip) = delivered {
        parse_exact(source, diags, skip, each);
    }
}

/// The plain path: every diagnostic, in source order. The first `skip` items (already handed
/// out by a fast path) are parsed again but not handed out.
fn parse_exact<'s>(
    source: &'s str,
    diags: &mut Diagnostics,
    mut skip: usize,
    mut each: impl FnMut(&[Item<'s>]),
) {
    let trailing = run(source, 0, false, |items, found, _| {
        for diag in found {
            diags.syntax(diag);
        }
        let skipped = skip.min(items.len());
        skip -= skipped;
        if skipped < items.len() {
            each(&items[skipped..]);
        }
        true
    });
    // Problems found after the last item (a stray character, an unclosed comment).
    for diag in trailing {
        diags.syntax(diag);
    }
}

/// Parses `text`, which begins at byte `base` of the source, with fused vectors, handing out
/// items chunk by chunk while no problem of any kind is met. True if the whole text parsed
/// without one (and so ended where an item ends); false once something was wrong or `cancel`
/// was set, the items handed out until then being exactly those the plain path gives.
fn parse_clean<'s>(
    text: &'s str,
    base: usize,
    cancel: &AtomicBool,
    mut deliver: impl FnMut(Vec<Item<'s>>),
) -> bool {
    let mut clean = true;
    let trailing = run(text, base, true, |items, found, errors| {
        if errors || !found.is_empty() || cancel.load(Ordering::Relaxed) {
            clean = false;
            return false;
        }
        if !items.is_empty() {
            deliver(items);
        }
        true
    });
    clean && trailing.is_empty()
}

/// Sources at least this large are parsed in segments on several threads.
const PARALLEL_MIN: usize = 512 * 1024;
/// Roughly how much of the source one segment is: big enough that its setup is noise, small
/// enough that the window of parsed segments waiting to be handed out stays a few megabytes.
const SEGMENT_BYTES: usize = 64 * 1024;
/// The most segments parsed ahead of the one being handed out.
const MAX_WINDOW: usize = 8;

/// Where to cut a large source into segments (the first is 0, the last the length), or `None`
/// to parse it on this thread: small, one thread, or already on a worker of some thread pool
/// (that pool's threads are busy with its own work; a parse pool beside them would
/// oversubscribe the cores).
fn segment_cuts(source: &str) -> Option<Vec<usize>> {
    if source.len() < PARALLEL_MIN
        || rayon::current_thread_index().is_some()
        || rayon::current_num_threads() < 2
    {
        return None;
    }
    let mut cuts = vec![0];
    let mut from = SEGMENT_BYTES;
    while from < source.len() {
        let Some(cut) = item_start_after(source, from) else {
            break;
        };
        cuts.push(cut);
        from = cut + SEGMENT_BYTES;
    }
    cuts.push(source.len());
    (cuts.len() > 2).then_some(cuts)
}

/// The first place after `from` that very likely begins a top-level item: the start of a line
/// that begins with an item keyword. Only likely: it may be inside a comment or a block, which
/// the segments on either side then show (they do not parse cleanly).
fn item_start_after(source: &str, from: usize) -> Option<usize> {
    let bytes = source.as_bytes();
    let mut at = from;
    loop {
        let line = at + source.get(at..)?.find('\n')? + 1;
        let rest = &bytes[line..];
        // Not `material:` (a property at the start of a line).
        let keyword = ITEM_KEYWORDS.iter().any(|k| {
            rest.starts_with(k.as_bytes())
                && rest
                    .get(k.len())
                    .is_some_and(|&c| !(c.is_ascii_alphanumeric() || c == b'_' || c == b':'))
        });
        if keyword {
            return Some(line);
        }
        at = line;
    }
}

/// A segment's result: its clean chunks of items, and whether all of it was clean.
type Segment<'s> = (Vec<Vec<Item<'s>>>, bool);

/// Parses the segment `start..end` of `source` on the fast path, keeping its items.
fn parse_segment<'s>(
    source: &'s str,
    start: usize,
    end: usize,
    cancel: &AtomicBool,
) -> Segment<'s> {
    let mut chunks = Vec::new();
    let clean = parse_clean(&source[start..end], start, cancel, |items| {
        chunks.push(items)
    });
    (chunks, clean)
}

/// Parses the segments between `cuts` on the thread pool, a few ahead at a time, and hands
/// their items to `each` in order on this thread. `None` if every segment was clean; otherwise
/// the number of items handed out, all from before the first problem.
fn parse_parallel<'s>(
    source: &'s str,
    cuts: &[usize],
    each: &mut impl FnMut(&[Item<'s>]),
) -> Option<usize> {
    let count = cuts.len() - 1;
    // Enough to keep every worker busy while this thread checks; few enough that the trees
    // waiting to be handed out stay a few megabytes.
    let window = (2 * rayon::current_num_threads()).min(MAX_WINDOW);
    let cancel = AtomicBool::new(false);
    // Whoever sets a segment's flag parses it: a worker, or this thread when it needs the
    // segment before any worker began it (so a machine whose other cores are busy degrades to
    // the one-thread speed rather than waiting for workers that do not get to run).
    let claimed: Vec<AtomicBool> = (0..count).map(|_| AtomicBool::new(false)).collect();
    let mut delivered = 0;
    let mut clean = true;
    // This thread parses and checks too, so the workers are one fewer than the cores: with as
    // many workers as cores, their spinning took the checker's core, and repeated compiles in
    // one process (a benchmark, the viewer's reloads) ran 60% slower than on one thread.
    let Ok(pool) = rayon::ThreadPoolBuilder::new()
        .num_threads(rayon::current_num_threads() - 1)
        .build()
    else {
        return Some(0);
    };
    pool.in_place_scope(|scope| {
        let (sender, receiver) = mpsc::channel::<(usize, Segment<'s>)>();
        let mut ready: Vec<Option<Segment<'s>>> = (0..count).map(|_| None).collect();
        // Segments this thread parsed itself.
        let mut mine = vec![false; count];
        let mut spawned = 0;
        for next in 0..count {
            while spawned < count && spawned < next + window {
                let (index, sender, cancel) = (spawned, sender.clone(), &cancel);
                let (start, end) = (cuts[index], cuts[index + 1]);
                let claimed = &claimed[index];
                scope.spawn(move |_| {
                    if claimed.swap(true, Ordering::AcqRel) {
                        return;
                    }
                    let parsed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        parse_segment(source, start, end, cancel)
                    }));
                    // A panic is left for the plain path to meet again, on the caller's thread.
                    let _ = sender.send((index, parsed.unwrap_or_else(|_| (Vec::new(), false))));
                });
                spawned += 1;
            }
            let segment_clean =
                if ready[next].is_none() && !claimed[next].swap(true, Ordering::AcqRel) {
                    let (start, end) = (cuts[next], cuts[next + 1]);
                    parse_clean(&source[start..end], start, &cancel, |items| {
                        delivered += items.len();
                        each(&items);
                    })
                } else {
                    while ready[next].is_none() {
                        match receiver.try_recv() {
                            Ok((index, segment)) => {
                                ready[index] = Some(segment);
                                continue;
                            }
                            Err(mpsc::TryRecvError::Disconnected) => break,
                            Err(mpsc::TryRecvError::Empty) => {}
                        }
                        // Rather than wait, parse a later segment that no worker has begun.
                        let idle =
                            (next + 1..spawned).find(|&j| !claimed[j].swap(true, Ordering::AcqRel));
                        if let Some(j) = idle {
                            ready[j] = Some(parse_segment(source, cuts[j], cuts[j + 1], &cancel));
                            mine[j] = true;
                            continue;
                        }
                        match receiver.recv() {
                            Ok((index, segment)) => ready[index] = Some(segment),
                            Err(_) => break,
                        }
                    }
                    let (chunks, segment_clean) = ready[next].take().unwrap_or_default();
                    for items in &chunks {
                        delivered += items.len();
                        each(items);
                    }
                    // A worker's trees go back to the pool to be freed: freeing them here would
                    // hand every block to another thread's malloc arena, under its lock.
                    if !mine[next] {
                        scope.spawn(move |_| drop(chunks));
                    }
                    segment_clean
                };
            if !segment_clean {
                clean = false;
                cancel.store(true, Ordering::Relaxed);
                break;
            }
        }
    });
    (!clean).then_some(delivered)
}

/// Runs the splitter and the generated parser over `text` (byte `base` onwards of the source),
/// handing `on_chunk` each chunk's items, its diagnostics in source order and whether the
/// parser met an error; stops when it returns false. Returns the problems found after the
/// last item.
fn run<'s>(
    text: &'s str,
    base: usize,
    fuse: bool,
    mut on_chunk: impl FnMut(Vec<Item<'s>>, Vec<Diag>, bool) -> bool,
) -> Vec<Diag> {
    let recent = Rc::new(RefCell::new(Recent::default()));
    let mut splitter = Splitter::new(text, base, fuse, recent.clone());
    let parser = grammar::ChunkParser::new();
    let mut ctx = Ctx {
        source_len: base + text.len(),
        diags: Vec::new(),
        runs: splitter.lexer.runs(),
        recent,
        deep_reported: false,
        error_block: None,
        errors: false,
    };
    while splitter.start_chunk() {
        ctx.deep_reported = false;
        ctx.error_block = None;
        ctx.errors = false;
        let result = parser.parse(&mut ctx, ChunkTokens(&mut splitter));
        let items = match result {
            Ok(items) => items,
            Err(error) => {
                ctx.report(error);
                Vec::new()
            }
        };
        // Lexer, splitter and parser diagnostics of this item, in source order. Nesting past
        // the splitter's limits is also past the grammar's: report it once.
        let mut found = std::mem::take(&mut splitter.diags);
        if found.iter().any(|d| d.code == Code::NestedTooDeeply) {
            ctx.diags.retain(|d| d.code != Code::NestedTooDeeply);
        }
        found.append(&mut ctx.diags);
        found.sort_by_key(|d| d.primary_span().map(|s| s.start));
        if !on_chunk(items, found, ctx.errors) {
            return Vec::new();
        }
    }
    std::mem::take(&mut splitter.diags)
}

/// The last few tokens handed to the parser, so that an error can say what came before it
/// ("expected `:` after property name `radius`").
#[derive(Default)]
struct Recent<'s> {
    /// A ring of the last `RECENT` tokens, with the innermost open `{` (`u32::MAX`: none)
    /// each was read in.
    ring: [Option<(Spanned<'s>, u32)>; RECENT],
    /// Where the next token goes in `ring`.
    head: usize,
    /// The innermost open `{` now.
    block: u32,
    /// The token after the end of the current chunk, if it was cut before it.
    next: Option<Spanned<'s>>,
}

const RECENT: usize = 8;

/// Top-level items parsed per call of the generated parser on the plain path. Small enough
/// that a chunk's syntax trees stay a few tens of kilobytes. (Some diagnostics are given once
/// per chunk: changing it changes them.)
const ITEMS_PER_CHUNK: u32 = 64;
/// The same on the fast path, which words no diagnostics. With mimalloc, 64 runs 2% fewer
/// instructions than 8 (which suited glibc's per-thread cache better).
const FAST_ITEMS_PER_CHUNK: u32 = 64;

/// Open parentheses allowed in one item (the grammar's expression depth limit is lower).
const MAX_PARENS: u32 = 256;
/// Open braces allowed (the grammar's loop depth limit is lower).
const MAX_BRACES: usize = 64;
/// `-` signs allowed in a row.
const MAX_MINUS_RUN: u32 = 256;

impl<'s> Recent<'s> {
    fn push(&mut self, token: Spanned<'s>, block: u32) {
        self.ring[self.head] = Some((token, block));
        self.head = (self.head + 1) % RECENT;
    }

    /// The ring from the newest token back.
    fn newest_first(&self) -> impl Iterator<Item = &(Spanned<'s>, u32)> {
        (1..=RECENT).filter_map(move |i| self.ring[(self.head + RECENT - i) % RECENT].as_ref())
    }

    /// The block a token (by its start) was read in.
    fn block_of(&self, start: usize) -> u32 {
        self.newest_first()
            .find(|((s, _, _), _)| *s == start)
            .map_or(self.block, |(_, b)| *b)
    }

    /// The tokens that end at or before `offset`, nearest first.
    fn before(&self, offset: usize) -> impl Iterator<Item = &Token<'s>> {
        self.newest_first()
            .filter(move |((_, _, end), _)| *end <= offset)
            .map(|((_, t, _), _)| t)
    }
}

/// How many tokens the splitter may read ahead.
const AHEAD: usize = 2;

/// The splitter's tokens read ahead: a queue of at most [`AHEAD`], without a `VecDeque`'s
/// bookkeeping on every token.
#[derive(Default)]
struct Ahead<'s>([Option<Spanned<'s>>; AHEAD]);

impl<'s> Ahead<'s> {
    fn len(&self) -> usize {
        self.0.iter().take_while(|t| t.is_some()).count()
    }

    /// Appends a token (there is room: [`Splitter::peek`] reads no further).
    fn push_back(&mut self, token: Spanned<'s>) {
        if let Some(slot) = self.0.iter_mut().find(|t| t.is_none()) {
            *slot = Some(token);
        }
    }

    fn get(&self, n: usize) -> Option<Spanned<'s>> {
        self.0.get(n).copied().flatten()
    }

    fn pop_front(&mut self) {
        self.0[0] = self.0[1].take();
    }
}

/// What kind of braces a `{` opened.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Braces {
    /// A property block: `sphere { ... }`.
    Properties,
    /// A loop body: `for i in 0..3 { ... }`.
    Items,
}

/// Cuts the token stream into top-level items by following the braces.
struct Splitter<'s> {
    lexer: Lexer<'s>,
    source: &'s str,
    /// Where `source` begins in the whole source: added to every span.
    base: usize,
    /// Real tokens read ahead (at most two: `material` needs to see whether `:` follows).
    ahead: Ahead<'s>,
    /// Tokens made up by the splitter (closing braces, a `;`) to hand out first.
    injected: VecDeque<Spanned<'s>>,
    /// The open braces: what they opened and where.
    open: Vec<(Braces, Span)>,
    /// A `for` was seen and its body's `{` not yet.
    for_header: bool,
    /// The current item's first token.
    first: Option<Token<'s>>,
    /// Whether the current item has had a `;` at depth 0 (for `let`).
    ended: bool,
    /// The current item is over.
    over: bool,
    /// Items finished in the current chunk.
    items: u32,
    /// Open parentheses in the current item.
    parens: u32,
    /// Consecutive `-` tokens just handed out.
    minus_run: u32,
    /// Whether nesting past the splitter's limits was reported in this item.
    deep_reported: bool,
    recent: Rc<RefCell<Recent<'s>>>,
    /// The last token handed out.
    last: Option<Spanned<'s>>,
    /// The fast path (fused vectors), whose problems are never worded: `recent` is not kept.
    fast: bool,
    /// Lexical and structural diagnostics of the current item.
    diags: Vec<Diag>,
}

impl<'s> Splitter<'s> {
    fn new(source: &'s str, base: usize, fuse: bool, recent: Rc<RefCell<Recent<'s>>>) -> Self {
        Splitter {
            lexer: if fuse {
                Lexer::fused(source)
            } else {
                Lexer::new(source)
            },
            source,
            base,
            ahead: Ahead::default(),
            injected: VecDeque::new(),
            open: Vec::new(),
            for_header: false,
            first: None,
            ended: false,
            over: false,
            items: 0,
            parens: 0,
            minus_run: 0,
            deep_reported: false,
            recent,
            last: None,
            fast: fuse,
            diags: Vec::new(),
        }
    }

    /// Begins the next chunk of items; false at the end of the input.
    fn start_chunk(&mut self) -> bool {
        self.items = 0;
        self.recent.borrow_mut().next = None;
        self.start_item();
        self.peek(0).is_some()
    }

    /// Begins the next item of the chunk.
    fn start_item(&mut self) {
        self.over = false;
        self.first = None;
        self.ended = false;
        self.parens = 0;
        self.minus_run = 0;
        self.deep_reported = false;
    }

    /// The `n`th real token ahead, reading from the lexer as needed.
    fn peek(&mut self, n: usize) -> Option<Spanned<'s>> {
        if n >= AHEAD {
            return None;
        }
        while self.ahead.len() <= n {
            let diags = &mut self.diags;
            let (start, token, end) = self.lexer.next_token(&mut |d| diags.push(d))?;
            self.ahead
                .push_back((start + self.base, token, end + self.base));
        }
        self.ahead.get(n)
    }

    /// The next token of the current item, or `None` where the item ends.
    fn next_token(&mut self) -> Option<Spanned<'s>> {
        if self.fast {
            // Nothing here will be worded for people: `recent` is not needed.
            let token = self.next_token_inner();
            if token.is_some() {
                self.last = token;
            }
            return token;
        }
        let block = self.innermost();
        let token = self.next_token_inner();
        if token.is_some() {
            self.last = token;
        }
        let mut recent = self.recent.borrow_mut();
        if let Some(token) = token {
            recent.push(token, block);
        }
        recent.block = self.innermost();
        token
    }

    fn innermost(&self) -> u32 {
        self.open.last().map_or(u32::MAX, |(_, span)| span.start)
    }

    fn next_token_inner(&mut self) -> Option<Spanned<'s>> {
        loop {
            if let Some(token) = self.injected.pop_front() {
                return Some(token);
            }
            if self.over {
                // Items go to the parser in chunks: one parse call per item made its stack
                // allocations (and their regrowth) a fifth of the parse time.
                self.items += 1;
                let next = self.peek(0);
                let per_chunk = if self.fast {
                    FAST_ITEMS_PER_CHUNK
                } else {
                    ITEMS_PER_CHUNK
                };
                if self.items >= per_chunk || next.is_none() {
                    self.recent.borrow_mut().next = next;
                    return None;
                }
                self.start_item();
            }
            let Some(token) = self.peek(0) else {
                return self.end_of_input();
            };
            let (start, kind, end) = token;
            match self.open.last().copied() {
                None => {
                    if kind.starts_item() && self.first.is_some() {
                        if let Some(semi) = self.cut_before(token) {
                            return Some(semi);
                        }
                        continue;
                    }
                    if matches!(kind, Token::RBrace | Token::FieldEnd(_) | Token::Fields(_)) {
                        self.ahead.pop_front();
                        self.diags.push(
                            Diag::error(Code::UnmatchedBrace, "unmatched `}`")
                                .with_label(Span::new(start, end), "no `{` is open here")
                                .with_help("remove it, or add the `{` it was meant to close"),
                        );
                        continue;
                    }
                }
                Some((Braces::Properties, _)) if self.begins_item_here(kind) => {
                    return self.close_unclosed(token);
                }
                _ => {}
            }
            self.ahead.pop_front();
            self.first.get_or_insert(kind);
            // The parser's stack grows with every open `(`, `{` and prefix `-`; past these
            // limits the nested part is skipped (and reported), so no input can make it grow
            // without bound. The grammar's own depth limits are lower, so nothing valid is lost.
            self.minus_run = if matches!(kind, Token::Minus) {
                self.minus_run + 1
            } else {
                0
            };
            match kind {
                Token::LParen if self.parens >= MAX_PARENS => {
                    // `f(...)` stays a call: stand in `(Invalid)` for the skipped part.
                    let skipped = self.skip_nested(token);
                    self.injected.push_back(skipped);
                    self.injected
                        .push_back((skipped.2, Token::RParen, skipped.2));
                    return Some((start, Token::LParen, end));
                }
                Token::LBrace if self.open.len() >= MAX_BRACES => {
                    let skipped = self.skip_nested(token);
                    // Stand in an empty block for the skipped one, keeping the braces balanced.
                    self.injected
                        .push_back((skipped.2, Token::RBrace, skipped.2));
                    return Some((skipped.0, Token::LBrace, skipped.0 + 1));
                }
                // A fused vector is a parenthesis too, and `sphere {` a brace: past the limits
                // they are reported (so the plain path takes over and words it).
                Token::Vector(_) if self.parens >= MAX_PARENS => {
                    self.too_deep(Span::new(start, end));
                }
                Token::Open(_) if self.open.len() >= MAX_BRACES => {
                    self.too_deep(Span::new(start, end));
                }
                Token::Minus if self.minus_run > MAX_MINUS_RUN => {
                    self.too_deep(Span::new(start, end));
                    continue;
                }
                Token::LParen => self.parens += 1,
                Token::RParen => self.parens = self.parens.saturating_sub(1),
                _ => {}
            }
            match kind {
                Token::LBrace | Token::Open(_) => {
                    let braces = if std::mem::take(&mut self.for_header) {
                        Braces::Items
                    } else {
                        Braces::Properties
                    };
                    self.open.push((braces, Span::new(start, end)));
                }
                Token::RBrace | Token::FieldEnd(_) | Token::Fields(_) => {
                    self.open.pop();
                    if self.open.is_empty() {
                        self.over = true;
                    }
                }
                Token::For => self.for_header = true,
                Token::Semi if self.open.is_empty() => {
                    self.ended = true;
                    self.over = true;
                }
                _ => {}
            }
            return Some(token);
        }
    }

    /// Skips from an opening `(` or `{` to its partner (or to where the item must end),
    /// returning one `Invalid` token in its place.
    fn skip_nested(&mut self, open: Spanned<'s>) -> Spanned<'s> {
        let mut depth = 1u32;
        let mut end = open.2;
        while let Some((_, kind, token_end)) = self.peek(0) {
            let closes = match kind {
                Token::LParen | Token::LBrace | Token::Open(_) => {
                    depth += 1;
                    false
                }
                Token::RParen | Token::RBrace | Token::FieldEnd(_) | Token::Fields(_) => {
                    depth -= 1;
                    depth == 0
                }
                other if other.starts_item() && open.1 == Token::LParen => break,
                _ => false,
            };
            self.ahead.pop_front();
            end = token_end;
            if closes {
                break;
            }
        }
        self.too_deep(Span::new(open.0, open.2));
        (open.0, Token::Invalid, end)
    }

    fn too_deep(&mut self, span: Span) {
        if !std::mem::replace(&mut self.deep_reported, true) {
            self.diags.push(
                Diag::error(Code::NestedTooDeeply, "nested too deeply")
                    .with_label(span, "nesting past the limit begins here; the rest of it was skipped")
                    .with_help(format!(
                        "at most {MAX_PARENS} parentheses, {MAX_BRACES} braces and {MAX_MINUS_RUN} signs in a row"
                    )),
            );
        }
    }

    /// Whether `kind`, met inside a property block, must begin a new item (so the block was
    /// never closed). `material` followed by `:` is the property, not the item.
    fn begins_item_here(&mut self, kind: Token<'s>) -> bool {
        // `material: sphere` is a (wrong) value, not a block that lost its `}`.
        if matches!(self.last, Some((_, Token::Colon | Token::Key(_), _))) {
            return false;
        }
        match kind {
            Token::Let => false,
            Token::Material => !matches!(self.peek(1), Some((_, Token::Colon, _))),
            other => other.starts_item(),
        }
    }

    /// The next item begins at `token`; end this one first.
    fn cut_before(&mut self, token: Spanned<'s>) -> Option<Spanned<'s>> {
        self.over = true;
        if self.first == Some(Token::Let) && !self.ended {
            // `let x = 1` followed by an item: supply the `;` so the binding is kept.
            let at = self.last_end();
            self.diags.push(
                Diag::error(
                    Code::UnexpectedToken,
                    "expected `;` after the value of `let`",
                )
                .with_label(Span::new(at, at), "add `;` here")
                .with_label(
                    Span::new(token.0, token.2),
                    format!("the next item begins with {}", token.1.describe()),
                ),
            );
            return Some((at, Token::Semi, at));
        }
        self.recent.borrow_mut().next = Some(token);
        None
    }

    /// A property block is still open where `token` begins a new item: close it (and any
    /// enclosing property blocks) there, with one diagnostic.
    fn close_unclosed(&mut self, token: Spanned<'s>) -> Option<Spanned<'s>> {
        let at = self.last_end();
        let mut first_open = None;
        while let Some((Braces::Properties, open)) = self.open.last().copied() {
            self.open.pop();
            first_open = Some(open);
            self.injected.push_back((at, Token::RBrace, at));
        }
        if let Some(open) = first_open {
            self.diags.push(
                Diag::error(Code::UnclosedBlock, "unclosed `{`")
                    .with_label(open, "this block is never closed")
                    .with_label(
                        Span::new(token.0, token.2),
                        format!("expected `}}` before {}", token.1.describe()),
                    )
                    .with_help("add `}` at the end of the block"),
            );
        }
        if self.open.is_empty() {
            self.over = true;
            self.recent.borrow_mut().next = Some(token);
        }
        self.injected.pop_front()
    }

    /// The input ended: close whatever is open.
    fn end_of_input(&mut self) -> Option<Spanned<'s>> {
        let at = self.base + self.source.len();
        if self.first == Some(Token::Let) && !self.ended && !self.over {
            self.ended = true;
            self.over = true;
            let end = self.last_end();
            self.diags.push(
                Diag::error(Code::UnexpectedEof, "expected `;` after the value of `let`")
                    .with_label(Span::new(end, end), "add `;` here"),
            );
            return Some((end, Token::Semi, end));
        }
        let comment_ate_it = self
            .diags
            .iter()
            .any(|d| d.code == Code::UnterminatedComment);
        if let Some(&(braces, innermost)) = self.open.last() {
            let what = match braces {
                Braces::Properties => "this block is never closed",
                Braces::Items => "this loop body is never closed",
            };
            if !comment_ate_it {
                let end = self.last_end();
                self.diags.push(
                    Diag::error(Code::UnclosedBlock, "unclosed `{`")
                        .with_label(innermost, what)
                        .with_label(Span::new(end, end), "the file ends after this")
                        .with_help("add `}` at the end of the block"),
                );
            }
            for _ in 0..self.open.len() {
                self.injected.push_back((at, Token::RBrace, at));
            }
            self.open.clear();
            self.over = true;
            return self.injected.pop_front();
        }
        self.over = true;
        None
    }

    fn last_end(&self) -> usize {
        self.last.map_or(0, |t| t.2)
    }
}

/// The tokens of one item, as the generated parser wants them.
struct ChunkTokens<'a, 's>(&'a mut Splitter<'s>);

impl<'s> Iterator for ChunkTokens<'_, 's> {
    type Item = Result<Spanned<'s>, Infallible>;

    fn next(&mut self) -> Option<Self::Item> {
        self.0.next_token().map(Ok)
    }
}

/// State the grammar actions share: diagnostics and depth limits.
pub struct Ctx<'s> {
    source_len: usize,
    diags: Vec<Diag>,
    /// The fields of the lexer's [`Token::Fields`], taken in order.
    runs: Runs<'s>,
    recent: Rc<RefCell<Recent<'s>>>,
    /// Only the first too-deep expression of an item is reported.
    deep_reported: bool,
    /// The block of the last syntax error reported: later errors in the same block are
    /// usually the parser's recovery stumbling over the rest of the same mistake.
    error_block: Option<u32>,
    /// Whether the parser met an error in this chunk (reported or not).
    errors: bool,
}

type Recovery<'s> = ErrorRecovery<usize, Token<'s>, Infallible>;

impl<'s> Ctx<'s> {
    /// `render`/`camera`/`sphere`/`plane` blocks.
    pub fn block_item(
        &mut self,
        (kind, keyword): (BlockKind, Span),
        props: Props<'s>,
        span: Span,
    ) -> Item<'s> {
        Item {
            kind: ItemKind::Block(block(kind, keyword, props)),
            span,
        }
    }

    /// A block item whose keyword and `{` were lexed as one token beginning at `start`.
    pub fn open_item(
        &mut self,
        open: Fused<'s>,
        start: usize,
        props: Props<'s>,
        span: Span,
    ) -> Item<'s> {
        // The scanner made it only for these four keywords, by the same table (`word`).
        let kind = match word(open.name()) {
            Token::Render => BlockKind::Render,
            Token::Camera => BlockKind::Camera,
            Token::Plane => BlockKind::Plane,
            _ => BlockKind::Sphere,
        };
        let keyword = Span::new(start, start + open.name().len());
        self.block_item((kind, keyword), props, span)
    }

    /// `material NAME { ... }` and `light KIND { ... }`: a keyword, a name, a block.
    pub fn named_item(
        &mut self,
        kind: BlockKind,
        keyword: Span,
        name: Ident<'s>,
        props: Props<'s>,
        span: Span,
    ) -> Item<'s> {
        let block = block(kind, keyword, props);
        let kind = match kind {
            BlockKind::Light => ItemKind::Light { kind: name, block },
            _ => ItemKind::Material { name, block },
        };
        Item { kind, span }
    }

    /// `for VAR in START..END { BODY }`, with the nesting limit.
    pub fn for_item(
        &mut self,
        var: Ident<'s>,
        start: Expr<'s>,
        end: Expr<'s>,
        body: Vec<Item<'s>>,
        span: Span,
    ) -> Item<'s> {
        let inner = body
            .iter()
            .map(|item| match &item.kind {
                ItemKind::For(f) => f.depth,
                _ => 0,
            })
            .max()
            .unwrap_or(0);
        if inner >= MAX_LOOP_DEPTH {
            if inner == MAX_LOOP_DEPTH {
                self.diags.push(
                    Diag::error(Code::NestedTooDeeply, "loops nested too deeply").with_label(
                        Span::new(span.start as usize, var.span.end as usize),
                        format!("more than {MAX_LOOP_DEPTH} nested `for` loops"),
                    ),
                );
            }
            // Keep the depth so enclosing loops are dropped silently too.
            return Item {
                kind: ItemKind::For(Box::new(For {
                    var,
                    start: Expr::leaf(ExprKind::Error, start.span),
                    end: Expr::leaf(ExprKind::Error, end.span),
                    body: Vec::new(),
                    depth: MAX_LOOP_DEPTH + 1,
                })),
                span,
            };
        }
        Item {
            kind: ItemKind::For(Box::new(For {
                var,
                start,
                end,
                body,
                depth: inner + 1,
            })),
            span,
        }
    }

    /// `-e`. Before a number (a literal, or a literal in parentheses) it makes a negative
    /// number, one node instead of two: a third of a generated scene's numbers are negative, and
    /// the boxed node was an allocation each. Evaluation and spans are the same either way.
    pub fn neg(&mut self, e: Expr<'s>, span: Span) -> Expr<'s> {
        if let ExprKind::Number(x) = e.kind {
            return Expr::leaf(ExprKind::Number(-x), span);
        }
        let depth = e.depth;
        self.node(ExprKind::Neg(Box::new(e)), span, depth)
    }

    /// `a op b`
    pub fn binary(
        &mut self,
        op: BinOp,
        op_span: Span,
        a: Expr<'s>,
        b: Expr<'s>,
        span: Span,
    ) -> Expr<'s> {
        let depth = a.depth.max(b.depth);
        self.node(ExprKind::Binary(op, op_span, Box::new([a, b])), span, depth)
    }

    /// `f(args)`
    pub fn call(&mut self, f: Ident<'s>, args: Vec<Expr<'s>>, span: Span) -> Expr<'s> {
        let depth = args.iter().map(|a| a.depth).max().unwrap_or(0);
        self.node(ExprKind::Call(Box::new((f, args))), span, depth)
    }

    /// A fused token's number `text[a..b]` (its sign included), the token beginning at `start`:
    /// the nodes the grammar builds for `-` and a number lexed apart.
    fn fused_number(&mut self, text: &'s str, (a, b): (u8, u8), start: usize) -> Expr<'s> {
        let (a, b) = (usize::from(a), usize::from(b));
        let digits = a + usize::from(text.as_bytes().get(a) == Some(&b'-'));
        let number = Expr::leaf(
            ExprKind::Number(parse_number(text.get(digits..b).unwrap_or_default())),
            Span::new(start + digits, start + b),
        );
        if digits > a {
            self.neg(number, Span::new(start + a, start + b))
        } else {
            number
        }
    }

    /// The three elements of a fused `(x, y, z)` (a vector token, or a field's value) whose
    /// token begins at `start`: the nodes the grammar builds for the same text lexed token by
    /// token.
    pub fn vector_parts(&mut self, v: Fused<'s>, start: usize) -> Vec<Expr<'s>> {
        let mut parts = Vec::with_capacity(3);
        for range in v.numbers {
            parts.push(self.fused_number(v.text, range, start));
        }
        parts
    }

    /// The fields of a [`Token::Fields`] beginning at `start`, from the front of the lexer's
    /// queue (where they were put in token order). A queue that does not hold them, which no
    /// clean parse gives, counts as a parser error, so the plain path takes over.
    pub fn fields(&mut self, props: &mut Props<'s>, run: Run<'s>, start: usize) {
        let runs = self.runs.clone();
        let mut queue = runs.borrow_mut();
        for _ in 0..run.count {
            match queue.pop_front() {
                Some((offset, f)) if usize::from(offset) + f.text.len() <= run.text.len() => {
                    props.list.push(self.field(f, start + usize::from(offset)));
                }
                _ => {
                    self.errors = true;
                    return;
                }
            }
        }
    }

    /// A fused `name: value,` or `name: value }` beginning at `start`: the property the
    /// grammar builds for the same text lexed token by token.
    pub fn field(&mut self, f: Fused<'s>, start: usize) -> Property<'s> {
        let (at, end) = (
            start + usize::from(f.value.0),
            start + usize::from(f.value.1),
        );
        let value = match f.value_text().as_bytes().first() {
            Some(b'(') => {
                let items = self.vector_parts(f, start);
                self.tuple(items, Span::new(at, end))
            }
            Some(b'-' | b'.' | b'0'..=b'9') => self.fused_number(f.text, f.numbers[0], start),
            _ => Expr::leaf(ExprKind::Name(f.value_text()), Span::new(at, end)),
        };
        let name = f.name();
        Property {
            name: Ident {
                name,
                span: Span::new(start, start + name.len()),
            },
            value,
        }
    }

    /// `(a)` is `a`; `(x, y, z)` is a vector; other lengths are left for `check` to report.
    pub fn tuple(&mut self, mut items: Vec<Expr<'s>>, span: Span) -> Expr<'s> {
        if items.len() == 1 {
            let mut inner = items
                .pop()
                .unwrap_or_else(|| Expr::leaf(ExprKind::Error, span));
            // Parentheses are not nodes, but a deep pile of them still nests.
            inner.span = span;
            return inner;
        }
        let depth = items.iter().map(|a| a.depth).max().unwrap_or(0);
        self.node(ExprKind::Tuple(items), span, depth)
    }

    /// A node above children of height `below`, or an error node past the depth limit.
    fn node(&mut self, kind: ExprKind<'s>, span: Span, below: u16) -> Expr<'s> {
        if below >= MAX_EXPR_DEPTH {
            match self.deep_reported {
                false => {
                    self.deep_reported = true;
                    self.diags.push(
                        Diag::error(
                            Code::NestedTooDeeply,
                            "expression too long or nested too deeply",
                        )
                        .with_label(
                            span,
                            format!("more than {MAX_EXPR_DEPTH} operators or calls in a chain"),
                        )
                        .with_help("split it into parts with `let`"),
                    );
                }
                true => {
                    // Widen the label to the outermost expression that was dropped.
                    if let Some(label) = self
                        .diags
                        .iter_mut()
                        .rev()
                        .find(|d| d.code == Code::NestedTooDeeply)
                        .and_then(|d| d.labels.first_mut())
                    {
                        label.span = label.span.to(span);
                    }
                }
            }
            return Expr {
                kind: ExprKind::Error,
                span,
                depth: MAX_EXPR_DEPTH,
            };
        }
        Expr {
            kind,
            span,
            depth: below + 1,
        }
    }

    /// Records a syntax error the parser recovered from.
    pub fn recover(&mut self, recovery: Recovery<'s>) {
        self.report(recovery.error);
    }

    /// Words a parse error for people.
    fn report(&mut self, error: ParseError<usize, Token<'s>, Infallible>) {
        self.errors = true;
        let at = match &error {
            ParseError::UnrecognizedToken { token, .. } | ParseError::ExtraToken { token } => {
                Some(token.0)
            }
            _ => None,
        };
        let block = {
            let recent = self.recent.borrow();
            at.map_or(recent.block, |start| recent.block_of(start))
        };
        // Top-level errors are each in an item of their own; recovery already skips to the
        // next item keyword there.
        let repeat = block != u32::MAX && self.error_block == Some(block);
        self.error_block = Some(block);
        if repeat {
            return;
        }
        let diag = match error {
            ParseError::UnrecognizedToken {
                token: (start, token, end),
                expected,
            } => {
                if token == Token::RBrace && start == end {
                    // A brace the splitter supplied for an unclosed block, already reported.
                    return;
                }
                self.unexpected(start, &expected, Found::Token(token), Span::new(start, end))
            }
            ParseError::UnrecognizedEof { location, expected } => {
                let next = self.recent.borrow().next;
                match next {
                    Some((start, token, end)) => self.unexpected(
                        location,
                        &expected,
                        Found::Token(token),
                        Span::new(start, end),
                    ),
                    None => self.unexpected(
                        location,
                        &expected,
                        Found::End,
                        Span::new(location.min(self.source_len), location.min(self.source_len)),
                    ),
                }
            }
            ParseError::InvalidToken { location } => {
                Diag::error(Code::UnexpectedToken, "invalid token")
                    .with_label(Span::new(location, location + 1), "here")
            }
            ParseError::ExtraToken {
                token: (start, token, end),
            } => Diag::error(
                Code::UnexpectedToken,
                format!("unexpected {}", token.describe()),
            )
            .with_label(Span::new(start, end), "not expected here"),
            ParseError::User { error } => match error {},
        };
        self.diags.push(diag);
    }

    /// "expected X after Y, found Z", from the expected-token list and the tokens before.
    fn unexpected(&self, at: usize, expected: &[String], found: Found<'s>, span: Span) -> Diag {
        // The fused tokens are accepted exactly where `(` and a property name are; the plain
        // path, the only one whose errors are worded, never hands them out.
        let expected: Vec<String> = expected
            .iter()
            .filter(|e| !matches!(e.trim_matches('"'), "Vector" | "Key" | "Field" | "FieldEnd"))
            .cloned()
            .collect();
        let expected = &expected[..];
        let recent = self.recent.borrow();
        let mut before = recent.before(at);
        let prev = before.next().copied();
        let prev2 = before.next().copied();
        let has = |name: &str| expected.iter().any(|e| e.trim_matches('"') == name);
        let found_text = match found {
            Found::Token(t) => t.describe(),
            Found::End => "the end of the file".to_string(),
        };
        let code = match found {
            Found::End => Code::UnexpectedEof,
            Found::Token(_) => Code::UnexpectedToken,
        };
        let expects_value = has("Num") && has("(");
        let (message, label, help): (String, String, Option<String>) = if has(":")
            && matches!(prev, Some(Token::Ident(_) | Token::Material))
        {
            let name = prev.map_or("", |p| match p {
                Token::Ident(n) => n,
                _ => "material",
            });
            (
                format!("expected `:` after property name `{name}`"),
                "expected `:` here".into(),
                Some(format!("write `{name}: value`")),
            )
        } else if has("=") && matches!(prev2, Some(Token::Let)) {
            let name = match prev {
                Some(Token::Ident(n)) => n,
                _ => "",
            };
            (
                format!("expected `=` after `let {name}`"),
                "expected `=` here".into(),
                Some(format!("write `let {name} = value;`")),
            )
        } else if has(";") && !expects_value {
            (
                "expected `;` after the value of `let`".into(),
                "expected `;` here".into(),
                None,
            )
        } else if has("in") {
            (
                "expected `in` after the loop variable".into(),
                "expected `in` here".into(),
                Some("write `for i in 0..10 { ... }`".into()),
            )
        } else if has("..") && !expects_value {
            (
                "expected `..` between the bounds of the range".into(),
                "expected `..` here".into(),
                Some("write `for i in 0..10 { ... }`".into()),
            )
        } else if has("{") && expected.len() <= 2 {
            let after = prev.map_or(String::new(), |p| format!(" after {}", p.describe()));
            (
                format!("expected `{{`{after}"),
                "expected `{` here".into(),
                None,
            )
        } else if has("Name") && matches!(prev, Some(Token::Material)) && !has(":") {
            (
                "expected a material name after `material`".into(),
                "expected a name here".into(),
                Some("write `material glass { ... }`".into()),
            )
        } else if has("Name") && matches!(prev, Some(Token::Light)) {
            (
                "expected a light kind after `light`".into(),
                "expected `point`, `spot` or `directional` here".into(),
                None,
            )
        } else if has("Name") && matches!(prev, Some(Token::For | Token::Let)) {
            (
                format!(
                    "expected a name after {}",
                    prev.map_or(String::new(), |p| p.describe())
                ),
                "expected a name here".into(),
                None,
            )
        } else if expects_value {
            let what = match (prev, prev2) {
                (Some(Token::Colon), Some(Token::Ident(name))) => {
                    format!("expected a value for `{name}`")
                }
                (Some(Token::Colon), Some(Token::Material)) => {
                    "expected a material name".to_string()
                }
                (Some(op @ (Token::Plus | Token::Minus | Token::Star | Token::Slash)), _) => {
                    format!("expected a value after `{}`", op.text())
                }
                (Some(Token::Eq), _) => "expected a value after `=`".to_string(),
                _ => "expected a value".to_string(),
            };
            (what, format!("found {found_text}"), None)
        } else if has("}") && has("Name") {
            let help = match found {
                Found::Token(Token::Ident(_) | Token::Number(_)) => {
                    Some("properties are written `name: value`".to_string())
                }
                _ => None,
            };
            (
                "expected a property or `}`".into(),
                format!("found {found_text}"),
                help,
            )
        } else if has(")") && has(",") {
            (
                "expected `,` or `)`".into(),
                format!("found {found_text}"),
                None,
            )
        } else if has("sphere") && has("let") {
            let help = match found {
                Found::Token(Token::Ident(name)) => {
                    did_you_mean(name, ITEM_KEYWORDS.iter().copied())
                }
                _ => None,
            }
            .or_else(|| Some("items begin with `sphere`, `plane`, `light`, `material`, `camera`, `render`, `let` or `for`".into()));
            (
                "expected an item".into(),
                format!("found {found_text}"),
                help,
            )
        } else {
            (
                format!("expected {}", expected_words(expected)),
                format!("found {found_text}"),
                None,
            )
        };
        Diag::error(code, format!("{message}, found {found_text}"))
            .with_label(span, label)
            .with_help_opt(help)
    }
}

/// What the parser found where it expected something else.
#[derive(Clone, Copy)]
enum Found<'s> {
    Token(Token<'s>),
    End,
}

/// "`)`, `,` or a value", from LALRPOP's quoted terminal names.
fn expected_words(expected: &[String]) -> String {
    let mut words: Vec<String> = Vec::new();
    for name in expected {
        let word = match name.trim_matches('"') {
            "Name" => "a name".to_string(),
            "Num" => "a number".to_string(),
            "Hex" => "a colour".to_string(),
            "Invalid" => continue,
            other => format!("`{}`", other.trim_matches('\\').replace("\\\"", "")),
        };
        if !words.contains(&word) {
            words.push(word);
        }
    }
    match words.len() {
        0 => "something else".to_string(),
        1 => words.remove(0),
        n => format!("{} or {}", words[..n - 1].join(", "), words[n - 1]),
    }
}

/// A block's properties as the grammar collects them.
pub struct Props<'s> {
    /// The properties that parsed, in order.
    pub list: Vec<Property<'s>>,
    /// Whether one failed to parse (and was reported).
    pub had_errors: bool,
}

impl<'s> Props<'s> {
    /// Room for a typical block's properties, so that the vector does not grow.
    pub fn new() -> Self {
        Props {
            list: Vec::with_capacity(4),
            had_errors: false,
        }
    }

    /// Adds a property, or notes one that failed to parse.
    pub fn push(&mut self, property: Option<Property<'s>>) {
        match property {
            Some(p) => self.list.push(p),
            None => self.had_errors = true,
        }
    }
}

impl Default for Props<'_> {
    fn default() -> Self {
        Props::new()
    }
}

fn block<'s>(kind: BlockKind, keyword: Span, props: Props<'s>) -> Block<'s> {
    Block {
        kind,
        keyword,
        properties: props.list,
        had_errors: props.had_errors,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plain path alone: no fused vectors, no segments.
    fn exact(source: &str) -> (Vec<Item<'_>>, Vec<Diag>) {
        let mut diags = Diagnostics::with_cap(usize::MAX);
        let mut items = Vec::new();
        parse_exact(source, &mut diags, 0, |chunk| {
            items.extend_from_slice(chunk)
        });
        (items, diags.into_vec())
    }

    /// On one thread of a pool: no segments.
    fn sequential(source: &str) -> (Vec<Item<'_>>, Vec<Diag>) {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("a pool");
        pool.install(|| parse(source))
    }

    const SOURCES: &[&str] = &[
        "sphere { center: (1, 2, 3), radius: 1 }",
        // Runs of fused fields (`Token::Fields`) and what breaks them.
        "material m { ambient: 0.1, diffuse: 0.5, specular: 1, shininess: 60, reflectivity: 0.5, transparency: 0.1, ior: 1.5, emission: 0, x: 1 }",
        "sphere { center: (1, 2, 3), radius: 1, // c\n material: m }",
        "sphere { center: (1, 2, 3), radius: true, material: m }",
        "sphere { center: (1, 2, 3),\n\n radius: 1,\n material: m }\nsphere { radius: 2, material: m } }",
        "render { width: 8, height: 8, samples: 1 } camera { eye: (0, 0, -5), look_at: (0, 0, 0) }",
        "for i in 0..2 { sphere { center: (1, 2, 3), radius: 1, material: m } }",
        "sphere { center: (1, 2, 3), radius: 1, material: m, }",
        "sphere { radius: 1, radius: 2 }",
        "sphere { center: (-1.5, -.25, 3) radius: 1 }",
        "sphere { center: ( 1 ,\n 2 ,\t3 ) }",
        "sphere { center: (1, /* c */ 2, 3) }",
        "sphere { center: (1e3, 2, 3e-2) }",
        "sphere { center: (1e999, 2, 3) }",
        "sphere { center: (1, 2) }",
        "sphere { center: (1, 2, 3, 4) }",
        "sphere { center: ((1, 2, 3)) }",
        "sphere { center: -(1, 2, 3) * 2 + (4, 5, 6) / 2 }",
        "sphere { center: (- 1, 2, 3) }",
        "sphere { center: (1., 2, 3) }",
        "sphere { center: (1, 2, 3)x }",
        "sphere { center: (1, 2, 3 }",
        "sphere { center (1, 2, 3) }",
        "sphere { (1, 2, 3) }",
        "(1, 2, 3) sphere { }",
        "material m { diffuse: rgb(0.2, 0.3, 0.4), specular: rgb(1) }",
        "light point { position: (500, 800, -500), diffuse: rgb(0.8) }",
        "let v = (1, 2, 3); sphere { center: v + (0, 1, 0) }",
        "let v = (1, 2, 3) sphere { center: v }",
        "for i in 0..3 { sphere { center: (i, 0, 0), radius: 0.5 } }",
        "sphere { center: [1, 2, 3] }",
        "sphere { center: <(1, 2, 3)> }",
        "sphere { center: @(1, 2, 3) }",
        "sphere { center: (1, 2, 3) /* never closed",
        "sphere { center: (00000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000001, 2, 3) }",
        "sphere { center: (\u{FEFF}1, 2, 3) }",
        "sphere { center :(1, 2, 3), radius\t: 1, material: m }",
        "sphere { sphere: 1 }",
        "sphere { true: 1 }",
        "sphere { material: sphere { } }",
        "material: m",
        "sphere { center\n: (1, 2, 3) }",
        "sphere { radius: 2.5e3, material: m }",
        "sphere { radius: 2.5e3: 4 }",
        "sphere { radius: 3px }",
        "sphere { radius: 2 * 3 }",
        "sphere { radius: 2 // two\n }",
        "sphere { radius: -2.5 material: m }",
        "sphere { radius: 1..2 }",
        "sphere { a: b: c }",
        "sphere { material: m(1, 2, 3) }",
        "material m { diffuse: rgb(0.5), shadows: true, epsilon: auto }",
        "sphere { center: (1, 2, 3) + (0, 1, 0), radius: r }",
        "sphere { center: (1, 2, 3)(4) }",
        "sphere { sphere: 2 }",
        "sphere { radius: 2 sphere { radius: 1 }",
        "sphere { radius:2}",
        "sphere { radius : -.5 }",
        "sphere { center: (1, 2, 3) }",
        "sphere { radius: 2 } }",
        "radius: 2 } sphere { }",
        "for i in 0..2 { radius: 1 }",
        "for i in 0..2 { sphere { radius: i } }",
        "sphere { radius: true }",
        "sphere { in: 1 }",
        "sphere { material: m }\nsphere { material: n\t}",
    ];

    /// A fused vector at the parenthesis limit: the fast path must report it as the plain path
    /// does, not parse past the limit. (Fused `sphere {` counts towards the brace limit too, but
    /// no clean file reaches it: 64 open braces take more than `MAX_LOOP_DEPTH` nested loops,
    /// which the grammar reports first.)
    #[test]
    fn fused_tokens_count_towards_the_nesting_limits() {
        let deep = format!(
            "let v = {}(1, 2, 3){};",
            "(".repeat(MAX_PARENS as usize),
            ")".repeat(MAX_PARENS as usize)
        );
        let (_, diags) = exact(&deep);
        assert!(diags.iter().any(|d| d.code == Code::NestedTooDeeply));
        assert_eq!(format!("{:?}", parse(&deep)), format!("{:?}", exact(&deep)));
    }

    #[test]
    fn fast_paths_give_what_the_plain_path_gives() {
        for source in SOURCES {
            // Debug, not PartialEq: it tells -0.0 from 0.0.
            assert_eq!(
                format!("{:?}", parse(source)),
                format!("{:?}", exact(source)),
                "{source}"
            );
        }
    }

    #[test]
    fn fused_vectors_build_the_same_tree() {
        let mut cleanly = 0;
        for source in SOURCES {
            let (plain, plain_diags) = exact(source);
            let mut fused = Vec::new();
            let clean = parse_clean(source, 0, &AtomicBool::new(false), |items| {
                fused.extend(items)
            });
            if clean {
                cleanly += 1;
                assert!(plain_diags.is_empty(), "{source}");
                assert_eq!(fused, plain, "{source}");
            }
        }
        assert!(cleanly >= 14, "{cleanly}");
        // The fast path does take the common case.
        let mut lexer = Lexer::fused("(1, -2.5, .5) rgb(0.2, 0.3, 0.4)");
        let mut tokens = Vec::new();
        while let Some((_, token, _)) = lexer.next_token(&mut |_| {}) {
            tokens.push(token);
        }
        assert!(matches!(
            tokens[..],
            [Token::Vector(_), Token::Ident("rgb"), Token::Vector(_)]
        ));
    }

    /// Random edits of a scene: the fast paths must give what the plain path gives.
    #[test]
    fn fast_paths_agree_on_mutated_scenes() {
        let scene = "render { width: 64, background: rgb(0.05, 0.05, 0.1) }\n\
                     camera { eye: (0, 3, -9), look_at: (0, 0, 0), fov: 40 }\n\
                     light point { position: (5, 8, -5), diffuse: rgb(0.8) }\n\
                     material m { diffuse: rgb(0.2, 0.5, 0.8), shininess: 40, reflectivity: .25 }\n\
                     plane { normal: (0, 1, 0), offset: -1, material: m }\n\
                     let r = 0.5;\n\
                     for i in 0..3 { sphere { center: (i * 2, r, -1.5), radius: r, material: m } }\n\
                     sphere { center: (-1.25, 0.5, 3), radius: 0.75 material: m }\n";
        let pieces = [
            "",
            " ",
            "\n",
            ",",
            ":",
            "(",
            ")",
            "{",
            "}",
            "-",
            "1",
            "2.5",
            "e3",
            "x",
            "m",
            ".",
            "*",
            "/* c */",
            "//",
            "sphere",
            "material",
            "true",
            ";",
            "\"",
            "@",
            "(1, 2, 3)",
            "radius: 2",
            "center: (1, -2, 3)",
            "material: m",
        ];
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = move |n: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % n as u64) as usize
        };
        for _ in 0..3000 {
            let mut text = scene.to_string();
            for _ in 0..1 + next(3) {
                let mut at = next(text.len() + 1);
                while !text.is_char_boundary(at) {
                    at -= 1;
                }
                let mut end = (at + next(4)).min(text.len());
                while !text.is_char_boundary(end) {
                    end -= 1;
                }
                text.replace_range(at..end, pieces[next(pieces.len())]);
            }
            assert_eq!(
                format!("{:?}", parse(&text)),
                format!("{:?}", exact(&text)),
                "{text}"
            );
        }
    }

    /// A file large enough to be parsed in segments, with `bad` written at the start of the
    /// `n`th sphere's line for each `(n, bad)`.
    fn big(broken: &[(usize, &str)]) -> String {
        let mut text = String::from("material m { diffuse: rgb(0.5) }\n");
        for n in 0..12_000 {
            if let Some((_, bad)) = broken.iter().find(|(at, _)| *at == n) {
                text.push_str(bad);
            }
            let x = n as f64 * 0.5 - 300.0;
            text.push_str(&format!(
                "sphere {{ center: ({x:.3}, -1.25, {}), radius: 0.{}, material: m }}\n",
                n % 97,
                n % 9 + 1
            ));
        }
        text
    }

    #[test]
    fn segments_give_what_one_thread_gives() {
        let cases: &[&[(usize, &str)]] = &[
            &[],
            &[(11_999, "sphere { radius: }\n")],
            &[(6_000, "sphere { center: (1, 2 }\n"), (9_000, "@@\n")],
            &[(1_500, "/*\n"), (4_000, "*/\n")],
            &[(2_500, "for i in 0..2 {\n"), (7_000, "}\n")],
            &[(3_000, "sphere {\n")],
            &[(5_000, "/* never closed\n")],
            &[(8_000, "let x = 1\n")],
        ];
        for broken in cases {
            let text = big(broken);
            if rayon::current_num_threads() >= 2 {
                assert!(segment_cuts(&text).is_some_and(|cuts| cuts.len() > 4));
            }
            let parsed = format!("{:?}", parse(&text));
            assert_eq!(parsed, format!("{:?}", exact(&text)), "{broken:?}");
            assert_eq!(parsed, format!("{:?}", sequential(&text)), "{broken:?}");
        }
    }
}
