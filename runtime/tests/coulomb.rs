//! The top with Coulomb friction (`kanegen_runtime::coulomb`): closed-form
//! sliding-to-rolling transitions on the flat surface, the classical
//! initial slip of a spinning upright top, energy bookkeeping, the sliding
//! model reproducing rolling under the friction rolling demands, the slip
//! onset direction, repeated stick-slip.

use kanegen_codegen::sliding;
use kanegen_runtime::cases;
use kanegen_runtime::coulomb::{
    self, CoulombTrajectory, Friction, slip_onset, slip_rate, solve_sliding,
};
use kanegen_runtime::integrate::{self, Method, Output, Tolerances};
use kanegen_runtime::simulate::{End, EventKind, Powered, SimConfig};
use kanegen_runtime::{System, TapeSystem, Top, TopModel, TopParams};

fn models(surface: &str) -> (Top, TapeSystem<10>) {
    let rolling = Top::on_tape(surface).unwrap();
    let sliding = TapeSystem::<10>::new(&sliding::model_on(surface).unwrap()).unwrap();
    (rolling, sliding)
}

/// A uniform ball: r2 = 0 (the mass centre at the tip's centre), I1 = I3 =
/// 2/5 m r1², r1 = 1 cm.
fn ball() -> TopParams {
    let m = 2.81;
    TopParams {
        m,
        g: 981.0,
        r1: 1.0,
        r2: 0.0,
        i1: 0.4 * m,
        i3: 0.4 * m,
    }
}

fn run(
    surface_models: &(Top, TapeSystem<10>),
    x0: [f64; 10],
    duration: f64,
    cfg: &SimConfig,
    friction: Friction,
) -> CoulombTrajectory {
    coulomb::simulate_coulomb_rows(
        &surface_models.0,
        &surface_models.1,
        x0,
        duration,
        cfg,
        friction,
    )
    .unwrap()
}

/// A ball sliding on the flat surface with speed v0 (along c2) and spin ω0
/// about c1 has slip speed s0 = v0 + r1 ω0; friction −μk m g decelerates
/// the slip at μk g (1 + m r1²/I), so it rolls from t* = s0 / (μk g (1 +
/// m r1²/I)) at v = v0 − μk g t*, having dissipated the kinetic energy
/// difference. (For ω0 = 0: t* = 2 v0/(7 μk g), v = 5/7 v0.)
#[test]
fn a_sliding_ball_rolls_when_and_as_fast_as_the_closed_form_says() {
    let m = models("flat");
    let p = ball();
    let cfg = SimConfig {
        params: p,
        fall_limit_deg: 180.0,
        rtol: 1e-12,
        atol: 1e-12,
        ..SimConfig::default()
    };
    let fr = Friction {
        mu_s: 0.3,
        mu_k: 0.2,
    };
    for (v0, w0) in [(10.0, 0.0), (10.0, 20.0), (10.0, -4.0)] {
        let x0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, v0, w0, 0.0, 0.0];
        let tr = run(&m, x0, 0.2, &cfg, fr);
        let s0: f64 = v0 + p.r1 * w0;
        let k = 1.0 + p.m * p.r1 * p.r1 / p.i1;
        let t_star = s0.abs() / (fr.mu_k * p.g * k);
        let v_end = v0 - s0.signum() * fr.mu_k * p.g * t_star;
        let sticks: Vec<_> = tr
            .events
            .iter()
            .filter(|e| e.kind == EventKind::Stick)
            .collect();
        assert_eq!(sticks.len(), 1, "{v0} {w0}: {:?}", tr.events);
        assert!(
            (sticks[0].t - t_star).abs() < 1e-10,
            "t* {} vs {t_star}",
            sticks[0].t
        );
        assert!(sticks[0].detail.contains("rolls"));
        assert_eq!(tr.sliding_intervals.len(), 1);
        assert_eq!(tr.end, End::Finished);
        let last = tr.rows.last().unwrap();
        assert!(!last.sliding && last.slip_speed == 0.0);
        // rolling at v_end along c2 (u2 = q2'), u3 = −v/r1
        assert!(
            (last.x[6] - v_end).abs() < 1e-9 * v0,
            "{} vs {v_end}",
            last.x[6]
        );
        assert!((last.x[7] + v_end / p.r1).abs() < 1e-9 * v0);
        let ke = |v: f64, w: f64| 0.5 * p.m * v * v + 0.5 * p.i1 * w * w;
        let dissipated = ke(v0, w0) - ke(v_end, -v_end / p.r1);
        assert!(
            (last.work_friction - dissipated).abs() < 1e-9 * ke(v0, w0),
            "{} vs {dissipated}",
            last.work_friction
        );
        // while sliding, the slip speed falls linearly
        for r in tr.rows.iter().filter(|r| r.sliding) {
            let expect = s0.abs() - fr.mu_k * p.g * k * r.t;
            assert!((r.slip_speed - expect).abs() < 1e-9 * s0.abs(), "{r:?}");
            assert!((r.fn_ - p.m * p.g).abs() < 1e-9 * p.m * p.g);
            assert!((r.ff - fr.mu_k * p.m * p.g).abs() < 1e-9 * p.m * p.g);
        }
    }
}

