//! The exact Coulomb law (`kanegen_runtime::coulomb`: rolling, sliding and
//! the switches between them) in quaternion coordinates (issue 27):
//!
//! * the ball: a uniform sphere launched sliding on the flat surface, in
//!   any direction, with or without backspin and spin about the vertical,
//!   from any orientation, stops slipping at the closed-form time and
//!   rolls on at the closed-form speed for many turns, through the
//!   orientations where the paper's 1-2-3 angles are singular, having
//!   dissipated the closed-form energy; the unit norm of e holds to the
//!   integration's accuracy;
//! * where both orientations are valid (tilt well below 90°) a sliding run
//!   and a stick-slip run give the same motion in quaternion coordinates
//!   as in the paper's angles;
//! * Jellett's integral is conserved across stick-slip in quaternion
//!   coordinates and the energy never rises.
//!
//! `cargo test -p kanegen-runtime --test coulomb_quaternion -- --nocapture`
//! prints the measured numbers.

use std::sync::OnceLock;

use kanegen_codegen::sliding::{self, outputs as so};
use kanegen_codegen::top::{self, Orientation};
use kanegen_runtime::coulomb::{self, CoulombTrajectory, Friction};
use kanegen_runtime::integrate::Output;
use kanegen_runtime::orientation;
use kanegen_runtime::simulate::{End, EventKind, NO_FALL_LIMIT, SimConfig, SimError};
use kanegen_runtime::{System, TapeSystem, Top, TopParams};

/// The flat surface's models: rolling and sliding, in the paper's angles
/// and in quaternion coordinates.
struct Models {
    roll_e: Top,
    slide_e: TapeSystem<10>,
    roll_q: TapeSystem<9>,
    slide_q: TapeSystem<11>,
}

fn flat() -> &'static Models {
    static M: OnceLock<Models> = OnceLock::new();
    M.get_or_init(|| Models {
        roll_e: Top::on_tape("flat").unwrap(),
        slide_e: TapeSystem::<10>::new(&sliding::model_on("flat").unwrap()).unwrap(),
        roll_q: TapeSystem::<9>::new(&top::model_on_with("flat", Orientation::Quaternion).unwrap())
            .unwrap(),
        slide_q: TapeSystem::<11>::new(
            &sliding::model_on_with("flat", Orientation::Quaternion).unwrap(),
        )
        .unwrap(),
    })
}

/// A uniform ball: r2 = 0 puts the mass centre at the tip sphere's centre,
/// and I1 = I3 = 2/5 m r1² makes the inertia a solid ball's about every
/// axis (the top's parameters express it as they are).
fn ball() -> TopParams {
    let (m, r1) = (10.0, 1.0);
    TopParams {
        m,
        g: 981.0,
        r1,
        r2: 0.0,
        i1: 0.4 * m * r1 * r1,
        i3: 0.4 * m * r1 * r1,
    }
}

/// The body axes e1, e2, e3 on C's basis of the Euler parameters `e`
/// (normalised): `axes[k]` is e_(k+1).
fn axes_of(e: &[f64]) -> [[f64; 3]; 3] {
    let n = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3]).sqrt();
    let [e0, e1, e2, e3] = [e[0] / n, e[1] / n, e[2] / n, e[3] / n];
    [
        [
            e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3,
            2.0 * (e1 * e2 + e0 * e3),
            2.0 * (e1 * e3 - e0 * e2),
        ],
        [
            2.0 * (e1 * e2 - e0 * e3),
            e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3,
            2.0 * (e2 * e3 + e0 * e1),
        ],
        [
            2.0 * (e1 * e3 + e0 * e2),
            2.0 * (e2 * e3 - e0 * e1),
            e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3,
        ],
    ]
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// ω on C's basis of a sliding state in quaternion coordinates.
fn omega_c(x: &[f64; 11]) -> [f64; 3] {
    let a = axes_of(&x[2..6]);
    std::array::from_fn(|i| (0..3).map(|k| a[k][i] * x[8 + k]).sum())
}

/// The sliding state in quaternion coordinates with orientation `e`, the
/// centre's velocity `v` and ω = `omega` on C's basis.
fn state_q(e: [f64; 4], v: [f64; 2], omega: [f64; 3]) -> [f64; 11] {
    let a = axes_of(&e);
    let w: [f64; 3] = std::array::from_fn(|k| dot(&a[k], &omega));
    [
        0.0, 0.0, e[0], e[1], e[2], e[3], v[0], v[1], w[0], w[1], w[2],
    ]
}

