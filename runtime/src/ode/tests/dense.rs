//! The dense output: its error at the midpoints of the steps and its local order.

use super::*;

/// Max error of the dense output at the midpoints of the accepted steps,
/// and max error at the step ends.
fn midstep_errors(method: Method, tol: f64, t_end: f64) -> (f64, f64, usize) {
    let mut sys: Sys2 = oscillator;
    let c = cfg(method, tol);
    let mut step_rows = Vec::new();
    integrate(&mut sys, 0.0, [1.0, 0.0], t_end, &c, &[], &mut |t, x| {
        step_rows.push((t, *x))
    })
    .unwrap();
    let e_end = step_rows
        .iter()
        .map(|(t, x)| err_inf(x, &exact(*t)))
        .fold(0.0, f64::max);
    let mids: Vec<f64> = step_rows
        .windows(2)
        .map(|w| 0.5 * (w[0].0 + w[1].0))
        .collect();
    let mut c = c;
    c.output = Output::At(mids.clone());
    let mut mid_rows = Vec::new();
    let out = integrate(&mut sys, 0.0, [1.0, 0.0], t_end, &c, &[], &mut |t, x| {
        mid_rows.push((t, *x))
    })
    .unwrap();
    assert_eq!(
        out.stats.accepted,
        step_rows.len() - 1,
        "dense output must not change the steps"
    );
    let ts: Vec<f64> = mid_rows.iter().map(|r| r.0).collect();
    assert_eq!(ts, mids);
    let e_mid = mid_rows
        .iter()
        .map(|(t, x)| err_inf(x, &exact(*t)))
        .fold(0.0, f64::max);
    (e_mid, e_end, mids.len())
}

#[test]
fn dense_output_dop853_midsteps() {
    for tol in [1e-6, 1e-10] {
        let (e_mid, e_end, n) = midstep_errors(Method::Dop853, tol, 4.0 * PI);
        eprintln!(
            "dop853 tol {tol:e}: {n} mid-steps, max error {e_mid:.3e} (step ends {e_end:.3e})"
        );
        assert!(e_mid < 100.0 * tol, "mid-step error {e_mid} vs tol {tol}");
        assert!(
            e_mid < 3.0 * e_end + tol,
            "mid-step error {e_mid} vs step-end error {e_end}"
        );
    }
}

#[test]
fn dense_output_dopri5_midsteps() {
    for tol in [1e-5, 1e-8] {
        let (e_mid, e_end, n) = midstep_errors(Method::Dopri5, tol, 4.0 * PI);
        eprintln!(
            "dopri5 tol {tol:e}: {n} mid-steps, max error {e_mid:.3e} (step ends {e_end:.3e})"
        );
        assert!(e_mid < 100.0 * tol, "mid-step error {e_mid} vs tol {tol}");
        assert!(
            e_mid < 3.0 * e_end + tol,
            "mid-step error {e_mid} vs step-end error {e_end}"
        );
    }
}

#[test]
fn dense_output_local_order() {
    // one step of length h from exact data; interpolant error at theta = 0.37
    // is O(h^(p+1)) with p the interpolant's order (7, 4, 3 for Hermite)
    let e = |scheme: Scheme, h: f64| {
        let tau = 0.37 * h;
        let (_, rows) = osc_fixed(scheme, h, h, Output::At(vec![tau]));
        assert_eq!(rows.len(), 1);
        err_inf(&rows[0].1, &exact(tau))
    };
    for (scheme, h, lo, hi) in [
        (Scheme::Dop853, 0.8, 7.5, 8.6),
        (Scheme::Dopri5, 0.2, 4.6, 5.4),
        (Scheme::Rk4, 0.2, 3.6, 4.4),
    ] {
        let (e1, e2) = (e(scheme, h), e(scheme, h / 2.0));
        let p = observed_order(e1, e2);
        eprintln!("{scheme:?} dense local errors {e1:.3e} {e2:.3e}, order {p:.2}");
        assert!((lo..hi).contains(&p), "{scheme:?}: local dense order {p}");
    }
}
