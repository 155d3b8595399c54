//! Kane and Levinson's rattleback under Coulomb friction
//! (`kanegen_runtime::coulomb::simulate_coulomb_rattleback`): the rolling
//! and the sliding rattleback as the two modes of the top's Coulomb
//! problem. Every run starts from Kane and Levinson's state (0.5° tilts,
//! ω = (0, 0, −5) rad/s on B), rolling, or with G pushed sideways.

use kanegen_codegen::rattleback;
use kanegen_runtime::coulomb::{
    CoulombTrajectory, Friction, SlidingRattleback, rattleback_spin_and_residual,
    rolling_to_sliding_state_rattleback, simulate_coulomb_rattleback_rows,
};
use kanegen_runtime::driver::{DriveConfig, SystemRun, simulate_system};
use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::simulate::{End, EventKind};
use kanegen_runtime::{System, TapeSystem};

struct Models {
    rolling: TapeSystem<9>,
    sliding: TapeSystem<11>,
    p: Vec<f64>,
}

fn models() -> Models {
    let m = rattleback::model().unwrap();
    let p = m.defaults();
    Models {
        rolling: TapeSystem::<9>::new(&m).unwrap(),
        sliding: TapeSystem::<11>::new(&rattleback::sliding_model().unwrap()).unwrap(),
        p,
    }
}

fn drive(rtol: f64, output: Output) -> DriveConfig {
    DriveConfig {
        method: Method::Dop853,
        rtol,
        atol: rtol,
        max_steps: 5_000_000,
        output,
    }
}

fn run(
    m: &Models,
    x0: [f64; 11],
    duration: f64,
    cfg: &DriveConfig,
    mu_s: f64,
    mu_k: f64,
) -> CoulombTrajectory<11, 13> {
    simulate_coulomb_rattleback_rows(
        &m.rolling,
        &m.sliding,
        &m.p,
        x0,
        duration,
        cfg,
        Friction { mu_s, mu_k },
    )
    .expect("the run completes")
}

/// Kane and Levinson's start as the sliding rattleback's state (vx, vy
/// those of rolling), G's velocity changed by `dv` (m/s on n1, n2).
fn start(m: &Models, dv: [f64; 2]) -> [f64; 11] {
    let mut x = rolling_to_sliding_state_rattleback(&m.rolling, &rattleback::initial_state(), &m.p);
    x[6] += dv[0];
    x[7] += dv[1];
    x
}

/// (spin, e·e − 1) of each row.
fn spin_and_residual(m: &Models, tr: &CoulombTrajectory<11, 13>) -> Vec<[f64; 2]> {
    let view = SlidingRattleback::new(&m.sliding).unwrap();
    tr.rows
        .iter()
        .map(|r| rattleback_spin_and_residual(&view, &r.x, &m.p))
        .collect()
}

/// The largest Ff/Fn rolling needs over the rows of a run that rolls
/// throughout, and where.
fn largest_demand(tr: &CoulombTrajectory<11, 13>) -> (f64, f64) {
    tr.rows
        .iter()
        .map(|r| (r.ff / r.fn_, r.t))
        .fold((0.0, 0.0), |b, v| if v.0 > b.0 { v } else { b })
}

/// (a) With μs above what rolling ever needs, the Coulomb run is the
/// rolling rattleback's run (`driver::simulate_system`): no event, no
/// sliding, no friction work, the same states on a grid to 1e-9 (of the
/// largest rate, for the rates of turn: the carrier's two extra speeds and
/// the works are integrated with the state, so the steps differ a
/// little), the same energy to 1e-12 J.
#[test]
fn never_sliding_the_coulomb_run_is_the_rolling_run() {
    let m = models();
    let (duration, rtol) = (10.0, 1e-12);
    let cfg = drive(rtol, Output::Grid(0.05));
    let tr = run(&m, start(&m, [0.0, 0.0]), duration, &cfg, 5.0, 5.0);
    assert_eq!(tr.end, End::Finished);
    assert!(tr.events.is_empty(), "{:?}", tr.events);
    assert!(tr.rows.iter().all(|r| !r.sliding && r.slip_speed == 0.0));
    assert_eq!((tr.work_friction(), tr.work_drive()), (0.0, 0.0));
    assert!(tr.sliding_intervals.is_empty());
    let sys = SystemRun::new(&m.rolling);
    let mut rows = Vec::new();
    let rolled = simulate_system(
        &sys,
        rattleback::initial_state(),
        duration,
        &cfg,
        &mut |r| rows.push(r),
    )
    .unwrap();
    assert_eq!(rolled.outcome.t, duration);
    assert_eq!(rows.len(), tr.rows.len());
    let ie = m.rolling.info().output_offset("energy").unwrap();
    // the coordinates to 1e-9 (m and Euler parameters), the rates of turn
    // to 1e-9 of the largest one (the pitching reaches tens of rad/s)
    let (mut dq, mut dw, mut wmax) = (0.0f64, 0.0f64, 0.0f64);
    for (a, b) in tr.rows.iter().zip(&rows) {
        assert_eq!(a.t, b.t);
        for k in 0..6 {
            dq = dq.max((a.x[k] - b.x[k]).abs());
        }
        for k in 0..3 {
            dw = dw.max((a.x[8 + k] - b.x[6 + k]).abs());
            wmax = wmax.max(b.x[6 + k].abs());
        }
        assert!(
            (a.energy - b.outputs[ie]).abs() < 1e-12,
            "{} vs {}",
            a.energy,
            b.outputs[ie]
        );
    }
    eprintln!(
        "never sliding (mu_s = 5), {duration} s at rtol 1e-12: largest difference from the rolling run {dq:e} in the coordinates, {dw:e} rad/s in w (largest |w| {wmax:.3} rad/s)"
    );
    assert!(dq < 1e-9, "{dq:e}");
    assert!(dw < 1e-9 * wmax, "{dw:e}");
}