/// The largest |e·e − 1| over the rows.
fn norm_residual(tr: &CoulombTrajectory<11, 13>) -> f64 {
    tr.rows
        .iter()
        .map(|r| (r.x[2..6].iter().map(|v| v * v).sum::<f64>() - 1.0).abs())
        .fold(0.0, f64::max)
}

fn output<const N: usize, S: System<N>>(s: &S, k: usize, x: &[f64; N], p: &TopParams) -> f64 {
    let mut o = [0.0];
    s.output(k, x, &p.as_array(), &[0.0; 4], &mut o);
    o[0]
}

/// A uniform ball launched sliding on the flat surface with its centre at
/// speed v0 along the horizontal direction d = (cos φ, sin φ, 0), no spin
/// about the rolling axis a = c3 × d but a backspin ω0 = −w0 a (w0 = 0:
/// none), and a spin ωz about the vertical. The contact's slip is
/// s0 = v0 + r w0 along d, and kinetic friction μk m g against it
/// decelerates the centre at μk g and spins the ball up at
/// 5 μk g / (2 r) about a, so the slip falls at 7/2 μk g: slip ends at
/// t* = 2 |s0| / (7 μk g), after which the ball rolls at
/// v = (5 v0 − 2 r w0)/7 along d (the angular momentum about the contact
/// point, I ω + m r v along a, is conserved: friction acts at that point)
/// — 5/7 v0 without backspin — with ωz unchanged, and no force or loss
/// any more. The energy lost is the kinetic energy's drop, (1/2) m v0² ·
/// 2/7 without spin. Run in quaternion coordinates with the exact Coulomb
/// law (μs = 0.3, μk = 0.2, rtol = atol = 1e-12) to t* + 10 s from a
/// generic orientation: the slip ends once, at t* within 1e-10 s, the
/// rolling speed is the closed form's to 1e-9 relative at every row
/// after it, the friction's work and the energy lost are the closed
/// form's to 1e-9 relative, the energy is then constant to 1e-10, and the
/// ball turns tens of times — for φ = 0 about c2, so that its symmetry
/// axis e3 passes through ±c1 (q4 = ±90°, where the 1-2-3 angles are
/// singular) twice a turn — with e·e − 1 at the integration's accuracy.
#[test]
fn a_sliding_ball_rolls_at_the_closed_form_time_and_speed_in_any_direction() {
    let m = flat();
    let p = ball();
    let cfg = SimConfig {
        params: p,
        fall_limit_deg: NO_FALL_LIMIT,
        rtol: 1e-12,
        atol: 1e-12,
        ..SimConfig::default()
    };
    let fr = Friction {
        mu_s: 0.3,
        mu_k: 0.2,
    };
    let half = |th: f64, axis: [f64; 3]| {
        let (s, c) = (th / 2.0).sin_cos();
        [c, s * axis[0], s * axis[1], s * axis[2]]
    };
    let generic = {
        let n = (1.0f64 + 4.0 + 9.0).sqrt();
        half(2.1, [1.0 / n, -2.0 / n, 3.0 / n])
    };
    let upright = [1.0, 0.0, 0.0, 0.0];
    // (φ deg, v0 cm/s, w0 rad/s backspin, ωz rad/s, orientation)
    let cases = [
        (0.0, 50.0, 0.0, 0.0, upright),
        (0.0, 50.0, 0.0, 0.0, generic),
        (90.0, 50.0, 0.0, 0.0, generic),
        (37.0, 50.0, 0.0, 12.0, generic),
        (0.0, 50.0, 30.0, 0.0, upright),
        (-120.0, 50.0, 200.0, 5.0, generic),
        (0.0, 50.0, -80.0, 0.0, upright),
    ];
    for (phi_deg, v0, w0, wz, e0) in cases {
        let phi = f64::to_radians(phi_deg);
        let d = [phi.cos(), phi.sin(), 0.0];
        let a = [-d[1], d[0], 0.0];
        let omega0 = [-w0 * a[0], -w0 * a[1], wz];
        let x0 = state_q(e0, [v0 * d[0], v0 * d[1]], omega0);
        let s0 = v0 + p.r1 * w0;
        let t_star = 2.0 * s0.abs() / (7.0 * fr.mu_k * p.g);
        let v_end = (5.0 * v0 - 2.0 * p.r1 * w0) / 7.0;
        let duration = t_star + 10.0;
        let tr = coulomb::simulate_coulomb_quaternion_rows(
            &m.roll_q, &m.slide_q, x0, duration, &cfg, fr,
        )
        .unwrap();
        let what = format!("phi {phi_deg}, v0 {v0}, w0 {w0}, wz {wz}");
        assert_eq!(tr.end, End::Finished, "{what}");
        // one slide, from the start to t*, and one stop
        let sticks: Vec<_> = tr
            .events
            .iter()
            .filter(|e| e.kind == EventKind::Stick)
            .collect();
        assert_eq!(sticks.len(), 1, "{what}: {:?}", tr.events);
        assert!(
            !tr.events.iter().any(|e| e.kind == EventKind::SlideStart),
            "{what}: {:?}",
            tr.events
        );
        assert_eq!(tr.sliding_intervals.len(), 1, "{what}");
        let dt_star = sticks[0].t - t_star;
        // rolling at v_end along d, ω = (v_end / r) a + ωz c3, at every row
        // after the stop
        let mut dv = 0.0f64;
        let mut dw = 0.0f64;
        let mut de = 0.0f64;
        let mut e_roll = None;
        let mut crossings = 0;
        let mut max_e3c1 = 0.0f64;
        let mut prev_c3: Option<f64> = None;
        for r in tr.rows.iter().filter(|r| r.t > sticks[0].t) {
            assert!(!r.sliding && r.slip_speed == 0.0, "{what}: {r:?}");
            for (k, v) in [r.x[6], r.x[7]].into_iter().enumerate() {
                dv = dv.max((v - v_end * d[k]).abs() / v0);
            }
            let w = omega_c(&r.x);
            for k in 0..3 {
                let want = v_end / p.r1 * a[k] + if k == 2 { wz } else { 0.0 };
                dw = dw.max((w[k] - want).abs() / (v0 / p.r1));
            }
            let e_now = r.energy;
            let e1 = *e_roll.get_or_insert(e_now);
            de = de.max((e_now - e1).abs() / e1);
            let e3 = axes_of(&r.x[2..6])[2];
            max_e3c1 = max_e3c1.max(e3[0].abs());
            if let Some(c) = prev_c3
                && (c < 0.0) != (e3[2] < 0.0)
            {
                crossings += 1;
            }
            prev_c3 = Some(e3[2]);
        }
        let ke = |v: f64, w: [f64; 3]| 0.5 * p.m * v * v + 0.5 * p.i1 * dot(&w, &w);
        let ke0 = ke(v0, omega0);
        let omega_end = [v_end / p.r1 * a[0], v_end / p.r1 * a[1], wz];
        let lost = ke0 - ke(v_end, omega_end);
        let dlost = (tr.work_friction() - lost).abs() / lost;
        let last = tr.rows.last().unwrap();
        let dbalance = ((tr.energy0 - last.energy) - lost).abs() / lost;
        let turns = v_end.abs() / p.r1 * (duration - t_star) / std::f64::consts::TAU;
        let res = norm_residual(&tr);
        println!(
            "{what}: t* {:.9} s (closed form {t_star:.9}, diff {dt_star:.1e}), v {:.6} cm/s \
             (closed form {v_end:.6}; |dv|/v0 {dv:.1e}, |dω|/(v0/r) {dw:.1e}), energy lost {:.6} erg \
             (closed form {lost:.6}, friction work {dlost:.1e}, E0 - E {dbalance:.1e} relative), \
             rolling energy drift {de:.1e}, {turns:.1} turns, e3 through the horizontal {crossings} \
             times, max |e3·c1| {max_e3c1:.9}, max |e·e - 1| {res:.1e}, {} steps",
            sticks[0].t,
            last.x[6] * d[0] + last.x[7] * d[1],
            tr.work_friction(),
            tr.stats.accepted
        );
        if w0 == 0.0 {
            assert!((v_end - 5.0 / 7.0 * v0).abs() < 1e-15 * v0);
            assert!((lost - 0.5 * p.m * v0 * v0 * 2.0 / 7.0).abs() < 1e-12 * lost);
        }
        assert!(dt_star.abs() < 1e-10, "{what}: {dt_star}");
        assert!(dv < 1e-9 && dw < 1e-9, "{what}: {dv} {dw}");
        assert!(
            dlost < 1e-9 && dbalance < 1e-9,
            "{what}: {dlost} {dbalance}"
        );
        assert!(de < 1e-10, "{what}: {de}");
        assert!(turns > 10.0, "{what}: {turns}");
        assert!(res < 1e-10, "{what}: {res}");
        if phi_deg == 0.0 && e0 == upright {
            // about c2 from upright: e3 turns in the c1-c3 plane through ±c1
            assert!(crossings as f64 >= 2.0 * turns.floor(), "{crossings}");
            assert!(max_e3c1 > 1.0 - 1e-4, "{max_e3c1}");
        }
    }
}

