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

    /// Whether every eigenvalue at `v` has real part at most `tol` times
    /// (1 + the spectral radius): a marginal mode's rounding, as in a
    /// conservative system, counts as stable.
    fn stable_at(&self, v: f64, tol: f64) -> Result<bool, EigError> {
        let s = self.at(v)?;
        let rho = s.eigenvalues.iter().fold(0.0f64, |m, z| m.max(z.norm()));
        let re = s
            .eigenvalues
            .iter()
            .map(|z| z.re)
            .fold(f64::NEG_INFINITY, f64::max);
        Ok(re <= tol * (1.0 + rho))
    }

    /// The intervals of speed within `speeds` (ascending) where every
    /// eigenvalue has real part <= 0: runs of stable speeds of the list
    /// (real parts within 1e-10 of the spectral radius count as zero, as
    /// [`SpeedAnalysis::weave_speed`]'s scan does), each end between a
    /// stable and an unstable neighbour refined by bisection to 1e-13
    /// relative (see the comments in the body for the allowance; an end of
    /// the list stays where it is). For the top spinning upright on
    /// the flat surface: one interval, from the critical spin on.
    pub fn stable_intervals(&self, speeds: &[f64]) -> Result<Vec<[f64; 2]>, EigError> {
        let flags = speeds
            .iter()
            .map(|&v| self.stable_at(v, 1e-10))
            .collect::<Result<Vec<bool>, _>>()?;
        // the boundary between speeds a (stable == sa) and b, by bisection
        // with the allowance `tol`
        let bisect = |a: f64, b: f64, sa: bool, tol: f64| -> Result<f64, EigError> {
            let (mut lo, mut hi) = (a, b);
            while hi - lo > 1e-13 * (1.0 + lo.abs().max(hi.abs())) {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if self.stable_at(mid, tol)? == sa {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Ok(0.5 * (lo + hi))
        };
        // first with the list's allowance (a conservative system's marginal
        // modes have real parts of 1e-10 from rounding near a collision of
        // two pairs, where the top turns stable); then, where the largest
        // real part changes sign within 1e-6 of that end (a mode crossing
        // the axis, as the bicycle's weave and capsize modes do), the exact
        // crossing, as weave_speed and capsize_speed give it
        let refine = |a: f64, b: f64, sa: bool| -> Result<f64, EigError> {
            let end = bisect(a, b, sa, 1e-10)?;
            let d = 1e-6 * (1.0 + end.abs());
            let (lo, hi) = ((end - d).max(a), (end + d).min(b));
            if self.stable_at(lo, 0.0)? == sa && self.stable_at(hi, 0.0)? != sa {
                bisect(lo, hi, sa, 0.0)
            } else {
                Ok(end)
            }
        };
        let mut out = Vec::new();
        let mut start: Option<f64> = None;
        for (k, (&v, &st)) in speeds.iter().zip(&flags).enumerate() {
            match (st, start) {
                (true, None) => {
                    start = Some(if k == 0 {
                        v
                    } else {
                        refine(speeds[k - 1], v, false)?
                    });
                }
                (false, Some(from)) => {
                    out.push([from, refine(speeds[k - 1], v, true)?]);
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
