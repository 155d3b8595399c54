//! The generated Jacobian ∂ẋ/∂x through `kanegen_runtime::System::jacobian`:
//! the code `build.rs` emitted (pendulums, rolling disk), the code
//! `#[derive(TopModel)]` emitted (the top on the bowl) and the tape, each
//! against central differences of its own `xdot`, and compiled against tape.

use kanegen_codegen::systems;
use kanegen_runtime::{System, TapeSystem};
use kanegen_systems::generated::{pendulum_3, rolling_disk};
use kanegen_systems::top::Bowl;

/// Central differences of `s.xdot`, step h·(1 + |xⱼ|), row-major.
fn central<const N: usize>(s: &dyn System<N>, x: &[f64; N], p: &[f64], inp: &[f64]) -> Vec<f64> {
    let mut jac = vec![0.0; N * N];
    for j in 0..N {
        let h = 1e-6 * (1.0 + x[j].abs());
        let (mut xp, mut xm) = (*x, *x);
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (s.xdot(&xp, p, inp), s.xdot(&xm, p, inp));
        for i in 0..N {
            jac[i * N + j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    jac
}

/// Largest |a − b| relative to max(1, max|b|).
fn worst(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

fn check<const N: usize>(name: &str, s: &dyn System<N>, x: &[f64; N], tol_fd: f64) -> Vec<f64> {
    let info = s.info();
    let (p, inp) = (info.defaults(), info.input_defaults());
    let mut jac = vec![f64::NAN; N * N];
    assert!(s.jacobian(x, &p, &inp, &mut jac), "{name}: no Jacobian");
    let fd = central(s, x, &p, &inp);
    let e = worst(&jac, &fd);
    println!("{name}: max |J - central differences| / max(1, |J|) = {e:.2e}");
    assert!(e < tol_fd, "{name}: {e}");
    assert!(
        !s.jacobian(x, &p[1..], &inp, &mut jac),
        "{name}: short p accepted"
    );
    jac
}

#[test]
fn compiled_and_tape_jacobians_match_central_differences_and_each_other() {
    let x3 = [0.1, 0.4, -0.7, 1.1, 0.3, -0.2, 0.5, 0.9];
    let m3 = systems::pendulum(3).unwrap();
    let tape3 = TapeSystem::<8>::new(&m3).unwrap();
    let a = check("pendulum_3 compiled", &pendulum_3::Pendulum3, &x3, 1e-7);
    let b = check("pendulum_3 tape", &tape3, &x3, 1e-7);
    assert!(
        worst(&a, &b) < 1e-12,
        "pendulum_3: compiled vs tape {}",
        worst(&a, &b)
    );

    let xd = [0.3, 0.2, 0.5, 0.1, -0.4, 0.7, -0.3, 8.0];
    let md = systems::rolling_disk().unwrap();
    let taped = TapeSystem::<8>::new(&md).unwrap();
    let a = check(
        "rolling_disk compiled",
        &rolling_disk::RollingDisk,
        &xd,
        1e-7,
    );
    let b = check("rolling_disk tape", &taped, &xd, 1e-7);
    assert!(
        worst(&a, &b) < 1e-12,
        "rolling_disk: compiled vs tape {}",
        worst(&a, &b)
    );
}

#[test]
fn the_tops_derived_jacobian_on_the_bowl_matches_central_differences() {
    // away from the bowl's apex (h is not differentiable at r = 0)
    let x = [1.2, -0.8, 0.15, 0.4, 0.3, 0.7, -1.1, 150.0];
    check("top on the bowl (derive macro)", &Bowl, &x, 1e-7);
}

#[test]
fn a_jacobian_with_a_singular_mass_matrix_is_nan() {
    let info = pendulum_3::Pendulum3.info();
    let mut p = info.defaults();
    p[info.param_index("m3").unwrap()] = 0.0;
    let x = [0.1, 0.4, -0.7, 1.1, 0.3, -0.2, 0.5, 0.9];
    let mut jac = vec![0.0; 64];
    assert!(pendulum_3::Pendulum3.jacobian(&x, &p, &[0.0], &mut jac));
    assert!(jac.iter().all(|v| v.is_nan()));
}

/// The unpowered top on the bowl is conservative: its eight Lyapunov
/// exponents (Benettin's method on the derive macro's Jacobian) sum to
/// about zero, and none is far from zero over 10 s (docs/lyapunov.md has
/// the long runs: the largest falls like 1/t).
#[test]
fn the_unpowered_tops_exponents_sum_to_zero() {
    use kanegen_runtime::cases::CASES;
    use kanegen_runtime::lyapunov::{LyapunovConfig, lyapunov};
    let cfg = LyapunovConfig {
        step: 2e-4,
        renormalize_every: 50,
        transient: 1.0,
        duration: 10.0,
        count: 8,
    };
    let p = Bowl.info().defaults();
    let l = lyapunov(&Bowl, CASES[2].x0, &p, &[0.0], &cfg).unwrap();
    let sum: f64 = l.exponents.iter().sum();
    println!("case 3 unpowered, 10 s: {:?}, sum {sum:e}", l.exponents);
    assert!(sum.abs() < 1e-3, "sum {sum}");
    assert!(
        l.exponents.iter().all(|e| e.abs() < 0.3),
        "{:?}",
        l.exponents
    );
}