/// The sliding state of the paper's angles in quaternion coordinates, and
/// the rows of both compared: at the same times, the tip centre, the body
/// axes, u1, u2, the energy, Jellett's quantity, the slip speed and the
/// contact's mode agree; the largest difference (the axes and speeds
/// relative to 1 and to the speeds' scale, the energy and Jellett's
/// quantity relative to their size).
fn compare(
    m: &Models,
    p: &TopParams,
    te: &CoulombTrajectory,
    tq: &CoulombTrajectory<11, 13>,
    scale: f64,
) -> f64 {
    assert_eq!(te.rows.len(), tq.rows.len());
    let mut worst = 0.0f64;
    for (a, b) in te.rows.iter().zip(&tq.rows) {
        assert_eq!(a.t, b.t);
        assert_eq!(a.sliding, b.sliding, "t = {}", a.t);
        let d = |u: f64, v: f64| (u - v).abs();
        let mut ax_e = [0.0; 9];
        m.slide_e
            .output(so::AXES, &a.x, &p.as_array(), &[0.0; 4], &mut ax_e);
        let ax_q = axes_of(&b.x[2..6]);
        for k in 0..9 {
            worst = worst.max(d(ax_e[k], ax_q[k / 3][k % 3]));
        }
        for k in 0..2 {
            worst = worst.max(d(a.x[k], b.x[k]));
            worst = worst.max(d(a.x[5 + k], b.x[6 + k]) / scale);
        }
        worst = worst.max(d(a.slip_speed, b.slip_speed) / scale);
        worst = worst.max(d(a.energy, b.energy) / a.energy.abs());
        let (ja, jb) = (
            output(&m.slide_e, so::JELLETT, &a.x, p),
            output(&m.slide_q, so::JELLETT, &b.x, p),
        );
        worst = worst.max(d(ja, jb) / ja.abs().max(1.0));
    }
    worst
}

