// Simulates the double pendulum that build.rs emitted.
#[allow(dead_code)] // the example uses only some of the generated functions
mod double_pendulum {
    include!(concat!(env!("OUT_DIR"), "/double_pendulum.rs"));
}

use kanegen_runtime::driver::{DriveConfig, Inputs, SystemRun, simulate_system};

/// Energy at the start and the largest relative change over a run.
fn run(run: &SystemRun<'_, 4, double_pendulum::DoublePendulum>) -> (f64, f64) {
    let mut energy = Vec::new();
    let x0 = [1.0, 0.5, 0.0, 0.0]; // q1, q2 (rad), u1, u2 (rad/s)
    let cfg = DriveConfig {
        rtol: 1e-12,
        atol: 1e-12,
        ..Default::default()
    };
    simulate_system(run, x0, 10.0, &cfg, &mut |row| energy.push(row.outputs[0]))
        .expect("the run finishes");
    let e0 = energy[0];
    (
        e0,
        energy
            .iter()
            .map(|e| ((e - e0) / e0).abs())
            .fold(0.0, f64::max),
    )
}

fn main() {
    let free = SystemRun::new(&double_pendulum::DoublePendulum); // defaults, T = 0
    let (e0, drift) = run(&free);
    println!("free: E0 = {e0:.6} J, largest relative energy change {drift:.1e}");
    let mut driven = SystemRun::new(&double_pendulum::DoublePendulum);
    driven.params[1] = 1.0; // m2 = 1 kg
    driven.inputs = Inputs::Function(Box::new(|t, _x, inp| inp[0] = 0.5 * t.sin()));
    let (_, change) = run(&driven);
    println!(
        "driven by T = 0.5 sin t: energy changed by up to {:.1}%",
        100.0 * change
    );
}

#[test]
fn the_free_pendulum_conserves_energy_and_the_motor_does_work() {
    assert!(run(&SystemRun::new(&double_pendulum::DoublePendulum)).1 < 1e-9);
    let mut driven = SystemRun::new(&double_pendulum::DoublePendulum);
    driven.inputs = Inputs::Function(Box::new(|t, _x, inp| inp[0] = 0.5 * t.sin()));
    assert!(run(&driven).1 > 1e-3);
}
