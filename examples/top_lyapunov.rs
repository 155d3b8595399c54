//! The largest Lyapunov exponent of the paper's top on the bowl (eq. 46),
//! for Table 2's Cases 1-4: unpowered (τ = 0) by Benettin's method with the
//! Jacobian the derive macro generated (`kanegen_runtime::lyapunov`), with
//! its running estimate to show convergence; and, unpowered and powered
//! (the torque band and drag of `kanegen simulate --powered`), by the
//! two-trajectory method on the full simulation (DOP853, band edges as
//! events): a neighbour 1e-6 away in the state, both advanced 0.1 s at a
//! time, the separation's logarithm summed and the neighbour pulled back.
//! Run with `cargo run --release --example top_lyapunov [DURATION [PLOT]]`
//! (default 30 s; PLOT, a .png or .svg path, gets the running estimates
//! of the largest exponent against time, from 5 s on), or
//! `... top_lyapunov robustness [DURATION]` (default 120 s) for the powered
//! estimates' dependence on the separation, start direction and tolerance.
//! `kanegen paper` computes the same two-trajectory estimates (section "Are
//! the powered motions chaotic?", Fig. 14).

use kanegen_runtime::System;
use kanegen_runtime::cases::CASES;
use kanegen_runtime::lyapunov::{
    LyapunovConfig, TwoTrajectoryConfig, lyapunov, top_two_trajectory,
};
use kanegen_runtime::simulate::{Powered, SimConfig};
use kanegen_systems::top::Bowl;

/// The start direction of the neighbour (generic: not along an ignorable
/// coordinate), the separation 1e-6 and the 0.1 s segments used here and by
/// `kanegen paper`.
const DIRECTION: [f64; 8] = [0.3, -0.5, 0.2, 0.4, -0.1, 0.35, -0.45, 0.3];

/// The two-trajectory estimate of the largest exponent over `duration`
/// after 1 s (`kanegen_runtime::lyapunov::top_two_trajectory`, DOP853 at
/// rtol = atol = 1e-12), with the running estimates at 1/4, 1/2, 3/4 of it;
/// an error when a run stops (a fall, a lost contact) or fails.
fn two_trajectory(
    x0: [f64; 8],
    duration: f64,
    powered: bool,
    history: &mut Vec<(f64, f64)>,
) -> Result<(f64, [f64; 3]), String> {
    let sim = SimConfig {
        powered: powered.then(Powered::paper),
        rtol: 1e-12,
        atol: 1e-12,
        ..SimConfig::default()
    };
    let cfg = TwoTrajectoryConfig {
        separation: 1e-6,
        segment: 0.1,
        transient: 1.0,
        duration,
    };
    let l = top_two_trajectory(&Bowl, x0, &DIRECTION, &sim, &cfg).map_err(|e| e.to_string())?;
    if let Some((t, why)) = &l.stopped {
        return Err(format!("{why}, in the segment from t = {t:.1} s"));
    }
    history.extend_from_slice(&l.history);
    let marks = [0.25, 0.5, 0.75].map(|f| l.at(f * duration).unwrap_or(f64::NAN));
    Ok((l.exponent.unwrap_or(f64::NAN), marks))
}