/// The upright top spinning about the vertical and sliding with speed v
/// along c1 (ω vertical does not move P): Fn = m g, and the slip
/// decelerates at μk g (1 + m (r1 + r2)²/I1), whatever the spin (the
/// gyroscopic term ω × Iω vanishes for ω along the axis) — friction at P
/// tilts the top about M, which moves P backwards too.
#[test]
fn an_upright_sliding_top_decelerates_its_slip_as_newton_euler_says() {
    let (_, s) = models("flat");
    let p = TopParams::paper();
    let pa = p.as_array();
    let mu_k = 0.25;
    for spin in [0.0, 300.0, -1000.0] {
        let x = [0.0, 0.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0, spin];
        let (ud, fnorm, w3) = solve_sliding(&s, &x, &pa, 0.0, [-mu_k, 0.0, 0.0]);
        assert!((fnorm - p.m * p.g).abs() < 1e-10 * p.m * p.g, "{fnorm}");
        assert!((w3 - spin).abs() < 1e-12 * spin.abs().max(1.0));
        let a = slip_rate(&s, &x, &pa, &ud);
        let expect = -mu_k * p.g * (1.0 + p.m * (p.r1 + p.r2).powi(2) / p.i1);
        assert!(
            (a[0] - expect).abs() < 1e-10 * expect.abs(),
            "{a:?} vs {expect}"
        );
        assert!(a[1].abs() < 1e-9 && a[2].abs() < 1e-9, "{a:?}");
        // M accelerates at friction over mass, −μk g c1; R, below M by r2,
        // also by the tilting α = μk m g (r1 + r2)/I1 about c2:
        // u̇1 = −μk g (1 + m r2 (r1 + r2)/I1)
        let expect = -mu_k * p.g * (1.0 + p.m * p.r2 * (p.r1 + p.r2) / p.i1);
        assert!(
            (ud[0] - expect).abs() < 1e-10 * p.g,
            "{} vs {expect}",
            ud[0]
        );
    }
}

fn powered_case3() -> SimConfig {
    SimConfig {
        powered: Some(Powered::paper()),
        ..SimConfig::default()
    }
}

