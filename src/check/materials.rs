//! Materials: the named ones, which may start from another (`material wet: glass { ior: 1.33 }`)
//! declared before or after, and the ones written in place, kept once each however often an
//! identical one is written.

use std::hash::BuildHasher;

use crate::check::block;
use crate::check::error::CheckError;
use crate::check::report::Reporter;
use crate::check::schema::MaterialBlock;
use crate::check::scope::Names;
use crate::diag::closest;
use crate::scene::{DEFAULT_MATERIAL, Material};
use crate::source::Span;
use crate::syntax::ast::Ident;

/// A declared material.
#[derive(Clone, Debug)]
pub struct CheckedMaterial<'s> {
    /// Its name as declared.
    pub name: Ident<'s>,
    /// The material it starts from, if any.
    pub base: Option<Ident<'s>>,
    /// Its own properties (which of them were written is in `own.at`).
    pub own: MaterialBlock,
    /// Its `material` keyword.
    pub keyword: Span,
    /// What it is: its own properties over its base's (or over the defaults), once resolved.
    pub material: Material,
}

/// The materials of a file.
#[derive(Debug, Default)]
pub struct Materials<'s> {
    /// Named materials, in the order declared.
    pub named: Vec<CheckedMaterial<'s>>,
    /// Materials written in place, each distinct one once.
    pub anonymous: Vec<Material>,
    /// The indices into `anonymous`, hashed by the material's bits: four bytes an entry, where
    /// a map keyed by the bits would hold another copy of every material.
    index: hashbrown::HashTable<u32>,
    hasher: foldhash::fast::RandomState,
}

/// Why a material written in place was not kept.
#[derive(Debug)]
pub enum AnonymousError {
    /// It would be one more distinct material than the limit.
    OverLimit,
    /// The memory for it could not be had: the bytes asked for.
    OutOfMemory(u64),
}

/// A material's bits: materials with the same bits are the same material.
fn bits(m: &Material) -> [u64; 16] {
    let c = |v: glam::DVec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
    let [a, d, s, e] = [c(m.ambient), c(m.diffuse), c(m.specular), c(m.emission)];
    [
        a[0],
        a[1],
        a[2],
        d[0],
        d[1],
        d[2],
        s[0],
        s[1],
        s[2],
        e[0],
        e[1],
        e[2],
        m.shininess.to_bits(),
        m.reflectivity.to_bits(),
        m.transparency.to_bits(),
        m.ior.to_bits(),
    ]
}

impl<'s> Materials<'s> {
    /// The index of a material written in place, the same for identical ones; at most `limit`
    /// distinct ones are kept.
    pub fn anonymous(&mut self, material: &Material, limit: u64) -> Result<u32, AnonymousError> {
        let key = bits(material);
        let hash = self.hasher.hash_one(key);
        let kept = &self.anonymous;
        if let Some(&index) = self.index.find(hash, |&i| bits(&kept[i as usize]) == key) {
            return Ok(index);
        }
        let next = self.anonymous.len();
        if next as u64 >= limit {
            return Err(AnonymousError::OverLimit);
        }
        if next == self.anonymous.capacity() {
            let more = next.max(16);
            self.anonymous.try_reserve(more).map_err(|_| {
                AnonymousError::OutOfMemory(((next + more) * size_of::<Material>()) as u64)
            })?;
        }
        let (hasher, kept) = (&self.hasher, &self.anonymous);
        let rehash = |&i: &u32| hasher.hash_one(bits(&kept[i as usize]));
        self.index
            .try_reserve(1, rehash)
            .map_err(|_| AnonymousError::OutOfMemory((next * size_of::<u32>() * 2) as u64))?;
        self.index.insert_unique(hash, next as u32, rehash);
        self.anonymous.push(material.clone());
        Ok(next as u32)
    }

