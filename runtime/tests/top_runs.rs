#![allow(clippy::excessive_precision)]
//! Runs of the top itself: energy conservation, order of convergence of the
//! integrators, and the powered cases that fall and that go on.

use kanegen_runtime::cases::case;
use kanegen_runtime::integrate::{Config, Method, Output, Tolerances, integrate};
use kanegen_runtime::simulate::{End, EventKind, ModelKind, Powered, SimConfig, simulate};
use kanegen_runtime::{Top, TopModel, TopParams};

fn bowl() -> Top {
    Top::on_tape("bowl").unwrap()
}

/// Integrates the unpowered top to `t_end` and returns the final state.
fn run(m: &Top, x0: [f64; 8], t_end: f64, method: Method, rtol: f64, h: Option<f64>) -> [f64; 8] {
    let p = TopParams::paper();
    let mut sys = |_t: f64, x: &[f64; 8]| -> Result<[f64; 8], String> { Ok(m.xdot(x, &p, 0.0)) };
    let mut cfg = Config::new(method, Tolerances::scalar(rtol, rtol));
    if let Some(h) = h {
        // a fixed step for an adaptive method: accept everything, never grow
        cfg.h0 = Some(h);
        cfg.h_max = h;
    }
    cfg.max_steps = 10_000_000;
    integrate(&mut sys, 0.0, x0, t_end, &cfg, &[], &mut |_, _| {})
        .unwrap()
        .x
}

fn max_diff(a: &[f64; 8], b: &[f64; 8]) -> f64 {
    (0..8).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max)
}

#[test]
fn unpowered_case3_conserves_energy_over_30_s() {
    let m = bowl();
    let c = case(3).unwrap();
    let cfg = SimConfig {
        rtol: 1e-12,
        atol: 1e-12,
        ..SimConfig::default()
    };
    let tr = simulate(&m, c.x0, 30.0, &cfg).unwrap();
    assert_eq!(tr.end, End::Finished);
    let e0 = tr.rows[0].energy;
    let drift = tr
        .rows
        .iter()
        .map(|r| ((r.energy - e0) / e0).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "Case 3, 30 s, DOP853 rtol=atol=1e-12: max relative energy drift {drift:e} over {} rows",
        tr.rows.len()
    );
    assert!(drift < 1e-10, "energy drift {drift:e}");
    // a wrong equation would not conserve energy: the eq. (40) model does not
    let cfg40 = SimConfig {
        model: ModelKind::Eq40,
        ..cfg
    };
    let tr40 = simulate(&m, c.x0, 5.0, &cfg40).unwrap();
    let d40 = tr40
        .rows
        .iter()
        .map(|r| ((r.energy - e0) / e0).abs())
        .fold(0.0, f64::max);
    assert!(
        d40 > 1e3 * drift,
        "eq. (40) drift {d40:e} should be far larger"
    );
}

#[test]
fn rk4_converges_at_order_4_on_the_top() {
    let m = bowl();
    let x0 = case(4).unwrap().x0;
    let t_end = 0.2;
    let reference = run(&m, x0, t_end, Method::Dop853, 1e-14, None);
    let errs: Vec<f64> = [4e-4, 2e-4, 1e-4]
        .iter()
        .map(|&h| {
            max_diff(
                &run(&m, x0, t_end, Method::Rk4 { step: h }, 1e-6, None),
                &reference,
            )
        })
        .collect();
    let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("RK4 errors {errs:?}, observed orders {orders:?}");
    for o in orders {
        assert!((3.7..4.3).contains(&o), "observed order {o}");
    }
}

#[test]
fn dop853_converges_at_order_8_on_the_top() {
    let m = bowl();
    let x0 = case(4).unwrap().x0;
    let t_end = 0.2;
    let reference = run(&m, x0, t_end, Method::Dop853, 1e-15, Some(2.5e-4));
    let errs: Vec<f64> = [4e-3, 2e-3]
        .iter()
        .map(|&h| {
            max_diff(
                &run(&m, x0, t_end, Method::Dop853, 1e10, Some(h)),
                &reference,
            )
        })
        .collect();
    let order = (errs[0] / errs[1]).log2();
    eprintln!("DOP853 fixed-step errors {errs:?}, observed order {order}");
    assert!((7.0..9.0).contains(&order), "observed order {order}");
}

