//! The one dense solver of `M x = f` for symmetric positive definite `M`
//! given by its packed upper triangle, for models evaluated at run time
//! (the tape) and for diagnosis. Emitted code inlines its own LDLᵀ (see
//! [`crate::emit`]); this is Cholesky, so a failure is a clear "not positive
//! definite" rather than a NaN.
//!
//! Hand-written rather than nalgebra's `Cholesky`: the matrices come packed
//! (upper triangle, row by row, as the tapes produce them), are small, and
//! the order of operations here is the one the 3×3 unrolled solver always
//! had, so results do not move by a bit (nalgebra benchmarked 8x slower on a
//! stack `Matrix3`, docs/benchmarks.md).

/// Index of `(r, c)`, `r <= c`, in an `n`×`n` packed upper triangle (row
/// by row: rows before `r` hold `n + (n - 1) + … + (n - r + 1)` entries).
#[inline]
pub fn upper_index(n: usize, r: usize, c: usize) -> usize {
    debug_assert!(r <= c && c < n);
    r * n - r * (r + 1) / 2 + c
}

/// Solves `M x = f` in place: `a` holds `M`'s packed upper triangle (it is
/// overwritten with the Cholesky factor, Lᵀ row by row) and `b` holds `f`
/// (overwritten with `x`). False when `M` is not positive definite or not
/// finite (then `a` and `b` hold partial results).
pub fn cholesky_solve_in_place(n: usize, a: &mut [f64], b: &mut [f64]) -> bool {
    let idx = |r: usize, c: usize| upper_index(n, r, c);
    let mut inv = f64::NAN;
    for j in 0..n {
        let mut s = a[idx(j, j)];
        for k in 0..j {
            let l = a[idx(k, j)];
            s -= l * l;
        }
        // also false for NaN
        if s.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        let ljj = s.sqrt();
        inv = 1.0 / ljj;
        a[idx(j, j)] = inv; // the diagonal keeps 1 / l_jj
        for i in j + 1..n {
            let mut e = a[idx(j, i)];
            for k in 0..j {
                e -= a[idx(k, i)] * a[idx(k, j)];
            }
            a[idx(j, i)] = e * inv;
        }
    }
    if n > 0 && !inv.is_finite() {
        return false;
    }
    cholesky_substitute(n, a, b);
    true
}

/// Solves `M x = b` in place given the factor that
/// [`cholesky_solve_in_place`] left in `a` (after it returned true): the
/// forward and back substitutions only, for another right-hand side.
pub fn cholesky_substitute(n: usize, a: &[f64], b: &mut [f64]) {
    let idx = |r: usize, c: usize| upper_index(n, r, c);
    for i in 0..n {
        let mut y = b[i];
        for k in 0..i {
            y -= a[idx(k, i)] * b[k];
        }
        b[i] = y * a[idx(i, i)];
    }
    for i in (0..n).rev() {
        let mut x = b[i];
        for k in i + 1..n {
            x -= a[idx(i, k)] * b[k];
        }
        b[i] = x * a[idx(i, i)];
    }
}

/// Solves `M x = f` for `M` given by its packed upper triangle `upper`,
/// writing `x` to `out`; false when `M` is not positive definite.
pub fn solve_spd_upper(n: usize, upper: &[f64], f: &[f64], out: &mut [f64]) -> bool {
    let mut a = upper.to_vec();
    out[..n].copy_from_slice(&f[..n]);
    cholesky_solve_in_place(n, &mut a, &mut out[..n])
}

/// Solves the general dense `A x = b` in place by Gaussian elimination
/// with partial pivoting: `a` is `n`×`n` row-major (overwritten), `b`
/// becomes `x`. False when a pivot is zero or not finite (singular).
pub fn solve_dense_in_place(n: usize, a: &mut [f64], b: &mut [f64]) -> bool {
    for k in 0..n {
        let mut p = k;
        for r in k + 1..n {
            if a[r * n + k].abs() > a[p * n + k].abs() {
                p = r;
            }
        }
        let piv = a[p * n + k];
        if piv == 0.0 || !piv.is_finite() {
            return false;
        }
        if p != k {
            for c in 0..n {
                a.swap(k * n + c, p * n + c);
            }
            b.swap(k, p);
        }
        for r in k + 1..n {
            let f = a[r * n + k] / piv;
            if f != 0.0 {
                for c in k..n {
                    a[r * n + c] -= f * a[k * n + c];
                }
                b[r] -= f * b[k];
            }
        }
    }
    for k in (0..n).rev() {
        let mut s = b[k];
        for c in k + 1..n {
            s -= a[k * n + c] * b[c];
        }
        b[k] = s / a[k * n + k];
    }
    b.iter().all(|v| v.is_finite())
}

/// `M a` for symmetric `M` given by its packed upper triangle (`n`×`n`).
pub fn symmetric_upper_times(n: usize, upper: &[f64], a: &[f64]) -> Vec<f64> {
    (0..n)
        .map(|r| {
            (0..n)
                .map(|c| upper[upper_index(n, r.min(c), r.max(c))] * a[c])
                .sum()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_and_rejects() {
        // M = [[4, 1, 0.5], [1, 3, -0.7], [0.5, -0.7, 2.5]]
        let m = [4.0, 1.0, 0.5, 3.0, -0.7, 2.5];
        let f = [1.0, -2.0, 0.3];
        let mut x = [0.0; 3];
        assert!(solve_spd_upper(3, &m, &f, &mut x));
        let full = [[4.0, 1.0, 0.5], [1.0, 3.0, -0.7], [0.5, -0.7, 2.5]];
        for r in 0..3 {
            let s: f64 = (0..3).map(|c| full[r][c] * x[c]).sum();
            assert!((s - f[r]).abs() < 1e-14);
        }
        assert!(!solve_spd_upper(
            3,
            &[1.0, 2.0, 0.0, 1.0, 0.0, 1.0],
            &f,
            &mut x
        ));
        assert!(!solve_spd_upper(1, &[f64::NAN], &[1.0], &mut x));
    }

    #[test]
    fn dense_solve_pivots() {
        // [[0, 2], [3, 1]] x = [4, 5]: x = (1, 2), needs a row swap
        let mut a = [0.0, 2.0, 3.0, 1.0];
        let mut b = [4.0, 5.0];
        assert!(solve_dense_in_place(2, &mut a, &mut b));
        assert!((b[0] - 1.0).abs() < 1e-15 && (b[1] - 2.0).abs() < 1e-15);
        let mut a = [1.0, 2.0, 2.0, 4.0];
        assert!(!solve_dense_in_place(2, &mut a, &mut [1.0, 1.0]));
    }
}
