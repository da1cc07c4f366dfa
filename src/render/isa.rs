//! Which instructions the tracer's loop runs on.
//!
//! rayq is built for baseline x86-64 (SSE2), so that one binary runs on any x86-64 processor.
//! The loop that traces a tile's rays (the nearest hits, shading, the light rays' walks, the
//! film's sums) is compiled a second time with AVX2 and the bit-manipulation extensions enabled
//! (`integrator/mod.rs`), and that copy is chosen at run time where the processor has them. The
//! gain is in the encoding (three-operand VEX forms save register copies; `tzcnt`, `blendv`),
//! not in wider vectors: about a tenth of model1's instructions.
//!
//! Both copies compute the same image, bit for bit: every floating-point operation is IEEE 754
//! basic arithmetic, which rounds the same in SSE2 and AVX encodings, and Rust never contracts a
//! multiply and an add into one fused operation unless asked (`mul_add`, which the renderer does
//! not call; FMA is also not among the features enabled). So the choice changes only speed.
//! (Across machines, the C library's own variants are outside this: glibc picks `powf`, which
//! non-whole exponents call, and the checker's `sin` and `cos` by the processor's features.)

/// The instructions the tracer's loop uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Isa {
    /// AVX2 with BMI1, BMI2, LZCNT and POPCNT where the processor has them all, else baseline.
    #[default]
    Best,
    /// Baseline x86-64 (SSE2) always: for comparing the two, which give the same image.
    Baseline,
}

impl Isa {
    /// Whether the loop runs its AVX2 copy: asked for, and every feature it is compiled with
    /// present on this processor.
    pub fn uses_avx2(self) -> bool {
        self == Isa::Best && avx2_present()
    }

    /// What the loop runs on, in words (for `--stats`).
    pub fn describe(self) -> &'static str {
        if self.uses_avx2() {
            "AVX2, BMI1, BMI2, LZCNT, POPCNT"
        } else if cfg!(target_arch = "x86_64") {
            "baseline x86-64 (SSE2)"
        } else {
            "the target's baseline"
        }
    }
}

/// Whether this processor has every feature of the tracer's AVX2 copy (the list in
/// `integrator/mod.rs`'s `trace_eye_rays_avx2`).
#[cfg(target_arch = "x86_64")]
fn avx2_present() -> bool {
    std::is_x86_feature_detected!("avx2")
        && std::is_x86_feature_detected!("bmi1")
        && std::is_x86_feature_detected!("bmi2")
        && std::is_x86_feature_detected!("lzcnt")
        && std::is_x86_feature_detected!("popcnt")
}

#[cfg(not(target_arch = "x86_64"))]
fn avx2_present() -> bool {
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn baseline_never_uses_avx2_and_best_does_where_present() {
        assert!(!Isa::Baseline.uses_avx2());
        assert_eq!(Isa::Best.uses_avx2(), avx2_present());
        assert_eq!(Isa::default(), Isa::Best);
    }
}
