//! One robot's timings for the race (peers/robots/race.py): ns per call of
//! kanegen's emitted `xdot` (compiled in release; also with each call's
//! state depending on the previous call's result, `latency_ns`), of the
//! same model on the tape (`TapeSystem`), of the emitted exact Jacobian
//! ∂ẋ/∂x and of its forward-difference estimate from `xdot`; best of
//! `ROUNDS` rounds over
//! 64 states cycled. Prints one JSON object, with ẋ at the states given on
//! standard input (one `q.. v.. tau..` line each), so that the script checks
//! the accelerations against Pinocchio's and MuJoCo's in the same run.

#![allow(clippy::all)]
#[allow(dead_code)]
mod robot {
    include!(concat!(env!("OUT_DIR"), "/robot.rs"));
}

use std::hint::black_box;
use std::io::BufRead;
use std::time::Instant;

use kanegen_runtime::{System, TapeSystem};

const ROUNDS: usize = 7;

/// The parameters with every damping zero (Pinocchio's and MuJoCo's runs
/// have none).
fn params() -> [f64; robot::NP] {
    let mut p = [0.0; robot::NP];
    for (v, (name, d, _, _)) in p.iter_mut().zip(robot::PARAMS) {
        *v = if name.starts_with("damping_") { 0.0 } else { d };
    }
    p
}

/// Best ns per call of `f` over `ROUNDS` rounds of about `calls` calls.
fn best_ns(calls: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..ROUNDS {
        let t = Instant::now();
        for k in 0..calls {
            f(k);
        }
        best = best.min(t.elapsed().as_nanos() as f64 / calls as f64);
    }
    best
}

