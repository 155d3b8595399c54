//! The nonlinear Whipple bicycle (compiled by `build.rs` from
//! `kanegen_codegen::systems::bicycle`), integrated with DOP853: energy is
//! conserved without torques, the configuration constraint (the front
//! contact's height) and the rolling constraints stay at round-off, a small
//! lean perturbation decays at a self-stable speed (5 m/s, between the
//! weave and capsize speeds) and grows below the weave speed (3 m/s), as
//! the linear eigenvalues (runtime/tests/bicycle.rs) say. The compiled
//! system also agrees with the tape.

use kanegen_codegen::constraint::{ConfigurationTape, NewtonOptions};
use kanegen_codegen::systems;
use kanegen_runtime::driver::{DriveConfig, SystemRun, simulate_system};
use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::{System, TapeSystem};
use kanegen_systems::generated::bicycle::Bicycle;

const N: usize = 11;

fn tight() -> DriveConfig {
    DriveConfig {
        method: Method::Dop853,
        rtol: 1e-12,
        atol: 1e-12,
        max_steps: 1_000_000,
        output: Output::Steps,
    }
}

/// A consistent state: lean, steer, lean rate, steer rate and speed as
/// given, the pitch from Newton's method.
fn start(lean: f64, steer: f64, lean_rate: f64, steer_rate: f64, v: f64) -> [f64; N] {
    let model = systems::bicycle().unwrap();
    let c = ConfigurationTape::new(&model).unwrap();
    let mut x = [0.0; N];
    x[3] = lean;
    x[5] = steer;
    x[8] = lean_rate;
    x[9] = steer_rate;
    x[10] = v;
    let (x, _) = c
        .solve(&x, &model.defaults(), &[0.0, 0.0], NewtonOptions::default())
        .unwrap();
    x.try_into().unwrap()
}

/// Runs the compiled bicycle; returns (t, lean) rows, the worst relative
/// energy drift, the largest |h| and the largest contact slip speed.
fn run(x0: [f64; N], duration: f64) -> (Vec<(f64, f64)>, f64, f64, f64) {
    let info = Bicycle.info();
    let columns = info.output_columns();
    let col = |name: &str| columns.iter().position(|c| c.starts_with(name)).unwrap();
    let (ke, kh, ks) = (
        col("energy"),
        col("configuration_residual"),
        col("contact_slip"),
    );
    let run = SystemRun::new(&Bicycle);
    let (mut rows, mut e0, mut drift, mut h, mut slip) = (Vec::new(), None, 0.0f64, 0.0f64, 0.0f64);
    simulate_system(&run, x0, duration, &tight(), &mut |row| {
        let e = row.outputs[ke];
        let e0 = *e0.get_or_insert(e);
        drift = drift.max(((e - e0) / e0).abs());
        h = h.max(row.outputs[kh].abs());
        for k in 0..4 {
            slip = slip.max(row.outputs[ks + k].abs());
        }
        rows.push((row.t, row.x[3]));
    })
    .expect("the run completes");
    (rows, drift, h, slip)
}

fn max_abs(rows: &[(f64, f64)], from: f64, to: f64) -> f64 {
    rows.iter()
        .filter(|(t, _)| *t >= from && *t <= to)
        .fold(0.0, |m, (_, l)| m.max(l.abs()))
}

#[test]
fn energy_and_constraints_are_kept() {
    // leaned, steered and turning, at 4.6 m/s
    let x0 = start(0.1, 0.05, 0.3, -0.2, 4.6);
    assert!(x0[4].abs() > 1e-4, "the pitch moved off zero: {}", x0[4]);
    let (rows, drift, h, slip) = run(x0, 5.0);
    eprintln!(
        "bicycle, 5 s DOP853 rtol = atol = 1e-12: {} rows, relative energy drift {drift:e}, max |h| {h:e} m, max contact slip {slip:e} m/s",
        rows.len()
    );
    assert!(drift < 1e-11, "energy drift {drift:e}");
    assert!(h < 1e-12, "configuration residual {h:e}");
    assert!(slip < 1e-12, "contact slip {slip:e}");
}

#[test]
fn a_lean_perturbation_decays_at_5_m_s_and_grows_at_3_m_s() {
    let (rows, ..) = run(start(0.0, 0.0, 0.5, 0.0, 5.0), 10.0);
    let (early, late) = (max_abs(&rows, 0.0, 2.0), max_abs(&rows, 8.0, 10.0));
    eprintln!("5 m/s: max |lean| 0-2 s {early:.4e} rad, 8-10 s {late:.4e} rad");
    assert!(
        early > 0.01 && late < 0.2 * early,
        "self-stable: {early} then {late}"
    );
    let (rows, ..) = run(start(0.0, 0.0, 0.05, 0.0, 3.0), 2.0);
    let (early, late) = (max_abs(&rows, 0.0, 0.5), max_abs(&rows, 1.5, 2.0));
    eprintln!("3 m/s: max |lean| 0-0.5 s {early:.4e} rad, 1.5-2 s {late:.4e} rad");
    assert!(
        late > 5.0 * early,
        "below the weave speed the lean grows: {early} then {late}"
    );
}

#[test]
fn compiled_bicycle_agrees_with_the_tape() {
    let model = systems::bicycle().unwrap();
    let tape = TapeSystem::<N>::new(&model).unwrap();
    let info = Bicycle.info();
    let p = info.defaults();
    for x in [
        start(0.1, 0.05, 0.3, -0.2, 4.6),
        start(-0.3, 0.4, 1.0, 2.0, 2.0),
    ] {
        let (a, b) = (
            Bicycle.xdot(&x, &p, &[0.0, 0.0]),
            tape.xdot(&x, &p, &[0.0, 0.0]),
        );
        for (u, w) in a.iter().zip(&b) {
            assert!((u - w).abs() <= 1e-12 * (1.0 + w.abs()), "{a:?} vs {b:?}");
        }
    }
    // the compiled bicycle's Jacobian is over the emission limit; the tape has it
    let mut jac = vec![0.0; N * N];
    assert!(!Bicycle.jacobian(&start(0.0, 0.0, 0.0, 0.0, 5.0), &p, &[0.0, 0.0], &mut jac));
    assert!(tape.jacobian(&start(0.0, 0.0, 0.0, 0.0, 5.0), &p, &[0.0, 0.0], &mut jac));
}
