//! Orders of the three methods, the fall of the error with the tolerance, and the evaluations per step (FSAL).

use super::*;

#[test]
fn rk4_order_four_on_oscillator() {
    let t_end = 10.0;
    let e = |step: f64| {
        err_inf(
            &osc(&cfg(Method::Rk4 { step }, 1e-6), t_end).x,
            &exact(t_end),
        )
    };
    let (e1, e2, e3) = (e(0.1), e(0.05), e(0.025));
    let (p1, p2) = (observed_order(e1, e2), observed_order(e2, e3));
    eprintln!(
        "rk4 errors {e1:.3e} {e2:.3e} {e3:.3e}, ratios {:.2} {:.2}, orders {p1:.3} {p2:.3}",
        e1 / e2,
        e2 / e3
    );
    assert!((3.7..4.3).contains(&p1), "order {p1}");
    assert!((3.7..4.3).contains(&p2), "order {p2}");
}

#[test]
fn rk4_order_four_on_exponential_and_last_step_shortened() {
    // y' = y over [0, 1] with steps that do not divide 1: the last step is shortened
    let run1 = |step: f64| {
        let mut sys = |_t: f64, y: &[f64; 1]| Ok([y[0]]);
        let mut last_t = f64::NAN;
        let c = Config::new(Method::Rk4 { step }, Tolerances::scalar(1e-6, 1e-6));
        let out = integrate(&mut sys, 0.0, [1.0], 1.0, &c, &[], &mut |t, _| last_t = t).unwrap();
        assert_eq!(out.t, 1.0);
        assert_eq!(last_t, 1.0);
        assert_eq!(out.stats.accepted, (1.0 / step).ceil() as usize);
        (out.x[0] - 1f64.exp()).abs()
    };
    let (e1, e2) = (run1(0.3 / 4.0), run1(0.3 / 8.0));
    let p = observed_order(e1, e2);
    eprintln!("rk4 exp errors {e1:.3e} {e2:.3e} order {p:.3}");
    assert!((3.7..4.3).contains(&p), "order {p}");
}

#[test]
fn rk4_evaluations_four_per_step() {
    let out = osc(&cfg(Method::Rk4 { step: 0.1 }, 1e-6), 1.0);
    assert_eq!(out.stats.accepted, 10);
    assert_eq!(out.stats.rejected, 0);
    assert_eq!(out.stats.evaluations, 1 + 4 * 10);
}

#[test]
fn dopri5_error_falls_with_tolerance() {
    let t_end = 20.0;
    let mut prev = f64::INFINITY;
    let mut prev_steps = 0;
    for tol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let out = osc(&cfg(Method::Dopri5, tol), t_end);
        let e = err_inf(&out.x, &exact(t_end));
        eprintln!("dopri5 tol {tol:e}: error {e:.3e}, {:?}", out.stats);
        assert!(e < prev, "error must fall: {e} !< {prev}");
        assert!(e < 1e3 * tol, "error {e} too large for tol {tol}");
        assert!(out.stats.accepted > prev_steps);
        prev = e;
        prev_steps = out.stats.accepted;
    }
}

#[test]
fn dop853_error_falls_with_tolerance() {
    let t_end = 20.0;
    let mut prev = f64::INFINITY;
    for tol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let out = osc(&cfg(Method::Dop853, tol), t_end);
        let e = err_inf(&out.x, &exact(t_end));
        eprintln!("dop853 tol {tol:e}: error {e:.3e}, {:?}", out.stats);
        assert!(e < prev, "error must fall: {e} !< {prev}");
        assert!(e < 1e3 * tol, "error {e} too large for tol {tol}");
        prev = e;
    }
}

#[test]
fn dop853_ten_periods_at_rtol_1e12() {
    let t_end = 20.0 * PI;
    let out = osc(&cfg(Method::Dop853, 1e-12), t_end);
    let e = err_inf(&out.x, &exact(t_end));
    eprintln!(
        "dop853 rtol 1e-12 over 10 periods: error {e:.3e}, {:?}",
        out.stats
    );
    assert!(e < 1e-10, "error {e}");
}

#[test]
fn evaluation_counts_show_fsal_reuse() {
    // DOPRI5: 1 (f(t0)) + 1 (hinit) + 6 per attempted step (k2..k7, k7 reused)
    let out = osc(&cfg(Method::Dopri5, 1e-6), 10.0);
    let s = out.stats;
    assert_eq!(s.evaluations, 2 + 6 * (s.accepted + s.rejected), "{s:?}");
    // DOP853: 1 + 1 + 11 per attempt + 1 per accepted step (FSAL) ...
    let out = osc(&cfg(Method::Dop853, 1e-6), 10.0);
    let s = out.stats;
    assert_eq!(
        s.evaluations,
        2 + 11 * (s.accepted + s.rejected) + s.accepted,
        "{s:?}"
    );
    // ... + 3 per accepted step that needs its dense output: here one
    // holding a grid point strictly inside (at most the 19 interior points
    // of the 0.5 grid over (0, 10)), never the others
    let mut c = cfg(Method::Dop853, 1e-6);
    c.output = Output::Grid(0.5);
    let s = osc(&c, 10.0).stats;
    let base = 2 + 11 * (s.accepted + s.rejected) + s.accepted;
    let dense = s.evaluations - base;
    assert!(
        dense.is_multiple_of(3) && dense > 0 && dense <= 3 * 19,
        "{s:?}"
    );
    // with h0 given, no hinit evaluation
    let mut c = cfg(Method::Dopri5, 1e-6);
    c.h0 = Some(0.01);
    let s = osc(&c, 10.0).stats;
    assert_eq!(s.evaluations, 1 + 6 * (s.accepted + s.rejected), "{s:?}");
}

#[test]
fn dop853_fixed_step_order_eight() {
    let t_end = 10.0;
    let e = |h: f64| {
        err_inf(
            &osc_fixed(Scheme::Dop853, h, t_end, Output::Steps).0.x,
            &exact(t_end),
        )
    };
    let (e1, e2) = (e(0.5), e(0.25));
    let p = observed_order(e1, e2);
    eprintln!(
        "dop853 fixed errors {e1:.3e} {e2:.3e} ratio {:.1} order {p:.3}",
        e1 / e2
    );
    assert!(
        e2 > 1e-13,
        "fine error {e2} is at roundoff level: test meaningless"
    );
    assert!((7.5..8.5).contains(&p), "order {p}");
}

#[test]
fn dopri5_fixed_step_order_five() {
    let t_end = 10.0;
    let e = |h: f64| {
        err_inf(
            &osc_fixed(Scheme::Dopri5, h, t_end, Output::Steps).0.x,
            &exact(t_end),
        )
    };
    let (e1, e2) = (e(0.1), e(0.05));
    let p = observed_order(e1, e2);
    eprintln!(
        "dopri5 fixed errors {e1:.3e} {e2:.3e} ratio {:.1} order {p:.3}",
        e1 / e2
    );
    assert!((4.7..5.3).contains(&p), "order {p}");
}
