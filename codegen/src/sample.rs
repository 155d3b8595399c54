//! A small deterministic random stream for sampled checks.
//!
//! xorshift64* (Vigna): the numerical comparisons (eq. 40 against the
//! generated coefficients, the flat-surface check, compiled against tape) need
//! the same samples on every run and every machine. A few lines of our own
//! keep that exact stream without a dependency whose output could change with
//! its version.

/// xorshift64*: a deterministic stream of uniform numbers.
#[derive(Clone, Debug)]
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * v
    }
}