#[test]
fn powered_case1_falls_in_an_extended_run_and_cases_3_and_4_go_on() {
    let m = bowl();
    let cfg = SimConfig {
        powered: Some(Powered::paper()),
        ..SimConfig::default()
    };
    let c1 = case(1).unwrap();
    let tr = simulate(&m, c1.x0, 10.0, &cfg).unwrap();
    assert_eq!(
        tr.end,
        End::Finished,
        "powered Case 1 stands for the paper's 10 s"
    );
    // it never reaches the band
    assert!(!tr.events.iter().any(|e| e.kind == EventKind::BandEnter));
    let tr = simulate(&m, c1.x0, 15.0, &cfg).unwrap();
    assert_eq!(
        tr.end,
        End::Stopped(EventKind::Fell),
        "powered Case 1 falls before 15 s"
    );
    eprintln!(
        "powered Case 1 falls at t = {} s with spin {} rad/s",
        tr.t_end, tr.x_end[7]
    );
    for n in [3, 4] {
        let c = case(n).unwrap();
        let tr = simulate(&m, c.x0, 30.0, &cfg).unwrap();
        assert_eq!(tr.end, End::Finished, "powered Case {n} must not fall");
        assert!(
            tr.events.iter().any(|e| e.kind == EventKind::BandEnter),
            "Case {n} is powered in the band"
        );
    }
}

#[test]
fn output_at_requested_times_and_no_nan_at_the_cone_point() {
    let m = bowl();
    let cfg = SimConfig {
        output: Output::At(vec![0.5, 1.0, 2.0]),
        ..SimConfig::default()
    };
    let tr = simulate(&m, case(3).unwrap().x0, 2.0, &cfg).unwrap();
    let ts: Vec<f64> = tr.rows.iter().map(|r| r.t).collect();
    assert_eq!(ts, vec![0.5, 1.0, 2.0]);
    // r = 0 is the bowl's cone point: an error naming time, state and cause, no rows
    let err = simulate(
        &m,
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 300.0],
        1.0,
        &SimConfig::default(),
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("t = 0") && msg.contains("not differentiable"),
        "{msg}"
    );
}