/// Where both orientations are valid (the tilt stays below 60°), the
/// exact Coulomb law gives the same motion in quaternion coordinates as in
/// the paper's angles, compared every 0.01 s at rtol = atol = 1e-12: a
/// sliding run on the flat surface (the paper's top spinning at 150
/// rad/s, tilted 0.2 rad, its tip slipping at 40 cm/s, μk = 0.02: still
/// sliding after 0.5 s) and a stick-slip run on the bowl (Table 2's Case
/// 1, unpowered, μs = μk = 0.15: it slides, sticks, and slips again from
/// rest and sticks again, over and over, in 0.4 s), to 1e-9, with the
/// same switches at the same times to 1e-9 s (a stop after which the
/// slide goes on is not a switch).
#[test]
fn both_orientations_give_the_same_coulomb_motion() {
    let m = flat();
    let bowl = Models {
        roll_e: Top::on_tape("bowl").unwrap(),
        slide_e: TapeSystem::<10>::new(&sliding::model_on("bowl").unwrap()).unwrap(),
        roll_q: TapeSystem::<9>::new(&top::model_on_with("bowl", Orientation::Quaternion).unwrap())
            .unwrap(),
        slide_q: TapeSystem::<11>::new(
            &sliding::model_on_with("bowl", Orientation::Quaternion).unwrap(),
        )
        .unwrap(),
    };
    let p = TopParams::paper();
    let case1 = coulomb::rolling_to_sliding_state(
        &bowl.roll_e,
        &kanegen_runtime::cases::case(1).unwrap().x0,
        &p,
    );
    let runs = [
        (
            "sliding, flat",
            m,
            [0.0, 0.0, 0.2, -0.1, 0.0, 40.0, -5.0, 0.0, 0.0, 150.0],
            Friction {
                mu_s: 0.02,
                mu_k: 0.02,
            },
            0.5,
        ),
        (
            "stick-slip, bowl",
            &bowl,
            case1,
            Friction {
                mu_s: 0.15,
                mu_k: 0.15,
            },
            0.4,
        ),
    ];
    for (name, models, x0, fr, duration) in runs {
        let grid: Vec<f64> = (0..)
            .map(|k| k as f64 * 0.01)
            .take_while(|t| *t <= duration + 1e-12)
            .collect();
        let cfg = SimConfig {
            params: p,
            fall_limit_deg: NO_FALL_LIMIT,
            rtol: 1e-12,
            atol: 1e-12,
            output: Output::At(grid),
            ..SimConfig::default()
        };
        let te =
            coulomb::simulate_coulomb_rows(&models.roll_e, &models.slide_e, x0, duration, &cfg, fr)
                .unwrap();
        let tq = coulomb::simulate_coulomb_quaternion_rows(
            &models.roll_q,
            &models.slide_q,
            orientation::sliding_to_quaternion(&x0),
            duration,
            &cfg,
            fr,
        )
        .unwrap();
        let scale = x0[5].abs() + x0[6].abs() + p.r1 * x0[7..].iter().map(|v| v.abs()).sum::<f64>();
        let worst = compare(models, &p, &te, &tq, scale);
        // a stop after which the slide goes on (a slip from rest that
        // reverses at once, with rolling still needing μs Fn: μk = μs is
        // the limit, where rounding decides) leaves the contact sliding;
        // the switches are the rest
        let kinds = |t: &[kanegen_runtime::simulate::Event]| {
            t.iter()
                .filter(|e| !e.detail.contains("slides on"))
                .map(|e| (e.kind, e.t))
                .collect::<Vec<_>>()
        };
        let slides_on = |t: &[kanegen_runtime::simulate::Event]| {
            t.iter().filter(|e| e.detail.contains("slides on")).count()
        };
        let (ke, kq) = (kinds(&te.events), kinds(&tq.events));
        assert_eq!(ke.len(), kq.len(), "{ke:?} vs {kq:?}");
        let dt = ke
            .iter()
            .zip(&kq)
            .map(|(a, b)| {
                assert_eq!(a.0, b.0, "{ke:?} vs {kq:?}");
                (a.1 - b.1).abs()
            })
            .fold(0.0, f64::max);
        let max_tilt = tq
            .rows
            .iter()
            .map(|r| {
                axes_of(&r.x[2..6])[2][2]
                    .clamp(-1.0, 1.0)
                    .acos()
                    .to_degrees()
            })
            .fold(0.0, f64::max);
        println!(
            "{name}: {} rows, {} events; largest difference {worst:.2e}, event times {dt:.1e} s; \
             sliding {:.6} s in {} intervals; max tilt {max_tilt:.1} deg; max |e·e - 1| {:.1e}; \
             {} / {} steps (angles / quaternion); stops that slide on: {} / {}",
            te.rows.len(),
            ke.len(),
            tq.time_sliding,
            tq.sliding_intervals.len(),
            norm_residual(&tq),
            te.stats.accepted,
            tq.stats.accepted,
            slides_on(&te.events),
            slides_on(&tq.events)
        );
        assert!(max_tilt < 60.0, "{max_tilt}");
        assert!(worst < 1e-9, "{name}: {worst}");
        assert!(dt < 1e-9, "{name}: {dt}");
        if name.starts_with("sliding") {
            assert!(ke.is_empty() && tq.rows.iter().all(|r| r.sliding));
        } else {
            let n = ke.iter().filter(|e| e.0 == EventKind::SlideStart).count();
            assert!(n >= 3, "{ke:?}");
        }
    }
}