/// (b) G pushed sideways (0.05 m/s on n2) at the rolling start with
/// μs = μk = 0.3: it slides at once, the slip stops and it rolls (the
/// first stop's event says so), and later it slips and sticks again;
/// the energy never rises and E = E0 − W_friction on every row.
#[test]
fn a_sideways_push_slides_then_rolls_and_friction_takes_the_energy() {
    let m = models();
    let cfg = drive(1e-12, Output::Steps);
    let tr = run(&m, start(&m, [0.0, 0.05]), 2.0, &cfg, 0.3, 0.3);
    assert_eq!(tr.end, End::Finished);
    assert!(tr.rows[0].sliding && tr.rows[0].slip_speed > 0.049);
    let (t0, t1) = tr.sliding_intervals[0];
    assert_eq!(t0, 0.0);
    let first = &tr.events[0];
    assert_eq!(first.kind, EventKind::Stick, "{first:?}");
    assert_eq!(first.t, t1);
    assert!(first.detail.ends_with("rolls"), "{first:?}");
    // rolling right after the stop
    let after = tr.rows.iter().find(|r| r.t > t1).unwrap();
    assert!(!after.sliding);
    let (e0, wf) = (tr.energy0, tr.work_friction());
    let mut rise = 0.0f64;
    let mut balance = 0.0f64;
    for w in tr.rows.windows(2) {
        rise = rise.max(w[1].energy - w[0].energy);
    }
    for r in &tr.rows {
        balance = balance.max((r.energy - (e0 - r.work_friction)).abs());
    }
    let last = tr.rows.last().unwrap();
    eprintln!(
        "sideways push 0.05 m/s, mu = 0.3, 2 s at rtol 1e-12: first slide 0 to {t1:.6} s, {} sliding intervals ({:.6} s in all), {} events; E0 = {e0:.9} J, W_friction = {wf:.9} J, E_end = {:.9} J; largest |E - (E0 - W_f)| {balance:e} J, largest rise between rows {rise:e} J",
        tr.sliding_intervals.len(),
        tr.time_sliding,
        tr.events.len(),
        last.energy
    );
    assert!(wf > 1e-3, "friction did work: {wf}");
    assert!(balance < 1e-9, "{balance:e}");
    assert!(rise < 1e-11, "the energy rose by {rise:e} J");
    assert!(tr.sliding_intervals.len() > 1, "it slips again");
}

/// (c) Frictionless (μk = 0, μs = 1e-9: the smallest a positive μs
/// admits in practice) with G pushed sideways: it slides throughout, the
/// energy is conserved to 1e-9 relative and so is G's horizontal
/// momentum M (vx, vy) (no horizontal force acts).
#[test]
fn frictionless_it_conserves_energy_and_horizontal_momentum() {
    let m = models();
    let cfg = drive(1e-12, Output::Steps);
    let x0 = start(&m, [0.02, 0.05]);
    let tr = run(&m, x0, 5.0, &cfg, 1e-9, 0.0);
    assert_eq!(tr.end, End::Finished);
    assert!(tr.rows.iter().all(|r| r.sliding), "{:?}", tr.events);
    assert_eq!(tr.work_friction(), 0.0);
    let e0 = tr.energy0;
    let drift = tr
        .rows
        .iter()
        .map(|r| ((r.energy - e0) / e0).abs())
        .fold(0.0, f64::max);
    let dv = tr
        .rows
        .iter()
        .map(|r| (r.x[6] - x0[6]).abs().max((r.x[7] - x0[7]).abs()))
        .fold(0.0, f64::max);
    eprintln!(
        "frictionless, 5 s at rtol 1e-12: relative energy drift {drift:e}, largest change of vx, vy {dv:e} m/s, {} events",
        tr.events.len()
    );
    assert!(drift < 1e-9, "{drift:e}");
    assert!(dv < 1e-12, "{dv:e}");
    // and G moves in a straight line at that velocity
    let last = tr.rows.last().unwrap();
    assert!((last.x[4] - x0[4] - 5.0 * x0[6]).abs() < 1e-9);
    assert!((last.x[5] - x0[5] - 5.0 * x0[7]).abs() < 1e-9);
}