/// The contact force uses a_M = a0 + Σ vr u̇r from the generated equations;
/// check it against a central finite difference of v_M = Σ vr ur along a
/// trajectory, and Z at rest on the flat surface against m g.
#[test]
fn contact_force_matches_finite_differences_of_the_mass_centre_velocity() {
    use kanegen_runtime::contact::contact_force;
    let m = bowl();
    let p = TopParams::paper();
    let v_m = |x: &[f64; 8]| {
        let k = m.contact(x, &p);
        let mut v = [0.0; 3];
        for (i, vi) in v.iter_mut().enumerate() {
            *vi = (0..3).map(|r| k.partial_velocity[r][i] * x[5 + r]).sum();
        }
        v
    };
    let x0 = case(4).unwrap().x0;
    for t in [0.1, 0.37, 0.8] {
        let x = run(&m, x0, t, Method::Dop853, 1e-14, None);
        let xd = m.xdot(&x, &p, 0.0);
        let c = contact_force(&m, &x, &p, [xd[5], xd[6], xd[7]]);
        // central differences at h and h/2, combined by Richardson extrapolation
        let diff = |h: f64| {
            let xp = run(&m, x, h, Method::Dop853, 1e-14, None);
            let xm = run(&m, x0, t - h, Method::Dop853, 1e-14, None);
            let (vp, vm) = (v_m(&xp), v_m(&xm));
            [0, 1, 2].map(|i| (vp[i] - vm[i]) / (2.0 * h))
        };
        let (d1, d2) = (diff(4e-5), diff(2e-5));
        for i in 0..3 {
            let a_fd = (4.0 * d2[i] - d1[i]) / 3.0;
            let a = (c.z[i] - if i == 2 { p.m * p.g } else { 0.0 }) / p.m;
            let scale = a.abs().max(10.0);
            assert!(
                (a - a_fd).abs() / scale < 1e-6,
                "t = {t}, component {i}: {a} vs finite difference {a_fd}"
            );
        }
        // Fn along n, Ff in the tangent plane: they recompose |Z|
        let z2: f64 = c.z.iter().map(|v| v * v).sum();
        assert!((c.normal.powi(2) + c.friction.powi(2) - z2).abs() < 1e-9 * z2);
    }
    let flat = Top::on_tape("flat").unwrap();
    let x = [0.3, -0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let c = contact_force(&flat, &x, &p, [0.0; 3]);
    assert!((c.normal - p.m * p.g).abs() < 1e-9 && c.friction.abs() < 1e-9);
}

/// Case 3 after 30 s against an independent derivation and integrator:
/// SymPy's KanesMethod, compiled C, scipy's DOP853 at rtol = atol = 1e-10
/// (`peers/sympy/top_sympy.py bench`, final state printed there).
#[test]
fn case3_final_state_matches_sympy_and_scipy() {
    let m = bowl();
    let tr = simulate(&m, case(3).unwrap().x0, 30.0, &SimConfig::default()).unwrap();
    let scipy = [
        -1.2792568310031867,
        -0.44414048144898843,
        0.014408340227385318,
        -0.054823807944135383,
        9420.3128858365944,
        0.61180210770517662,
        0.30260692161776881,
        314.06653509943612,
    ];
    for (k, (ours, theirs)) in tr.x_end.iter().zip(scipy).enumerate() {
        let d = (ours - theirs).abs();
        assert!(
            d < 1e-7 * theirs.abs().max(1.0),
            "component {k}: {ours} vs {theirs}"
        );
    }
}

/// The runtime's hand-coded eq. (40) as printed and the generated-coefficient
/// form differ by exactly the two misprinted terms found by `kanegen eq40`:
/// +2 r1 ω hx in q̇2 and +2 hxy K2' hy in u̇4. Everything else agrees.
#[test]
fn eq40_as_printed_differs_from_the_generated_form_by_the_two_misprints() {
    use kanegen_runtime::eq40::{Coefficients, Corrected, xdot_as_printed};
    let m = bowl();
    let p = TopParams::paper();
    let corrected = Corrected::shared().unwrap();
    for x in [
        [1.5, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0],
        [0.5, 1.0, -0.01, 0.033, 0.2, 0.025, -0.011, 314.0],
        [-2.0, 0.7, 0.02, -0.03, 1.0, 0.5, -0.4, -150.0],
    ] {
        let a = xdot_as_printed(&m, &x, &p, 0.0);
        let b = corrected.xdot(&m, &x, &p, 0.0);
        let s = m.surface(x[0], x[1]);
        let c = Coefficients::new(&p, x[7]);
        let mut want = [0.0; 8];
        want[1] = 2.0 * p.r1 * x[7] * s.hx;
        want[6] = 2.0 * s.hxy * c.k2p * s.hy;
        for k in 0..8 {
            let d = a[k] - b[k];
            let scale = a[k].abs().max(b[k].abs()).max(1.0);
            assert!(
                (d - want[k]).abs() < 1e-10 * scale,
                "row {k}: printed - generated = {d}, expected {}",
                want[k]
            );
        }
    }
}

/// Band events alternate enter/exit, starting from the side the top starts
/// on; their kind comes from the direction of the crossing (at the event the
/// state is on the edge to rounding, so r there cannot tell the side).
#[test]
fn band_events_alternate_from_the_starting_side() {
    let m = bowl();
    let cfg = SimConfig {
        powered: Some(Powered::paper()),
        ..SimConfig::default()
    };
    for (n, starts_inside) in [(2, false), (3, true), (4, true)] {
        let c = case(n).unwrap();
        let tr = simulate(&m, c.x0, 30.0, &cfg).unwrap();
        let kinds: Vec<EventKind> = tr
            .events
            .iter()
            .map(|e| e.kind)
            .filter(|k| matches!(k, EventKind::BandEnter | EventKind::BandExit))
            .collect();
        assert!(!kinds.is_empty(), "Case {n} crosses a band edge");
        for (i, k) in kinds.iter().enumerate() {
            let enter = (i % 2 == 0) != starts_inside;
            assert_eq!(
                *k == EventKind::BandEnter,
                enter,
                "Case {n}, band event {i}: {kinds:?}"
            );
        }
    }
}

/// A powered run from r = 2.41 cm crosses the band's outer edge r4 = 2.5 cm
/// again and again; at t = 23.02 s it enters and 2.1 ms later grazes back
/// out. Before the band events had hysteresis, the restart on the edge took
/// the sign of r − r4 from rounding, and where it came out wrong the exit
/// went unseen: the torque stayed on outside the band for 1.4 s (one run of
/// a 1,000-run sweep; the build with glibc's sine missed it, the one with
/// libm's did not). Now, from that start moved by up to 8 ulps in q1 (which
/// moves the rounding at every restart), the band events alternate, the
/// graze is seen, and every row lies on the side of the edge that its band
/// state says.
#[test]
fn band_state_follows_r_through_a_grazing_crossing() {
    let m = bowl();
    let q1: f64 = 2.410_683_514_674_409;
    for k in -8i64..=8 {
        let q1 = f64::from_bits(q1.to_bits().wrapping_add_signed(k));
        let x0 = [q1, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 229.882_895_560_809_17];
        band_state_follows_r(&m, x0);
    }
}

fn band_state_follows_r(m: &Top, x0: [f64; 8]) {
    let pw = Powered::paper();
    let cfg = SimConfig {
        powered: Some(pw),
        ..SimConfig::default()
    };
    let tr = simulate(m, x0, 30.0, &cfg).unwrap();
    let band: Vec<_> = tr
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::BandEnter | EventKind::BandExit))
        .collect();
    assert!(band.len() > 10, "x0 = {x0:?}: {band:?}");
    for (i, e) in band.iter().enumerate() {
        // r(0) = 2.41 cm is inside: exit, enter, exit, ...
        assert_eq!(
            e.kind == EventKind::BandExit,
            i % 2 == 0,
            "x0 = {x0:?}, band event {i}: {band:?}"
        );
    }
    assert!(
        band.windows(2).any(|w| w[0].kind == EventKind::BandEnter
            && w[1].kind == EventKind::BandExit
            && (w[0].t - 23.02).abs() < 0.01
            && w[1].t - w[0].t < 3e-3),
        "x0 = {x0:?}, the graze at 23.02 s: {band:?}"
    );
    let mut inside = true;
    let mut k = 0;
    for row in &tr.rows {
        while k < band.len() && band[k].t <= row.t {
            inside = band[k].kind == EventKind::BandEnter;
            k += 1;
        }
        let r = row.x[0].hypot(row.x[1]);
        let slack = 1e-6;
        let ok = if inside {
            r > pw.r3 - slack && r < pw.r4 + slack
        } else {
            r < pw.r3 + slack || r > pw.r4 - slack
        };
        assert!(
            ok,
            "x0 = {x0:?}, t = {}: r = {r} but inside = {inside}",
            row.t
        );
    }
    assert_eq!(tr.end, End::Stopped(EventKind::Fell), "x0 = {x0:?}");
}

