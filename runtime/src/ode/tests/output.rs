//! Output modes: every step, requested times and a grid, with and without a terminal event, and the trivial interval.

use super::*;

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