/// Jellett's quantity L_M · (r1 n + r2 d3) is constant across stick-slip
/// in quaternion coordinates, and the energy never rises: on the flat
/// surface, (1) the paper's top from Table 2's Case 1 with μs = μk = 0.15
/// slides, sticks and slips again from rest, over and over, for 0.29 s
/// (to 0.35 s, through the livelock the slip floor's hysteresis resolves:
/// `the_stick_slip_livelock_at_mu_k_equal_mu_s_finishes`); (2) the tippe top (I1/I3 = 0.9, α = 0.2, μs = μk = 0.05)
/// spun at 150 rad/s at a tilt of 0.5 rad with R at rest slides for 0.98
/// s, then sticks and rolls, 3 s. rtol = atol = 1e-10, every step:
/// |ΔJ/J0| below 1e-8, no row's energy above the one before by more than
/// 1e-9 E0, E = E0 − W_friction to 1e-9 E0, e·e − 1 at 1e-9.
#[test]
fn jellett_is_conserved_across_stick_slip_in_quaternion_coordinates() {
    let m = flat();
    let tippe = TopParams {
        m: 15.0,
        g: 981.0,
        r1: 1.5,
        r2: -0.3,
        i1: 0.9 * 13.5,
        i3: 13.5,
    };
    let paper = TopParams::paper();
    let case1 = orientation::rolling_to_quaternion(&kanegen_runtime::cases::case(1).unwrap().x0);
    let runs = [
        (
            "paper's top, Case 1",
            paper,
            coulomb::rolling_to_sliding_state_quaternion(&m.roll_q, &case1, &paper),
            0.15,
            0.29,
            6,
        ),
        (
            "tippe top",
            tippe,
            orientation::sliding_to_quaternion(&[
                0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 150.0,
            ]),
            0.05,
            3.0,
            1,
        ),
    ];
    for (name, p, x0, mu, duration, min_switches) in runs {
        let cfg = SimConfig {
            params: p,
            fall_limit_deg: NO_FALL_LIMIT,
            rtol: 1e-10,
            atol: 1e-10,
            ..SimConfig::default()
        };
        let fr = Friction { mu_s: mu, mu_k: mu };
        let tr = coulomb::simulate_coulomb_quaternion_rows(
            &m.roll_q, &m.slide_q, x0, duration, &cfg, fr,
        )
        .unwrap();
        let jel = |x: &[f64; 11]| output(&m.slide_q, so::JELLETT, x, &p);
        let j0 = jel(&tr.rows[0].x);
        let dj = tr
            .rows
            .iter()
            .map(|r| (jel(&r.x) - j0).abs())
            .fold(0.0, f64::max)
            / j0.abs();
        let rise = tr
            .rows
            .windows(2)
            .map(|w| w[1].energy - w[0].energy)
            .fold(f64::MIN, f64::max);
        let balance = tr
            .rows
            .iter()
            .map(|r| (r.energy - (tr.energy0 - r.work_friction)).abs())
            .fold(0.0, f64::max);
        let tilt = |r: &coulomb::CoulombRow<11>| {
            axes_of(&r.x[2..6])[2][2]
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees()
        };
        let max_tilt = tr.rows.iter().map(tilt).fold(0.0, f64::max);
        let switches = tr
            .events
            .iter()
            .filter(|e| matches!(e.kind, EventKind::SlideStart | EventKind::Stick))
            .count();
        let res = norm_residual(&tr);
        println!(
            "{name}, mu_s = mu_k = {mu}, {duration} s: {switches} contact switches ({} sliding intervals, {:.4} s sliding), \
             J0 = {j0:.6}, |dJ/J0| = {dj:.2e}, energy {:.3} -> {:.3} erg (friction work {:.3}), largest rise between rows {rise:.2e} erg, \
             |E - (E0 - W_f)| <= {balance:.2e} erg, tilt {:.1} -> {:.1} deg (max {max_tilt:.1}), max |e·e - 1| {res:.1e}, {} rows",
            tr.sliding_intervals.len(),
            tr.time_sliding,
            tr.energy0,
            tr.rows.last().unwrap().energy,
            tr.work_friction(),
            tilt(&tr.rows[0]),
            tilt(tr.rows.last().unwrap()),
            tr.rows.len()
        );
        assert_eq!(tr.end, End::Finished);
        assert!(switches >= min_switches, "{:?}", tr.events);
        assert!(tr.rows.iter().any(|r| r.sliding) && tr.rows.iter().any(|r| !r.sliding));
        assert!(dj < 1e-8, "{dj}");
        assert!(rise < 1e-9 * tr.energy0, "{rise}");
        assert!(balance < 1e-9 * tr.energy0, "{balance}");
        assert!(tr.work_friction() > 0.0);
        assert!(res < 1e-9, "{res}");
    }
}

