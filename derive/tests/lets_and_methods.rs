//! A surface with `let` bindings and method calls compiles and runs: an
//! ordinary test (not a trybuild pass case), so it builds in the workspace's
//! target with everything already compiled; trybuild then only checks the
//! failing cases (`cargo check`, no code generation for the runtime).

use kanegen_runtime::{TopModel, TopParams};

#[derive(kanegen_derive::TopModel)]
#[top(surface = |x, y| {
    let r2 = x * x + y * y;
    let r = r2.sqrt();
    0.01 * r2 - 0.001 * r.powi(3) + 0.002 * x.cos() * y.sin() + 0.0001 * (x.abs() + 1.0).ln()
})]
pub struct Custom;

#[test]
fn a_surface_with_lets_and_methods_compiles_and_runs() {
    let x = [0.7, -0.4, 0.02, -0.01, 0.0, 0.1, 0.2, 300.0];
    let xd = Custom.xdot(&x, &TopParams::paper(), 0.0);
    assert!(xd.iter().all(|v| v.is_finite()));
    let s = Custom.surface(0.7, -0.4);
    assert!(
        (s.h - (0.01 * 0.65 - 0.001 * 0.65f64.powf(1.5)
            + 0.002 * 0.7f64.cos() * (-0.4f64).sin()
            + 0.0001 * 1.7f64.ln()))
        .abs()
            < 1e-15
    );
}
