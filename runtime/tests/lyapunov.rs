//! Lyapunov exponents by Benettin's method with the generated Jacobian
//! (`kanegen_runtime::lyapunov`), on the pendulum on a cart (a
//! conservative system): the spectrum sums to about zero and comes in ±
//! pairs, a small oscillation has exponents near zero, and the double
//! pendulum at high energy has a positive largest exponent, which agrees
//! with the two-trajectory estimate (a nearby trajectory renormalized,
//! using ẋ only: independent of the Jacobian).

use kanegen_codegen::systems;
use kanegen_runtime::lyapunov::{
    LargestExponent, LyapunovConfig, LyapunovError, TwoTrajectoryConfig, lyapunov, two_trajectory,
};
use kanegen_runtime::{System, TapeSystem};

fn cfg(count: usize, duration: f64) -> LyapunovConfig {
    LyapunovConfig {
        step: 0.002,
        renormalize_every: 50,
        transient: 5.0,
        duration,
        count,
    }
}

/// `t / step` RK4 steps of the system with its default parameters and zero
/// inputs: the flow for [`two_trajectory`].
fn rk4_flow<const N: usize>(
    s: &dyn System<N>,
    step: f64,
) -> impl FnMut(&[f64; N], f64) -> Result<[f64; N], String> + '_ {
    let p = s.info().defaults();
    let inp = vec![0.0; s.info().inputs.len()];
    move |x0: &[f64; N], t: f64| {
        let h = step;
        let f = |x: &[f64; N]| s.xdot(x, &p, &inp);
        let add = |a: &[f64; N], b: &[f64; N], k: f64| -> [f64; N] {
            std::array::from_fn(|i| a[i] + k * b[i])
        };
        let mut x = *x0;
        for _ in 0..(t / h).round() as usize {
            let k1 = f(&x);
            let k2 = f(&add(&x, &k1, 0.5 * h));
            let k3 = f(&add(&x, &k2, 0.5 * h));
            let k4 = f(&add(&x, &k3, h));
            x = std::array::from_fn(|i| {
                x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        if x.iter().all(|v| v.is_finite()) {
            Ok(x)
        } else {
            Err("not finite".to_string())
        }
    }
}

/// The largest exponent from two trajectories 1e-8 apart (library
/// [`two_trajectory`], ẋ only), renormalized every `renormalize_every` RK4
/// steps, after the same transient.
fn two_trajectory_estimate<const N: usize>(
    s: &dyn System<N>,
    x0: [f64; N],
    c: &LyapunovConfig,
) -> LargestExponent {
    let mut dir = [0.0; N];
    dir[1] = 1.0;
    two_trajectory(
        rk4_flow(s, c.step),
        x0,
        &dir,
        &TwoTrajectoryConfig {
            separation: 1e-8,
            segment: c.step * c.renormalize_every as f64,
            transient: c.transient,
            duration: c.duration,
        },
    )
    .unwrap()
}

#[test]
fn a_small_oscillation_has_exponents_near_zero() {
    let m = systems::pendulum(1).unwrap();
    let s = TapeSystem::<4>::new(&m).unwrap();
    let l = lyapunov(
        &s,
        [0.0, 0.05, 0.0, 0.0],
        &m.defaults(),
        &[0.0],
        &cfg(4, 100.0),
    )
    .unwrap();
    eprintln!("pendulum 1, small oscillation, 100 s: {:?}", l.exponents);
    assert!(
        l.exponents.iter().all(|e| e.abs() < 0.05),
        "{:?}",
        l.exponents
    );
}

#[test]
fn the_double_pendulum_at_high_energy_is_chaotic() {
    let m = systems::pendulum(2).unwrap();
    let s = TapeSystem::<6>::new(&m).unwrap();
    let x0 = [0.0, 2.0, 2.5, 0.0, 0.0, 0.0];
    let c = cfg(6, 100.0);
    let l = lyapunov(&s, x0, &m.defaults(), &[0.0], &c).unwrap();
    let e = &l.exponents;
    let sum: f64 = e.iter().sum();
    let two = two_trajectory_estimate(&s, x0, &cfg(1, 100.0));
    assert!(two.stopped.is_none());
    let two = two.exponent.unwrap();
    eprintln!(
        "pendulum 2 from {x0:?}, 100 s: exponents {e:?}, sum {sum:e}; two-trajectory largest {two}"
    );
    assert!(e[0] > 0.5, "largest exponent {}", e[0]);
    assert!(sum.abs() < 0.02, "a conservative system: the sum is {sum}");
    // ± pairs
    for i in 0..3 {
        assert!(
            (e[i] + e[5 - i]).abs() < 0.05 + 0.02 * e[0],
            "pair {i}: {e:?}"
        );
    }
    assert!(
        (two - e[0]).abs() < 0.15 * e[0],
        "two-trajectory {two} vs Benettin {}",
        e[0]
    );
    // the running estimate is recorded, ending at the result
    let (t, last) = l.history.last().unwrap();
    assert!((t - 100.0).abs() < 1e-9 && (last[0] - e[0]).abs() < 1e-12);
}

/// The two-trajectory estimator on a regular motion (a small oscillation):
/// the estimate falls like 1/t (neighbours separate polynomially), while on
/// the chaotic double pendulum it converges to a positive value and the
/// summed logarithm grows at that rate.
#[test]
fn two_trajectories_tell_regular_from_chaotic() {
    let m1 = systems::pendulum(1).unwrap();
    let s1 = TapeSystem::<4>::new(&m1).unwrap();
    let regular = two_trajectory_estimate(&s1, [0.0, 0.05, 0.0, 0.0], &cfg(1, 200.0));
    let f = regular.fits(0.5).unwrap();
    eprintln!(
        "pendulum 1, small oscillation, two trajectories: at 50, 100, 200 s {:?}, {:?}, {:?}; {f:?}",
        regular.at(50.0),
        regular.at(100.0),
        regular.exponent
    );
    let e = regular.exponent.unwrap();
    assert!(e.abs() < 0.05, "{e}");
    assert!(f.growth_rate.abs() < 0.01, "{f:?}");
    assert!(f.loglog_slope.is_some_and(|k| k < -0.5), "{f:?}");
    assert!(f.growth_rate < 0.5 * e, "{f:?}");

    let m2 = systems::pendulum(2).unwrap();
    let s2 = TapeSystem::<6>::new(&m2).unwrap();
    let chaotic = two_trajectory_estimate(&s2, [0.0, 2.0, 2.5, 0.0, 0.0, 0.0], &cfg(1, 100.0));
    let f = chaotic.fits(0.5).unwrap();
    eprintln!(
        "pendulum 2, high energy, two trajectories: {:?}; {f:?}",
        chaotic.exponent
    );
    let e = chaotic.exponent.unwrap();
    assert!(e > 0.5, "{e}");
    assert!(
        f.growth_rate > 0.5 && (f.growth_rate - e).abs() < 0.3 * e,
        "{f:?}"
    );
    assert!(f.loglog_slope.is_some_and(|k| k.abs() < 0.3), "{f:?}");
}

#[test]
fn bad_settings_are_errors() {
    let m = systems::pendulum(1).unwrap();
    let s = TapeSystem::<4>::new(&m).unwrap();
    let x0 = [0.0, 0.05, 0.0, 0.0];
    let p = m.defaults();
    for c in [
        LyapunovConfig {
            count: 0,
            ..cfg(1, 1.0)
        },
        LyapunovConfig {
            count: 5,
            ..cfg(1, 1.0)
        },
        LyapunovConfig {
            step: 0.0,
            ..cfg(1, 1.0)
        },
        LyapunovConfig {
            duration: f64::NAN,
            ..cfg(1, 1.0)
        },
        LyapunovConfig {
            renormalize_every: 0,
            ..cfg(1, 1.0)
        },
    ] {
        assert!(
            matches!(
                lyapunov(&s, x0, &p, &[0.0], &c),
                Err(LyapunovError::Config(_))
            ),
            "{c:?}"
        );
    }
    // a singular mass matrix: not finite, an error rather than NaN exponents
    let mut bad = p.clone();
    bad[1] = 0.0;
    bad[0] = 0.0;
    assert!(lyapunov(&s, x0, &bad, &[0.0], &cfg(1, 1.0)).is_err());
}