    /// Resolves every material that starts from another, in dependency order, reporting
    /// unknown bases and circles (whose materials keep the defaults under their own
    /// properties).
    pub fn resolve(&mut self, names: &mut Names<'s>, report: &mut Reporter<'s>) {
        #[derive(Clone, Copy, PartialEq)]
        enum State {
            Waiting,
            Visiting,
            Done,
        }
        let mut state = vec![State::Waiting; self.named.len()];
        for start in 0..self.named.len() {
            // Walk down the chain of bases, iteratively (a chain may be long).
            let mut chain = Vec::new();
            let mut at = start;
            loop {
                if state[at] == State::Done {
                    break;
                }
                if state[at] == State::Visiting {
                    // A circle: from `at` round to itself.
                    let from = chain.iter().position(|&i| i == at).unwrap_or(0);
                    let circle = &chain[from..];
                    let mut names_round: Vec<String> = circle
                        .iter()
                        .map(|&i: &usize| self.named[i].name.name.to_string())
                        .collect();
                    names_round.push(names_round[0].clone());
                    let base_span =
                        |i: usize| self.named[i].base.map_or(Span::default(), |b| b.span);
                    report.report(CheckError::CyclicMaterial {
                        chain: names_round,
                        span: base_span(circle[0]),
                        others: circle[1..].iter().map(|&i| base_span(i)).collect(),
                    });
                    for &i in circle {
                        self.named[i].material = over(&DEFAULT_MATERIAL, &self.named[i].own);
                        state[i] = State::Done;
                    }
                    break;
                }
                state[at] = State::Visiting;
                chain.push(at);
                let Some(base) = self.named[at].base else {
                    break;
                };
                let id = names.id(base.name);
                match id.and_then(|id| names.material(id)) {
                    Some(next) => at = next as usize,
                    None => {
                        let declared = self.named.iter().map(|m| m.name.name);
                        let suggestion = closest(base.name, declared);
                        // The material meant is not reported as unused too.
                        names.suggested.extend(suggestion);
                        report.report(CheckError::UnknownMaterial {
                            name: base.name.to_string(),
                            span: base.span,
                            suggestion: suggestion.map(String::from),
                        });
                        break;
                    }
                }
            }
            // Unwind: each material over the one it starts from.
            while let Some(i) = chain.pop() {
                if state[i] == State::Done {
                    continue;
                }
                let base = self.named[i]
                    .base
                    .and_then(|b| names.id(b.name))
                    .and_then(|id| names.material(id))
                    .map(|j| j as usize)
                    .filter(|&j| state[j] == State::Done);
                let m = &self.named[i];
                self.named[i].material = match (m.base, base) {
                    (None, _) => m.material.clone(),
                    (Some(_), Some(j)) => {
                        let material = over(&self.named[j].material, &self.named[i].own);
                        block::material_energy(
                            &material,
                            &self.named[i].own,
                            self.named[i].keyword,
                            report,
                        );
                        material
                    }
                    // An unknown base, reported: the defaults under its own properties.
                    (Some(_), None) => over(&DEFAULT_MATERIAL, &self.named[i].own),
                };
                state[i] = State::Done;
            }
        }
    }
}

/// `mine` where it is written, else `theirs`.
fn pick<T>(written: bool, mine: T, theirs: T) -> T {
    if written { mine } else { theirs }
}

/// `own`'s written properties over `base`.
fn over(base: &Material, own: &MaterialBlock) -> Material {
    let at = &own.at;
    Material {
        ambient: pick(at.ambient.is_some(), own.ambient, base.ambient),
        diffuse: pick(at.diffuse.is_some(), own.diffuse, base.diffuse),
        specular: pick(at.specular.is_some(), own.specular, base.specular),
        emission: pick(at.emission.is_some(), own.emission, base.emission),
        shininess: pick(at.shininess.is_some(), own.shininess, base.shininess),
        reflectivity: pick(
            at.reflectivity.is_some(),
            own.reflectivity,
            base.reflectivity,
        ),
        transparency: pick(
            at.transparency.is_some(),
            own.transparency,
            base.transparency,
        ),
        ior: pick(at.ior.is_some(), own.ior, base.ior),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn materials_written_in_place_are_kept_once_up_to_the_limit() {
        let mut materials = Materials::default();
        let shade = |r: f64| Material {
            diffuse: glam::DVec3::new(r, 0.0, 0.0),
            ..DEFAULT_MATERIAL
        };
        // 100 distinct materials, each written three times, past the table's growth points.
        for round in 0..3 {
            for i in 0..100 {
                let index = materials.anonymous(&shade(f64::from(i)), 100).unwrap();
                assert_eq!(index, i, "round {round}");
            }
        }
        assert_eq!(materials.anonymous.len(), 100);
        assert!(matches!(
            materials.anonymous(&shade(100.0), 100),
            Err(AnonymousError::OverLimit)
        ));
        // The limit counts distinct materials: one already kept is still found.
        assert_eq!(materials.anonymous(&shade(5.0), 100).unwrap(), 5);
    }
}
