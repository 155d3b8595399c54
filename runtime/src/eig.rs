//! Eigenvalues of any model's linearization against a forward speed: the
//! operating point at each speed (one state component set to the speed,
//! the dependent coordinates made consistent by Newton's method), the
//! exact `A` ([`kanegen_codegen::linear`]), its decoupled states set aside
//! and the eigenvalues of the rest; and the critical speeds where a mode
//! changes stability, by bisection. For the Whipple bicycle this is the
//! benchmark's Table 2 and its weave and capsize speeds.

use kanegen_codegen::constraint::{ConfigurationTape, ConstraintError, NewtonOptions};
use kanegen_codegen::linear::{LinearError, Linearizer};
use kanegen_codegen::model::Model;
use kanegen_codegen::tape::TapeError;
use nalgebra::Complex;

/// Why a speed analysis failed.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum EigError {
    /// The speed state is not a state of the model.
    #[error("`{0}` is not a state of the model")]
    UnknownState(String),
    /// The speed state is a dependent coordinate.
    #[error("`{0}` is a dependent coordinate: it cannot be set")]
    Dependent(String),
    /// Lowering failed.
    #[error(transparent)]
    Tape(#[from] TapeError),
    /// No consistent configuration.
    #[error(transparent)]
    Constraint(#[from] ConstraintError),
    /// The linearization failed.
    #[error(transparent)]
    Linear(#[from] LinearError),
    /// The eigenvalue iteration did not converge.
    #[error("the eigenvalues at speed {0} could not be computed")]
    Eigenvalues(f64),
    /// A speed is not finite.
    #[error("speed {0} is not a finite number")]
    Speed(f64),
}

/// The eigenvalues at one speed.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    /// The speed.
    pub speed: f64,
    /// The states the eigenvalues belong to (the decoupled ones set aside).
    pub states: Vec<String>,
    /// Sorted by real part, then imaginary part.
    pub eigenvalues: Vec<Complex<f64>>,
}

/// The states of `a` (`n`×`n`, row-major) that feed back into the others,
/// by index. A state whose column is zero outside its own diagonal entry
/// (within the states still kept) drives nothing, so its eigenvalue is that
/// entry (`det(A − λI)` factors along the column) and the rest of the
/// spectrum is the matrix without it; this is repeated until none is left.
/// "Zero" is at most `1e-12` of the largest entry, the rounding of terms
/// that cancel exactly. Ignorable coordinates (position, heading, wheel
/// angles) and a speed held constant fall out this way.
pub fn coupled_states(n: usize, a: &[f64]) -> Vec<usize> {
    let tol = 1e-12 * a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut keep: Vec<usize> = (0..n).collect();
    loop {
        let drop = keep
            .iter()
            .copied()
            .find(|&j| keep.iter().all(|&i| i == j || a[i * n + j].abs() <= tol));
        match drop {
            Some(j) => keep.retain(|&k| k != j),
            None => return keep,
        }
    }
}

/// A model's eigenvalues against the speed given by one of its states.
pub struct SpeedAnalysis {
    lin: Linearizer,
    config: Option<ConfigurationTape>,
    speed: usize,
    base: Vec<f64>,
    p: Vec<f64>,
    inp: Vec<f64>,
    names: Vec<String>,
}

impl SpeedAnalysis {
    /// For `model` with parameters `p` and inputs `inp`, about the state
    /// `base` (usually zero) with the state named `speed_state` set to
    /// each speed.
    pub fn new(
        model: &Model,
        speed_state: &str,
        base: Vec<f64>,
        p: Vec<f64>,
        inp: Vec<f64>,
    ) -> Result<SpeedAnalysis, EigError> {
        let names = model.state_names();
        let speed = names
            .iter()
            .position(|s| s == speed_state)
            .ok_or_else(|| EigError::UnknownState(speed_state.into()))?;
        if model.dependent_coordinates.contains(&speed) {
            return Err(EigError::Dependent(speed_state.into()));
        }
        let config = if model.configuration.is_empty() {
            None
        } else {
            Some(ConfigurationTape::new(model)?)
        };
        Ok(SpeedAnalysis {
            lin: Linearizer::new(model)?,
            config,
            speed,
            base,
            p,
            inp,
            names,
        })
    }

    /// The consistent operating point at speed `v`.
    pub fn operating_point(&self, v: f64) -> Result<Vec<f64>, EigError> {
        if !v.is_finite() {
            return Err(EigError::Speed(v));
        }
        let mut x = self.base.clone();
        x[self.speed] = v;
        if let Some(c) = &self.config {
            x = c.solve(&x, &self.p, &self.inp, NewtonOptions::default())?.0;
        }
        Ok(x)
    }

    /// The exact `A` at speed `v` on the independent state, with its names.
    pub fn matrix(&self, v: f64) -> Result<(Vec<String>, Vec<f64>), EigError> {
        let x = self.operating_point(v)?;
        let l = self.lin.at(&x, &self.p, &self.inp)?;
        Ok((l.states, l.a))
    }

    /// The eigenvalues of the coupled states ([`coupled_states`]) at `v`.
    pub fn at(&self, v: f64) -> Result<Spectrum, EigError> {
        let (states, a) = self.matrix(v)?;
        let n = states.len();
        let keep = coupled_states(n, &a);
        let sub: Vec<f64> = keep
            .iter()
            .flat_map(|&r| keep.iter().map(move |&c| (r, c)))
            .map(|(r, c)| a[r * n + c])
            .collect();
        let eigenvalues =
            crate::linear::eigenvalues(keep.len(), &sub).ok_or(EigError::Eigenvalues(v))?;
        Ok(Spectrum {
            speed: v,
            states: keep.iter().map(|&i| states[i].clone()).collect(),
            eigenvalues,
        })
    }

    /// The name of the speed state.
    pub fn speed_state(&self) -> &str {
        &self.names[self.speed]
    }

    /// The speed where `f` (a function of the spectrum, finite) changes sign
    /// from positive (`from_positive`) or negative to the other, first on
    /// `speeds` (ascending), then refined by bisection to 1e-13; None when no
    /// neighbouring pair of `speeds` brackets one.
    fn crossing(
        &self,
        speeds: &[f64],
        from_positive: bool,
        f: &dyn Fn(&Spectrum) -> Option<f64>,
    ) -> Result<Option<f64>, EigError> {
        let sign =
            |v: f64| -> Result<Option<bool>, EigError> { Ok(f(&self.at(v)?).map(|y| y > 0.0)) };
        // on the list, a value within 1e-10 of the spectral radius of zero
        // has no sign (a marginal mode's rounding, as in a conservative
        // system, is not a crossing); the bisection then uses exact signs
        let scan = |v: f64| -> Result<Option<bool>, EigError> {
            let s = self.at(v)?;
            let rho = s.eigenvalues.iter().fold(0.0f64, |m, z| m.max(z.norm()));
            Ok(f(&s)
                .filter(|y| y.abs() > 1e-10 * (1.0 + rho))
                .map(|y| y > 0.0))
        };
        let mut prev: Option<(f64, bool)> = None;
        for &v in speeds {
            let s = scan(v)?;
            if let (Some((v0, s0)), Some(s1)) = (prev, s)
                && s0 == from_positive
                && s1 != from_positive
            {
                let (mut lo, mut hi) = (v0, v);
                while hi - lo > 1e-13 {
                    let mid = 0.5 * (lo + hi);
                    match sign(mid)? {
                        Some(s) if s == from_positive => lo = mid,
                        Some(_) => hi = mid,
                        None => break,
                    }
                }
                return Ok(Some(0.5 * (lo + hi)));
            }
            prev = s.map(|s| (v, s));
        }
        Ok(None)
    }

    /// The intervals of speed within `speeds` (ascending) where every
    /// eigenvalue has real part <= 0 ([`stable_intervals`] on this model's
    /// spectra). For the top spinning upright on the flat surface: one
    /// interval, from the critical spin on.
    pub fn stable_intervals(&self, speeds: &[f64]) -> Result<Vec<[f64; 2]>, EigError> {
        stable_intervals(speeds, &|v| Ok(self.at(v)?.eigenvalues))
    }

    /// The weave speed: the lowest speed of `speeds` (bracketing, then
    /// bisection) where the oscillatory modes (eigenvalues with imaginary
    /// part beyond 1e-9) turn from growing to decaying.
    pub fn weave_speed(&self, speeds: &[f64]) -> Result<Option<f64>, EigError> {
        self.crossing(speeds, true, &|s| {
            s.eigenvalues
                .iter()
                .filter(|z| z.im.abs() > 1e-9)
                .map(|z| z.re)
                .reduce(f64::max)
        })
    }

    /// The capsize speed: the lowest speed where the largest real part of
    /// the non-oscillatory eigenvalues turns from negative to positive.
    pub fn capsize_speed(&self, speeds: &[f64]) -> Result<Option<f64>, EigError> {
        self.crossing(speeds, false, &|s| {
            s.eigenvalues
                .iter()
                .filter(|z| z.im.abs() <= 1e-9)
                .map(|z| z.re)
                .reduce(f64::max)
        })
    }
}

/// Whether every eigenvalue of `ev` has real part at most `tol` times
/// (1 + the spectral radius): a marginal mode's rounding, as in a
/// conservative system, counts as stable.
fn stable_within(ev: &[Complex<f64>], tol: f64) -> bool {
    let rho = ev.iter().fold(0.0f64, |m, z| m.max(z.norm()));
    let re = ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    re <= tol * (1.0 + rho)
}

/// The intervals of speed within `speeds` (ascending) where every
/// eigenvalue of `spectrum(v)` has real part <= 0: runs of stable speeds of
/// the list (real parts within 1e-10 of the spectral radius count as zero,
/// as [`SpeedAnalysis::weave_speed`]'s scan does), each end between a
/// stable and an unstable neighbour refined by bisection to 1e-13
/// relative, then located exactly where a mode crosses the imaginary axis
/// ([`refine_end`]; an end of the list stays where it is).
pub fn stable_intervals(
    speeds: &[f64],
    spectrum: &dyn Fn(f64) -> Result<Vec<Complex<f64>>, EigError>,
) -> Result<Vec<[f64; 2]>, EigError> {
    let flags = speeds
        .iter()
        .map(|&v| Ok(stable_within(&spectrum(v)?, 1e-10)))
        .collect::<Result<Vec<bool>, EigError>>()?;
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for (k, (&v, &st)) in speeds.iter().zip(&flags).enumerate() {
        match (st, start) {
            (true, None) => {
                start = Some(if k == 0 {
                    v
                } else {
                    refine_end(speeds[k - 1], v, false, spectrum)?
                });
            }
            (false, Some(from)) => {
                out.push([from, refine_end(speeds[k - 1], v, true, spectrum)?]);
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(from), Some(&last)) = (start, speeds.last()) {
        out.push([from, last]);
    }
    Ok(out)
}

/// Bisection between `a` (where `side(a)`) and `b` (where not) to 1e-13
/// relative; `side` None (no sign) stops it.
fn bisect(
    a: f64,
    b: f64,
    side: &dyn Fn(f64) -> Result<Option<bool>, EigError>,
) -> Result<f64, EigError> {
    let (mut lo, mut hi) = (a, b);
    while hi - lo > 1e-13 * (1.0 + lo.abs().max(hi.abs())) {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        match side(mid)? {
            Some(true) => lo = mid,
            Some(false) => hi = mid,
            None => break,
        }
    }
    Ok(0.5 * (lo + hi))
}

/// The end of a stable interval between the neighbouring speeds `a`
/// (stable when `a_stable`) and `b` (the other), in three steps:
///
/// 1. bisection on stability with the scan's allowance (real parts within
///    1e-10 of the spectral radius count as zero), to `end`;
/// 2. where the unstable mode near `end` is one of two eigenvalues that
///    collide on the imaginary axis there (a conservative, gyroscopic
///    system's Krein collision: `s + ia` beside its mirror `−s + ia`, as
///    the upright top's at its critical spin), the root of the pair's
///    discriminant `D = Re (λ1 − λ2)²` (`4 s²` > 0 unstable, `−4 t²` < 0
///    for the stable `i(a ± t)`), bisected on its sign. `D` is smooth in
///    the speed (about linear), and computed to the rounding of the
///    matrix, while a real part there is `√D`, and its rounding `√ε`,
///    about 1e-8: the allowance's bisection stops up to 1e-8 from the
///    collision (2e-9 rad/s for the top), `D`'s at about 1e-13;
/// 3. otherwise, where the largest real part changes sign within 1e-6 of
///    `end` (a simple mode crossing the axis, as the bicycle's weave and
///    capsize modes do), the exact crossing, as [`SpeedAnalysis::weave_speed`]
///    and [`SpeedAnalysis::capsize_speed`] give it.
pub fn refine_end(
    a: f64,
    b: f64,
    a_stable: bool,
    spectrum: &dyn Fn(f64) -> Result<Vec<Complex<f64>>, EigError>,
) -> Result<f64, EigError> {
    let stable =
        |v: f64, tol: f64| -> Result<bool, EigError> { Ok(stable_within(&spectrum(v)?, tol)) };
    let end = bisect(a, b, &|v| Ok(Some(stable(v, 1e-10)? == a_stable)))?;
    let d = 1e-6 * (1.0 + end.abs());
    let (lo, hi) = ((end - d).max(a), (end + d).min(b));
    let (u, s) = if a_stable { (hi, lo) } else { (lo, hi) };
    if let Some(z0) = collision_point(&spectrum(u)?) {
        let disc = |v: f64| -> Result<Option<f64>, EigError> {
            Ok(discriminant(&spectrum(v)?, z0).filter(|x| x.is_finite()))
        };
        if let (Some(du), Some(ds)) = (disc(u)?, disc(s)?)
            && du > 0.0
            && ds < 0.0
        {
            // `side` is "on a's side": D < 0 where a is stable
            return bisect(lo, hi, &|v| Ok(disc(v)?.map(|x| (x < 0.0) == a_stable)));
        }
    }
    if stable(lo, 0.0)? == a_stable && stable(hi, 0.0)? != a_stable {
        bisect(lo, hi, &|v| Ok(Some(stable(v, 0.0)? == a_stable)))
    } else {
        Ok(end)
    }
}

/// Where the most unstable eigenvalue of `ev`, `s + ia` (s > 0), has its
/// mirror `−s + ia` in `ev` (to 1e-8 of the spectral radius): `ia`, the
/// point on the imaginary axis where the two collide. None otherwise.
fn collision_point(ev: &[Complex<f64>]) -> Option<Complex<f64>> {
    let rho = ev.iter().fold(0.0f64, |m, z| m.max(z.norm()));
    let (k, top) = ev
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.re.total_cmp(&b.1.re))?;
    if top.re.is_nan() || top.re <= 1e-10 * (1.0 + rho) {
        return None;
    }
    let mirror = Complex::new(-top.re, top.im);
    ev.iter()
        .enumerate()
        .any(|(j, z)| j != k && (z - mirror).norm() <= 1e-8 * (1.0 + rho))
        .then(|| Complex::new(0.0, top.im))
}

/// `Re (λ1 − λ2)²` of the two eigenvalues of `ev` nearest `z0`.
fn discriminant(ev: &[Complex<f64>], z0: Complex<f64>) -> Option<f64> {
    let mut near: Vec<Complex<f64>> = ev.to_vec();
    near.sort_by(|a, b| (a - z0).norm().total_cmp(&(b - z0).norm()));
    let [l1, l2, ..] = near.as_slice() else {
        return None;
    };
    let w = l1 - l2;
    Some((w * w).re)
}

/// The eigenvalues of consecutive spectra arranged so that each column
/// follows one mode across the speeds: each row is the permutation of its
/// eigenvalues nearest (least total distance) to the rows before,
/// extrapolated linearly from the last two (so that crossing modes keep
/// their columns); the first row keeps its sorted order. Every permutation is tried up to 8
/// eigenvalues; beyond that each previous value takes its nearest free
/// one, in order. Rows of another length start afresh.
pub fn follow_modes(spectra: &[Spectrum]) -> Vec<Vec<Complex<f64>>> {
    let mut out: Vec<Vec<Complex<f64>>> = Vec::with_capacity(spectra.len());
    for s in spectra {
        let n = s.eigenvalues.len();
        let row = match out.as_slice() {
            // each mode extrapolated linearly from its last two values, so
            // that two modes that cross are told apart
            [.., a, b] if a.len() == n && b.len() == n => {
                let guess: Vec<Complex<f64>> = a.iter().zip(b).map(|(a, b)| b * 2.0 - a).collect();
                nearest(&guess, &s.eigenvalues)
            }
            [.., b] if b.len() == n => nearest(b, &s.eigenvalues),
            _ => s.eigenvalues.clone(),
        };
        out.push(row);
    }
    out
}

fn nearest(prev: &[Complex<f64>], next: &[Complex<f64>]) -> Vec<Complex<f64>> {
    let n = next.len();
    let cost = |perm: &[usize]| -> f64 {
        perm.iter()
            .enumerate()
            .map(|(i, &j)| (prev[i] - next[j]).norm())
            .sum()
    };
    if n <= 8 {
        // Heap's algorithm over the index permutations; ties keep the first
        let mut perm: Vec<usize> = (0..n).collect();
        let (mut best, mut best_cost) = (perm.clone(), cost(&perm));
        let mut c = vec![0usize; n];
        let mut i = 0;
        while i < n {
            if c[i] < i {
                if i % 2 == 0 {
                    perm.swap(0, i);
                } else {
                    perm.swap(c[i], i);
                }
                let k = cost(&perm);
                if k < best_cost {
                    (best, best_cost) = (perm.clone(), k);
                }
                c[i] += 1;
                i = 0;
            } else {
                c[i] = 0;
                i += 1;
            }
        }
        return best.iter().map(|&j| next[j]).collect();
    }
    let mut free: Vec<bool> = vec![true; n];
    prev.iter()
        .map(|p| {
            let j = (0..n)
                .filter(|&j| free[j])
                .min_by(|&a, &b| (p - next[a]).norm().total_cmp(&(p - next[b]).norm()))
                .unwrap_or(0);
            free[j] = false;
            next[j]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decoupled_states_are_set_aside() {
        // x' = v, v' = -4 y, y' = w, w' = -y: x and v drive nothing
        // (v enters only x's row), so the rest is the oscillator (y, w)
        #[rustfmt::skip]
        let a = [
            0.0, 1.0, 0.0, 0.0,
            0.0, 0.0, -4.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            0.0, 0.0, -1.0, 0.0,
        ];
        assert_eq!(coupled_states(4, &a), [2, 3]);
        let b = [0.0, 1.0, -1.0, 0.0];
        assert_eq!(coupled_states(2, &b), [0, 1]);
    }
    /// The gyroscopic matrix `[0 I; K −G J]` with `G = w` (K = 4): its two
    /// pairs collide on the imaginary axis at `w² = 4K`, w = 4, and it is
    /// stable from there on (moved from kanegen-paper's stability tests).
    #[test]
    fn a_gyroscopic_collision_is_located_exactly() {
        let k = 4.0;
        #[rustfmt::skip]
        let a = |w: f64| [
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            k, 0.0, 0.0, -w,
            0.0, k, w, 0.0,
        ];
        let spectrum =
            |w: f64| crate::linear::eigenvalues(4, &a(w)).ok_or(EigError::Eigenvalues(w));
        assert!(!stable_within(&spectrum(2.0).unwrap(), 1e-10));
        assert!(stable_within(&spectrum(4.5).unwrap(), 1e-10));
        let iv = stable_intervals(&[1.0, 3.0, 10.0, 1e4], &spectrum).unwrap();
        assert_eq!(iv.len(), 1, "{iv:?}");
        assert!((iv[0][0] - 4.0).abs() < 1e-12, "{iv:?}");
        assert_eq!(iv[0][1], 1e4);
    }

    #[test]
    fn modes_are_followed_by_continuity() {
        let c = |re: f64, im: f64| Complex::new(re, im);
        let sp = |speed: f64, ev: Vec<Complex<f64>>| Spectrum {
            speed,
            states: vec![],
            eigenvalues: ev,
        };
        // two real modes crossing: sorted rows swap them, followed rows do not
        let spectra = vec![
            sp(0.0, vec![c(-2.0, 0.0), c(-1.0, 0.0), c(3.0, 1.0)]),
            sp(1.0, vec![c(-1.6, 0.0), c(-1.4, 0.0), c(3.0, 1.1)]),
            sp(2.0, vec![c(-1.8, 0.0), c(-1.2, 0.0), c(3.0, 1.2)]),
        ];
        let f = follow_modes(&spectra);
        assert_eq!(f[0], spectra[0].eigenvalues);
        // mode 0 went -2 -> -1.6 -> -1.2 (the sorted row has it second)
        assert_eq!(f[2][0], c(-1.2, 0.0));
        assert_eq!(f[2][1], c(-1.8, 0.0));
        assert_eq!(f[2][2], c(3.0, 1.2));
    }
}
