//! Events: directions, location, terminal events, several in one step, a zero at the start.

use super::*;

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
