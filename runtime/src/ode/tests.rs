//! Tests of the integrators through `integrate` (and the fixed-step testing
//! mode of `run`): orders, dense output, events, output modes, errors, and
//! Hairer's reference runs.

use super::problem::Problem;
use super::run::run;
use super::tableau::Scheme;
use super::*;
use crate::events::{ClosureEvent, Direction};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_3, PI};

type Sys2 = fn(f64, &[f64; 2]) -> Result<[f64; 2], String>;

/// x'' = -x as a first-order system; with x0 = [1, 0]: x = cos t, v = -sin t.
fn oscillator(_t: f64, x: &[f64; 2]) -> Result<[f64; 2], String> {
    Ok([x[1], -x[0]])
}

fn exact(t: f64) -> [f64; 2] {
    [t.cos(), -t.sin()]
}

fn err_inf(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    (a[0] - b[0]).abs().max((a[1] - b[1]).abs())
}

fn cfg(method: Method, tol: f64) -> Config<2> {
    Config::new(method, Tolerances::scalar(tol, tol))
}

fn no_obs() -> impl FnMut(f64, &[f64; 2]) {
    |_t, _x| {}
}

/// Integrate the oscillator over [0, t_end], returning the outcome.
fn osc(c: &Config<2>, t_end: f64) -> Outcome<2> {
    let mut sys: Sys2 = oscillator;
    integrate(&mut sys, 0.0, [1.0, 0.0], t_end, c, &[], &mut no_obs()).unwrap()
}

/// Fixed-step run of an embedded method (testing mode).
fn osc_fixed(
    scheme: Scheme,
    h: f64,
    t_end: f64,
    output: Output,
) -> (Outcome<2>, Vec<(f64, [f64; 2])>) {
    let mut sys: Sys2 = oscillator;
    let mut c = cfg(Method::Dopri5, 1e-6);
    c.output = output;
    let mut rows = Vec::new();
    let out = run(
        &mut sys,
        Problem {
            t0: 0.0,
            x0: [1.0, 0.0],
            t_end,
        },
        &c,
        scheme,
        Some(h),
        &[],
        &mut |t, x| rows.push((t, *x)),
    )
    .unwrap();
    (out, rows)
}

fn observed_order(e_coarse: f64, e_fine: f64) -> f64 {
    (e_coarse / e_fine).log2()
}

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

fn x_event(
    name: &str,
    dir: Direction,
    terminal: bool,
) -> ClosureEvent<impl Fn(f64, &[f64; 2]) -> f64> {
    ClosureEvent::new(name, dir, terminal, |_t: f64, x: &[f64; 2]| x[0])
}

#[test]
fn events_either_direction_on_cosine() {
    let ev = x_event("x = 0", Direction::Either, false);
    let mut sys: Sys2 = oscillator;
    for method in [Method::Dop853, Method::Dopri5] {
        let c = cfg(method, 1e-12);
        let out = integrate(&mut sys, 0.0, [1.0, 0.0], 10.0, &c, &[&ev], &mut no_obs()).unwrap();
        assert_eq!(out.stop, Stop::Finished);
        assert_eq!(out.t, 10.0);
        let want = [FRAC_PI_2, 3.0 * FRAC_PI_2, 5.0 * FRAC_PI_2];
        assert_eq!(out.events.len(), want.len(), "{:?}", out.events);
        for (hit, w) in out.events.iter().zip(want) {
            eprintln!(
                "{method:?}: event at {:.15} (error {:.2e}), x = {:?}",
                hit.t,
                hit.t - w,
                hit.x
            );
            assert!((hit.t - w).abs() < 1e-10, "{hit:?} vs {w}");
            assert!(hit.x[0].abs() < 1e-10);
            assert_eq!(hit.index, 0);
            assert_eq!(hit.name, "x = 0");
        }
    }
}

