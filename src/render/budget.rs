//! The per-sample ray budget. Materials that both reflect and refract double the ray tree at
//! every bounce, so with a deep `max_depth` and a low cutoff one sample could spawn 2^64 rays.
//! Each eye ray therefore carries a budget of [`RAYS_PER_SAMPLE`] object rays for itself and its
//! descendants; a traced ray spends one and hands the rest to its children, split evenly, and a
//! child left with none is dropped and counted. The split depends only on the ray tree, never
//! on scheduling, so images stay bit-identical for any thread count and queue capacity, and a
//! render's work is at most pixels × samples × the budget object rays (each with one light ray
//! per light).

pub use crate::limits::RAYS_PER_SAMPLE;

/// What a ray with `budget` (itself included) leaves to its reflection and refraction children,
/// of which only the ones `wanted` get a share.
pub fn split(budget: u32, wanted: [bool; 2]) -> [u32; 2] {
    let left = budget.saturating_sub(1);
    match wanted {
        [true, true] => [left - left / 2, left / 2],
        [true, false] => [left, 0],
        [false, true] => [0, left],
        [false, false] => [0, 0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spends the budget down a full binary tree: never more rays than the budget.
    fn rays(budget: u32, depth: u32) -> u64 {
        if budget == 0 {
            return 0;
        }
        if depth == 0 {
            return 1;
        }
        let [a, b] = split(budget, [true, true]);
        1 + rays(a, depth - 1) + rays(b, depth - 1)
    }

    #[test]
    fn a_doubling_tree_stays_within_the_budget() {
        for budget in [1, 2, 3, 7, 100, RAYS_PER_SAMPLE] {
            assert!(rays(budget, 64) <= u64::from(budget), "{budget}");
        }
        // A tree of 2^6 − 1 rays (depth 5) fits the default budget whole.
        assert_eq!(rays(RAYS_PER_SAMPLE, 5), 63);
        // One child gets everything left.
        assert_eq!(split(10, [false, true]), [0, 9]);
        assert_eq!(split(10, [true, true]), [5, 4]);
    }
}