/// E(t) = E0 + W_drive − W_friction along a powered run that slides, to
/// integration tolerance; the dissipated work only grows, and only while
/// sliding.
#[test]
fn energy_equals_the_work_of_the_motor_minus_what_sliding_dissipates() {
    let m = models("bowl");
    let c = cases::case(3).unwrap();
    let x0 = coulomb::rolling_to_sliding_state(&m.0, &c.x0, &TopParams::paper());
    let tr = run(
        &m,
        x0,
        20.0,
        &powered_case3(),
        Friction {
            mu_s: 0.3,
            mu_k: 0.25,
        },
    );
    assert!(tr.time_sliding > 0.01, "{}", tr.time_sliding);
    let emax = tr.rows.iter().map(|r| r.energy.abs()).fold(0.0, f64::max);
    let mut prev_w = 0.0;
    for w in tr.rows.windows(2) {
        let r = &w[1];
        let balance = r.energy - (tr.energy0 + r.work_drive - r.work_friction);
        // to integration tolerance; a stop at the error level (`Settle`)
        // drops a slip of at most ~2e-7 cm/s, a jump of ~1e-11 of emax
        assert!(balance.abs() < 1e-10 * emax, "t = {}: {balance}", r.t);
        assert!(r.work_friction >= prev_w);
        if !r.sliding && !w[0].sliding {
            assert_eq!(r.work_friction, prev_w);
        }
        prev_w = r.work_friction;
    }
    assert!(prev_w > 1.0, "{prev_w}");
}

/// The sliding model with the friction force that rolling demands (and no
/// Coulomb law) reproduces the rolling top: the slip stays at zero and the
/// coordinates agree, to integration tolerance, over 3 s of Case 1.
#[test]
fn the_sliding_model_under_the_rolling_friction_rolls() {
    let (roll, s) = models("bowl");
    let p = TopParams::paper();
    let pa = p.as_array();
    let c = cases::case(1).unwrap();
    let friction_demanded = |x: &[f64; 10]| -> [f64; 3] {
        let x8 = [x[0], x[1], x[2], x[3], x[4], x[7], x[8], x[9]];
        let xd = TopModel::xdot(&roll, &x8, &p, 0.0);
        let cf = kanegen_runtime::contact::contact_force(&roll, &x8, &p, [xd[5], xd[6], xd[7]]);
        let n = roll.contact(&x8, &p).normal;
        std::array::from_fn(|i| cf.z[i] - cf.normal * n[i])
    };
    let mut slide_rhs = |_t: f64, x: &[f64; 10]| -> Result<[f64; 10], String> {
        let f = friction_demanded(x);
        Ok(s.xdot(x, &pa, &[0.0, f[0], f[1], f[2]]))
    };
    let mut roll_rhs = |_t: f64, x: &[f64; 8]| -> Result<[f64; 8], String> {
        Ok(TopModel::xdot(&roll, x, &p, 0.0))
    };
    let cfg10 = integrate::Config::new(Method::Dop853, Tolerances::scalar(1e-12, 1e-12));
    let mut cfg8 = integrate::Config::new(Method::Dop853, Tolerances::scalar(1e-12, 1e-12));
    cfg8.output = Output::Steps;
    let x10 = coulomb::rolling_to_sliding_state(&roll, &c.x0, &p);
    let a =
        integrate::integrate(&mut slide_rhs, 0.0, x10, 3.0, &cfg10, &[], &mut |_, _| {}).unwrap();
    let b =
        integrate::integrate(&mut roll_rhs, 0.0, c.x0, 3.0, &cfg8, &[], &mut |_, _| {}).unwrap();
    for (i, k) in [
        (0, 0),
        (1, 1),
        (2, 2),
        (3, 3),
        (4, 4),
        (7, 5),
        (8, 6),
        (9, 7),
    ] {
        let scale = b.x[k].abs().max(1.0);
        assert!(
            (a.x[i] - b.x[k]).abs() < 1e-7 * scale,
            "{i}: {} vs {}",
            a.x[i],
            b.x[k]
        );
    }
    let mut vp = [0.0; 3];
    s.output(
        sliding::outputs::SLIP_VELOCITY,
        &a.x,
        &pa,
        &[0.0; 4],
        &mut vp,
    );
    let speed = (vp[0] * vp[0] + vp[1] * vp[1] + vp[2] * vp[2]).sqrt();
    assert!(speed < 1e-6, "slip {speed} cm/s after 3 s");
}