/// The stick-slip livelock at μk = μs (docs/tops.md, "The chatter at μk =
/// μs"), resolved: `kanegen simulate --case 1 --surface flat --contact
/// coulomb --mu-s 0.15 --mu-k 0.15 --duration 0.35 --orientation
/// quaternion` (here its library equivalent: the default tolerances
/// 1e-10, every step) cycled Resolve/Settle at the slip floor from t =
/// 0.30170 s and never finished. With the hysteresis (a slide from rest
/// begun at a stop at the floor is resolved at twice the floor) it
/// finishes: the top slides from rest seven times (at the start and six
/// times more, each where rolling needs just over μs Fn), a stop at the
/// floor after the seventh slides on from rest, and every slide ends in a
/// stop that rolls; Jellett's quantity holds to 1e-8, no row's energy is
/// above the one before by more than 1e-9 E0, E = E0 − W_friction to 1e-9
/// E0, e·e − 1 at 1e-9. The run in the paper's angles (which got through
/// without the hysteresis, and does not use it: none of its slides starts
/// at a stop) has the same first twelve events at the same times to 1e-8
/// s (measured 1.8e-9 s: event times at 1e-10, where a slip that settles
/// slowly crosses its level at a shallow angle), and its seventh slide
/// ends in the stop that rolls at the same time to 1e-7 s, the friction
/// work the same to 1e-5 relative: the stop that slides on is the
/// quaternion run's only difference.
#[test]
fn the_stick_slip_livelock_at_mu_k_equal_mu_s_finishes() {
    let m = flat();
    let p = TopParams::paper();
    let cfg = SimConfig::default();
    let fr = Friction {
        mu_s: 0.15,
        mu_k: 0.15,
    };
    let case1 = kanegen_runtime::cases::case(1).unwrap().x0;
    let x0q = coulomb::rolling_to_sliding_state_quaternion(
        &m.roll_q,
        &orientation::rolling_to_quaternion(&case1),
        &p,
    );
    let tq = coulomb::simulate_coulomb_quaternion_rows(&m.roll_q, &m.slide_q, x0q, 0.35, &cfg, fr)
        .unwrap();
    let x0e = coulomb::rolling_to_sliding_state(&m.roll_e, &case1, &p);
    let te = coulomb::simulate_coulomb_rows(&m.roll_e, &m.slide_e, x0e, 0.35, &cfg, fr).unwrap();
    for e in &tq.events {
        println!("  {:.9} {} {}", e.t, e.kind.name(), e.detail);
    }
    let count = |ev: &[kanegen_runtime::simulate::Event], k: EventKind, on: bool| {
        ev.iter()
            .filter(|e| e.kind == k && e.detail.contains("slides on") == on)
            .count()
    };
    let jel = |x: &[f64; 11]| output(&m.slide_q, so::JELLETT, x, &p);
    let j0 = jel(&tq.rows[0].x);
    let dj = tq
        .rows
        .iter()
        .map(|r| (jel(&r.x) - j0).abs())
        .fold(0.0, f64::max)
        / j0.abs();
    let rise = tq
        .rows
        .windows(2)
        .map(|w| w[1].energy - w[0].energy)
        .fold(f64::MIN, f64::max);
    let balance = tq
        .rows
        .iter()
        .map(|r| (r.energy - (tq.energy0 - r.work_friction)).abs())
        .fold(0.0, f64::max);
    let res = norm_residual(&tq);
    // the events before the seventh slide's stop, in both orientations
    let early = |ev: &[kanegen_runtime::simulate::Event]| {
        ev.iter()
            .take(12)
            .map(|e| (e.kind, e.t))
            .collect::<Vec<_>>()
    };
    let (ee, eq) = (early(&te.events), early(&tq.events));
    let dt = ee
        .iter()
        .zip(&eq)
        .map(|(a, b)| {
            assert_eq!(a.0, b.0, "{ee:?} vs {eq:?}");
            (a.1 - b.1).abs()
        })
        .fold(0.0, f64::max);
    println!(
        "quaternion: {:?} at {} s, {} events ({} slides, {} stops that roll, {} that slide on), \
         {} sliding intervals ({:.6} s sliding), {} segments, {} steps, {} onset searches; \
         J0 = {j0:.6}, |dJ/J0| = {dj:.2e}; friction work {:.6e} erg of E0 = {:.3} erg; \
         largest rise between rows {rise:.2e} erg; |E - (E0 - W_f)| <= {balance:.2e} erg; \
         max |e·e - 1| {res:.1e}; paper's angles: {} events, {} sliding intervals ({:.6} s), \
         friction work {:.6e} erg; the first 12 events' times agree to {dt:.1e} s",
        tq.end,
        tq.t_end,
        tq.events.len(),
        count(&tq.events, EventKind::SlideStart, false),
        count(&tq.events, EventKind::Stick, false),
        count(&tq.events, EventKind::Stick, true),
        tq.sliding_intervals.len(),
        tq.time_sliding,
        tq.segments,
        tq.stats.accepted,
        tq.onset_searches,
        tq.work_friction(),
        tq.energy0,
        te.events.len(),
        te.sliding_intervals.len(),
        te.time_sliding,
        te.work_friction(),
    );
    assert_eq!(tq.end, End::Finished);
    assert_eq!(tq.t_end, 0.35);
    // six slides from rolling (the start slides from rest without an event)
    assert_eq!(count(&tq.events, EventKind::SlideStart, false), 6);
    assert_eq!(count(&tq.events, EventKind::Stick, false), 7);
    assert_eq!(count(&tq.events, EventKind::Stick, true), 1);
    assert_eq!(tq.sliding_intervals.len(), 7);
    // the restart at the floor, and a stop that rolls after it
    let on = tq
        .events
        .iter()
        .position(|e| e.detail.contains("slides on"))
        .unwrap();
    assert!((0.3017..0.3018).contains(&tq.events[on].t));
    assert!(
        tq.events[on + 1..]
            .iter()
            .any(|e| e.kind == EventKind::Stick
                && e.detail.ends_with("rolls")
                && e.t > tq.events[on].t + 1e-3)
    );
    assert!(tq.segments < 100, "{}", tq.segments);
    assert!(!tq.rows.last().unwrap().sliding);
    assert!(dj < 1e-8, "{dj}");
    assert!(rise < 1e-9 * tq.energy0, "{rise}");
    assert!(balance < 1e-9 * tq.energy0, "{balance}");
    assert!(res < 1e-9, "{res}");
    assert_eq!(te.end, End::Finished);
    assert_eq!(ee.len(), 12);
    assert!(dt < 1e-8, "{dt}");
    // and the seventh slide ends in the stop that rolls at the same time in
    // both, with the same friction work
    let (le, lq) = (te.events.last().unwrap(), tq.events.last().unwrap());
    println!(
        "the last stop: {:.9} s (angles), {:.9} s (quaternion); friction work relative difference {:.1e}",
        le.t,
        lq.t,
        (te.work_friction() - tq.work_friction()).abs() / te.work_friction()
    );
    assert!(le.detail.ends_with("rolls") && lq.detail.ends_with("rolls"));
    assert!((le.t - lq.t).abs() < 1e-7, "{} vs {}", le.t, lq.t);
    assert!((te.work_friction() - tq.work_friction()).abs() < 1e-5 * te.work_friction());
    assert!((te.time_sliding - tq.time_sliding).abs() < 1e-6);
}

