//! A model read from an Autolev file runs on the runtime unchanged: SymPy's
//! PyDy double pendulum (with a KE() energy output appended) as a
//! `TapeSystem<4>`, integrated by `simulate_system` with DOP853 from the
//! file's INPUT state and parameters, conserves its energy.

use kanegen_codegen::autolev;
use kanegen_runtime::driver::{DriveConfig, SystemRun, simulate_system};
use kanegen_runtime::integrate::{Method, Output};
use kanegen_runtime::{System, TapeSystem};

#[test]
fn autolev_double_pendulum_conserves_energy_on_the_runtime() {
    let mut src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../codegen/tests/data/autolev/double_pendulum.al"
    ))
    .expect("the file");
    src.push_str("ENERGY = KE() - M*G*DOT(P_O_P>, N1>) - M*G*DOT(P_O_R>, N1>)\nOUTPUT ENERGY\n");
    let read = autolev::read_named("double_pendulum", &src).unwrap_or_else(|e| panic!("{e}"));
    let sys = TapeSystem::<4>::new(&read.model).expect("tape system");
    let info = sys.info();
    assert_eq!(info.state, ["q1", "q2", "u1", "u2"]);
    assert_eq!(info.outputs[0].name, "energy");
    let run = SystemRun::new(&sys);
    assert!(info.inputs.is_empty());
    let cfg = DriveConfig {
        method: Method::Dop853,
        rtol: 1e-12,
        atol: 1e-12,
        max_steps: 1_000_000,
        output: Output::Steps,
    };
    // a large swing from the file's start, q = (0.1, 0.2) scaled up
    let x0 = [1.0, 2.0, read.initial_state[2], read.initial_state[3]];
    let mut e0 = None;
    let mut worst = 0.0f64;
    let mut swing = 0.0f64;
    let traj = simulate_system(&run, x0, 5.0, &cfg, &mut |row| {
        let e = row.outputs[0];
        let e0 = *e0.get_or_insert(e);
        worst = worst.max(((e - e0) / e0).abs());
        swing = swing.max((row.x[0] - 1.0).abs());
    })
    .expect("the run completes");
    assert_eq!(traj.outcome.t, 5.0);
    assert!(swing > 0.5, "it moved ({swing})");
    assert!(worst < 1e-9, "energy drift {worst:e}");
}
