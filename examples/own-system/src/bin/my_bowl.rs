// A surface of your own for the paper's top, and a powered run of it.
use kanegen_runtime::simulate::{End, Powered, SimConfig, simulate};
use kanegen_runtime::{TopModel, TopParams};

#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| {
    let r2 = x * x + y * y;
    0.05 * r2 - 0.002 * r2 * r2
})]
pub struct MyBowl;

fn main() {
    // q1..q5 (cm, rad), u3, u4, u5 (rad/s): 1 cm out, tilted 0.05 rad, spinning
    let x0 = [1.0, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0];
    println!(
        "xdot at x0: {:?}",
        MyBowl.xdot(&x0, &TopParams::paper(), 0.0)
    );
    let cfg = SimConfig {
        powered: Some(Powered::paper()), // 85 dyne cm inside 0.6 < r < 2.5 cm
        ..SimConfig::default()
    };
    let run = simulate(&MyBowl, x0, 10.0, &cfg).expect("the run completes");
    let outcome = match run.end {
        End::Finished => "finished".to_string(),
        End::Stopped(kind) => format!("stopped: {}", kind.name()),
    };
    let last = run.rows.last().expect("rows");
    println!(
        "{outcome} at t = {:.3} s, {} rows, {} events, spin {:.1} rad/s",
        run.t_end,
        run.rows.len(),
        run.events.len(),
        last.x[7]
    );
}
