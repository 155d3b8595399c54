//! Kane and Levinson's rattleback under Coulomb friction
//! (`kanegen_runtime::coulomb::simulate_coulomb_rattleback`): the rolling
//! and the sliding rattleback as the two modes of the top's Coulomb
//! problem.

use kanegen_codegen::rattleback;
use kanegen_runtime::coulomb::{
    CoulombTrajectory, Friction, rolling_to_sliding_state_rattleback,
    simulate_coulomb_rattleback_rows,
};
use kanegen_runtime::driver::DriveConfig;
use kanegen_runtime::integrate::{Method, Output};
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

#[test]
fn explore() {
    let m = models();
    let x0 = rolling_to_sliding_state_rattleback(&m.rolling, &rattleback::initial_state(), &m.p);
    let cfg = drive(1e-12, Output::Steps);
    let tr = run(&m, x0, 20.0, &cfg, 100.0, 100.0);
    let max = tr.rows.iter().map(|r| r.ff / r.fn_).fold(0.0, f64::max);
    let at = tr.rows.iter().max_by(|a, b| (a.ff / a.fn_).total_cmp(&(b.ff / b.fn_))).unwrap();
    eprintln!("rows {} events {:?} max ratio {max} at t {} fn range {:?}", tr.rows.len(), tr.events, at.t,
        tr.rows.iter().map(|r| r.fn_).fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v))));
    let mut x1 = x0;
    x1[7] += 0.05;
    let tr = run(&m, x1, 5.0, &cfg, 0.3, 0.3);
    eprintln!("slip start: events {:#?} intervals {:?} wf {} e0 {} e_end {}", tr.events, tr.sliding_intervals, tr.work_friction(), tr.energy0, tr.rows.last().unwrap().energy);
    let _ = m.sliding.info();
}