/// Where rolling needs more friction than μk Fn, the onset direction is
/// unique and consistent: under the kinetic friction −μk Fn ŝ the slip
/// accelerates along +ŝ (its rate has no component across ŝ). Where rolling
/// needs less, no slip direction is consistent (the contact sticks).
#[test]
fn slip_starts_in_the_one_consistent_direction() {
    let (roll, s) = models("bowl");
    let p = TopParams::paper();
    let pa = p.as_array();
    let mut seed = 7u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let (mut unique, mut none) = (0, 0);
    for _ in 0..16 {
        let x8 = [
            1.0 + rnd(),
            rnd(),
            0.3 * rnd(),
            0.3 * rnd(),
            rnd(),
            20.0 * rnd(),
            20.0 * rnd(),
            300.0 + 100.0 * rnd(),
        ];
        let xd = TopModel::xdot(&roll, &x8, &p, 0.0);
        let demand =
            kanegen_runtime::contact::contact_force(&roll, &x8, &p, [xd[5], xd[6], xd[7]]).ratio();
        let x10 = coulomb::rolling_to_sliding_state(&roll, &x8, &p);
        for mu_k in [0.0, 0.5 * demand, 0.9 * demand, 1.1 * demand, 2.0 * demand] {
            let onset = slip_onset(&s, &x10, &pa, 0.0, mu_k);
            if mu_k > 1.01 * demand {
                assert!(
                    onset.is_none(),
                    "{x8:?}: demand {demand}, mu_k {mu_k}: {onset:?}"
                );
                none += 1;
                continue;
            }
            let (sh, count) = onset.expect("a direction");
            assert_eq!(count, 1, "{x8:?} mu_k {mu_k}");
            unique += 1;
            let k = sh.map(|v| -mu_k * v);
            let (ud, _, _) = solve_sliding(&s, &x10, &pa, 0.0, k);
            let a = slip_rate(&s, &x10, &pa, &ud);
            let along = a[0] * sh[0] + a[1] * sh[1] + a[2] * sh[2];
            let across = [
                a[0] - along * sh[0],
                a[1] - along * sh[1],
                a[2] - along * sh[2],
            ];
            let across = (across[0].powi(2) + across[1].powi(2) + across[2].powi(2)).sqrt();
            assert!(along > 0.0);
            assert!(across < 1e-9 * along.abs().max(1.0), "{across} vs {along}");
        }
    }
    assert!(unique >= 48 && none >= 32, "{unique} {none}");
}

/// With μs = μk the powered Case 3 sticks and slips again within a few
/// milliseconds; every switch is recorded in order and the run finishes.
#[test]
fn repeated_stick_slip_is_recorded_switch_by_switch() {
    let m = models("bowl");
    let c = cases::case(3).unwrap();
    let x0 = coulomb::rolling_to_sliding_state(&m.0, &c.x0, &TopParams::paper());
    let tr = run(
        &m,
        x0,
        21.0,
        &powered_case3(),
        Friction {
            mu_s: 0.3,
            mu_k: 0.3,
        },
    );
    assert_eq!(tr.end, End::Finished);
    let switches: Vec<_> = tr
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::SlideStart | EventKind::Stick))
        .collect();
    assert!(switches.len() >= 4, "{switches:?}");
    for (i, e) in switches.iter().enumerate() {
        let want = if i % 2 == 0 {
            EventKind::SlideStart
        } else {
            EventKind::Stick
        };
        assert_eq!(e.kind, want, "{switches:?}");
    }
    assert_eq!(tr.sliding_intervals.len(), switches.len() / 2);
    // the rows say sliding exactly inside the intervals
    for r in &tr.rows {
        let inside = tr
            .sliding_intervals
            .iter()
            .any(|&(a, b)| r.t > a && r.t < b);
        if inside {
            assert!(r.sliding, "{r:?}");
        }
    }
    assert!(tr.max_stick_residual < 1e-6, "{}", tr.max_stick_residual);
    check_sticks(&tr);
}

