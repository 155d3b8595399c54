//! Errors: an unstable fixed step, non-finite values, the model's errors, bad settings, step underflow, too many steps; and h_max and overflowing trial steps.

use super::*;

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