/// A start exactly on the band's inner edge r3 is inside when r grows and
/// outside when it shrinks (the same state with every speed reversed), so
/// the first band event leaves the band in one case and enters it in the
/// other.
#[test]
fn a_start_on_the_edge_takes_its_side_from_the_motion() {
    let m = bowl();
    let pw = Powered::paper();
    let p = TopParams::paper();
    let cfg = SimConfig {
        powered: Some(pw),
        ..SimConfig::default()
    };
    let mut sides = Vec::new();
    for sign in [1.0, -1.0] {
        let x0 = [
            pw.r3,
            0.0,
            0.05,
            0.02,
            0.0,
            sign * 1.0,
            sign * 0.5,
            sign * 314.0,
        ];
        let xd = m.xdot(&x0, &p, 0.0);
        let outwards = x0[0] * xd[0] + x0[1] * xd[1] > 0.0;
        sides.push(outwards);
        let tr = simulate(&m, x0, 5.0, &cfg).unwrap();
        let first = tr
            .events
            .iter()
            .find(|e| matches!(e.kind, EventKind::BandEnter | EventKind::BandExit))
            .unwrap_or_else(|| panic!("sign {sign}: no band event in {:?}", tr.events));
        let expected = if outwards {
            EventKind::BandExit
        } else {
            EventKind::BandEnter
        };
        assert_eq!(
            first.kind, expected,
            "sign {sign}, outwards {outwards}: {:?}",
            tr.events
        );
        assert!(first.t > 1e-6, "no event at the start: {first:?}");
    }
    assert_ne!(sides[0], sides[1], "the reversed state moves the other way");
}

#[test]
fn a_terminal_condition_that_holds_at_the_start_ends_the_run_there() {
    let model = kanegen_runtime::Top::on_tape("bowl").unwrap();
    let cfg = kanegen_runtime::simulate::SimConfig::default();
    // tilted 68.75 degrees: past the 60-degree fall limit before any step
    let x0 = [1.0, 0.0, 1.2, 0.0, 0.0, 0.0, 0.0, 300.0];
    let tr = kanegen_runtime::simulate::simulate(&model, x0, 1.0, &cfg).unwrap();
    assert_eq!(
        tr.end,
        kanegen_runtime::simulate::End::Stopped(kanegen_runtime::simulate::EventKind::Fell)
    );
    assert_eq!((tr.t_end, tr.stats.accepted, tr.events.len()), (0.0, 0, 1));
    // inside the limit the same start runs
    let mut ok = x0;
    ok[2] = 0.5;
    let tr = kanegen_runtime::simulate::simulate(&model, ok, 0.5, &cfg).unwrap();
    assert_eq!(tr.end, kanegen_runtime::simulate::End::Finished);
    assert!(tr.stats.accepted > 10);
}
