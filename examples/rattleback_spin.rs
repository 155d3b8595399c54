//! Kane and Levinson's rattleback (`kanegen_codegen::rattleback`, `kanegen
//! simulate --system rattleback`): its spin against time, with the
//! reversals, and the energy drift and the Euler parameters' norm residual
//! of the run. Run with
//! `cargo run --example rattleback_spin [DURATION [RTOL [PLOT]]]`
//! (default 50 s, rtol = atol = 1e-12, PLOT a .png or .svg path for the
//! figure of spin against time).

use kanegen_codegen::rattleback;
use kanegen_runtime::driver::{DriveConfig, SystemRun, simulate_system};
use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::{System, TapeSystem};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, default: f64| {
        args.get(i).map_or(default, |s| {
            s.parse().unwrap_or_else(|_| {
                eprintln!("rattleback_spin: `{s}` is not a number");
                std::process::exit(2)
            })
        })
    };
    let (duration, rtol) = (num(0, 50.0), num(1, 1e-12));
    let model = rattleback::model().unwrap_or_else(|e| {
        eprintln!("rattleback_spin: {e}");
        std::process::exit(2)
    });
    let sys = TapeSystem::<9>::new(&model).expect("the rattleback lowers to a tape");
    let info = sys.info();
    let col = |name: &str| info.output_offset(name).expect(name);
    let (ie, is, ir) = (col("energy"), col("spin"), col("configuration_residual"));
    let cfg = DriveConfig {
        method: Method::Dop853,
        rtol,
        atol: rtol,
        max_steps: 10_000_000,
        output: Output::Steps,
    };
    let run = SystemRun::new(&sys);
    let (mut spin, mut e0, mut drift, mut residual) = (Vec::new(), None, 0.0f64, 0.0f64);
    let traj = simulate_system(
        &run,
        rattleback::initial_state(),
        duration,
        &cfg,
        &mut |r| {
            let e = r.outputs[ie];
            let e0 = *e0.get_or_insert(e);
            drift = drift.max(((e - e0) / e0).abs());
            residual = residual.max(r.outputs[ir].abs());
            spin.push((r.t, r.outputs[is]));
        },
    )
    .unwrap_or_else(|e| {
        eprintln!("rattleback_spin: {e}");
        std::process::exit(2)
    });
    // reversals: sign changes more than a second after the previous one
    let mut reversals: Vec<f64> = Vec::new();
    for w in spin.windows(2) {
        if w[0].1.signum() != w[1].1.signum() && w[0].1 != 0.0 {
            let t = w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1);
            if reversals.last().is_none_or(|&l| t - l > 1.0) {
                reversals.push(t);
            }
        }
    }
    println!(
        "rattleback, {duration} s, DOP853 rtol = atol = {rtol:e}: {} steps, relative energy drift {drift:.2e}, largest |e.e - 1| {residual:.2e}, spin reversals at t = {reversals:.2?} s",
        traj.outcome.stats.accepted
    );
    if let Some(path) = args.get(2) {
        let series = [kanegen::plot::Series {
            label: "spin (vertical component of ω)",
            points: &spin,
            kind: kanegen::plot::SeriesKind::Line,
        }];
        if let Err(e) = kanegen::plot::time_series(
            std::path::Path::new(path),
            "Kane and Levinson's rattleback: spin against time",
            "t (s)",
            "spin (rad/s, anticlockwise seen from above)",
            &series,
            Some((0.0, "0")),
        ) {
            eprintln!("rattleback_spin: {e}");
            std::process::exit(2);
        }
    }
}