fn main() {
    let (n, nu) = (robot::N, robot::NU);
    let p = params();
    // 64 pseudo-random states and efforts (a fixed LCG)
    let mut seed = 0x2028_u64;
    let mut uniform = |lo: f64, hi: f64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    let states: Vec<([f64; robot::N], [f64; robot::NI])> = (0..64)
        .map(|_| {
            let mut x = [0.0; robot::N];
            for (i, v) in x.iter_mut().enumerate() {
                *v = if i < nu {
                    uniform(-3.0, 3.0)
                } else {
                    uniform(-2.0, 2.0)
                };
            }
            let mut tau = [0.0; robot::NI];
            tau.iter_mut().for_each(|t| *t = uniform(-10.0, 10.0));
            (x, tau)
        })
        .collect();
    let calls = (2_000_000 / (robot::N * robot::N)).clamp(2_000, 200_000);
    let emitted = best_ns(calls, |k| {
        let (x, tau) = &states[k & 63];
        black_box(robot::xdot(black_box(x), black_box(&p), black_box(tau)));
    });
    // the same calls made dependent: each state is the cycled one nudged by
    // 1e-12 times the previous call's ẋ, so no call can start before the
    // one before it ends (latency; `emitted_ns` lets calls overlap)
    let mut prev = [0.0; robot::N];
    let latency = best_ns(calls, |k| {
        let (x, tau) = &states[k & 63];
        let mut y = *x;
        for i in 0..n {
            y[i] += 1e-12 * prev[i];
        }
        prev = robot::xdot(black_box(&y), black_box(&p), black_box(tau));
    });
    black_box(prev);
    let text = std::fs::read_to_string(env!("RACE_URDF")).unwrap();
    let t0 = Instant::now();
    let model = kanegen_codegen::urdf::read_named("robot", &text).unwrap();
    let tape_derive_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let tape = TapeSystem::<{ robot::N }>::new(&model).unwrap();
    let tape_build_ms = t1.elapsed().as_secs_f64() * 1e3;
    let tape_ns = best_ns((calls / 10).max(200), |k| {
        let (x, tau) = &states[k & 63];
        black_box(tape.xdot(black_box(x), &p, black_box(tau)));
    });
    // the emitted Jacobian against forward differences of the emitted xdot
    #[cfg(has_jacobian)]
    let jac_ns = Some(best_ns((calls / 20).max(100), |k| {
        let (x, tau) = &states[k & 63];
        black_box(robot::jacobian(black_box(x), black_box(&p), black_box(tau)));
    }));
    #[cfg(not(has_jacobian))]
    let jac_ns: Option<f64> = None;
    #[cfg(has_jacobian)]
    let jac_check = {
        // largest difference from central differences, relative to the
        // largest entry
        let (x, tau) = &states[0];
        let j = robot::jacobian(x, &p, tau);
        let (mut d, mut s) = (0.0f64, 0.0f64);
        for c in 0..n {
            let h = 1e-6;
            let (mut a, mut b) = (*x, *x);
            a[c] += h;
            b[c] -= h;
            let (fa, fb) = (robot::xdot(&a, &p, tau), robot::xdot(&b, &p, tau));
            for r in 0..n {
                let fd = (fa[r] - fb[r]) / (2.0 * h);
                d = d.max((fd - j[r][c]).abs());
                s = s.max(j[r][c].abs());
            }
        }
        Some(d / s)
    };
    #[cfg(not(has_jacobian))]
    let jac_check: Option<f64> = None;
    let fd_ns = best_ns((calls / (2 * n)).max(100), |k| {
        let (x, tau) = &states[k & 63];
        let f0 = robot::xdot(x, &p, tau);
        let mut j = [[0.0; robot::N]; robot::N];
        for c in 0..n {
            let mut y = *x;
            let h = 1e-7 * (1.0 + y[c].abs());
            y[c] += h;
            let f = robot::xdot(black_box(&y), &p, tau);
            for r in 0..n {
                j[r][c] = (f[r] - f0[r]) / h;
            }
        }
        black_box(j);
    });
    // the same states as the emitted code, on the tape: largest difference
    let mut tape_diff = 0.0f64;
    for (x, tau) in &states {
        let (a, b) = (robot::xdot(x, &p, tau), tape.xdot(x, &p, tau));
        for i in 0..n {
            tape_diff = tape_diff.max((a[i] - b[i]).abs() / (1.0 + a[i].abs()));
        }
    }
    // ẋ at the states on standard input: q, v, tau in our joint order
    let mut checks = Vec::new();
    for line in std::io::stdin().lock().lines() {
        let v: Vec<f64> = line
            .unwrap()
            .split_whitespace()
            .map(|s| s.parse().unwrap())
            .collect();
        if v.len() != n + nu {
            continue;
        }
        let x: [f64; robot::N] = v[..n].try_into().unwrap();
        let tau: [f64; robot::NI] = v[n..].try_into().unwrap();
        checks.push(robot::xdot(&x, &p, &tau)[nu..].to_vec());
    }
    let opt = |v: Option<f64>| v.map_or("null".to_string(), |v| format!("{v:.1}"));
    let opt_e = |v: Option<f64>| v.map_or("null".to_string(), |v| format!("{v:.2e}"));
    println!(
        "{{\"dof\": {nu}, \"state\": {:?}, \"emitted_ns\": {emitted:.1}, \"latency_ns\": {latency:.1}, \"tape_ns\": {tape_ns:.1}, \"jacobian_ns\": {}, \"fd_jacobian_ns\": {fd_ns:.1}, \"jacobian_vs_central_differences\": {}, \"tape_vs_emitted\": {tape_diff:.2e}, \"derive_ms\": {}, \"emit_ms\": {}, \"rs_bytes\": {}, \"ops\": {}, \"cse_ms\": {}, \"jacobian_ms\": {}, \"tape_derive_ms\": {tape_derive_ms:.1}, \"tape_build_ms\": {tape_build_ms:.1}, \"accelerations\": {checks:?}}}",
        robot::STATE,
        opt(jac_ns),
        opt_e(jac_check),
        env!("RACE_DERIVE_MS"),
        env!("RACE_EMIT_MS"),
        env!("RACE_RS_BYTES"),
        env!("RACE_OPS"),
        env!("RACE_CSE_MS"),
        env!("RACE_JACOBIAN_MS"),
    );
}
