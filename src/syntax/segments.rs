//! Large sources read on several threads: workers run the fast path over segments of the file
//! while this thread checks items, reads the parts the fast path leaves, and hands everything
//! out in order.
//!
//! A segment begins at a line that starts with an item keyword. The fast path reads an item from
//! its text alone, so what a worker reads from a segment's start is what one thread would read
//! from there, as long as an item really begins there: this thread uses a segment only when its
//! own reading arrives exactly at the segment's start, and reads on by itself past where the
//! worker stopped. So the items, their diagnostics and the trivia are those of one thread, for
//! any number of threads and wherever segments were cut.

use std::sync::{Condvar, Mutex};

use crate::syntax::ast::Item;
use crate::syntax::lexer::item_keywords;
use crate::syntax::{Reader, Trivia, fast, skip_whitespace};

/// Sources at least this large are read in segments on several threads.
const PARALLEL_MIN: usize = 512 * 1024;
/// Roughly how much of the source one segment is: big enough that handing it over is noise,
/// small enough that the segments waiting to be handed out stay a few megabytes.
const SEGMENT_BYTES: usize = 64 * 1024;
/// The most segments read ahead of the one being handed out.
const MAX_WINDOW: usize = 8;

/// Where to cut a large source into segments (each a start, in order), or `None` to read it on
/// this thread: small, one thread, or already on a worker of some thread pool (whose threads
/// are busy with their own work).
pub fn cuts(source: &str) -> Option<Vec<usize>> {
    if source.len() < PARALLEL_MIN
        || rayon::current_thread_index().is_some()
        || rayon::current_num_threads() < 2
    {
        return None;
    }
    let cuts = starts(source);
    (cuts.len() >= 2).then_some(cuts)
}

/// Segment starts: about every [`SEGMENT_BYTES`], the next line that begins with an item
/// keyword.
pub fn starts(source: &str) -> Vec<usize> {
    let mut cuts = Vec::new();
    let mut from = SEGMENT_BYTES;
    while from < source.len() {
        let Some(cut) = item_start_after(source, from) else {
            break;
        };
        cuts.push(cut);
        from = cut + SEGMENT_BYTES;
    }
    cuts
}

/// The first line start after `from` that begins with an item keyword, which very likely begins
/// an item. Only likely: it may be inside a comment or a loop, and then no reading arrives there.
fn item_start_after(source: &str, from: usize) -> Option<usize> {
    let bytes = source.as_bytes();
    let mut at = from;
    loop {
        // By bytes: `from` may fall inside a character.
        let line = at + bytes.get(at..)?.iter().position(|&b| b == b'\n')? + 1;
        let rest = &bytes[line..];
        // Not `material:` (a property at the start of a line).
        let keyword = item_keywords().any(|k| {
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

/// What a worker read of one segment: the fast path's items from its start, their trivia, and
/// where it stopped (the segment's end, or where the fast path could not read an item).
#[derive(Default)]
struct Segment<'s> {
    items: Vec<Item<'s>>,
    trivia: Trivia,
    reached: usize,
}

fn read_segment(source: &str, start: usize, end: usize) -> Segment<'_> {
    let mut segment = Segment::default();
    let mut at = start;
    loop {
        at = skip_whitespace(source, at, &mut segment.trivia);
        if at >= end {
            break;
        }
        match fast::item(source, at) {
            Some((item, next)) => {
                segment.items.push(item);
                at = next;
            }
            None => break,
        }
    }
    segment.reached = at;
    segment
}

/// A segment's state, shared by the threads.
enum Slot<'s> {
    /// No thread has begun it.
    Waiting,
    /// A thread is reading it.
    Reading,
    /// Read, and not yet handed out.
    Ready(Segment<'s>),
    /// Handed out, or no reading arrives at it: nothing more to do.
    Gone,
}

/// The segments between threads: one lock over all of their state.
struct Shared<'s> {
    source: &'s str,
    /// Segment starts; the last segment ends at the end of the source.
    cuts: Vec<usize>,
    state: Mutex<State<'s>>,
    changed: Condvar,
    /// How many segments past the one being handed out may be read ahead.
    window: usize,
}

struct State<'s> {
    slots: Vec<Slot<'s>>,
    /// Segments before this one are gone: workers stay within `window` of it.
    passed: usize,
    /// The handing-out thread is done (or failed): workers stop.
    done: bool,
}