#[test]
fn events_falling_and_rising_only() {
    let fall = x_event("fall", Direction::Falling, false);
    let rise = x_event("rise", Direction::Rising, false);
    let mut sys: Sys2 = oscillator;
    let c = cfg(Method::Dop853, 1e-12);
    let out = integrate(
        &mut sys,
        0.0,
        [1.0, 0.0],
        12.0,
        &c,
        &[&fall, &rise],
        &mut no_obs(),
    )
    .unwrap();
    let got: Vec<(usize, f64)> = out.events.iter().map(|h| (h.index, h.t)).collect();
    let want = [(0, FRAC_PI_2), (1, 1.5 * PI), (0, 2.5 * PI), (1, 3.5 * PI)];
    assert_eq!(got.len(), want.len(), "{got:?}");
    for ((gi, gt), (wi, wt)) in got.iter().zip(want) {
        assert_eq!(*gi, wi);
        assert!((gt - wt).abs() < 1e-10, "{gt} vs {wt}");
    }
}

#[test]
fn terminal_event_stops_and_last_row_is_event() {
    let ev = x_event("rise", Direction::Rising, true);
    let mut sys: Sys2 = oscillator;
    for (method, tol_t) in [
        (Method::Dop853, 1e-10),
        (Method::Dopri5, 1e-8),
        (Method::Rk4 { step: 0.01 }, 1e-7),
    ] {
        let c = cfg(method, 1e-12);
        let mut rows = Vec::new();
        let out = integrate(&mut sys, 0.0, [1.0, 0.0], 10.0, &c, &[&ev], &mut |t, x| {
            rows.push((t, *x))
        })
        .unwrap();
        let te = 1.5 * PI;
        eprintln!(
            "{method:?}: terminal event at {:.15}, error {:.2e}",
            out.t,
            out.t - te
        );
        assert!((out.t - te).abs() < tol_t, "{method:?}: {}", out.t);
        match out.stop {
            Stop::Event { index, t, x } => {
                assert_eq!(index, 0);
                assert_eq!(t, out.t);
                assert_eq!(x, out.x);
            }
            Stop::Finished => panic!("should stop at the event"),
        }
        let (t_last, x_last) = *rows.last().unwrap();
        assert_eq!(t_last, out.t, "last observed row must be at the event");
        assert_eq!(x_last, out.x);
        assert!(rows.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(out.events.len(), 1);
        // the returned time is on the post-crossing side
        assert!(out.x[0] >= 0.0);
    }
}

/// Classical RK4 on x'' = -x is stable for h < 2.78 (|hλ| on the
/// imaginary axis): a step past that is reported as a numerical failure
/// at once, a coarse stable one (h = 1.6, as in the event test) and a
/// fine one are not.
#[test]
fn an_unstable_fixed_step_is_a_numerical_failure() {
    let mut sys: Sys2 = oscillator;
    for step in [0.01, 0.1, 1.6] {
        let c = cfg(Method::Rk4 { step }, 1e-6);
        let r = integrate(&mut sys, 0.0, [1.0, 0.0], 30.0, &c, &[], &mut no_obs());
        assert!(r.is_ok(), "h = {step}: {r:?}");
    }
    let c = cfg(Method::Rk4 { step: 3.5 }, 1e-6);
    let r = integrate(&mut sys, 0.0, [1.0, 0.0], 30.0, &c, &[], &mut no_obs());
    match r {
        Err(IntegrateError::Unstable { h, ratio, t, .. }) => {
            assert_eq!(h, 3.5);
            assert!(ratio > RK4_ALARM);
            assert!(t <= 2.0 * 3.5, "seen within two steps, at {t}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn earliest_of_several_events_in_one_step() {
    // one RK4 step of 1.6 covers both cos t = 0.5 (pi/3) and cos t = 0 (pi/2)
    let at_half = ClosureEvent::new("half", Direction::Falling, true, |_t: f64, x: &[f64; 2]| {
        x[0] - 0.5
    });
    let at_zero = x_event("zero", Direction::Falling, true);
    let mut sys: Sys2 = oscillator;
    let c = cfg(Method::Rk4 { step: 1.6 }, 1e-6);
    let out = integrate(
        &mut sys,
        0.0,
        [1.0, 0.0],
        3.0,
        &c,
        &[&at_zero, &at_half],
        &mut no_obs(),
    )
    .unwrap();
    assert_eq!(out.stats.accepted, 1);
    match out.stop {
        Stop::Event { index, t, .. } => {
            assert_eq!(index, 1, "the earlier event is the second in the list");
            // cubic Hermite over a step of 1.6 is coarse: ~1.5e-2 off
            assert!((t - FRAC_PI_3).abs() < 5e-2, "{t}");
        }
        Stop::Finished => panic!("should stop"),
    }
    assert_eq!(out.events.len(), 1, "the later crossing is not reached");
    // non-terminal: both recorded in time order, and integration continues
    let half_nt = ClosureEvent::new(
        "half",
        Direction::Falling,
        false,
        |_t: f64, x: &[f64; 2]| x[0] - 0.5,
    );
    let zero_nt = x_event("zero", Direction::Falling, false);
    let out = integrate(
        &mut sys,
        0.0,
        [1.0, 0.0],
        3.0,
        &c,
        &[&zero_nt, &half_nt],
        &mut no_obs(),
    )
    .unwrap();
    assert_eq!(out.stop, Stop::Finished);
    let idx: Vec<usize> = out.events.iter().map(|h| h.index).collect();
    assert_eq!(idx, vec![1, 0]);
    assert!(out.events[0].t < out.events[1].t);
    assert!(
        (out.events[1].t - FRAC_PI_2).abs() < 5e-2,
        "{:?}",
        out.events
    );
}

#[test]
fn zero_at_start_does_not_retrigger_and_restart_is_clean() {
    // v = -sin t is exactly 0 at t = 0 and falls: not an event; next crossing at pi
    let v_ev = ClosureEvent::new("v", Direction::Either, true, |_t: f64, x: &[f64; 2]| x[1]);
    let mut sys: Sys2 = oscillator;
    let c = cfg(Method::Dop853, 1e-12);
    let out = integrate(&mut sys, 0.0, [1.0, 0.0], 10.0, &c, &[&v_ev], &mut no_obs()).unwrap();
    assert!((out.t - PI).abs() < 1e-10, "{}", out.t);
    // restart from the located event with the same event: next crossing at 2 pi
    let out2 = integrate(&mut sys, out.t, out.x, 10.0, &c, &[&v_ev], &mut no_obs()).unwrap();
    assert!(
        (out2.t - 2.0 * PI).abs() < 1e-9,
        "restart re-triggered at {}",
        out2.t
    );
    // same with a rising terminal event on x restarted at 3pi/2
    let ev = x_event("rise", Direction::Rising, true);
    let a = integrate(&mut sys, 0.0, [1.0, 0.0], 20.0, &c, &[&ev], &mut no_obs()).unwrap();
    let b = integrate(&mut sys, a.t, a.x, 20.0, &c, &[&ev], &mut no_obs()).unwrap();
    assert!((b.t - 3.5 * PI).abs() < 1e-9, "{} then {}", a.t, b.t);
}

#[test]
fn output_modes() {
    let mut sys: Sys2 = oscillator;
    // Steps: first row t0, last t_end, increasing
    let mut rows = Vec::new();
    let c = cfg(Method::Dopri5, 1e-8);
    integrate(&mut sys, 0.5, exact(0.5), 3.0, &c, &[], &mut |t, x| {
        rows.push((t, *x))
    })
    .unwrap();
    assert_eq!(rows[0], (0.5, exact(0.5)));
    assert_eq!(rows.last().unwrap().0, 3.0);
    assert!(rows.windows(2).all(|w| w[0].0 < w[1].0));
    // At: exactly the requested times (t0 included when requested, duplicates kept)
    let want = vec![0.0, 0.5, 0.5, 1.0, 2.0, 3.0];
    let mut c = cfg(Method::Dop853, 1e-10);
    c.output = Output::At(want.clone());
    let mut rows = Vec::new();
    integrate(&mut sys, 0.0, [1.0, 0.0], 3.0, &c, &[], &mut |t, x| {
        rows.push((t, *x))
    })
    .unwrap();
    assert_eq!(rows.iter().map(|r| r.0).collect::<Vec<_>>(), want);
    assert_eq!(rows[0].1, [1.0, 0.0]);
    for (t, x) in &rows {
        assert!(err_inf(x, &exact(*t)) < 1e-8, "{t}: {x:?}");
    }
    // At without t0: no row at t0
    c.output = Output::At(vec![1.0]);
    let mut ts = Vec::new();
    integrate(&mut sys, 0.0, [1.0, 0.0], 3.0, &c, &[], &mut |t, _| {
        ts.push(t)
    })
    .unwrap();
    assert_eq!(ts, vec![1.0]);
    // Grid: t0, t0 + dt, ..., plus t_end; no near-duplicate at t_end
    for (dt, want) in [
        (0.3, vec![0.0, 0.3, 0.6, 0.9, 1.0]),
        (0.25, vec![0.0, 0.25, 0.5, 0.75, 1.0]),
        (0.1, (0..=10).map(|k| k as f64 * 0.1).collect()),
    ] {
        c.output = Output::Grid(dt);
        let mut ts = Vec::new();
        integrate(&mut sys, 0.0, [1.0, 0.0], 1.0, &c, &[], &mut |t, _| {
            ts.push(t)
        })
        .unwrap();
        assert_eq!(ts.len(), want.len(), "dt {dt}: {ts:?}");
        for (a, b) in ts.iter().zip(&want) {
            assert!((a - b).abs() < 1e-12, "dt {dt}: {ts:?}");
        }
        assert_eq!(*ts.last().unwrap(), 1.0);
    }
}

#[test]
fn at_and_grid_with_terminal_event_stop_before_event() {
    let ev = x_event("rise", Direction::Rising, true);
    let mut sys: Sys2 = oscillator;
    let mut c = cfg(Method::Dop853, 1e-10);
    c.output = Output::At(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let mut ts = Vec::new();
    let out = integrate(&mut sys, 0.0, [1.0, 0.0], 6.0, &c, &[&ev], &mut |t, _| {
        ts.push(t)
    })
    .unwrap();
    assert!((out.t - 1.5 * PI).abs() < 1e-10);
    assert_eq!(
        ts,
        vec![1.0, 2.0, 3.0, 4.0],
        "only times before the event, no event row"
    );
    c.output = Output::Grid(1.0);
    let mut ts = Vec::new();
    integrate(&mut sys, 0.0, [1.0, 0.0], 6.0, &c, &[&ev], &mut |t, _| {
        ts.push(t)
    })
    .unwrap();
    assert_eq!(ts, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
}

#[test]
fn trivial_interval() {
    let mut sys: Sys2 = oscillator;
    let mut rows = Vec::new();
    let out = integrate(
        &mut sys,
        1.0,
        [1.0, 2.0],
        1.0,
        &cfg(Method::Dop853, 1e-6),
        &[],
        &mut |t, x| rows.push((t, *x)),
    )
    .unwrap();
    assert_eq!(rows, vec![(1.0, [1.0, 2.0])]);
    assert_eq!(out.stop, Stop::Finished);
    assert_eq!((out.t, out.x), (1.0, [1.0, 2.0]));
    assert_eq!(out.stats, Stats::default());
}

#[test]
fn nan_derivative_is_non_finite_error() {
    for method in [Method::Rk4 { step: 0.1 }, Method::Dopri5, Method::Dop853] {
        let mut sys = |t: f64, x: &[f64; 2]| {
            Ok(if t > 1.0 {
                [x[1], f64::NAN]
            } else {
                [x[1], -x[0]]
            })
        };
        let mut saw_nan = false;
        let mut c = cfg(method, 1e-8);
        c.output = Output::Grid(0.05);
        let e = integrate(&mut sys, 0.0, [1.0, 0.0], 3.0, &c, &[], &mut |t, x| {
            saw_nan |= !t.is_finite() || x.iter().any(|v| !v.is_finite());
        })
        .unwrap_err();
        assert!(!saw_nan, "the observer got a NaN");
        match &e {
            IntegrateError::NonFinite { t, x, what } => {
                assert!(*t > 1.0 && *t < 1.2, "{t}");
                assert_eq!(x.len(), 2);
                assert!(what.contains("component 1"), "{what}");
            }
            other => panic!("{method:?}: wrong error {other:?}"),
        }
        let msg = e.to_string();
        eprintln!("{msg}");
        assert!(
            msg.contains("t = 1.") && msg.contains("x = [") && msg.contains("NaN"),
            "{msg}"
        );
        assert!(!msg.contains('\n'));
    }
}

#[test]
fn model_error_propagates() {
    for method in [Method::Rk4 { step: 0.1 }, Method::Dopri5, Method::Dop853] {
        let mut sys = |_t: f64, x: &[f64; 2]| {
            if x[0] < 0.5 {
                Err(format!("surface not differentiable at x = {}", x[0]))
            } else {
                Ok([x[1], -x[0]])
            }
        };
        let e = integrate(
            &mut sys,
            0.0,
            [1.0, 0.0],
            3.0,
            &cfg(method, 1e-8),
            &[],
            &mut no_obs(),
        )
        .unwrap_err();
        match &e {
            IntegrateError::Model { t, x, cause } => {
                assert!(x[0] < 0.5 && (0.9..1.1).contains(t), "{t} {x:?}");
                assert!(cause.starts_with("surface not differentiable"));
            }
            other => panic!("{method:?}: wrong error {other:?}"),
        }
        let msg = e.to_string();
        assert!(
            msg.contains("surface not differentiable")
                && msg.contains("t = ")
                && msg.contains("x = ["),
            "{msg}"
        );
    }
}

#[test]
fn non_finite_event_value_is_error() {
    let ev = ClosureEvent::new("bad", Direction::Either, false, |t: f64, _x: &[f64; 2]| {
        if t > 1.0 { f64::NAN } else { 1.0 }
    });
    let mut sys: Sys2 = oscillator;
    let e = integrate(
        &mut sys,
        0.0,
        [1.0, 0.0],
        3.0,
        &cfg(Method::Dopri5, 1e-8),
        &[&ev],
        &mut no_obs(),
    )
    .unwrap_err();
    assert!(
        matches!(&e, IntegrateError::NonFinite { what, .. } if what.contains("event 0")),
        "{e}"
    );
}

#[test]
fn bad_config_rejected() {
    let mut sys: Sys2 = oscillator;
    let good = cfg(Method::Dopri5, 1e-6);
    let check = |c: &Config<2>, t0: f64, x0: [f64; 2], t_end: f64, needle: &str| {
        let mut sys: Sys2 = oscillator;
        let mut called = false;
        let e = integrate(&mut sys, t0, x0, t_end, c, &[], &mut |_, _| called = true).unwrap_err();
        assert!(!called, "observer called for an invalid config");
        match &e {
            IntegrateError::InvalidConfig(m) => {
                assert!(m.contains(needle), "{m:?} should mention {needle:?}")
            }
            other => panic!("expected InvalidConfig for {needle}, got {other:?}"),
        }
    };
    check(&good, 1.0, [1.0, 0.0], 0.0, "t_end");
    check(&good, f64::NAN, [1.0, 0.0], 1.0, "t0");
    check(&good, 0.0, [1.0, 0.0], f64::INFINITY, "t_end");
    check(&good, 0.0, [f64::NAN, 0.0], 1.0, "x0[0]");
    check(&good, 0.0, [1.0, f64::INFINITY], 1.0, "x0[1]");
    let mut c = good.clone();
    c.tol.rtol[1] = 0.0;
    check(&c, 0.0, [1.0, 0.0], 1.0, "rtol[1]");
    let mut c = good.clone();
    c.tol.atol[0] = -1e-9;
    check(&c, 0.0, [1.0, 0.0], 1.0, "atol[0]");
    let mut c = good.clone();
    c.tol.atol[0] = f64::NAN;
    check(&c, 0.0, [1.0, 0.0], 1.0, "atol[0]");
    check(
        &cfg(Method::Rk4 { step: 0.0 }, 1e-6),
        0.0,
        [1.0, 0.0],
        1.0,
        "step",
    );
    check(
        &cfg(Method::Rk4 { step: -0.1 }, 1e-6),
        0.0,
        [1.0, 0.0],
        1.0,
        "step",
    );
    check(
        &cfg(Method::Rk4 { step: f64::NAN }, 1e-6),
        0.0,
        [1.0, 0.0],
        1.0,
        "step",
    );
    let mut c = good.clone();
    c.h0 = Some(0.0);
    check(&c, 0.0, [1.0, 0.0], 1.0, "h0");
    let mut c = good.clone();
    c.h_max = 0.0;
    check(&c, 0.0, [1.0, 0.0], 1.0, "h_max");
    let mut c = good.clone();
    c.max_steps = 0;
    check(&c, 0.0, [1.0, 0.0], 1.0, "max_steps");
    let mut c = good.clone();
    c.output = Output::At(vec![0.5, 1.5]);
    check(&c, 0.0, [1.0, 0.0], 1.0, "outside");
    c.output = Output::At(vec![-0.5]);
    check(&c, 0.0, [1.0, 0.0], 1.0, "outside");
    c.output = Output::At(vec![f64::NAN]);
    check(&c, 0.0, [1.0, 0.0], 1.0, "outside");
    c.output = Output::At(vec![0.5, 0.25]);
    check(&c, 0.0, [1.0, 0.0], 1.0, "non-decreasing");
    c.output = Output::Grid(0.0);
    check(&c, 0.0, [1.0, 0.0], 1.0, "Grid");
    // the good config works
    integrate(&mut sys, 0.0, [1.0, 0.0], 1.0, &good, &[], &mut no_obs()).unwrap();
}

#[test]
fn step_underflow_at_singularity() {
    // y' = y^2, y(0) = 1: y = 1/(1 - t) blows up at t = 1
    let mut sys = |_t: f64, y: &[f64; 1]| Ok([y[0] * y[0]]);
    for method in [Method::Dopri5, Method::Dop853] {
        let c = Config::new(method, Tolerances::scalar(1e-8, 1e-8));
        let e = integrate(&mut sys, 0.0, [1.0], 2.0, &c, &[], &mut |_, _| {}).unwrap_err();
        eprintln!("{method:?}: {e}");
        match e {
            IntegrateError::StepUnderflow { t, h } => {
                assert!((t - 1.0).abs() < 1e-3, "{t}");
                assert!(h < 16.0 * f64::EPSILON * t.abs());
            }
            other => panic!("{method:?}: expected StepUnderflow, got {other:?}"),
        }
    }
}

#[test]
fn too_many_steps() {
    let mut c = cfg(Method::Dopri5, 1e-10);
    c.max_steps = 20;
    let mut sys: Sys2 = oscillator;
    let e = integrate(&mut sys, 0.0, [1.0, 0.0], 100.0, &c, &[], &mut no_obs()).unwrap_err();
    assert!(
        matches!(e, IntegrateError::TooManySteps { steps: 20, t } if t > 0.0 && t < 100.0),
        "{e:?}"
    );
    let mut c = cfg(Method::Rk4 { step: 0.1 }, 1e-6);
    c.max_steps = 10;
    assert!(integrate(&mut sys, 0.0, [1.0, 0.0], 1.0, &c, &[], &mut no_obs()).is_ok());
    assert!(matches!(
        integrate(&mut sys, 0.0, [1.0, 0.0], 1.05, &c, &[], &mut no_obs()),
        Err(IntegrateError::TooManySteps { steps: 10, .. })
    ));
}

#[test]
fn h_max_bounds_steps() {
    let mut c = cfg(Method::Dop853, 1e-6);
    c.h_max = 0.1;
    let mut ts = Vec::new();
    let mut sys: Sys2 = oscillator;
    integrate(&mut sys, 0.0, [1.0, 0.0], 5.0, &c, &[], &mut |t, _| {
        ts.push(t)
    })
    .unwrap();
    assert!(
        ts.windows(2).all(|w| w[1] - w[0] <= 0.1 * (1.0 + 1e-12)),
        "{ts:?}"
    );
}

#[test]
fn overflowing_trial_step_is_rejected_not_fatal() {
    // a huge h0 makes the first DOPRI5 trial on a fast exponential overflow:
    // the step must be rejected and retried, not reported as an error
    let mut sys = |_t: f64, y: &[f64; 1]| Ok([200.0 * y[0]]);
    let mut c = Config::new(Method::Dopri5, Tolerances::scalar(1e-6, 1e-6));
    c.h0 = Some(10.0);
    let out = integrate(&mut sys, 0.0, [1.0], 1.0, &c, &[], &mut |_, _| {}).unwrap();
    assert!(out.stats.rejected > 0);
    assert!(
        ((out.x[0] - 200f64.exp()) / 200f64.exp()).abs() < 1e-4,
        "{:?}",
        out.x
    );
}

/// Hairer's driver for DOPRI5 on the Arenstorf orbit (rtol = atol = 1e-7,
/// h0 = 1e-4, default controller); reference output of the Fortran code,
/// as run by cpmech/hwode (`examples/dopri5_aren.f`).
#[test]
#[allow(clippy::excessive_precision)]
fn dopri5_reproduces_hairer_arenstorf_run() {
    const MU: f64 = 0.012277471;
    let mut sys = |_t: f64, y: &[f64; 4]| {
        let mup = 1.0 - MU;
        let r1 = (y[0] + MU).powi(2) + y[1] * y[1];
        let r1 = r1 * r1.sqrt();
        let r2 = (y[0] - mup).powi(2) + y[1] * y[1];
        let r2 = r2 * r2.sqrt();
        Ok([
            y[2],
            y[3],
            y[0] + 2.0 * y[3] - mup * (y[0] + MU) / r1 - MU * (y[0] - mup) / r2,
            y[1] - 2.0 * y[2] - mup * y[1] / r1 - MU * y[1] / r2,
        ])
    };
    let x0 = [0.994, 0.0, 0.0, -2.00158510637908252240537862224];
    let t_end = 17.0652165601579625588917206249;
    let mut c = Config::new(Method::Dopri5, Tolerances::scalar(1e-7, 1e-7));
    c.h0 = Some(1e-4);
    c.output = Output::At((1..=17).map(f64::from).chain([t_end]).collect());
    let mut rows = Vec::new();
    let out = integrate(&mut sys, 0.0, x0, t_end, &c, &[], &mut |t, x| {
        rows.push((t, *x))
    })
    .unwrap();
    eprintln!("arenstorf dopri5: {:?}, final {:?}", out.stats, out.x);
    // Fortran: 238 steps, 217 accepted, 21 rejected, 1430 evaluations
    // (it always counts 2 for the start, we count 1 when h0 is given)
    assert_eq!((out.stats.accepted, out.stats.rejected), (217, 21));
    assert_eq!(out.stats.evaluations, 1429);
    let reference = [
        (
            1,
            [
                3.132838429324978E-01,
                3.480091155210374E-01,
                -1.042618215839560E+00,
                6.733839248384575E-01,
            ],
        ),
        (
            5,
            [
                2.268867961342928E-02,
                8.665401519108538E-01,
                -1.177361292733348E-01,
                -4.217863140456828E-01,
            ],
        ),
        (
            12,
            [
                1.314719824382037E-02,
                -8.385751955510712E-01,
                1.752757009860339E-01,
                -4.358668845307599E-01,
            ],
        ),
        (
            17,
            [
                9.413011551544933E-01,
                3.531669084568508E-02,
                6.983649876011137E-01,
                -1.853067154749635E-01,
            ],
        ),
        (
            18,
            [
                9.940021704030663E-01,
                9.040891036151961E-06,
                1.459758305600828E-03,
                -2.001245515834718E+00,
            ],
        ),
    ];
    for (i, want) in reference {
        let (t, got) = rows[i - 1];
        // same steps, so agreement to round-off; the last row is close to
        // a primary, where an ulp in t moves the velocity by ~1e-11
        let bound = if i == 18 { 1e-10 } else { 1e-12 };
        for j in 0..4 {
            assert!(
                (got[j] - want[j]).abs() < bound,
                "t = {t}, component {j}: {} vs {}",
                got[j],
                want[j]
            );
        }
    }
}

/// Hairer's driver for DOP853 on van der Pol, eps = 1e-3 (rtol = atol =
/// 1e-9, h0 = 1e-6); reference output of the Fortran code (cpmech/hwode
/// `examples/dop853_vdp.f`), dense output by `contd8` at 0.1, 0.2, ...
#[test]
#[allow(clippy::excessive_precision)]
fn dop853_reproduces_hairer_van_der_pol_run() {
    let mut sys = |_t: f64, y: &[f64; 2]| Ok([y[1], ((1.0 - y[0] * y[0]) * y[1] - y[0]) / 1e-3]);
    let mut c = Config::new(Method::Dop853, Tolerances::scalar(1e-9, 1e-9));
    c.h0 = Some(1e-6);
    c.output = Output::At((1..=19).map(|k| f64::from(k) * 0.1).chain([2.0]).collect());
    let mut rows = Vec::new();
    let out = integrate(&mut sys, 0.0, [2.0, 0.0], 2.0, &c, &[], &mut |t, x| {
        rows.push((t, *x))
    })
    .unwrap();
    eprintln!("van der Pol dop853: {:?}, final {:?}", out.stats, out.x);
    // Fortran: 1469 steps, 1348 accepted, 121 rejected, 21553 evaluations
    // (2 at the start + 11 per step + 1 + 3 dense stages per accepted
    // step). We book one start-up call fewer, and build the dense output
    // only for the 19 steps that hold an output time strictly inside:
    // the same steps, 3 x (1348 - 19) evaluations fewer.
    assert_eq!((out.stats.accepted, out.stats.rejected), (1348, 121));
    assert_eq!(out.stats.evaluations, 21553 - 1 - 3 * (1348 - 19));
    let reference = [
        (1, [1.931611417501184E+00, -7.070951240604973E-01]),
        (8, [1.102733648413240E+00, -4.482889108091831E+00]),
        (9, [-1.959570969570627E+00, 6.898639929483857E-01]),
        (16, [-1.227570508060995E+00, 2.379082947865465E+00]),
        (19, [1.843292936171062E+00, -7.685214701753735E-01]),
        (20, [1.763234540172087E+00, -8.356886819301910E-01]),
    ];
    for (i, want) in reference {
        let (t, got) = rows[i - 1];
        // same steps; round-off is amplified right after the fast transitions
        for j in 0..2 {
            assert!(
                (got[j] - want[j]).abs() < 1e-10 * want[j].abs().max(1.0),
                "t = {t}, component {j}: {} vs {}",
                got[j],
                want[j]
            );
        }
    }
}
