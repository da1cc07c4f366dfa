//! Features that change the text: rename, the did-you-mean quick fixes, and formatting.

use crate::lsp::analysis::{Analysis, NameKind};
use crate::source::Span;
use crate::syntax::lexer::keyword;

/// Why a rename is refused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RenameError {
    /// Nothing renamable is at the cursor.
    NothingHere,
    /// The new name is not a name (`2x`, `a-b`).
    NotAName(String),
    /// The new name is a keyword, a builtin or a constant.
    Reserved(String),
    /// Another name of that spelling would be confused with this one.
    Collision(String),
}

impl std::fmt::Display for RenameError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenameError::NothingHere => write!(f, "there is no variable or material here"),
            RenameError::NotAName(n) => write!(
                f,
                "`{n}` is not a name: names are letters, digits and `_`, not starting with a digit"
            ),
            RenameError::Reserved(n) => write!(f, "`{n}` is reserved: it cannot be a name"),
            RenameError::Collision(n) => {
                write!(
                    f,
                    "`{n}` is already a name here: renaming would mix them up"
                )
            }
        }
    }
}

/// The definition at `offset` and the span of the occurrence there, if it can be renamed.
pub fn prepare(analysis: &Analysis, offset: usize) -> Option<(usize, Span)> {
    let d = analysis.definition_at(offset)?;
    let span = analysis
        .occurrences(d)
        .into_iter()
        .find(|s| s.start as usize <= offset && offset <= s.end as usize)?;
    Some((d, span))
}

/// Every span to replace with `new_name` to rename the name at `offset`.
pub fn rename(
    analysis: &Analysis,
    offset: usize,
    new_name: &str,
) -> Result<Vec<Span>, RenameError> {
    let (d, _) = prepare(analysis, offset).ok_or(RenameError::NothingHere)?;
    let is_name = new_name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && new_name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !is_name {
        return Err(RenameError::NotAName(new_name.to_string()));
    }
    let reserved = keyword(new_name).is_some()
        || crate::check::eval::BUILTINS
            .iter()
            .any(|b| b.name == new_name)
        || crate::check::eval::CONSTANTS
            .iter()
            .any(|(c, _)| *c == new_name);
    if reserved {
        return Err(RenameError::Reserved(new_name.to_string()));
    }
    let this = &analysis.definitions[d];
    if this.name == new_name {
        return Ok(analysis.occurrences(d));
    }
    let overlaps = |a: Span, b: Span| a.start <= b.end && b.start <= a.end;
    let occurrences = analysis.occurrences(d);
    for (i, other) in analysis.definitions.iter().enumerate() {
        if i == d || other.name != new_name {
            continue;
        }
        // Two materials of one name; a variable of that name where this one is used (it would
        // take the uses over), or this one where the other is used.
        let clash = match (this.kind, other.kind) {
            (NameKind::Material, NameKind::Material) => true,
            _ => {
                occurrences.iter().any(|s| overlaps(*s, other.visible))
                    || analysis
                        .occurrences(i)
                        .iter()
                        .any(|s| overlaps(*s, this.visible))
            }
        };
        if clash {
            return Err(RenameError::Collision(new_name.to_string()));
        }
    }
    Ok(occurrences)
}