/// A state given sliding starts sliding; one with no slip starts rolling.
#[test]
fn the_initial_contact_follows_the_initial_slip() {
    let m = models("flat");
    let cfg = SimConfig::default();
    let fr = Friction {
        mu_s: 0.3,
        mu_k: 0.25,
    };
    let x0 = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 300.0];
    let tr = run(&m, x0, 0.01, &cfg, fr);
    assert!(tr.rows[0].sliding);
    assert!((tr.rows[0].slip_speed - 1.0).abs() < 1e-12);
    let x0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 300.0];
    let tr = run(&m, x0, 0.01, &cfg, fr);
    assert!(!tr.rows[0].sliding && tr.time_sliding == 0.0);
    // bad coefficients are an error, not a run
    let e = coulomb::simulate_coulomb_rows(
        &m.0,
        &m.1,
        x0,
        0.01,
        &cfg,
        Friction {
            mu_s: 0.3,
            mu_k: f64::NAN,
        },
    );
    assert!(e.is_err());
}

/// Case 1 starts with rolling needing Ff/Fn = 0.15002; with μs = μk = 0.15
/// it slides with almost no slip rate, where v_P is at the integration's
/// error level: the run still finishes in a normal number of steps.
#[test]
fn a_slip_at_the_friction_limit_does_not_stall_the_integrator() {
    let m = models("bowl");
    let c = cases::case(1).unwrap();
    let x0 = coulomb::rolling_to_sliding_state(&m.0, &c.x0, &TopParams::paper());
    let tr = run(
        &m,
        x0,
        10.0,
        &powered_case3(),
        Friction {
            mu_s: 0.15,
            mu_k: 0.15,
        },
    );
    assert!(tr.rows[0].sliding);
    assert!(tr.stats.accepted < 200_000, "{} steps", tr.stats.accepted);
    assert!(tr.t_end > 9.99 || tr.end != End::Finished, "{}", tr.t_end);
}

/// The slip speed a `stick` event's detail gives (`slip speed 1.234e-9
/// cm/s ...`).
fn stick_speed(detail: &str) -> f64 {
    let rest = detail.strip_prefix("slip speed ").expect(detail);
    rest.split(' ').next().unwrap().parse().expect(detail)
}

/// Every `stick` event says the slip speed its row shows (the row at the
/// event's time, in the sliding segment that ends there), and that speed
/// is a stop: at most the integration's error level in v_P.
fn check_sticks(tr: &CoulombTrajectory) {
    for e in tr.events.iter().filter(|e| e.kind == EventKind::Stick) {
        let said = stick_speed(&e.detail);
        let row = tr
            .rows
            .iter()
            .find(|r| r.t == e.t && r.sliding)
            .unwrap_or_else(|| panic!("no sliding row at the stick {e:?}"));
        assert!(
            (said - row.slip_speed).abs() <= 1e-3 * row.slip_speed + 1e-300,
            "{e:?}: row says {}",
            row.slip_speed
        );
        // the error level at these tolerances is ~2e-7 cm/s (slip_floor)
        assert!(said < 1e-6, "{e:?}");
    }
}

/// With μk = 0 the slide is frictionless: nothing drives the slip to zero,
/// and a return to rolling where it has not (the issue: a `stick` at
/// 0.0286 cm/s, v_P nearly reversing within one step) would discard its
/// kinetic energy (0.307 erg). So the balance E = E0 + W_drive − W_friction
/// closes to the integration's level for μk = 0 and for μk = 1e-9 (here
/// 3e-13 of the energy; bound 1e-10 of it, rtol's level, as for μk > 0),
/// W_friction never decreases, and every stick is a stop.
#[test]
fn frictionless_and_nearly_frictionless_slides_keep_the_energy_balance() {
    let m = models("bowl");
    let c = cases::case(3).unwrap();
    let x0 = coulomb::rolling_to_sliding_state(&m.0, &c.x0, &TopParams::paper());
    for mu_k in [0.0, 1e-9] {
        let tr = run(&m, x0, 30.0, &powered_case3(), Friction { mu_s: 0.3, mu_k });
        assert_eq!(tr.end, End::Finished, "mu_k {mu_k}");
        assert!(tr.time_sliding > 1.0, "mu_k {mu_k}: {}", tr.time_sliding);
        let emax = tr.rows.iter().map(|r| r.energy.abs()).fold(0.0, f64::max);
        let mut prev_w = 0.0;
        for r in &tr.rows {
            let balance = r.energy - (tr.energy0 + r.work_drive - r.work_friction);
            assert!(
                balance.abs() < 1e-10 * emax,
                "mu_k {mu_k}, t = {}: {balance} erg",
                r.t
            );
            assert!(r.work_friction >= prev_w, "mu_k {mu_k}, t = {}", r.t);
            prev_w = r.work_friction;
        }
        if mu_k == 0.0 {
            assert_eq!(prev_w, 0.0);
        }
        check_sticks(&tr);
    }
}

