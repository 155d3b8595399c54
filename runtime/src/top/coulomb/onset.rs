//! Where a slip starts from rest: the slip's rate under a friction
//! direction ([`slip_rate`]) and the direction consistent with the
//! kinetic friction it produces ([`slip_onset`], and [`slip_onset_near`]
//! for a slip tracked from a known direction).

use kanegen_codegen::sliding::outputs as out;
use nalgebra::Vector3;

use super::law::solve_sliding;
use crate::system::System;

/// The rate of the slip velocity v_P at `x10` for u̇ = `ud`, on C's basis.
/// Either orientation: `N` = 10 (the paper's angles) or 11 (quaternion
/// coordinates), as for every function here.
pub fn slip_rate<const N: usize, S: System<N> + ?Sized>(
    s: &S,
    x10: &[f64; N],
    p: &[f64],
    ud: &[f64; 5],
) -> [f64; 3] {
    let mut sr = [0.0; 18];
    s.output(out::SLIP_RATE, x10, p, &[0.0; 4], &mut sr);
    std::array::from_fn(|c| sr[c] + (0..5).map(|r| sr[3 + 3 * r + c] * ud[r]).sum::<f64>())
}

/// The direction in which slip starts at a state `x10` with v_P = 0 (see
/// the module documentation): the unit tangent ŝ whose kinetic friction
/// −μk Fn ŝ makes the slip accelerate along +ŝ. Returns ŝ on C's basis
/// and the number of consistent directions found, or `None` when there is
/// none (or the state cannot be evaluated).
///
/// With the slip's rate affine in the friction force F, `a = W (F − F_d)`
/// (W = J M⁻¹ Jᵀ positive definite, F_d the friction rolling demands),
/// `a = λ ŝ` with `F = −μk Fn ŝ` means `ŝ = −(μk Fn I + λ W⁻¹)⁻¹ F_d`, whose
/// length falls monotonically in λ from |F_d|/(μk Fn) at λ = 0: there is
/// one consistent direction when rolling needs more than μk Fn, none when
/// it needs less (the contact then sticks), which the tests check. (The
/// normal force's own dependence on F perturbs this picture only through
/// the slope; the scan does not assume it.)
pub fn slip_onset<const N: usize, S: System<N> + ?Sized>(
    s: &S,
    x10: &[f64; N],
    p: &[f64],
    tau: f64,
    mu_k: f64,
) -> Option<([f64; 3], usize)> {
    onset_search(s, x10, p, tau, mu_k, None)
}

/// [`slip_onset`] near a known direction: the consistent direction within
/// 20° of `near` (16 samples, then bisection), or `None`. A slip that has
/// just started is tracked with it (see the module documentation).
pub fn slip_onset_near<const N: usize, S: System<N> + ?Sized>(
    s: &S,
    x10: &[f64; N],
    p: &[f64],
    tau: f64,
    mu_k: f64,
    near: [f64; 3],
) -> Option<[f64; 3]> {
    onset_search(s, x10, p, tau, mu_k, Some(near)).map(|(d, _)| d)
}

/// The consistent slip directions: on the whole circle (`near = None`) or
/// within 20° of `near`; the fastest, and how many were found.
fn onset_search<const N: usize, S: System<N> + ?Sized>(
    s: &S,
    x10: &[f64; N],
    p: &[f64],
    tau: f64,
    mu_k: f64,
    near: Option<[f64; 3]>,
) -> Option<([f64; 3], usize)> {
    let mut n = [0.0; 3];
    s.output(out::NORMAL, x10, p, &[0.0; 4], &mut n);
    let n = Vector3::from(n);
    // a tangent basis t1, t2 = n × t1
    let helper = if n[0].abs() < 0.9 {
        Vector3::new(1.0, 0.0, 0.0)
    } else {
        Vector3::new(0.0, 1.0, 0.0)
    };
    let t1 = {
        let c = n.cross(&helper);
        let l = c.norm();
        c.map(|v| v / l)
    };
    let t2 = n.cross(&t1);
    let dir = |th: f64| -> Vector3<f64> {
        let (sn, cs) = th.sin_cos();
        t1.zip_map(&t2, |a, b| cs * a + sn * b)
    };
    // g(θ) = a·(n × ŝ): zero where the slip rate is along ±ŝ; along: a·ŝ;
    // and |a|
    let eval = |th: f64| -> Option<(f64, f64, f64)> {
        let sh = dir(th);
        let k = sh.map(|v| -mu_k * v);
        let (ud, fnorm, _) = solve_sliding(s, x10, p, tau, k.into());
        let a = Vector3::from(slip_rate(s, x10, p, &ud));
        let perp = n.cross(&sh);
        let (g, along) = (a.dot(&perp), a.dot(&sh));
        (g.is_finite() && along.is_finite() && fnorm.is_finite()).then_some((g, along, a.norm()))
    };
    // the whole circle in 360 samples, or 40° about `near` in 16
    let (start, span, samples) = match near {
        None => (0.0, std::f64::consts::TAU, 360),
        Some(c) => {
            let w = 20f64.to_radians();
            let c = Vector3::from(c);
            (c.dot(&t2).atan2(c.dot(&t1)) - w, 2.0 * w, 16)
        }
    };
    let step = span / samples as f64;
    let mut roots: Vec<(f64, f64)> = Vec::new();
    let mut prev = eval(start)?;
    let mut amax = prev.2;
    for i in 1..=samples {
        let th = start + i as f64 * step;
        let cur = eval(th)?;
        amax = amax.max(cur.2);
        if (prev.0 <= 0.0) != (cur.0 <= 0.0) {
            // bisect the sign change of g
            let (mut lo, mut hi, mut glo) = (th - step, th, prev.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                let gm = eval(mid)?.0;
                if (gm <= 0.0) == (glo <= 0.0) {
                    lo = mid;
                    glo = gm;
                } else {
                    hi = mid;
                }
            }
            let root = 0.5 * (lo + hi);
            roots.push((root, eval(root)?.1));
        }
        prev = cur;
    }
    // along > 0 strictly where rolling needs more than μk Fn; where it needs
    // exactly μk Fn (μk = μs at the onset) the slip starts with zero rate
    // along the friction rolling needed, which rounding puts either side
    // of zero
    let floor = -1e-9 * amax;
    let ok: Vec<(f64, f64)> = roots.into_iter().filter(|r| r.1 > floor).collect();
    let best = ok
        .iter()
        .copied()
        .fold(None, |b: Option<(f64, f64)>, r| match b {
            Some(b) if b.1 >= r.1 => Some(b),
            _ => Some(r),
        });
    best.map(|(th, _)| (dir(th).into(), ok.len()))
}