/// A system that is `inner` with its first state renamed: not the top.
struct Renamed<'a, S>(&'a S);

impl<const N: usize, S: System<N>> System<N> for Renamed<'_, S> {
    fn info(&self) -> kanegen_runtime::SystemInfo {
        let mut info = self.0.info();
        info.name = "renamed".into();
        info.state[0] = "x".into();
        info
    }
    fn xdot(&self, x: &[f64; N], p: &[f64], inp: &[f64]) -> [f64; N] {
        self.0.xdot(x, p, inp)
    }
    fn mass_matrix(&self, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]) {
        self.0.mass_matrix(x, p, inp, out)
    }
    fn forcing(&self, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]) {
        self.0.forcing(x, p, inp, out)
    }
    fn output(&self, k: usize, x: &[f64; N], p: &[f64], inp: &[f64], out: &mut [f64]) {
        self.0.output(k, x, p, inp, out)
    }
}

/// Models that are not the top's in quaternion coordinates (a state
/// renamed; the sliding top under the smooth law, whose only input is τ),
/// and an orientation of zero, are clear errors, not runs.
#[test]
fn the_wrong_models_or_no_orientation_are_errors() {
    use kanegen_runtime::friction::{SmoothFriction, SmoothSliding};
    let m = flat();
    let cfg = SimConfig::default();
    let fr = Friction {
        mu_s: 0.3,
        mu_k: 0.2,
    };
    let x0 = state_q([1.0, 0.0, 0.0, 0.0], [1.0, 0.0], [0.0; 3]);
    let bad = |r: Result<CoulombTrajectory<11, 13>, SimError>| match r {
        Err(SimError::Invalid(s)) => s,
        other => panic!("not an input error: {:?}", other.map(|t| t.events)),
    };
    let mut zero = x0;
    zero[2] = 0.0;
    let e = bad(coulomb::simulate_coulomb_quaternion_rows(
        &m.roll_q, &m.slide_q, zero, 0.1, &cfg, fr,
    ));
    println!("{e}");
    assert!(e.contains("e0..e3"), "{e}");
    let e = bad(coulomb::simulate_coulomb_quaternion_rows(
        &Renamed(&m.roll_q),
        &m.slide_q,
        x0,
        0.1,
        &cfg,
        fr,
    ));
    println!("{e}");
    assert!(
        e.contains("rolling top in quaternion coordinates") && e.contains("states"),
        "{e}"
    );
    let smooth = SmoothSliding::new(
        TapeSystem::<11>::new(&sliding::model_on_with("flat", Orientation::Quaternion).unwrap())
            .unwrap(),
        SmoothFriction {
            mu: 0.2,
            v_eps: 1.0,
        },
    )
    .unwrap();
    let e = bad(coulomb::simulate_coulomb_quaternion_rows(
        &m.roll_q, &smooth, x0, 0.1, &cfg, fr,
    ));
    println!("{e}");
    assert!(
        e.contains("sliding top in quaternion coordinates") && e.contains("inputs"),
        "{e}"
    );
    // and the right ones run
    assert!(
        coulomb::simulate_coulomb_quaternion_rows(&m.roll_q, &m.slide_q, x0, 0.1, &cfg, fr).is_ok()
    );
}