/// (d) Kane and Levinson's start: rolling needs up to about 0.76 Fn of
/// friction within the first second (the pitching the reversal feeds makes
/// Fn swing between about 1.7 and 69 N), so with μs just above the largest
/// demand it never slides, just below it slides where the demand first
/// passes μs; at μs = μk = 0.3 it slips and sticks again and again, and
/// the spin still reverses. (e) The Euler parameters' norm stays at the
/// integration's error throughout, across every switch.
#[test]
fn the_default_start_slides_above_its_largest_demand_and_still_reverses() {
    let m = models();
    let cfg = drive(1e-12, Output::Steps);
    let x0 = start(&m, [0.0, 0.0]);
    let duration = 10.0;
    let rolled = run(&m, x0, duration, &cfg, 100.0, 100.0);
    assert!(rolled.events.is_empty());
    let (need, at) = largest_demand(&rolled);
    let (fmin, fmax) = rolled
        .rows
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), r| {
            (a.min(r.fn_), b.max(r.fn_))
        });
    eprintln!(
        "default start rolling {duration} s: largest Ff/Fn {need:.6} at t = {at:.4} s; Fn in [{fmin:.3}, {fmax:.3}] N; Ff/Fn at t = 0 {:.6}",
        rolled.rows[0].ff / rolled.rows[0].fn_
    );
    assert!(need > 0.3 && need < 1.0, "{need}");
    let above = run(&m, x0, duration, &cfg, need * 1.001, need * 1.001);
    assert!(above.events.is_empty(), "{:?}", above.events);
    // rolling throughout, it reverses as the rolling rattleback does
    let above_lo = spin_and_residual(&m, &above)
        .iter()
        .map(|v| v[0])
        .fold(f64::INFINITY, f64::min);
    assert!(above_lo < -5.0, "{above_lo}");
    let below = run(&m, x0, duration, &cfg, need * 0.999, need * 0.999);
    let slide = &below.events[0];
    assert_eq!(slide.kind, EventKind::SlideStart, "{slide:?}");
    // the same start as the rolling run's first row past 0.999 of the
    // largest demand, within one of its steps
    let cross = rolled
        .rows
        .windows(2)
        .find(|w| w[1].ff / w[1].fn_ > need * 0.999)
        .unwrap();
    assert!(
        slide.t >= cross[0].t - 1e-9 && slide.t <= cross[1].t + 1e-9,
        "{} not in [{}, {}]",
        slide.t,
        cross[0].t,
        cross[1].t
    );
    let tr = run(&m, x0, duration, &cfg, 0.3, 0.3);
    assert_eq!(tr.end, End::Finished);
    let sr = spin_and_residual(&m, &tr);
    let residual = sr.iter().map(|v| v[1].abs()).fold(0.0, f64::max);
    let lo = sr.iter().map(|v| v[0]).fold(f64::INFINITY, f64::min);
    let first_reversal = tr
        .rows
        .iter()
        .zip(&sr)
        .find(|(_, v)| v[0] < 0.0)
        .map(|(r, _)| r.t)
        .unwrap();
    let rolled_sr = spin_and_residual(&m, &rolled);
    let rolled_reversal = rolled
        .rows
        .iter()
        .zip(&rolled_sr)
        .find(|(_, v)| v[0] < 0.0)
        .map(|(r, _)| r.t)
        .unwrap();
    eprintln!(
        "default start, mu_s = mu_k = 0.3, {duration} s: first slide at t = {:.6} s, {} sliding intervals ({:.6} s sliding), W_friction = {:.6e} J of E0 = {:.6} J; spin first negative at t = {first_reversal:.4} s (rolling: {rolled_reversal:.4} s), least spin {lo:.4} rad/s; largest |e.e - 1| {residual:e}",
        tr.sliding_intervals[0].0,
        tr.sliding_intervals.len(),
        tr.time_sliding,
        tr.work_friction(),
        tr.energy0
    );
    assert!(!tr.sliding_intervals.is_empty());
    assert!(lo < -1.0, "the spin reverses: least {lo}");
    assert!(residual < 1e-10, "{residual:e}");
    let rolled_residual = rolled_sr.iter().map(|v| v[1].abs()).fold(0.0, f64::max);
    assert!(rolled_residual < 1e-10, "{rolled_residual:e}");
}