/// μs = 0.02, μk = 0: the top slides throughout. Frictionless sliding needs
/// no slip direction, so no onset search runs per evaluation (before, one
/// ran at every evaluation: 11.5 s against rolling's 0.08 s); the
/// direction is searched at most at the switches, and the integrator's
/// evaluations stay within a small multiple of the rolling run's (the
/// sliding motion is another one, with its own step sizes). With
/// μk = 1e-9 the friction work still never decreases (it went negative:
/// friction along the onset direction of a slip that had not stopped).
#[test]
fn frictionless_sliding_costs_about_what_rolling_does() {
    let m = models("bowl");
    let c = cases::case(3).unwrap();
    let x0 = coulomb::rolling_to_sliding_state(&m.0, &c.x0, &TopParams::paper());
    let rolling = kanegen_runtime::simulate::simulate(&m.0, c.x0, 30.0, &powered_case3()).unwrap();
    let tr = run(
        &m,
        x0,
        30.0,
        &powered_case3(),
        Friction {
            mu_s: 0.02,
            mu_k: 0.0,
        },
    );
    assert_eq!(tr.end, End::Finished);
    assert!(tr.time_sliding > 29.0, "{}", tr.time_sliding);
    let switches = tr
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::SlideStart | EventKind::Stick))
        .count();
    assert!(
        tr.onset_searches <= switches + 1,
        "{} onset searches, {switches} switches",
        tr.onset_searches
    );
    assert!(
        tr.stats.evaluations <= 4 * rolling.stats.evaluations,
        "{} evaluations against rolling's {}",
        tr.stats.evaluations,
        rolling.stats.evaluations
    );
    check_sticks(&tr);
    let tr = run(
        &m,
        x0,
        30.0,
        &powered_case3(),
        Friction {
            mu_s: 0.02,
            mu_k: 1e-9,
        },
    );
    let mut prev_w = 0.0;
    for r in &tr.rows {
        assert!(r.work_friction >= prev_w, "t = {}", r.t);
        prev_w = r.work_friction;
    }
    check_sticks(&tr);
}

/// At the bowl's centre (r = 0, the cone's point) the surface is not
/// differentiable: the Coulomb run says so, as the rolling run does, with
/// the time and state (before: "t = NaN, x = []: no slip direction is
/// consistent").
#[test]
fn a_start_at_the_bowls_centre_names_the_real_cause() {
    let m = models("bowl");
    let x0 = [0.0, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 314.0];
    let e = coulomb::simulate_coulomb_rows(
        &m.0,
        &m.1,
        x0,
        1.0,
        &powered_case3(),
        Friction {
            mu_s: 0.3,
            mu_k: 0.25,
        },
    )
    .unwrap_err();
    let rolling = kanegen_runtime::simulate::simulate(
        &m.0,
        [0.0, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0],
        1.0,
        &powered_case3(),
    )
    .unwrap_err();
    let s = e.to_string();
    assert!(s.contains("not differentiable"), "{s}");
    assert!(s.contains("t = 0,"), "{s}");
    assert!(s.contains("314"), "{s}");
    assert!(!s.contains("NaN") && !s.contains("slip direction"), "{s}");
    let cause = |s: &str| s.rsplit_once("]: ").map(|(_, c)| c.to_string());
    assert_eq!(cause(&s), cause(&rolling.to_string()), "{s} / {rolling}");
}
