//! Elementary functions that the generated models call.
//!
//! Sine and cosine come from the `libm` crate (Rust's port of musl's libm,
//! correctly rounded to within an ulp like the platform's) rather than std's
//! `f64::sin_cos`, which on glibc saves and restores the floating-point
//! rounding mode on every call. The two angles q3 and q4 are the only
//! transcendental inputs of a model's `xdot`; with std they took 12% of a
//! 30 s Case 3 run, and the `libm` version made the whole run 4-5% faster
//! (`target/release/examples/case3_once 30`, two builds alternated).

/// `cos x`.
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

#[cfg(test)]
mod tests {
    use super::sin_cos;

    #[test]
    fn agrees_with_std_to_an_ulp_or_two() {
        for k in -2000..=2000 {
            let x = f64::from(k) * 1e-3 * std::f64::consts::PI;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!((s - s0).abs() <= 2.0 * f64::EPSILON, "sin {x}: {s} vs {s0}");
            assert!((c - c0).abs() <= 2.0 * f64::EPSILON, "cos {x}: {c} vs {c0}");
        }
        for x in [0.0, 1e-300, 1e6, 1e15] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!((s - s0).abs() <= 4.0 * f64::EPSILON && (c - c0).abs() <= 4.0 * f64::EPSILON);
        }
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }
}