/// `top_lyapunov robustness [DURATION]`: the two-trajectory estimate for
/// powered Cases 3 and 4 with other separations (1e-8, 1e-6, 1e-4), start
/// directions (the generic one, along q1 + q2, along u5) and tolerances
/// (1e-12, 1e-10): the running estimate at 30 s and at the end, S = λ t
/// at both, and the slope of S over the second half.
fn robustness(duration: f64) {
    let dirs = [
        ("generic", DIRECTION),
        ("q1 + q2", [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ("u5", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
    ];
    for c in &CASES[2..] {
        for (name, d) in &dirs {
            for separation in [1e-8, 1e-6, 1e-4] {
                for tol in [1e-12, 1e-10] {
                    let sim = SimConfig {
                        powered: Some(Powered::paper()),
                        rtol: tol,
                        atol: tol,
                        ..SimConfig::default()
                    };
                    let cfg = TwoTrajectoryConfig {
                        separation,
                        segment: 0.1,
                        transient: 1.0,
                        duration,
                    };
                    match top_two_trajectory(&Bowl, c.x0, d, &sim, &cfg) {
                        Ok(l) => {
                            let f = l.fits(0.5);
                            let g = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.4}"));
                            println!(
                                "powered case {}, direction {name}, separation {separation:e}, tolerance {tol:e}: λ at 30 s {}, at {:.0} s {}; S at 30 s {}, at the end {}; slope of S over the second half {}, log-log slope {}",
                                c.number,
                                g(l.at(30.0)),
                                l.span,
                                g(l.exponent),
                                g(l.growth_at(30.0)),
                                g(l.growth_at(l.span)),
                                g(f.map(|f| f.growth_rate)),
                                g(f.and_then(|f| f.loglog_slope)),
                            );
                        }
                        Err(e) => println!("powered case {}: {e}", c.number),
                    }
                }
            }
        }
    }
}

fn main() {
    if std::env::args().nth(1).as_deref() == Some("robustness") {
        let duration = std::env::args()
            .nth(2)
            .and_then(|s| s.parse().ok())
            .unwrap_or(120.0);
        robustness(duration);
        return;
    }
    let duration: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(30.0);
    let plot = std::env::args().nth(2);
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    let p = Bowl.info().defaults();
    let cfg = LyapunovConfig {
        step: 2e-4,
        renormalize_every: 50,
        transient: 1.0,
        duration,
        count: 8,
    };
    for case in CASES {
        let t = std::time::Instant::now();
        match lyapunov(&Bowl, case.x0, &p, &[0.0], &cfg) {
            Ok(l) => {
                curves.push((
                    format!("case {}, Benettin, unpowered", case.number),
                    l.history.iter().map(|(t, e)| (*t, e[0])).collect(),
                ));
                let at = |frac: f64| {
                    let target = frac * duration;
                    l.history
                        .iter()
                        .find(|(s, _)| *s >= target - 1e-9)
                        .map_or(f64::NAN, |(_, e)| e[0])
                };
                let sum: f64 = l.exponents.iter().sum();
                println!(
                    "case {} unpowered, {duration} s after 1 s: largest {:.4} 1/s (running estimate at 1/4, 1/2, 3/4 of the run: {:.4}, {:.4}, {:.4}); all {:?}; sum {:.2e}; {:.1} s",
                    case.number,
                    l.exponents[0],
                    at(0.25),
                    at(0.5),
                    at(0.75),
                    l.exponents
                        .iter()
                        .map(|e| (e * 1e4).round() / 1e4)
                        .collect::<Vec<_>>(),
                    sum,
                    t.elapsed().as_secs_f64()
                );
            }
            Err(e) => println!("case {}: {e}", case.number),
        }
    }
    for powered in [false, true] {
        for case in CASES {
            let t = std::time::Instant::now();
            let mut h = Vec::new();
            let r = two_trajectory(case.x0, duration, powered, &mut h);
            if powered && r.is_ok() {
                curves.push((
                    format!("case {}, two trajectories, powered", case.number),
                    h,
                ));
            }
            match r {
                Ok((l, m)) => println!(
                    "case {} {}, two trajectories, {duration} s after 1 s: largest {l:.4} 1/s (at 1/4, 1/2, 3/4: {:.4}, {:.4}, {:.4}); {:.1} s",
                    case.number,
                    if powered { "powered" } else { "unpowered" },
                    m[0],
                    m[1],
                    m[2],
                    t.elapsed().as_secs_f64()
                ),
                Err(e) => println!(
                    "case {} {}: stopped: {e}",
                    case.number,
                    if powered { "powered" } else { "unpowered" }
                ),
            }
        }
    }
    if let Some(path) = plot {
        // the first seconds' estimates (large, of either sign) would set the scale
        for (_, pts) in &mut curves {
            pts.retain(|(t, _)| *t >= 5.0);
        }
        let series: Vec<kanegen::plot::Series> = curves
            .iter()
            .map(|(label, pts)| kanegen::plot::Series {
                label,
                points: pts,
                kind: kanegen::plot::SeriesKind::Line,
            })
            .collect();
        if let Err(e) = kanegen::plot::time_series(
            std::path::Path::new(&path),
            "The top on the bowl: largest Lyapunov exponent, running estimate",
            "averaging time (s)",
            "largest exponent (1/s)",
            &series,
            Some((0.0, "0")),
        ) {
            eprintln!("plot: {e}");
            std::process::exit(2);
        }
    }
}