impl<'s> Shared<'s> {
    fn end_of(&self, k: usize) -> usize {
        self.cuts.get(k + 1).copied().unwrap_or(self.source.len())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State<'s>> {
        // Nothing panics while the lock is held; if it did, the state is still consistent.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Claims the first waiting segment in `from..` within the window, if any.
    fn claim(&self, state: &mut State<'s>, from: usize) -> Option<usize> {
        let end = (state.passed + self.window).min(self.cuts.len());
        let k = (from..end).find(|&k| matches!(state.slots[k], Slot::Waiting))?;
        state.slots[k] = Slot::Reading;
        Some(k)
    }

    /// Reads segment `k` (claimed) and stores it, unless it was dropped meanwhile. A panic would
    /// leave the handing-out thread waiting for it: an empty segment is stored instead, and that
    /// thread reads the text itself and meets the same problem.
    fn read(&self, k: usize) {
        let (start, end) = (self.cuts[k], self.end_of(k));
        let segment = std::panic::catch_unwind(|| read_segment(self.source, start, end))
            .unwrap_or_else(|_| Segment {
                reached: start,
                ..Segment::default()
            });
        let mut state = self.lock();
        if matches!(state.slots[k], Slot::Reading) {
            state.slots[k] = Slot::Ready(segment);
        }
        self.changed.notify_all();
    }

    /// A worker: reads waiting segments in order, within the window, until done.
    fn work(&self) {
        let mut state = self.lock();
        loop {
            if state.done {
                return;
            }
            let from = state.passed;
            match self.claim(&mut state, from) {
                Some(k) => {
                    drop(state);
                    self.read(k);
                    state = self.lock();
                }
                None if state.passed >= self.cuts.len() => return,
                None => state = self.changed.wait(state).unwrap_or_else(|e| e.into_inner()),
            }
        }
    }

    /// Segment `k`, read by a worker (waiting for it) or by this thread if none began it. While
    /// a worker reads it, this thread reads a later segment no worker has begun rather than wait,
    /// so that a machine whose other cores are busy runs at one thread's speed, not slower.
    fn take(&self, k: usize) -> Segment<'s> {
        let mut state = self.lock();
        loop {
            match std::mem::replace(&mut state.slots[k], Slot::Gone) {
                Slot::Ready(segment) => {
                    state.passed = k + 1;
                    self.changed.notify_all();
                    return segment;
                }
                Slot::Waiting => {
                    drop(state);
                    let segment = read_segment(self.source, self.cuts[k], self.end_of(k));
                    let mut state = self.lock();
                    state.passed = k + 1;
                    self.changed.notify_all();
                    return segment;
                }
                taken => state.slots[k] = taken,
            }
            match self.claim(&mut state, k + 1) {
                Some(j) => {
                    drop(state);
                    self.read(j);
                    state = self.lock();
                }
                None => state = self.changed.wait(state).unwrap_or_else(|e| e.into_inner()),
            }
        }
    }

    /// No reading arrives at segment `k`: drop it, and let the workers go on.
    fn skip(&self, k: usize) {
        let mut state = self.lock();
        state.slots[k] = Slot::Gone;
        state.passed = state.passed.max(k + 1);
        self.changed.notify_all();
    }
}

/// Tells the workers to stop when the handing-out thread is done, however it ends (a panic on
/// it would otherwise leave them waiting, and the scope joining them, for ever).
struct Finish<'a, 's>(&'a Shared<'s>);

impl Drop for Finish<'_, '_> {
    fn drop(&mut self) {
        self.0.lock().done = true;
        self.0.changed.notify_all();
    }
}

/// Reads the source as [`super::parse_items`] does, with workers reading the segments at `cuts`.
pub fn parse<'s>(reader: &mut Reader<'_, 's>, cuts: Vec<usize>, mut each: impl FnMut(Item<'s>)) {
    let source = reader.source;
    let count = cuts.len();
    let workers = (rayon::current_num_threads() - 1).clamp(1, MAX_WINDOW);
    let shared = Shared {
        source,
        state: Mutex::new(State {
            slots: (0..count).map(|_| Slot::Waiting).collect(),
            passed: 0,
            done: false,
        }),
        changed: Condvar::new(),
        window: (2 * (workers + 1)).min(MAX_WINDOW),
        cuts,
    };
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| shared.work());
        }
        let _finish = Finish(&shared);
        let mut at = 0;
        let mut k = 0;
        loop {
            while k < count && shared.cuts[k] < at {
                shared.skip(k);
                k += 1;
            }
            if k < count && shared.cuts[k] == at {
                let segment = shared.take(k);
                segment.items.into_iter().for_each(&mut each);
                for trivium in segment.trivia.iter() {
                    reader.trivia.push(trivium);
                }
                at = segment.reached;
                k += 1;
                continue;
            }
            at = skip_whitespace(source, at, reader.trivia);
            if at >= source.len() {
                break;
            }
            if k < count && shared.cuts[k] == at {
                continue;
            }
            at = reader.item(at, &mut each);
        }
    });
}
